# The look of every figure of this report, loaded by each NAME.gp after it set fmt (pdf, png
# or svg), width_cm and height_cm. Edit here to restyle them all.
dpi = 300
if (fmt eq "pdf") { set terminal pdfcairo enhanced color size width_cm/2.54, height_cm/2.54 font "Helvetica,8" linewidth 1 }
if (fmt eq "png") { set terminal pngcairo enhanced color size int(width_cm/2.54*dpi+0.5), int(height_cm/2.54*dpi+0.5) font "Helvetica,8" fontscale dpi/72 linewidth dpi/72 }
if (fmt eq "svg") { set terminal svg enhanced size width_cm/2.54*72, height_cm/2.54*72 font "Helvetica,8" background rgb '#ffffff' }
set style line 1 lc rgb '#0072B2' pt 7 ps 0.45 lw 1.2
set style line 2 lc rgb '#D55E00' pt 5 ps 0.45 lw 1.2
set style line 3 lc rgb '#009E73' pt 9 ps 0.45 lw 1.2
set style line 4 lc rgb '#CC79A7' pt 13 ps 0.45 lw 1.2
set style line 5 lc rgb '#E69F00' pt 11 ps 0.45 lw 1.2
set style line 6 lc rgb '#56B4E9' pt 7 ps 0.45 lw 1.2
set style line 7 lc rgb '#000000' pt 5 ps 0.45 lw 1.2
set style line 8 lc rgb '#999999' pt 9 ps 0.45 lw 1.2
set style line 100 lc rgb '#000000' dt 2 lw 1
set style line 101 lc rgb '#000000' pt 6 ps 0.6 lw 1
set tics scale 0.6 font ",7"
set key samplen 1.5 spacing 0.9 font ",6"
set palette defined (0 '#440154', 1 '#3b528b', 2 '#21918c', 3 '#5ec962', 4 '#fde725')
