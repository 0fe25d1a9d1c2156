# Fig. 22: lateral displacement of the chassis CoM in the lane change, ideal vs bushing joints.
load "tools/figures/common.gp"
set multiplot title "Fig. 22 (rtbush): chassis CoM lateral displacement, lane change (first steer towards y < 0)"
set lmargin 10
speeds = "60 90 120"
set key bottom left
do for [k = 0:2] {
    v = int(word(speeds, k + 1))
    eval panel(k)
    set ylabel "y (m)"
    if (k == 2) { set xlabel "t (s)" } else { unset xlabel }
    set label 1 sprintf("%d km/h", v) at graph 0.02, 0.88 front
    plot csv("lane_change", v, "ideal") u "t":"y" w l ls 1 t "ideal joints", \
         csv("lane_change", v, "bushing") u "t":"y" w l ls 2 t "bushing joints"
}
unset multiplot
