# Effective acceleration on the axis at D = 60 mm (paper Fig. 10)
# Written by `silo report`. Edit freely; `gnuplot fig10_aeff_D60.gp` in this folder rewrites
# fig10_aeff_D60.pdf (vector, 8.5 cm wide), fig10_aeff_D60.png (300 dpi) and fig10_aeff_D60.svg from fig10_aeff_D60.dat; silo_style.gp holds the style.
set encoding utf8
data = 'fig10_aeff_D60.dat'
width_cm = 8.500; height_cm = 7.010
do for [fmt in "pdf png svg"] {
reset
load 'silo_style.gp'
set output 'fig10_aeff_D60.'.fmt
set multiplot layout 1,1 margins 0.2059,0.9706,0.1569,0.7989 spacing 0.1882,0.1498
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
set yrange [-0.978779:0.0608816]
set ytics 0.2
set key at screen 0.5, screen 0.995 center top vertical maxrows 3 Left reverse samplen 1.5 width 1 spacing 0.9 font ",6"
plot data index 0 using 1:2 with lines ls 2 title 'L/d = 2.5, 0 Hz' noenhanced, \
     data index 1 using 1:2 with lines ls 2 dt 2 title 'L/d = 2.5, 0.32 Hz' noenhanced, \
     data index 2 using 1:2 with lines ls 3 title 'L/d = 3.3, 0 Hz' noenhanced, \
     data index 3 using 1:2 with lines ls 3 dt 2 title 'L/d = 3.3, 0.32 Hz' noenhanced, \
     data index 0 using 1:2:3 with yerrorbars ls 2 pt 0 notitle, \
     data index 1 using 1:2:3 with yerrorbars ls 2 pt 0 notitle, \
     data index 2 using 1:2:3 with yerrorbars ls 3 pt 0 notitle, \
     data index 3 using 1:2:3 with yerrorbars ls 3 pt 0 notitle, \
     keyentry with lines ls 1 title 'spheres, 0 Hz' noenhanced, \
     keyentry with lines ls 1 dt 2 title 'spheres, 0.32 Hz' noenhanced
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
set lmargin at screen 0.5882
set rmargin at screen 0.9476
set bmargin at screen 0.2853
set tmargin at screen 0.5549
unset key
set tics font ",5" scale 0.4
set object 1 rectangle from graph 0, graph 0 to graph 1, graph 1 behind fc rgb '#ffffff' fillstyle solid noborder
set label 2 'spheres' at graph 0.95, graph 0.15 right font ",6"
set xrange [0.03:4.97]
set xtics 2
set yrange [-1.16815:0.111086]
set ytics 0.5
plot data index 4 using 1:2 with lines ls 1 notitle, data index 5 using 1:2 with lines ls 1 dt 2 notitle, data index 4 using 1:2:3 with yerrorbars ls 1 pt 0 notitle, data index 5 using 1:2:3 with yerrorbars ls 1 pt 0 notitle
unset object 1
unset multiplot

set output
}
