# share/lcem/plots/branch.gp - a bifurcation diagram (scene:continuation's
# branches).  Set by lcem.figures.branch: datafile (x, y, branch number;
# index 0 the stable segments, 1 the unstable ones, 2 the located folds and
# branch points; segments of two points separated by blank lines),
# title_text, xlabel_text, ylabel_text.  One colour per branch (its
# number as the line type); the key shows the styles in black.
set title title_text noenhanced
set xlabel xlabel_text noenhanced
set ylabel ylabel_text
set key outside right top noenhanced
set grid lc rgb '#d8d8d8'
set tics out
plot datafile index 0 using 1:2:3 with lines lw 2 dt 1 lc variable notitle, \
     datafile index 1 using 1:2:3 with lines lw 2 dt 2 lc variable notitle, \
     datafile index 2 using 1:2 with points pt 7 ps 1.2 lc rgb '#000000' title 'fold / branch point', \
     NaN with lines lw 2 dt 1 lc rgb '#000000' title 'stable (index 0)', \
     NaN with lines lw 2 dt 2 lc rgb '#000000' title 'unstable'
