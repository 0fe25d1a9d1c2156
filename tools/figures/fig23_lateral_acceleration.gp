# Fig. 23: lateral acceleration of the chassis CoM in the lane change, ideal vs bushing joints.
load "tools/figures/common.gp"
set multiplot title "Fig. 23 (rtbush): chassis CoM lateral acceleration (world y), lane change"
set lmargin 10
speeds = "60 90 120"
do for [k = 0:2] {
    v = int(word(speeds, k + 1))
    eval panel(k)
    set ylabel "a_y (m/s^2)"
    if (k == 2) { set xlabel "t (s)" } else { unset xlabel }
    set label 1 sprintf("%d km/h", v) at graph 0.02, 0.88 front
    plot csv("lane_change", v, "ideal") u "t":"ay" w l ls 1 t "ideal joints", \
         csv("lane_change", v, "bushing") u "t":"ay" w l ls 2 t "bushing joints"
}
unset multiplot
