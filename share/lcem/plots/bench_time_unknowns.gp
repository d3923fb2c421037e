# bench_time_unknowns.gp - wall time to relative error 1e-6 against the number of
# free unknowns, one line per backend, one panel per case (scripts/bench/paper.lua).
#   gnuplot -e "dir='out/bench'; cases='...'; backends='...'; out='x.png'" bench_time_unknowns.gp
set terminal pngcairo size 1200,450 font ",11"
set output out
set logscale xy
set format y "10^{%L}"
set xlabel "free unknowns"
set ylabel "wall time to 1e-6 (s)"
set grid
set key top left
n = words(cases)
set multiplot layout 1, n title "time to relative energy error 1e-6 against problem size (log-log)" font ",12"
do for [i = 1:n] {
  c = word(cases, i)
  set title sprintf("%s", c) noenhanced
  file(b) = sprintf("%s/growth_%s_%s.dat", dir, c, b)
  plot for [b in backends] file(b) using 1:2 with linespoints pt 7 lw 2 title b
}
unset multiplot
