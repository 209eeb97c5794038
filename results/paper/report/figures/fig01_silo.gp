# The silo with its particles (paper Fig. 1)
# Written by `silo report`. Edit freely; `gnuplot fig01_silo.gp` in this folder rewrites
# fig01_silo.pdf (vector, 8.5 cm wide), fig01_silo.png (300 dpi) and fig01_silo.svg from fig01_silo.dat; silo_style.gp holds the style.
set encoding utf8
data = 'fig01_silo.dat'
width_cm = 8.500; height_cm = 10.971
do for [fmt in "pdf png svg"] {
reset
load 'silo_style.gp'
set output 'fig01_silo.'.fmt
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
set size ratio -1
set lmargin at screen 0.1647
set rmargin at screen 0.7412
set bmargin at screen 0.1094
set tmargin at screen 0.9544
set xrange [-101:101]
set yrange [-46:336.2]
set cbrange [0:1]
set xtics 50 font ",6"
set ytics 0, 50 font ",6"
set mxtics 5
set xtics out nomirror
set ytics out nomirror
set xlabel '{/:Italic x} (mm)' offset 0, 0.6
set ylabel '{/:Italic z} (mm)' offset 1.5, 0
set cblabel 'axis tilt |{/:Italic u}_z| (0: horizontal)' font ",7" offset -0.5, 0
set cbtics font ",6"
set colorbox user origin graph 1.05, graph 0.3 size graph 0.05, graph 0.45
set arrow 1 from -95,0 to -95,336.2 nohead lw 1.5 front
set arrow 2 from 95,0 to 95,336.2 nohead lw 1.5 front
set arrow 3 from -95,0 to -30,0 nohead lw 4 lc rgb '#555555' front
set arrow 4 from 30,0 to 95,0 nohead lw 4 lc rgb '#555555' front
set arrow 5 from -30,-8 to 30,-8 heads size 2,30 lw 0.8 front
set label 2 'orifice D = 60 mm' at 0,-19 center font ",6" front
set label 3 'rotating bottom, f = 0.32 Hz' at 0,-35 center font ",6" front
set label 1 'L/d = 3.3, N = 10000, t = 0.02 s' at graph 0, graph 1 left offset 0, 0.7 font ",6" noenhanced
set style fill solid 1.0 noborder
unset key
plot data index 0 using 1:2:3 with filledcurves closed fc palette notitle

set output
}
