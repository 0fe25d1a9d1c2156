# Fig. 18: roll acceleration of the chassis over the bumps, ideal vs bushing joints.
load "tools/figures/common.gp"
set multiplot title "Fig. 18 (rtbush): chassis roll acceleration over the bumps"
set lmargin 10
speeds = "60 90 120"
do for [k = 0:2] {
    v = int(word(speeds, k + 1))
    eval panel(k)
    set ylabel "roll acc. (rad/s^2)"
    if (k == 2) { set xlabel "t (s)" } else { unset xlabel }
    set label 1 sprintf("%d km/h", v) at graph 0.02, 0.88 front
    plot csv("bumps", v, "ideal") u "t":"roll_acc" w l ls 1 t "ideal joints", \
         csv("bumps", v, "bushing") u "t":"roll_acc" w l ls 2 t "bushing joints"
}
unset multiplot
