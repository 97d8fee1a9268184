# Fig 2: total tracking error, feedback control only (speed step 100 -> 130 m/s, NOE manoeuvre).
load "paper_figures/common.gp"
data = results . "/fig2/trajectory.csv"
lqr = results . "/fig2/trajectory_lqr.csv"
set title "Fig 2: NOE manoeuvre, feedback control only (eps1 = 0.1, beta1 = 0.01, beta2 = 0.2)"
set xlabel "time t (s)"
set ylabel "total tracking error sqrt(e_X^2 + e_Z^2) (m)"
set xrange [0:120]
set yrange [0:*]
plotcmd = "plot data using 't_s':'total_error_m' with lines lw 2 lc rgb '#1f77b4' title 'printed gains k', \
  lqr using 't_s':'total_error_m' with lines lw 1.5 dt 2 lc rgb '#d62728' title 'suite LQR gains (Q, R of the paper)'"
set terminal pngcairo size 1000,600 font "Sans,11"
set output figures . "/fig2.png"
@plotcmd
set terminal svg size 1000,600 font "Sans,11" dynamic
set output figures . "/fig2.svg"
@plotcmd
set output
