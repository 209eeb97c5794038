# Orientation of the rods at the orifice against f at D = 60 mm (paper Fig. 9)
# Written by `silo report`. Edit freely; `gnuplot fig09_orientation_D60.gp` in this folder rewrites
# fig09_orientation_D60.pdf (vector, 8.5 cm wide), fig09_orientation_D60.png (300 dpi) and fig09_orientation_D60.svg from fig09_orientation_D60.dat; silo_style.gp holds the style.
set encoding utf8
data = 'fig09_orientation_D60.dat'
width_cm = 8.500; height_cm = 9.140
do for [fmt in "pdf png svg"] {
reset
load 'silo_style.gp'
set output 'fig09_orientation_D60.'.fmt
set multiplot layout 2,2 margins 0.2059,0.9706,0.1204,0.8698 spacing 0.2235,0.1149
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
set label 4 '<{/:Italic O}_{zz}>' at graph -0.6087, graph 0.5 center rotate by 90
set label 1 '(a) ' at graph 0,1.06 left front noenhanced font ",7"
set xrange [-0.0768:1.357]
set xtics 0,0.5
set yrange [0.28226:0.668814]
set ytics 0.1
set key at screen 0.5, screen 0.995 center top vertical maxrows 2 Left reverse samplen 1.5 width 1 spacing 0.9 font ",6"
plot data index 0 using 1:2:3 with yerrorlines ls 2 title 'L/d = 2.5' noenhanced, \
     data index 1 using 1:2:3 with yerrorlines ls 3 title 'L/d = 3.3' noenhanced, \
     keyentry with lines ls 7 dt 3 lw 0.8 title 'random axes (S floor)'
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
set label 1 '(b) ' at graph 0,1.06 left front noenhanced font ",7"
set label 4 '<{/:Italic O}_{rr}>' at graph -0.6087, graph 0.5 center rotate by 90
set xrange [-0.0768:1.357]
set xtics 0,0.5
set yrange [0.18004:0.519209]
set ytics 0.1
unset key
plot data index 2 using 1:2:3 with yerrorlines ls 2 notitle, \
     data index 3 using 1:2:3 with yerrorlines ls 3 notitle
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
set label 3 '{/:Italic f} (Hz)' at graph 0.5, graph -0.2931 center
set label 4 '<{/:Italic O}_{θθ}>' at graph -0.6087, graph 0.5 center rotate by 90
set label 1 '(c) ' at graph 0,1.06 left front noenhanced font ",7"
set xrange [-0.0768:1.357]
set xtics 0,0.5
set yrange [0.142885:0.250684]
set ytics 0.05
unset key
plot data index 4 using 1:2:3 with yerrorlines ls 2 notitle, \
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
set label 3 '{/:Italic f} (Hz)' at graph 0.5, graph -0.2931 center
set label 1 '(d) ' at graph 0,1.06 left front noenhanced font ",7"
set label 4 '<{/:Italic S}>' at graph -0.6087, graph 0.5 center rotate by 90
set xrange [-0.0768:1.357]
set xtics 0,0.5
set yrange [0.384277:0.70061]
set ytics 0.1
unset key
plot data index 6 using 1:2:3 with yerrorlines ls 2 notitle, \
     data index 7 using 1:2 with lines ls 2 dt 3 lw 0.8 notitle, \
     data index 8 using 1:2:3 with yerrorlines ls 3 notitle, \
     data index 9 using 1:2 with lines ls 3 dt 3 lw 0.8 notitle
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
set lmargin at screen 0.3195
set rmargin at screen 0.4656
set bmargin at screen 0.7112
set tmargin at screen 0.8508
unset key
set tics font ",5" scale 0.4
set object 1 rectangle from graph 0, graph 0 to graph 1, graph 1 behind fc rgb '#ffffff' fillstyle solid noborder
set label 2 '<{/:Italic O}_{rr}>' at graph 0.95, graph 0.15 right font ",6"
set xrange [-0.0768:1.357]
set xtics 0,0.5
set yrange [0.18004:0.519209]
set ytics 0.2
set format x ''
plot data index 10 using 1:2:3 with yerrorlines ls 2 notitle, data index 11 using 1:2:3 with yerrorlines ls 3 notitle
unset object 1
unset multiplot

set output
}
