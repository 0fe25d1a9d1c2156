# The car following lane -1 of the country road at 80 km/h (docs/roads.md "Following a lane"),
# from rtbush-closedloop's --trace of a road run (tools/lane_follow_figure.sh):
#   gnuplot -e "trace='TRACE.csv'; out='docs/figures/road_lane_follow.png'; tmin=T" tools/lane_follow.gp
# Columns by name (rtbush-closedloop --trace with --road or --lane: t, x, y, yaw and the last
# ROAD_STATE's road, s, t_road, heading_rel, left, right and each tire's left/right). The lane's
# edges in the plan view are the CoM offset by `left` and `right` along the normal of the lane's
# direction (yaw - heading_rel; t is horizontal, rb_road.h); in t(s) they are t_road + left and
# t_road - right, a tire's t the left edge's minus its tire_left (at the CoM's s). tmin: the
# time of the smallest tire margin (the zoom's centre).
set datafile separator ","
set terminal pngcairo size 1000,1150 font "sans,9" linewidth 1.1
set output out
set grid lc rgb "#dddddd"
dir(yaw, h) = yaw - h
ex(x, yaw, h, d) = x - d * sin(dir(yaw, h))
ey(y, yaw, h, d) = y + d * cos(dir(yaw, h))
S(r, s) = s + (r == 1 ? 400.0 : 0.0) # along the lane: road 2 follows road 1 (400 m)
# the zoom's centre: the CoM at tmin
stats trace u (abs(column("t") - tmin) < 5e-4 ? column("x") : NaN) name "ZX" nooutput
stats trace u (abs(column("t") - tmin) < 5e-4 ? column("y") : NaN) name "ZY" nooutput
set multiplot layout 3,1 title "Paper car (ideal) driven by rtbush-closedloop along lane -1 of config/roads/country\\_road.xodr at 80 km/h" font "sans,11"
# 1: the whole road
set title "plan view: the CoM's path and the lane's edges (the box: the zoom below)"
set xlabel "x (m)"
set ylabel "y (m)"
set size ratio -1
set key bottom right
set object 1 rect from ZX_mean - 40, ZY_mean - 25 to ZX_mean + 40, ZY_mean + 25 fs empty border lc rgb "#000000" dt 2
plot trace u (column("x")):(column("y")) every 50 w l lw 1.6 lc rgb "#1f77b4" t "CoM path", \
     trace u (ex(column("x"), column("yaw"), column("heading_rel"), column("left"))):(ey(column("y"), column("yaw"), column("heading_rel"), column("left"))) every 50 w l lw 0.8 lc rgb "#000000" t "lane -1: left edge (reference line)", \
     trace u (ex(column("x"), column("yaw"), column("heading_rel"), -column("right"))):(ey(column("y"), column("yaw"), column("heading_rel"), -column("right"))) every 50 w l lw 0.8 lc rgb "#7f7f7f" t "right edge"
unset object 1
# 2: the zoom, to scale, around the smallest margin
set title sprintf("zoom around the smallest tire margin (t = %.2f s), to scale", tmin)
set xrange [ZX_mean - 40 : ZX_mean + 40]
set yrange [ZY_mean - 25 : ZY_mean + 25]
plot trace u (column("x")):(column("y")) every 10 w l lw 1.6 lc rgb "#1f77b4" t "CoM path", \
     trace u (ex(column("x"), column("yaw"), column("heading_rel"), column("left"))):(ey(column("y"), column("yaw"), column("heading_rel"), column("left"))) every 10 w l lw 1.0 lc rgb "#000000" t "left edge", \
     trace u (ex(column("x"), column("yaw"), column("heading_rel"), -column("right"))):(ey(column("y"), column("yaw"), column("heading_rel"), -column("right"))) every 10 w l lw 1.0 lc rgb "#7f7f7f" t "right edge"
# 3: t(s)
set size noratio
set autoscale
set title "t(s): the CoM and the four tire contacts between the lane's edges (t = 0: the reference line)"
set xlabel "distance along the lane, road 1 then road 2 (m)"
set ylabel "t (m)"
set yrange [-4.4 : 0.4]
set key bottom left horizontal
plot trace u (S(column("road"), column("s"))):(column("t_road") + column("left")) every 20 w l lw 1.2 lc rgb "#000000" t "left edge", \
     trace u (S(column("road"), column("s"))):(column("t_road") - column("right")) every 20 w l lw 1.2 lc rgb "#7f7f7f" t "right edge", \
     trace u (S(column("road"), column("s"))):(column("t_road")) every 20 w l lw 1.6 lc rgb "#1f77b4" t "CoM", \
     trace u (S(column("road"), column("s"))):(column("t_road") + column("left") - column("fl_left")) every 20 w l lw 0.9 lc rgb "#d62728" t "FL", \
     trace u (S(column("road"), column("s"))):(column("t_road") + column("left") - column("fr_left")) every 20 w l lw 0.9 lc rgb "#ff7f0e" t "FR", \
     trace u (S(column("road"), column("s"))):(column("t_road") + column("left") - column("rl_left")) every 20 w l lw 0.9 lc rgb "#2ca02c" dt 2 t "RL", \
     trace u (S(column("road"), column("s"))):(column("t_road") + column("left") - column("rr_left")) every 20 w l lw 0.9 lc rgb "#9467bd" dt 2 t "RR"
unset multiplot
