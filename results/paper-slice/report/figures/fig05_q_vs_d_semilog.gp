# Flow rate against orifice size, semilog (paper Fig. 5)
# Written by `silo report`. Edit freely; `gnuplot fig05_q_vs_d_semilog.gp` in this folder rewrites
# fig05_q_vs_d_semilog.pdf (vector, 8.5 cm wide), fig05_q_vs_d_semilog.png (300 dpi) and fig05_q_vs_d_semilog.svg from fig05_q_vs_d_semilog.dat; silo_style.gp holds the style.
set encoding utf8
data = 'fig05_q_vs_d_semilog.dat'
width_cm = 8.500; height_cm = 9.320
do for [fmt in "pdf png svg"] {
reset
load 'silo_style.gp'
set output 'fig05_q_vs_d_semilog.'.fmt
set multiplot layout 2,2 margins 0.2059,0.9706,0.1180,0.9174 spacing 0.1882,0.1127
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
set xrange [40.3051:86.9741]
set xtics 10
set logscale y
set yrange [56.1794:308.393]
set mytics 10
set ytics (60, 80, 100, 150, 200)
set mytics 10
set key at screen 0.5, screen 0.995 center top vertical maxrows 1 Left reverse samplen 1.5 width 1 spacing 0.9 font ",6"
plot data index 0 using 1:2:3 with yerrorbars ls 1 title 'spheres' noenhanced, \
     data index 1 using 1:2:3 with yerrorbars ls 2 title 'L/d = 3.3' noenhanced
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
set xrange [40.3051:86.9741]
set xtics 10
set logscale y
set yrange [56.1794:308.393]
set mytics 10
set ytics (60, 80, 100, 150, 200)
set mytics 10
unset key
plot data index 2 using 1:2:3 with yerrorbars ls 1 notitle, \
     data index 3 using 1:2:3 with yerrorbars ls 2 notitle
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
set label 3 '{/:Italic D} (mm)' at graph 0.5, graph -0.2656 center
set label 4 '{/:Italic Q} (g s^{-1})' at graph -0.5714, graph 0.5 center rotate by 90
set xrange [40.3051:86.9741]
set xtics 10
set logscale y
set yrange [56.1794:308.393]
set mytics 10
set ytics (60, 80, 100, 150, 200)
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
set label 1 '(d) f = 1.28 Hz' at graph 0,1.06 left front noenhanced font ",7"
set label 3 '{/:Italic D} (mm)' at graph 0.5, graph -0.2656 center
set xrange [40.3051:86.9741]
set xtics 10
set logscale y
set yrange [56.1794:308.393]
set mytics 10
set ytics (60, 80, 100, 150, 200)
set mytics 10
unset key
plot data index 6 using 1:2:3 with yerrorbars ls 1 notitle, \
     data index 7 using 1:2:3 with yerrorbars ls 2 notitle
unset multiplot

set output
}
