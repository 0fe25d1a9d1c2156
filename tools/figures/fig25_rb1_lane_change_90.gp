# Fig. 25: RB1 right and left deformations at 90 km/h in the lane change (bushing model).
load "tools/figures/common.gp"
set multiplot title "Fig. 25 (rtbush): RB1 deformations, lane change at 90 km/h, bushing model (lines: the paper's 0.5 s and 1.1 s)"
set lmargin 10
f = csv("lane_change", 90, "bushing")
set arrow 1 from 0.5, graph 0 to 0.5, graph 1 nohead lc rgb "#888888" dt 3 back
set arrow 2 from 1.1, graph 0 to 1.1, graph 1 nohead lc rgb "#888888" dt 3 back
do for [k = 0:2] {
    eval panel(k)
    if (k == 0) { set ylabel "radial (mm)"; c = "radial"; s = 1e3 }
    if (k == 1) { set ylabel "tangential (mm)"; c = "tangential"; s = 1e3 }
    if (k == 2) { set ylabel "angular (deg)"; c = "angular"; s = 180/pi; set xlabel "t (s)" } else { unset xlabel }
    plot f u "t":(s*column("rb1_r_".c)) w l ls 3 t "RB1 paper-right (y > 0)", \
         f u "t":(s*column("rb1_l_".c)) w l ls 4 t "RB1 paper-left (y < 0)"
}
unset multiplot
