# Effective acceleration on the axis, fast rotation, D = 48 mm (supplement Fig. S4)
# Written by `silo report`. Edit freely; `gnuplot figS4_aeff_D48.gp` in this folder rewrites
# figS4_aeff_D48.pdf (vector, 8.5 cm wide), figS4_aeff_D48.png (300 dpi) and figS4_aeff_D48.svg from figS4_aeff_D48.dat; silo_style.gp holds the style.
set encoding utf8
data = 'figS4_aeff_D48.dat'
width_cm = 8.500; height_cm = 6.370
do for [fmt in "pdf png svg"] {
reset
load 'silo_style.gp'
set output 'figS4_aeff_D48.'.fmt
set multiplot layout 1,1 margins 0.2059,0.9706,0.1727,0.8791 spacing 0.1882,0.1648
unset label
unset logscale
unset arrow
set autoscale
set xtics autofreq
set ytics autofreq
unset mxtics
unset mytics
set key default
set key top right Left reverse samplen 1.5 spacing 0.9 font ",6"
set format x '%h'
set format y '%h'
set label 3 '{/:Italic z}/{/:Italic D}' at graph 0.5, graph -0.1889 center
set label 4 '{/:Italic a}_{eff} / {/:Italic g}' at graph -0.2154, graph 0.5 center rotate by 90
set xrange [0.03:4.97]
set xtics 1
set yrange [-1.10859:0.0653451]
set ytics 0.2
set key at screen 0.5, screen 0.995 center top vertical maxrows 1 Left reverse samplen 1.5 width 1 spacing 0.9 font ",6"
plot data index 0 using 1:2 with lines ls 1 title 'spheres, 0 Hz' noenhanced, \
     data index 1 using 1:2 with lines ls 1 dt 2 title 'spheres, 1.28 Hz' noenhanced, \
     data index 1 using 1:2:3 with yerrorbars ls 1 pt 0 notitle
unset multiplot

set output
}
