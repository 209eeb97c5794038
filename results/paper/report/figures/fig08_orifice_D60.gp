# Orifice averages against f at D = 60 mm (paper Fig. 8)
# Written by `silo report`. Edit freely; `gnuplot fig08_orifice_D60.gp` in this folder rewrites
# fig08_orifice_D60.pdf (vector, 8.5 cm wide), fig08_orifice_D60.png (300 dpi) and fig08_orifice_D60.svg from fig08_orifice_D60.dat; silo_style.gp holds the style.
set encoding utf8
data = 'fig08_orifice_D60.dat'
width_cm = 8.500; height_cm = 9.770
do for [fmt in "pdf png svg"] {
reset
load 'silo_style.gp'
set output 'fig08_orifice_D60.'.fmt
set multiplot layout 3,1 margins 0.2059,0.9294,0.1126,0.9519 spacing 0.1412,0.0205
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
set label 4 '<φ>' at graph -0.2276, graph 0.5 center rotate by 90
set label 1 '(a)' at graph 1.02,0.9 left front
set format x ''
set xrange [-0.0768:1.357]
set xtics 0,0.5
set yrange [0.27479:0.421406]
set ytics 0.05
set key at screen 0.5, screen 0.995 center top vertical maxrows 1 Left reverse samplen 1.5 width 1 spacing 0.9 font ",6"
plot data index 0 using 1:2:3 with yerrorlines ls 1 title 'spheres' noenhanced, \
     data index 1 using 1:2:3 with yerrorlines ls 2 title 'L/d = 2.5' noenhanced, \
     data index 2 using 1:2:3 with yerrorlines ls 3 title 'L/d = 3.3' noenhanced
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
set label 4 '<{/:Italic v}_z> (m s^{-1})' at graph -0.2276, graph 0.5 center rotate by 90
set label 1 '(b)' at graph 1.02,0.9 left front
set format x ''
set xrange [-0.0768:1.357]
set xtics 0,0.5
set yrange [-0.456091:-0.0879371]
set ytics 0.1
unset key
plot data index 3 using 1:2:3 with yerrorlines ls 1 notitle, \
     data index 4 using 1:2:3 with yerrorlines ls 2 notitle, \
     data index 5 using 1:2:3 with yerrorlines ls 3 notitle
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
set label 3 '{/:Italic f} (Hz)' at graph 0.5, graph -0.3269 center
set label 4 '<{/:Italic p}_k> (Pa)' at graph -0.2276, graph 0.5 center rotate by 90
set label 1 '(c)' at graph 1.02,0.9 left front
set xrange [-0.0768:1.357]
set xtics 0,0.5
set yrange [2.81637:11.6842]
set ytics 2
unset key
plot data index 6 using 1:2:3 with yerrorlines ls 1 notitle, \
     data index 7 using 1:2:3 with yerrorlines ls 2 notitle, \
     data index 8 using 1:2:3 with yerrorlines ls 3 notitle
unset multiplot

set output
}
