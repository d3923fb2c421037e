# share/lcem/plots/density.gp - a scalar field (an energy density) as a colour
# map over the reference rectangle (figs. 11, 14).
# Set by lcem.figures.density: datafile, title_text, cX1 cX2 cf (columns), ev (grid stride),
# flo fhi (colour range), field_label, logc (1: log colour scale).
set title title_text noenhanced
set xlabel 'X_1 (mm)'
set ylabel 'X_2 (mm)'
set size ratio -1
set autoscale fix
set tics out
unset key
set palette defined (0 '#440154', 0.25 '#3b528b', 0.5 '#21918c', 0.75 '#5ec962', 1 '#fde725')
if (logc) { set logscale cb }
set cbrange [flo:fhi]
set cblabel field_label noenhanced
plot datafile skip 1 every ev:ev using (column(cX1)*1e3):(column(cX2)*1e3):(column(cf)) with image notitle
