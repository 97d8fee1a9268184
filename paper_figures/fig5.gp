# Fig 5: ideal driven dynamics of the NOE manoeuvre: the bounded theta*(t) and theta*'(t).
load "paper_figures/common.gp"
data = results . "/fig5/theta_star.csv"
set xlabel "time t (s)"
set xrange [-8:128]
do_plot = "set multiplot layout 3,1 title 'Fig 5: ideal driven dynamics, NOE manoeuvre (bounded solution of eq 41, noncausal stable inversion)'; \
  set ylabel 'theta* (rad)'; \
  plot data using 't_s':'theta_star_rad' with lines lw 2 lc rgb '#1f77b4' title 'theta*'; \
  set ylabel 'theta*dot (rad/s)'; \
  plot data using 't_s':'theta_star_dot_radps' with lines lw 2 lc rgb '#d62728' title 'theta*dot'; \
  set ylabel 'u_x* = T*/(m g)'; \
  plot data using 't_s':'ux_star' with lines lw 2 lc rgb '#2ca02c' title 'u_x*'; \
  unset multiplot"
set terminal pngcairo size 1000,900 font "Sans,11"
set output figures . "/fig5.png"
@do_plot
set terminal svg size 1000,900 font "Sans,11" dynamic
set output figures . "/fig5.svg"
@do_plot
set output
