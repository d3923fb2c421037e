# share/lcem/plots/history.gp - energies against the iteration (figs. 10, 13).
# Set by lcem.figures.history: datafile (x, then one column per series, in
# 1e-6 N m), title_text, nseries, series_title[], nstages, stage_x[],
# stage_name[] (where each stage starts), logy (1: log scale).
set title title_text noenhanced
set xlabel 'iteration'
set ylabel 'energy (10^{-6} N m)'
set key outside right top noenhanced
set grid lc rgb '#d8d8d8'
set tics out
if (logy) { set logscale y }
if (nstages > 1) {
    do for [i = 1:nstages] {
        set arrow i from first stage_x[i], graph 0 to first stage_x[i], graph 1 nohead dt 2 lc rgb '#808080'
        set label i stage_name[i] at first stage_x[i], graph 0.98 offset 0.5, 0 left front noenhanced tc rgb '#606060'
    }
}
plot for [i = 1:nseries] datafile using 1:(column(i + 1)) with lines lw 2 title series_title[i]
