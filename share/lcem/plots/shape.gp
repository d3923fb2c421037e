# share/lcem/plots/shape.gp - the deformed surface in 3-D, coloured by z (fig. 8).
# Set by lcem.figures.shape: datafile, title_text, cx cy cz (columns of x, y, z
# in m), ev (grid stride), zlo zhi (colour range, mm), zstep (z tic step, mm),
# rot_x rot_z (view, deg).
set title title_text noenhanced
set xlabel 'x (mm)'
set ylabel 'y (mm)'
set zlabel 'z (mm)' rotate parallel
set view rot_x, rot_z, 1.35
set view equal xyz
set xyplane relative 0
set autoscale fix
set ztics zstep
set border 4095 lc rgb '#808080'
set grid xtics ytics ztics lc rgb '#d0d0d0'
unset key
set pm3d depthorder
set pm3d lighting primary 0.45 specular 0.15
# blue (down) - white - red (up)
set palette defined (0 '#2166ac', 0.25 '#67a9cf', 0.5 '#f7f7f7', 0.75 '#ef8a62', 1 '#b2182b')
set cbrange [zlo:zhi]
set cblabel 'z (mm)'
set colorbox vertical user origin 0.88, 0.2 size 0.025, 0.6
splot datafile skip 1 every ev:ev using (column(cx)*1e3):(column(cy)*1e3):(column(cz)*1e3):(column(cz)*1e3) \
      with pm3d notitle
