# Work-precision diagram of the two 120 s closed loops (`make bench`): CPU time against the largest
# deviation of the total-error trajectory from the rtol 1e-13 reference, one curve per integrator
# configuration over rtol 1e-4 .. 1e-12; the figures' setting (CVODE Adams, rtol 1e-10) circled.
# Data: bench/work_precision.cpp -> results/work_precision.csv.
set datafile separator ","
set datafile commentschars "#"
system("mkdir -p " . figures)
data = results . "/work_precision.csv"
configs = "cvode-adams cvode-adams-maxord6-lsetup50 cvode-bdf arkode-dormand-prince-7-4-5 arkode-fehlberg-13-7-8 dop853 verner7 verner7-free verner7-hermite"
colors = "#1f77b4 #17becf #d62728 #2ca02c #9467bd #ff7f0e #8c564b #e377c2 #7f7f7f"
set logscale xy
set format y "10^{%L}"
set grid xtics ytics mxtics mytics lc rgb "#dddddd"
set key inside right top font ",8" box opaque
set xlabel "CPU time per 120 s run (ms), median of interleaved repetitions"
set ylabel "max |total error - reference| (m)"
pick(c, k) = (strcol(1) eq k && strcol(2) eq c) ? $5 : NaN
pickdefault(k) = (strcol(1) eq k && $9 == 1) ? $5 : NaN
panel(k, name) = sprintf("set title '%s'; plot for [i=1:words(configs)] data using 4:(pick(word(configs, i), '%s')) with linespoints lw 1.5 pt 7 ps 0.6 lc rgb word(colors, i) title word(configs, i), data using 4:(pickdefault('%s')) with points pt 6 ps 2.5 lw 2 lc rgb 'black' title 'figures: cvode-adams, rtol 1e-10'", name, k, k)
draw = "set multiplot layout 1,2; \
  eval panel('feedback_only', 'Fig 2 case: feedback only, speed step 100 -> 130 m/s'); \
  eval panel('feedforward', 'Fig 6 case: feedforward + feedback, paper initial state'); \
  unset multiplot"
set terminal pngcairo size 1400,620 font "Sans,10"
set output figures . "/work_precision.png"
eval draw
set terminal svg size 1400,620 font "Sans,10" dynamic
set output figures . "/work_precision.svg"
eval draw
set output
