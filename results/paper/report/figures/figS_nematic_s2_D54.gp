# Nematic order S(r, z) (paper Fig. S1b): rod3.3, D = 54 mm
# Written by `silo report`. Edit freely; `gnuplot figS_nematic_s2_D54.gp` in this folder rewrites
# figS_nematic_s2_D54.pdf (vector, 8.5 cm wide), figS_nematic_s2_D54.png (300 dpi) and figS_nematic_s2_D54.svg from figS_nematic_s2_D54.dat; silo_style.gp holds the style.
set encoding utf8
data = 'figS_nematic_s2_D54.dat'
width_cm = 8.500; height_cm = 6.602
do for [fmt in "pdf png svg"] {
reset
load 'silo_style.gp'
set output 'figS_nematic_s2_D54.'.fmt
set multiplot layout 1,3 margins 0.2059,0.9000,0.4317,0.9091 spacing 0.0235,0.0303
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
set xrange [-95:95]
set yrange [0:326.6]
set cbrange [0.3333:1]
set tics font ",6" front
set xtics ("50" -50, "0" 0, "50" 50)
set ytics 0, 100, 296.6
set label 3 '{/:Italic r} (mm)' at graph 0.5, graph -0.2697 center
set label 4 '{/:Italic z} (mm)' at graph -0.7636, graph 0.5 center rotate by 90
set label 5 '{/:Italic t} = 0.25 s' at graph 0.5, graph 1 center offset 0, 0.7 font ",7"
unset colorbox
plot data index 0 using 1:2:3 with image notitle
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
set xrange [-95:95]
set yrange [0:326.6]
set cbrange [0.3333:1]
set tics font ",6" front
set xtics ("50" -50, "0" 0, "50" 50)
set ytics 0, 100, 296.6
set label 3 '{/:Italic r} (mm)' at graph 0.5, graph -0.2697 center
set format y ''
set label 5 '{/:Italic t} = 5.25 s' at graph 0.5, graph 1 center offset 0, 0.7 font ",7"
unset colorbox
plot data index 1 using 1:2:3 with image notitle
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
set xrange [-95:95]
set yrange [0:326.6]
set cbrange [0.3333:1]
set tics font ",6" front
set xtics ("50" -50, "0" 0, "50" 50)
set ytics 0, 100, 296.6
set label 3 '{/:Italic r} (mm)' at graph 0.5, graph -0.2697 center
set format y ''
set label 5 '{/:Italic t} = 9.75 s' at graph 0.5, graph 1 center offset 0, 0.7 font ",7"
set label 6 '0 Hz' at graph 1, graph 0.5 center rotate by -90 offset 2.0, 0 font ",7"
set colorbox horizontal user origin screen 0.31, screen 0.1893 size screen 0.4859, screen 0.03332
set cblabel 'nematic order {/:Italic S}' font ",7" offset 0, 0.4
set cbtics font ",6" scale 0.5
set cbtics 0.2
plot data index 2 using 1:2:3 with image notitle
unset multiplot

set output
}
