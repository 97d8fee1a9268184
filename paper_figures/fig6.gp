# Fig 6: total tracking error with feedforward plus feedback (eps1 = 1, beta1 = 6, beta2 = 8).
load "paper_figures/common.gp"
paper = results . "/fig6/paper_initial_state.csv"
exact = results . "/fig6/exact_initial_state.csv"
nofeed = results . "/fig6/feedback_only_same_gains.csv"
set xlabel "time t (s)"
set xrange [0:120]
do_plot = "set multiplot layout 2,1 title 'Fig 6: NOE manoeuvre, feedback plus feedforward control'; \
  set ylabel 'total error (m)'; set yrange [0:*]; unset logscale y; \
  plot paper using 't_s':'total_error_m' with lines lw 2 lc rgb '#1f77b4' title 'printed initial state (0, 130, 0, 0, 0.0227, 0)'; \
  set ylabel 'total error (m), log scale'; set logscale y; set yrange [1e-10:100]; set format y '10^{%L}'; \
  plot paper using 't_s':'total_error_m' with lines lw 2 lc rgb '#1f77b4' title 'printed initial state', \
       exact using 't_s':'total_error_m' with lines lw 2 lc rgb '#2ca02c' title 'exact initial state (0, 0, 0, eta_s(0))', \
       nofeed using 't_s':'total_error_m' with lines lw 2 dt 2 lc rgb '#d62728' title 'same gains, no feedforward'; \
  unset multiplot; unset logscale y; set format y"
set terminal pngcairo size 1000,800 font "Sans,11"
set output figures . "/fig6.png"
@do_plot
set terminal svg size 1000,800 font "Sans,11" dynamic
set output figures . "/fig6.svg"
@do_plot
set output
