# Fig. 19: RB1 deformations at 90 km/h over the bumps (bushing model), both sides.
load "tools/figures/common.gp"
set multiplot title "Fig. 19 (rtbush): RB1 deformations, bumps at 90 km/h, bushing model (shaded: the paper's 0.25-0.8 s)"
set lmargin 10
f = csv("bumps", 90, "bushing")
set object 1 rect from 0.25, graph 0 to 0.8, graph 1 fc rgb "#f0f0f0" fs solid noborder behind
do for [k = 0:2] {
    eval panel(k)
    if (k == 0) { set ylabel "radial (mm)"; c = "radial"; s = 1e3 }
    if (k == 1) { set ylabel "tangential (mm)"; c = "tangential"; s = 1e3 }
    if (k == 2) { set ylabel "angular (deg)"; c = "angular"; s = 180/pi; set xlabel "t (s)" } else { unset xlabel }
    plot f u "t":(s*column("rb1_r_".c)) w l ls 3 t "RB1 paper-right (y > 0)", \
         f u "t":(s*column("rb1_l_".c)) w l ls 4 t "RB1 paper-left (y < 0)"
}
unset multiplot
