# Drop and rise of Q(f) against L/d (paper Fig. 3)
# Written by `silo report`. Edit freely; `gnuplot fig03_drop_rise.gp` in this folder rewrites
# fig03_drop_rise.pdf (vector, 8.5 cm wide), fig03_drop_rise.png (300 dpi) and fig03_drop_rise.svg from fig03_drop_rise.dat; silo_style.gp holds the style.
set encoding utf8
data = 'fig03_drop_rise.dat'
width_cm = 8.500; height_cm = 9.440
do for [fmt in "pdf png svg"] {
reset
load 'silo_style.gp'
set output 'fig03_drop_rise.'.fmt
set multiplot layout 2,1 margins 0.2059,0.9647,0.1165,0.8845 spacing 0.1412,0.0900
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
set label 1 '(a) drop' at graph 0,1.06 left front noenhanced font ",7"
set label 4 '{/:Italic Q}_{min} / {/:Italic Q}_0' at graph -0.2171, graph 0.5 center rotate by 90
set xrange [0.816:3.484]
set xtics 0.5
set yrange [0.308339:1.05263]
set ytics 0.2
set key at screen 0.5, screen 0.995 center top vertical maxrows 2 Left reverse samplen 1.5 width 1 spacing 0.9 font ",6"
plot data index 0 using 1:2:3 with yerrorbars ls 1 title 'D/d* = 7' noenhanced, \
     data index 1 using 1:2:3 with yerrorbars ls 2 title 'D/d* = 8' noenhanced, \
     data index 2 using 1:2 with lines ls 3 dt 2 notitle, \
     data index 2 using 1:2:3 with yerrorbars ls 3 title 'D = 60 mm' noenhanced, \
     data index 3 using 1:2:3 with yerrorbars ls 4 title 'D = 70 mm' noenhanced, \
     data index 4 using 1:2:3 with yerrorbars ls 5 title 'D = 80 mm' noenhanced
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
set label 1 '(b) rise' at graph 0,1.06 left front noenhanced font ",7"
set label 3 '{/:Italic L}/{/:Italic d}' at graph 0.5, graph -0.2656 center
set label 4 '{/:Italic Q}_{1.28 Hz} / {/:Italic Q}_{min}' at graph -0.2171, graph 0.5 center rotate by 90
set xrange [0.816:3.484]
set xtics 0.5
set yrange [0.907323:1.47989]
set ytics 0.1
unset key
plot data index 0 using 1:4:5 with yerrorbars ls 1 notitle, \
     data index 1 using 1:4:5 with yerrorbars ls 2 notitle, \
     data index 2 using 1:4 with lines ls 3 dt 2 notitle, \
     data index 2 using 1:4:5 with yerrorbars ls 3 notitle, \
     data index 3 using 1:4:5 with yerrorbars ls 4 notitle, \
     data index 4 using 1:4:5 with yerrorbars ls 5 notitle
unset multiplot

set output
}
