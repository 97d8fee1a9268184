# Iterative learning (make ilc): the max total error of iterative_learning against the trial
# number, the median over the perturbed aircraft of each sigma and the nominal aircraft; solid,
# learning from the stable inversion's theta* (trial 0 is feedforward_feedback); dashed, from the
# trim (trial 0 is feedback only); dotted, the stable inversion's median error of the same
# aircraft. Left ideal, right limited actuators.
load "paper_figures/common.gp"
f = results . "/ilc/curves.csv"
groups = "nominal sigma_5 sigma_10 sigma_20"
label(g) = g == 1 ? "nominal aircraft" : g == 2 ? "sigma 5 %" : g == 3 ? "sigma 10 %" : "sigma 20 %"
colour(g) = word("#000000 #1b9e77 #d95f02 #7570b3", g)
pick(g, m, s) = sprintf("(strcol('group') eq '%s' && strcol('actuators') eq '%s' && strcol('start') eq '%s')", \
  word(groups, g), m, s)
curve(g, m, s, dash, title) = sprintf("f using (%s ? column('trial') : NaN):(column('p50_max_total_error_m')) \
  with linespoints lw 2 dt %d pt 7 ps 0.6 lc rgb '%s' title '%s'", pick(g, m, s), dash, colour(g), title)
reference(g, m) = sprintf("f using (%s ? column('trial') : NaN):(column('p50_stable_inversion_max_total_error_m')) \
  with lines lw 1.5 dt 3 lc rgb '%s' notitle", pick(g, m, 'stable_inversion'), colour(g))
panel(m) = sprintf("set title '%s actuators'; plot %s, %s, %s, %s, %s, %s, %s, %s, %s, %s, %s, %s, \
  NaN with lines lw 2 dt 1 lc rgb '#555555' title 'from the stable inversion', \
  NaN with lines lw 2 dt 2 lc rgb '#555555' title 'from the trim', \
  NaN with lines lw 1.5 dt 3 lc rgb '#555555' title 'stable inversion alone'", m, \
  curve(1, m, 'stable_inversion', 1, label(1)), curve(2, m, 'stable_inversion', 1, label(2)), \
  curve(3, m, 'stable_inversion', 1, label(3)), curve(4, m, 'stable_inversion', 1, label(4)), \
  curve(1, m, 'trim', 2, ''), curve(2, m, 'trim', 2, ''), curve(3, m, 'trim', 2, ''), curve(4, m, 'trim', 2, ''), \
  reference(1, m), reference(2, m), reference(3, m), reference(4, m))

set logscale y
set format y '10^{%L}'
set yrange [0.01:30]
set xlabel 'trial'
set ylabel 'max total error (m), median over the aircraft'
set key top right font ',8' box opaque
do_plot = "set multiplot layout 1,2 title 'Iterative learning control on the NOE of Fig 6: nominal and perturbed aircraft'; \
  eval panel('ideal'); eval panel('limited'); unset multiplot"
set terminal pngcairo size 1500,650 font "Sans,10"
set output figures . "/ilc.png"
@do_plot
set terminal svg size 1500,650 font "Sans,10" dynamic
set output figures . "/ilc.svg"
@do_plot
set output
