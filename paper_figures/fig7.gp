# Fig 7: control responses with feedback plus feedforward control (printed initial state).
load "paper_figures/common.gp"
paper = results . "/fig6/paper_initial_state.csv"
set xlabel "time t (s)"
set xrange [0:120]
do_plot = "set multiplot layout 2,1 title 'Fig 7: control responses, feedback plus feedforward control'; \
  set ylabel 'u_x = T/(m g) (thrust / weight)'; \
  plot paper using 't_s':'u_x' with lines lw 2 lc rgb '#1f77b4' title 'u_x'; \
  set ylabel 'u_m = M/I_y (rad/s^2)'; \
  plot paper using 't_s':'u_m_radps2' with lines lw 2 lc rgb '#2ca02c' title 'u_m'; \
  unset multiplot"
set terminal pngcairo size 1000,700 font "Sans,11"
set output figures . "/fig7.png"
@do_plot
set terminal svg size 1000,700 font "Sans,11" dynamic
set output figures . "/fig7.svg"
@do_plot
set output
