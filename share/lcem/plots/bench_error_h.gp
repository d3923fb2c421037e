# bench_error_h.gp - discretisation error of the converged references against h
# (relative to the Richardson value), per case of scripts/bench/paper.lua.
#   gnuplot -e "dir='out/bench'; cases='frozen_up_up ...'; out='x.png'" bench_error_h.gp
set terminal pngcairo size 1200,450 font ",11"
set output out
set logscale xy
set format y "10^{%L}"
set xlabel "h (mm)"
set ylabel "|E_h - E_{Richardson}| / |E_{Richardson}|"
set grid
set key bottom right
n = words(cases)
set multiplot layout 1, n title "discretisation error against h (log-log)" font ",12"
do for [i = 1:n] {
  c = word(cases, i)
  set title sprintf("%s", c) noenhanced
  f = sprintf("%s/disc_%s.dat", dir, c)
  plot f using 1:2 with linespoints pt 7 lw 2 title "membrane", \
       f using 1:3 with linespoints pt 5 lw 2 title "Laplacian", \
       f using 1:4 with linespoints pt 9 lw 2 title "total"
}
unset multiplot
