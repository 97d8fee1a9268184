# Fig 3: control responses over the first 2 s, feedback control only.
load "paper_figures/common.gp"
data = results . "/fig2/trajectory.csv"
set xlabel "time t (s)"
set xrange [0:2]
set key autotitle columnhead
do_plot = "set multiplot layout 2,1 title 'Fig 3: control responses, feedback control only (printed gains)'; \
  set ylabel 'u_x = T/(m g) (thrust / weight)'; \
  plot data using 't_s':'u_x' with lines lw 2 lc rgb '#1f77b4' title 'u_x'; \
  set ylabel 'u_m = M/I_y (rad/s^2)'; \
  plot data using 't_s':'u_m_radps2' with lines lw 2 lc rgb '#2ca02c' title 'u_m'; \
  unset multiplot"
set terminal pngcairo size 1000,700 font "Sans,11"
set output figures . "/fig3.png"
@do_plot
set terminal svg size 1000,700 font "Sans,11" dynamic
set output figures . "/fig3.svg"
@do_plot
set output
