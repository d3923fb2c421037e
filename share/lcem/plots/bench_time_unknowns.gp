# bench_time_unknowns.gp - wall time to relative error 1e-6 against the number of
# free unknowns, one line per run, one panel per case (scripts/bench/paper.lua).
# Panel i: casei, tagsi (file names' run parts), namesi (legend).
#   gnuplot -e "dir='out/bench'; n=1; case1='frozen_up_up'; tags1='newton lbfgs'; names1='newton lbfgs'; out='x.png'" bench_time_unknowns.gp
set terminal pngcairo size (n > 1 ? 1200 : 700),450 font ",11"
set output out
set logscale xy
set format y "10^{%L}"
set xlabel "free unknowns"
set ylabel "wall time to 1e-6 (s)"
set grid
set key bottom right noenhanced font ",9"
set multiplot layout 1, n title "time to relative energy error 1e-6 against problem size (log-log)" font ",12"
do for [i = 1:n] {
  c = value(sprintf("case%d", i))
  tags = value(sprintf("tags%d", i))
  names = value(sprintf("names%d", i))
  # sprintf: a bare one-letter variable after `set title` is not read as the title
  set title sprintf("%s", c) noenhanced
  file(t) = sprintf("%s/growth_%s_%s.dat", dir, c, t)
  plot for [j = 1:words(tags)] file(word(tags, j)) using 1:2 with linespoints pt 7 lw 2 title word(names, j)
}
unset multiplot
