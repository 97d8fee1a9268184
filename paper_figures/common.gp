# Shared look of the figures. Called with -e "results='...'; figures='...'".
if (!exists("results")) results = "build/results"
if (!exists("figures")) figures = "build/figures"
system("mkdir -p " . figures)
set datafile separator ","
# The first row of every CSV names its columns; the scripts select columns by those names.
set datafile columnheaders
set key autotitle columnhead
set grid lc rgb "#dddddd"
set key top right box opaque
set border lw 1.2
