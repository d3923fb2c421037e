# share/lcem/plots/director.gp - the in-plane director as headless segments over
# the reference rectangle, coloured by its angle from X1 (fig. 15).
# Set by lcem.figures.director: datafile, title_text, cX1 cX2 (reference point),
# cd1 cd2 (director components), ev (every ev-th lattice point), seg (segment
# length, mm), field_label.
set title title_text noenhanced
set xlabel 'X_1 (mm)'
set ylabel 'X_2 (mm)'
set size ratio -1
set tics out
unset key
set autoscale fix
set offsets graph 0.02, graph 0.02, graph 0.04, graph 0.04
set palette defined (0 '#440154', 0.25 '#3b528b', 0.5 '#21918c', 0.75 '#5ec962', 1 '#fde725')
set cbrange [0:90]
set cbtics 15
set cblabel sprintf('%s: angle from X_1 (deg)', field_label) noenhanced
# a director is a line, not an arrow: fold the angle into [0, 90]
angle(a, b) = atan2(abs(b), abs(a)) * 180 / pi
plot datafile skip 1 every ev:ev \
     using (column(cX1)*1e3 - 0.5*seg*column(cd1)):(column(cX2)*1e3 - 0.5*seg*column(cd2)): \
           (seg*column(cd1)):(seg*column(cd2)):(angle(column(cd1), column(cd2))) \
     with vectors nohead lc palette lw 1.5 notitle
