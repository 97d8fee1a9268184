# Falsification (make falsify, docs/falsification.md): the best robustness found so far against
# the simulations spent, for one controller (the paper's, feedforward_feedback, unless
# -e "controller='...'" names another). One panel per problem, one colour per falsifier: the
# median over the repetitions as a line, their range (min-max) as a shaded band, both as steps
# (the best so far holds until a better one is found). Below 0 the requirement is violated. The
# y axis is asinh(robustness / 0.1): linear within about +-0.1 of the boundary, logarithmic
# beyond; a robustness below -2 (a run that did not finish has -1 or less) is drawn at -2. The
# problems and falsifiers are those of convergence.csv, in its order.
load "paper_figures/common.gp"
if (!exists("controller")) controller = "feedforward_feedback"
f = results . "/falsification/convergence.csv"
summary_file = results . "/falsification/summary.csv"

# Unique names of a column (1: property, 3: falsifier) among the controller's rows, in file order.
names(c) = system(sprintf("awk -F, -v c=%d -v k='%s' 'NR > 1 && $2 == k && !seen[$c]++ { print $c }' '%s'", c, controller, f))
problems = names(1)
falsifiers = names(3)
if (words(problems) == 0) {
  print sprintf("falsification_convergence.gp: %s has no row of controller %s", f, controller)
  exit status 1
}
budget = system(sprintf("awk -F, -v k='%s' 'NR > 1 && $2 == k && $4 > m { m = $4 } END { print m + 0 }' '%s'", controller, f)) + 0
repetitions = system(sprintf("awk -F, 'NR == 2 { print $4 }' '%s' 2>/dev/null", summary_file))

# The rows of one problem x falsifier, with the header (columns go by name), as steps: before
# each row the previous row's values again at this row's simulation.
rows(p, fa) = sprintf("\"< awk -F, -v OFS=, -v p='%s' -v k='%s' -v fa='%s' 'NR == 1 { print; next } $1 == p && $2 == k && $3 == fa { if (n++) print $1, $2, $3, $4, m, lo, hi; print; m = $5; lo = $6; hi = $7 }' '%s'\"", \
  p, controller, fa, f)
# A robustness cell: empty (not known) and +inf are left out; -inf and anything below ymin is
# drawn at ymin.
ymin = -2.0
clipped(c) = strcol(c) eq '' || strcol(c) eq 'inf' ? NaN : (strcol(c) eq '-inf' ? ymin : (column(c) < ymin ? ymin : column(c)))
colour(i) = word("#1b9e77 #d95f02 #7570b3 #e7298a #66a61e #e6ab02 #a6761d #666666", (i - 1) % 8 + 1)
band(p, i) = sprintf("%s using 'simulation':(clipped('min')):(clipped('max')) with filledcurves fs transparent solid 0.22 noborder lc rgb '%s' notitle", \
  rows(p, word(falsifiers, i)), colour(i))
median_line(p, i) = sprintf("%s using 'simulation':(clipped('median')) with lines lw 2.2 lc rgb '%s' notitle", \
  rows(p, word(falsifiers, i)), colour(i))
# The plot command of a panel: every band first, so that no band covers a median line.
band_list(p, i) = i > words(falsifiers) ? "" : band(p, i) . ", " . band_list(p, i + 1)
median_list(p, i) = i > words(falsifiers) ? "" : median_line(p, i) . ", " . median_list(p, i + 1)
boundary = "0 with lines dt 2 lw 1.5 lc rgb '#222222' notitle, ymin with lines dt 3 lw 1 lc rgb '#888888' notitle"
plot_of(p) = "plot " . band_list(p, 1) . median_list(p, 1) . boundary
# The key, alone in the panel after the last problem's.
key_entry(i) = sprintf("keyentry with lines lw 2.2 lc rgb '%s' title '%s (median)'", colour(i), word(falsifiers, i))
key_list(i) = i > words(falsifiers) ? "" : key_entry(i) . ", " . key_list(i + 1)
key_plot = "plot NaN notitle, " . key_list(1) . \
  "keyentry with boxes fs transparent solid 0.22 noborder lc rgb '#777777' title 'min-max over the repetitions', \
   keyentry with lines dt 2 lw 1.5 lc rgb '#222222' title 'robustness 0: the requirement''s boundary', \
   keyentry with lines dt 3 lw 1 lc rgb '#888888' title 'robustness below -2 drawn at -2'"

n = words(problems)
columns = n + 1 < 3 ? n + 1 : 3
panel_rows = int((n + columns) / columns)
s = 0.1
# One y range for every panel, so that they compare: up to the largest finite robustness shown,
# with a little room above it.
highest = system(sprintf("awk -F, -v k='%s' 'NR > 1 && $2 == k && $7 != \"\" && $7 != \"inf\" && (!n++ || $7 + 0 > m) { m = $7 + 0 } END { print (n ? m : 0.5) }' '%s'", controller, f)) + 0
ytop = s * sinh(asinh((highest > 0 ? highest : 0.05) / s) + 0.25)
# The panels' axes (again before each terminal: the key's panel unsets them).
axes = "set border; set tics; set grid; set nonlinear y via asinh(y / s) inverse s * sinh(y); \
  set ytics (-2, -1, -0.5, -0.2, -0.1, 0, 0.1, 0.2, 0.5, 1, 2, 5, 10, 20, 50) nomirror; set xtics nomirror; \
  set logscale x; set xrange [1:(budget > 1 ? budget : 2)]; set yrange [ymin - 0.2:ytop]; \
  set xlabel 'simulations'; set ylabel 'best robustness so far (asinh scale)'"
span = (repetitions eq '' ? 'over the repetitions' : sprintf('over %s repetitions', repetitions))
heading = sprintf("Falsification of %s: best robustness against simulations, median and min-max %s", \
  controller, span)
do_plot = "set multiplot layout " . panel_rows . "," . columns . " title heading noenhanced font ',12'; \
  eval axes; unset key; \
  do for [j = 1:n] { set title word(problems, j) font ',11' noenhanced; eval plot_of(word(problems, j)) }; \
  unset title; unset border; unset tics; unset xlabel; unset ylabel; unset grid; \
  unset logscale x; unset nonlinear y; set xrange [0:1]; set yrange [0:1]; \
  set key center center box opaque noenhanced font ',11' spacing 1.4 width 2; \
  eval key_plot; \
  unset multiplot"
width = 80 + 560 * columns
height = 70 + 430 * panel_rows
set terminal pngcairo size width,height font "Sans,10"
set output figures . "/falsification_convergence.png"
@do_plot
set terminal svg size width,height font "Sans,10" dynamic
set output figures . "/falsification_convergence.svg"
@do_plot
set output
