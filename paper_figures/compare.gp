# Method comparison (make compare): total tracking error of each method on the paper's NOE
# (250 m, 120 s) and a harder one (500 m, 60 s), with ideal and limited actuators, and the error
# of the eps = 0 design against its gain lambda.
load "paper_figures/common.gp"
dir = results . "/compare/"
file(m, a) = dir . "errors_" . m . "_" . a . ".csv"
sweep = dir . "lambda_sweep.csv"
curves(m, a) = sprintf("plot '%s' using 't_s':'naive_inversion_total_error_m' with lines lw 2 lc rgb '#9467bd' title 'naive inversion', \
  '' using 't_s':'approximate_minimum_phase_total_error_m' with lines lw 2 lc rgb '#ff7f0e' title 'eps = 0 design (best lambda)', \
  '' using 't_s':'feedback_only_total_error_m' with lines lw 2 lc rgb '#d62728' title 'feedback only (Fig 2)', \
  '' using 't_s':'feedforward_feedback_total_error_m' with lines lw 2 lc rgb '#1f77b4' title 'feedforward + feedback (Fig 6)', \
  '' using 't_s':'feedforward_feedback_exact_start_total_error_m' with lines lw 2 dt 2 lc rgb '#2ca02c' title 'same, exact start'", file(m, a))
do_plot = "set multiplot layout 2,3 title 'Method comparison: total tracking error (m), log scale'; \
  set logscale y; set format y '10^{%L}'; set yrange [1e-14:1e3]; set xlabel 'time t (s)'; set key bottom right font ',8'; \
  set title 'NOE 250 m, 120 s, ideal actuators'; @c1; \
  set title 'NOE 500 m, 60 s, ideal actuators'; @c2; \
  set title 'eps = 0 design against lambda (ideal)'; set xlabel 'lambda (1/s)'; set logscale x; set yrange [1e-3:1e3]; \
  plot sweep using 'lambda':'noe_250m_120s_max_total_error_m' with linespoints lw 2 pt 7 lc rgb '#ff7f0e' title 'NOE 250 m, 120 s', \
       '' using 'lambda':'noe_500m_60s_max_total_error_m' with linespoints lw 2 pt 5 lc rgb '#8c564b' title 'NOE 500 m, 60 s'; \
  unset logscale x; set yrange [1e-14:1e3]; set xlabel 'time t (s)'; \
  set title 'NOE 250 m, 120 s, limited actuators'; @c3; \
  set title 'NOE 500 m, 60 s, limited actuators'; @c4; \
  unset multiplot; unset logscale y; set format y; unset title"
c1 = curves("noe_250m_120s", "ideal")
c2 = curves("noe_500m_60s", "ideal")
c3 = curves("noe_250m_120s", "limited")
c4 = curves("noe_500m_60s", "limited")
set terminal pngcairo size 1500,900 font "Sans,10"
set output figures . "/compare.png"
@do_plot
set terminal svg size 1500,900 font "Sans,10" dynamic
set output figures . "/compare.svg"
@do_plot
set output
