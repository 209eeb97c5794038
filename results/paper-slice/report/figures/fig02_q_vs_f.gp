# Flow rate against rotation frequency (paper Fig. 2)
# Written by `silo report`. Edit freely; `gnuplot fig02_q_vs_f.gp` in this folder rewrites
# fig02_q_vs_f.pdf (vector, 8.5 cm wide), fig02_q_vs_f.png (300 dpi) and fig02_q_vs_f.svg from fig02_q_vs_f.dat; silo_style.gp holds the style.
set encoding utf8
data = 'fig02_q_vs_f.dat'
width_cm = 8.500; height_cm = 5.270
do for [fmt in "pdf png svg"] {
reset
load 'silo_style.gp'
set output 'fig02_q_vs_f.'.fmt
set multiplot layout 1,2 margins 0.2059,0.9706,0.2087,0.8539 spacing 0.1882,0.1992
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
set label 3 '{/:Italic f} (Hz)' at graph 0.5, graph -0.2500 center
set label 4 '{/:Italic Q} (g s^{-1})' at graph -0.5714, graph 0.5 center rotate by 90
set xrange [-0.0768:1.357]
set xtics 0,0.5
set yrange [230.135:260.726]
set ytics 10
set key at screen 0.5, screen 0.995 center top vertical maxrows 1 Left reverse samplen 1.5 width 1 spacing 0.9 font ",6"
plot data index 0 using 1:2:3 with yerrorlines ls 1 title 'D = 60 mm' noenhanced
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
set label 1 '(b) L/d = 3.3' at graph 0,1.06 left front noenhanced font ",7"
set label 3 '{/:Italic f} (Hz)' at graph 0.5, graph -0.2500 center
set xrange [-0.0768:1.357]
set xtics 0,0.5
set yrange [52.7617:235.986]
set ytics 50
unset key
plot data index 1 using 1:2:3 with yerrorlines ls 1 notitle
unset multiplot

set output
}
