# Tracking envelope (make envelope): for every NOE cell (duration T, height H, both log axes) the
# max total error of each method on a log colour scale, failures in their own colours; and the
# stable inversion: Picard's largest update ratio and its iterations, with o where Picard failed
# but Newton collocation converged and x where both failed.
load "paper_figures/common.gp"
f = results . "/envelope/cells.csv"

# The grid from the data: log-spaced, so every cell spans a factor sqrt(r) either side.
stats f using (column('height_m')) nooutput
hmin = STATS_min; hmax = STATS_max; cells = STATS_records
stats f using (column('height_m') == hmin ? 1 : 0) nooutput
nT = STATS_sum; nH = cells / nT
stats f using (column('duration_s')) nooutput
tmin = STATS_min; tmax = STATS_max
rH = nH > 1 ? (hmax / hmin)**(1.0 / (nH - 1)) : 2.0
rT = nT > 1 ? (tmax / tmin)**(1.0 / (nT - 1)) : 2.0
sH = sqrt(rH); sT = sqrt(rT)

# x y xlow xhigh ylow yhigh of a cell, x given (NaN hides the cell).
box(x) = sprintf("(%s):(column('height_m')):(column('duration_s')/sT):(column('duration_s')*sT):(column('height_m')/sH):(column('height_m')*sH)", x)
only(run, name) = sprintf("strcol('%s_class') eq '%s' ? column('duration_s') : NaN", run, name)
failure(run, name, colour) = sprintf("'' using %s with boxxyerror fs solid 1.0 noborder lc rgb '%s' notitle", box(only(run, name)), colour)
ok_cells(run) = sprintf("f using %s:(column('%s_max_total_error_m')) with boxxyerror fs solid 1.0 noborder lc palette notitle", box(only(run, 'ok')), run)
keys = "keyentry with boxes fs solid 1.0 lc rgb '#000000' title 'diverged', \
  keyentry with boxes fs solid 1.0 lc rgb '#bdbdbd' title 'inversion failed', \
  keyentry with boxes fs solid 1.0 lc rgb '#e7298a' title 'transform infeasible', \
  keyentry with boxes fs solid 1.0 lc rgb '#d95f02' title 'actuator limits exceeded'"
panel(run, label) = sprintf("set title '%s'; plot %s, %s, %s, %s, %s, %s", label, ok_cells(run), \
  failure(run, 'diverged', '#000000'), failure(run, 'inversion_failed', '#bdbdbd'), \
  failure(run, 'transform_infeasible', '#e7298a'), failure(run, 'actuator_limits_exceeded', '#d95f02'), keys)
picard_failed(c) = sprintf("strcol('picard_class') eq 'inversion_failed' && strcol('collocation_class') eq '%s' ? column('duration_s') : NaN", c)
markers = sprintf("f using (%s):(column('height_m')) with points pt 6 ps 0.9 lw 1.5 lc rgb '#000000' title 'Picard failed, collocation converged', \
  f using (%s):(column('height_m')) with points pt 2 ps 0.7 lc rgb '#d62728' title 'both failed'", picard_failed('ok'), picard_failed('inversion_failed'))
# Where Picard failed before any update was known (an iterate outside the transform's domain);
# tested on the text, since a row whose plotted column is "nan" is skipped whatever the formula.
no_history = sprintf("f using %s with boxxyerror fs solid 1.0 noborder lc rgb '#bdbdbd' title 'Picard failed (no update history)'", \
  box("strcol('picard_class') eq 'inversion_failed' && strcol('picard_iterations') eq 'nan' ? column('duration_s') : NaN"))
inversion(value, label) = sprintf("set title '%s'; plot f using %s:(%s) with boxxyerror fs solid 1.0 noborder lc palette notitle, %s, %s", label, box("column('duration_s')"), value, no_history, markers)

set palette defined (0 '#440154', 1 '#3b528b', 2 '#21908d', 3 '#5dc963', 4 '#fde725')
set logscale xy
set xrange [tmin / sT : tmax * sT]
set yrange [hmin / sH : hmax * sH]
set xlabel 'NOE duration T (s)'
set ylabel 'NOE height H (m)'
set grid front lc rgb '#888888'
set key bottom right font ',8' box opaque
do_plot = "set multiplot layout 2,3 title 'Tracking envelope: max total error over NOE height x duration (130 m/s, from trim)'; \
  set logscale cb; set cbrange [1e-3:1e3]; set format cb '10^{%L}'; set cblabel 'max total error (m)'; \
  eval panel('feedback_only_ideal', 'feedback only, ideal actuators'); \
  eval panel('feedback_only_limited', 'feedback only, limited actuators'); \
  unset logscale cb; set cbrange [0:1.3]; set format cb '%g'; set cblabel 'largest update_k / update_{k-1}'; \
  eval inversion(\"column('picard_contraction_max')\", 'Picard: contraction ratio'); \
  set logscale cb; set cbrange [1e-3:1e3]; set format cb '10^{%L}'; set cblabel 'max total error (m)'; \
  eval panel('feedforward_feedback_ideal', 'feedforward + feedback, ideal actuators'); \
  eval panel('feedforward_feedback_limited', 'feedforward + feedback, limited actuators'); \
  unset logscale cb; set cbrange [0:60]; set format cb '%g'; set cblabel 'iterations (max 60)'; \
  eval inversion(\"column('picard_iterations')\", 'Picard: iterations'); \
  unset multiplot"
set terminal pngcairo size 1800,1100 font "Sans,10"
set output figures . "/envelope.png"
@do_plot
set terminal svg size 1800,1100 font "Sans,10" dynamic
set output figures . "/envelope.svg"
@do_plot
set output
