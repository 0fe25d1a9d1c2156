# Fig. 17: vertical displacement of the chassis CoM over the bumps, ideal vs bushing joints.
load "tools/figures/common.gp"
set multiplot title "Fig. 17 (rtbush): chassis CoM vertical displacement over the ten 0.1 m bumps"
set lmargin 10
speeds = "60 90 120"
do for [k = 0:2] {
    v = int(word(speeds, k + 1))
    eval panel(k)
    set ylabel "z - z_0 (mm)"
    if (k == 2) { set xlabel "t (s)" } else { unset xlabel }
    set label 1 sprintf("%d km/h", v) at graph 0.02, 0.88 front
    plot csv("bumps", v, "ideal") u "t":(1e3*column("z_disp")) w l ls 1 t "ideal joints", \
         csv("bumps", v, "bushing") u "t":(1e3*column("z_disp")) w l ls 2 t "bushing joints"
}
unset multiplot
