# bench_error_time.gp - relative energy error against wall time, one line per
# run, for one case and mesh of scripts/bench/paper.lua (tags: the file names'
# run parts, names: the legend, word for word).
#   gnuplot -e "dir='out/bench'; section='B'; case='frozen_up_up'; cells='50x20'; tags='newton newton-L3'; names='newton newton@3'; title='...'; out='x.png'" bench_error_time.gp
set terminal pngcairo size 900,600 font ",11"
set output out
set logscale xy
set format y "10^{%L}"
set format x "10^{%L}"
set xlabel "wall time of the solve (s)"
set ylabel "|E(t) - E_{ref}| / |E_{ref}|"
set title title noenhanced
set grid
set key outside right top noenhanced
set yrange [1e-16:*]
set arrow 1 from graph 0, first 1e-3 to graph 1, first 1e-3 nohead dt 2 lc rgb "gray40"
set arrow 2 from graph 0, first 1e-6 to graph 1, first 1e-6 nohead dt 2 lc rgb "gray40"
file(t) = sprintf("%s/err_%s_%s_%s_%s.dat", dir, section, case, cells, t)
plot for [i = 1:words(tags)] file(word(tags, i)) using ($1 > 0 ? $1 : 1e-4):3 with linespoints pt 7 ps 0.4 lw 2 title word(names, i)
