# Flow rate against orifice size, semilog (paper Fig. 5)
# Written by `silo report`. Edit freely; `gnuplot fig05_q_vs_d_semilog.gp` in this folder rewrites
# fig05_q_vs_d_semilog.pdf (vector, 8.5 cm wide), fig05_q_vs_d_semilog.png (300 dpi) and fig05_q_vs_d_semilog.svg from fig05_q_vs_d_semilog.dat; silo_style.gp holds the style.
set encoding utf8
data = 'fig05_q_vs_d_semilog.dat'
width_cm = 8.500; height_cm = 13.890
do for [fmt in "pdf png svg"] {
reset
load 'silo_style.gp'
set output 'fig05_q_vs_d_semilog.'.fmt
set multiplot layout 3,2 margins 0.2059,0.9706,0.0792,0.9215 spacing 0.1882,0.0756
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
set label 1 '(a) f = 0 Hz' at graph 0,1.06 left front noenhanced font ",7"
set label 4 '{/:Italic Q} (g s^{-1})' at graph -0.5714, graph 0.5 center rotate by 90
set xrange [38.9384:84.025]
set xtics 10
set logscale y
set yrange [60.2854:821.591]
set mytics 10
set ytics (80, 100, 150, 200, 300, 500)
set mytics 10
set key at screen 0.5, screen 0.995 center top vertical maxrows 2 Left reverse samplen 1.5 width 1 spacing 0.9 font ",6"
plot data index 0 using 1:2:3 with yerrorlines ls 1 title 'spheres' noenhanced, \
     data index 1 using 1:2:3 with yerrorbars ls 2 title 'L/d = 2.5' noenhanced, \
     data index 2 using 1:2:3 with yerrorlines ls 3 title 'L/d = 3.3' noenhanced, \
     data index 3 using 1:2 with lines ls 3 lw 0.8 dt 3 notitle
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
set label 1 '(b) f = 0.16 Hz' at graph 0,1.06 left front noenhanced font ",7"
set xrange [38.9384:84.025]
set xtics 10
set logscale y
set yrange [60.2854:821.591]
set mytics 10
set ytics (80, 100, 150, 200, 300, 500)
set mytics 10
unset key
plot data index 4 using 1:2:3 with yerrorbars ls 1 notitle, \
     data index 5 using 1:2:3 with yerrorbars ls 2 notitle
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
set label 1 '(c) f = 0.32 Hz' at graph 0,1.06 left front noenhanced font ",7"
set label 4 '{/:Italic Q} (g s^{-1})' at graph -0.5714, graph 0.5 center rotate by 90
set xrange [38.9384:84.025]
set xtics 10
set logscale y
set yrange [60.2854:821.591]
set mytics 10
set ytics (80, 100, 150, 200, 300, 500)
set mytics 10
unset key
plot data index 6 using 1:2:3 with yerrorlines ls 1 notitle, \
     data index 7 using 1:2:3 with yerrorbars ls 2 notitle, \
     data index 8 using 1:2:3 with yerrorlines ls 3 notitle, \
     data index 9 using 1:2 with lines ls 3 lw 0.8 dt 3 notitle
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
set label 1 '(d) f = 0.64 Hz' at graph 0,1.06 left front noenhanced font ",7"
set xrange [38.9384:84.025]
set xtics 10
set logscale y
set yrange [60.2854:821.591]
set mytics 10
set ytics (80, 100, 150, 200, 300, 500)
set mytics 10
unset key
plot data index 10 using 1:2:3 with yerrorbars ls 1 notitle, \
     data index 11 using 1:2:3 with yerrorbars ls 2 notitle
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
set label 1 '(e) f = 0.96 Hz' at graph 0,1.06 left front noenhanced font ",7"
set label 3 '{/:Italic D} (mm)' at graph 0.5, graph -0.2656 center
set label 4 '{/:Italic Q} (g s^{-1})' at graph -0.5714, graph 0.5 center rotate by 90
set xrange [38.9384:84.025]
set xtics 10
set logscale y
set yrange [60.2854:821.591]
set mytics 10
set ytics (80, 100, 150, 200, 300, 500)
set mytics 10
unset key
plot data index 12 using 1:2:3 with yerrorbars ls 1 notitle, \
     data index 13 using 1:2:3 with yerrorbars ls 2 notitle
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
set label 1 '(f) f = 1.28 Hz' at graph 0,1.06 left front noenhanced font ",7"
set label 3 '{/:Italic D} (mm)' at graph 0.5, graph -0.2656 center
set xrange [38.9384:84.025]
set xtics 10
set logscale y
set yrange [60.2854:821.591]
set mytics 10
set ytics (80, 100, 150, 200, 300, 500)
set mytics 10
unset key
plot data index 14 using 1:2:3 with yerrorlines ls 1 notitle, \
     data index 15 using 1:2:3 with yerrorbars ls 2 notitle, \
     data index 16 using 1:2:3 with yerrorlines ls 3 notitle
unset multiplot

set output
}
