# Falsification (make falsify, docs/falsification.md): how often each falsifier falsified each
# controller on each problem. One heat map per falsifier, problems across, controllers down;
# each cell coloured by the falsification rate and labelled with the falsified repetitions out of
# the repetitions run (grey "-": none ran, as in a shard's folder). The problems, controllers and
# falsifiers are those of summary.csv, in its order.
load "paper_figures/common.gp"
f = results . "/falsification/summary.csv"

# Unique names of a column (1: property, 2: controller, 3: falsifier), in file order.
names(c) = system(sprintf("awk -F, -v c=%d 'NR > 1 && !seen[$c]++ { print $c }' '%s'", c, f))
problems = names(1)
controllers = names(2)
falsifiers = names(3)
if (words(falsifiers) == 0) {
  print sprintf("falsification_rates.gp: %s has no row", f)
  exit status 1
}
# The rows of one falsifier, with the header and two columns more: the problem's and the
# controller's place (0, 1, ...) in the orders above.
rows(fa) = sprintf("\"< awk -F, -v OFS=, -v fa='%s' 'NR == 1 { print $0, \\\"problem_index\\\", \\\"controller_index\\\"; next } { if (!($1 in p)) p[$1] = np++; if (!($2 in c)) c[$2] = nc++ } $3 == fa { print $0, p[$1], c[$2] }' '%s'\"", fa, f)
ran(x) = strcol('falsification_rate') ne ''
cell_label = "(ran(0) ? sprintf('%d/%d', column('falsified'), column('repetitions')) : '-')"
heat(fa) = sprintf("plot %s using 'problem_index':'controller_index':(0.5):(0.5):(ran(0) ? column('falsification_rate') : NaN):xtic(strcol('property')):ytic(strcol('controller')) with boxxyerror fs solid 1.0 border lc rgb 'white' fc palette notitle, \
  '' using (ran(0) ? NaN : column('problem_index')):'controller_index':(0.5):(0.5) with boxxyerror fs solid 1.0 border lc rgb 'white' fc rgb '#cccccc' notitle, \
  '' using 'problem_index':'controller_index':%s with labels font ',11' noenhanced notitle", rows(fa), cell_label)

np = words(problems)
nc = words(controllers)
nf = words(falsifiers)
set palette defined (0 '#f7fcf5', 0.25 '#fee391', 0.5 '#fdae61', 0.75 '#f46d43', 1 '#d73027')
set cbrange [0:1]
set cbtics 0.25
set cblabel 'falsification rate'
unset grid
unset key
set tics scale 0
set xtics noenhanced font ',10' nomirror
set ytics noenhanced font ',10' nomirror
set xrange [-0.5:np - 0.5]
set yrange [nc - 0.5:-0.5]
set title noenhanced font ',11'
set lmargin 30
do_plot = "set multiplot layout " . nf . ",1 title 'Falsification rate: falsified repetitions out of those run, every controller on every problem' font ',12'; \
  do for [j = 1:nf] { set title 'falsifier ' . word(falsifiers, j); eval heat(word(falsifiers, j)) }; \
  unset multiplot"
width = 520 + 150 * np
height = 60 + nf * (90 + 38 * nc)
set terminal pngcairo size width,height font "Sans,10"
set output figures . "/falsification_rates.png"
@do_plot
set terminal svg size width,height font "Sans,10" dynamic
set output figures . "/falsification_rates.svg"
@do_plot
set output
