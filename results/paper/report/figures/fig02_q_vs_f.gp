# Flow rate against rotation frequency (paper Fig. 2)
# Written by `silo report`. Edit freely; `gnuplot fig02_q_vs_f.gp` in this folder rewrites
# fig02_q_vs_f.pdf (vector, 8.5 cm wide), fig02_q_vs_f.png (300 dpi) and fig02_q_vs_f.svg from fig02_q_vs_f.dat; silo_style.gp holds the style.
set encoding utf8
data = 'fig02_q_vs_f.dat'
width_cm = 8.500; height_cm = 10.040
do for [fmt in "pdf png svg"] {
reset
load 'silo_style.gp'
set output 'fig02_q_vs_f.'.fmt
set multiplot layout 2,2 margins 0.2059,0.9706,0.1096,0.8914 spacing 0.1882,0.1046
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
set label 1 '(a) spheres' at graph 0,1.06 left front noenhanced font ",7"
set label 4 '{/:Italic Q} (g s^{-1})' at graph -0.5714, graph 0.5 center rotate by 90
set xrange [-0.0768:1.357]
set xtics 0,0.5
set yrange [36.4265:677.416]
set ytics 200
set key at screen 0.5, screen 0.995 center top vertical maxrows 2 Left reverse samplen 1.5 width 1 spacing 0.9 font ",6"
plot data index 0 using 1:2:3 with yerrorlines ls 1 title 'D = 42 mm' noenhanced, \
     data index 1 using 1:2:3 with yerrorlines ls 2 title 'D = 48 mm' noenhanced, \
     data index 2 using 1:2:3 with yerrorlines ls 3 title 'D = 54 mm' noenhanced, \
     data index 3 using 1:2:3 with yerrorlines ls 4 title 'D = 60 mm' noenhanced, \
     data index 4 using 1:2:3 with yerrorlines ls 5 title 'D = 70 mm' noenhanced, \
     data index 5 using 1:2:3 with yerrorlines ls 6 title 'D = 80 mm' noenhanced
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
set label 1 '(b) L/d = 2.5' at graph 0,1.06 left front noenhanced font ",7"
set xrange [-0.0768:1.357]
set xtics 0,0.5
set yrange [77.1255:223.068]
set ytics 50
unset key
plot data index 6 using 1:2:3 with yerrorlines ls 4 notitle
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
set label 1 '(c) L/d = 3.3' at graph 0,1.06 left front noenhanced font ",7"
set label 3 '{/:Italic f} (Hz)' at graph 0.5, graph -0.2500 center
set label 4 '{/:Italic Q} (g s^{-1})' at graph -0.5714, graph 0.5 center rotate by 90
set xrange [-0.0768:1.357]
set xtics 0,0.5
set yrange [46.9316:581.434]
set ytics 100
unset key
plot data index 7 using 1:2:3 with yerrorlines ls 2 notitle, \
     data index 8 using 1:2:3 with yerrorlines ls 3 notitle, \
     data index 9 using 1:2:3 with yerrorlines ls 4 notitle, \
     data index 10 using 1:2:3 with yerrorlines ls 5 notitle, \
     data index 11 using 1:2:3 with yerrorlines ls 6 notitle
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
set label 1 '(d) L/d = 4' at graph 0,1.06 left front noenhanced font ",7"
unset logscale
set xrange [0:1]
set yrange [0:1]
unset xtics
unset ytics
unset xlabel
set label 2 'no finished runs' at graph 0.5,0.5 center noenhanced font ",6"
plot NaN notitle
set xtics
set ytics
unset multiplot

set output
}
