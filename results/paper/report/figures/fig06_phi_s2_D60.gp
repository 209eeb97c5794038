# Packing fraction phi(r, z) (as paper Fig. 6): rod3.3, D = 60 mm
# Written by `silo report`. Edit freely; `gnuplot fig06_phi_s2_D60.gp` in this folder rewrites
# fig06_phi_s2_D60.pdf (vector, 8.5 cm wide), fig06_phi_s2_D60.png (300 dpi) and fig06_phi_s2_D60.svg from fig06_phi_s2_D60.dat; silo_style.gp holds the style.
set encoding utf8
data = 'fig06_phi_s2_D60.dat'
width_cm = 8.500; height_cm = 13.306
do for [fmt in "pdf png svg"] {
reset
load 'silo_style.gp'
set output 'fig06_phi_s2_D60.'.fmt
set multiplot layout 3,3 margins 0.2059,0.9000,0.2142,0.9549 spacing 0.0235,0.0150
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
set cbrange [0:0.7644]
set tics font ",6" front
set xtics ("" -50, "" 0, "" 50)
set ytics 0, 100, 296.6
set format x ''
set label 4 '{/:Italic z} (mm)' at graph -0.7636, graph 0.5 center rotate by 90
set label 5 '{/:Italic t} = 0.475 s' at graph 0.5, graph 1 center offset 0, 0.7 font ",7"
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
set cbrange [0:0.7644]
set tics font ",6" front
set xtics ("" -50, "" 0, "" 50)
set ytics 0, 100, 296.6
set format x ''
set format y ''
set label 5 '{/:Italic t} = 2.475 s' at graph 0.5, graph 1 center offset 0, 0.7 font ",7"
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
set cbrange [0:0.7644]
set tics font ",6" front
set xtics ("" -50, "" 0, "" 50)
set ytics 0, 100, 296.6
set format x ''
set format y ''
set label 5 '{/:Italic t} = 4.975 s' at graph 0.5, graph 1 center offset 0, 0.7 font ",7"
set label 6 '0 Hz' at graph 1, graph 0.5 center rotate by -90 offset 2.0, 0 font ",7"
unset colorbox
plot data index 2 using 1:2:3 with image notitle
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
set cbrange [0:0.7644]
set tics font ",6" front
set xtics ("" -50, "" 0, "" 50)
set ytics 0, 100, 296.6
set format x ''
set label 4 '{/:Italic z} (mm)' at graph -0.7636, graph 0.5 center rotate by 90
unset colorbox
plot data index 3 using 1:2:3 with image notitle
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
set cbrange [0:0.7644]
set tics font ",6" front
set xtics ("" -50, "" 0, "" 50)
set ytics 0, 100, 296.6
set format x ''
set format y ''
unset colorbox
plot data index 4 using 1:2:3 with image notitle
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
set cbrange [0:0.7644]
set tics font ",6" front
set xtics ("" -50, "" 0, "" 50)
set ytics 0, 100, 296.6
set format x ''
set format y ''
set label 6 '0.32 Hz' at graph 1, graph 0.5 center rotate by -90 offset 2.0, 0 font ",7"
unset colorbox
plot data index 5 using 1:2:3 with image notitle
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
set cbrange [0:0.7644]
set tics font ",6" front
set xtics ("50" -50, "0" 0, "50" 50)
set ytics 0, 100, 296.6
set label 3 '{/:Italic r} (mm)' at graph 0.5, graph -0.2697 center
set label 4 '{/:Italic z} (mm)' at graph -0.7636, graph 0.5 center rotate by 90
unset colorbox
plot data index 6 using 1:2:3 with image notitle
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
set cbrange [0:0.7644]
set tics font ",6" front
set xtics ("50" -50, "0" 0, "50" 50)
set ytics 0, 100, 296.6
set label 3 '{/:Italic r} (mm)' at graph 0.5, graph -0.2697 center
set format y ''
unset colorbox
plot data index 7 using 1:2:3 with image notitle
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
set cbrange [0:0.7644]
set tics font ",6" front
set xtics ("50" -50, "0" 0, "50" 50)
set ytics 0, 100, 296.6
set label 3 '{/:Italic r} (mm)' at graph 0.5, graph -0.2697 center
set format y ''
set label 6 '1.28 Hz' at graph 1, graph 0.5 center rotate by -90 offset 2.0, 0 font ",7"
set colorbox horizontal user origin screen 0.31, screen 0.09395 size screen 0.4859, screen 0.01653
set cblabel 'packing fraction φ' font ",7" offset 0, 0.4
set cbtics font ",6" scale 0.5
set cbtics 0.2
plot data index 8 using 1:2:3 with image notitle
unset multiplot

set output
}
