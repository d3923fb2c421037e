# share/lcem/plots/isolines.gp - contours of a scalar field over the reference
# rectangle (figs. 9, 12: the out-of-plane displacement z).
# Set by lcem.figures.isolines: datafile, title_text, cX1 cX2 cf (columns), ev (grid stride),
# fscale (factor to plotted units), flo fhi fstep (colour range; the levels
# are flo + k fstep strictly inside it, 0 included for a signed field), field_label,
# background (1: colour map under black lines, 0: lines coloured by level),
# diverging (1: a signed field, blue-white-red).
set title title_text noenhanced
set xlabel 'X_1 (mm)'
set ylabel 'X_2 (mm)'
set view map
set size ratio -1
set autoscale fix
set tics out
unset key
set contour base
set cntrparam linear
set cntrparam levels incremental flo + fstep, fstep, fhi - 0.5 * fstep
# (lines on white get a palette without white in the middle)
if (diverging) {
    if (background) {
        set palette defined (0 '#2166ac', 0.25 '#67a9cf', 0.5 '#f7f7f7', 0.75 '#ef8a62', 1 '#b2182b')
    } else {
        set palette defined (0 '#2166ac', 0.5 '#505050', 1 '#b2182b')
    }
} else {
    set palette defined (0 '#440154', 0.25 '#3b528b', 0.5 '#21918c', 0.75 '#5ec962', 1 '#fde725')
}
set cbrange [flo:fhi]
set cblabel field_label noenhanced
if (background) {
    set cntrlabel onecolor
    splot datafile skip 1 every ev:ev using (column(cX1)*1e3):(column(cX2)*1e3):(column(cf)*fscale) with pm3d notitle, \
          datafile skip 1 every ev:ev using (column(cX1)*1e3):(column(cX2)*1e3):(column(cf)*fscale) \
          with lines nosurface lc rgb 'black' lw 1 notitle
} else {
    splot datafile skip 1 every ev:ev using (column(cX1)*1e3):(column(cX2)*1e3):(column(cf)*fscale) \
          with lines nosurface lc palette lw 1.5 notitle
}
