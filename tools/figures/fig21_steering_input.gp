# Fig. 21: steering input of the lane change (M2), as the measured front road-wheel angle.
load "tools/figures/common.gp"
set terminal pngcairo size 800,400 font "sans,9" linewidth 1.2
set output out
set title "Fig. 21 (rtbush): lane-change steering (M2), mean front road-wheel angle; solid ideal, dashed bushing"
set xlabel "t (s)"
set ylabel "road-wheel angle (deg)"
rw(a, b) = 90/pi * (a + b)
plot csv("lane_change", 60, "ideal")   u "t":(rw(column("steer_fl"), column("steer_fr"))) w l ls 5 t "60 km/h", \
     csv("lane_change", 90, "ideal")   u "t":(rw(column("steer_fl"), column("steer_fr"))) w l ls 6 t "90 km/h", \
     csv("lane_change", 120, "ideal")  u "t":(rw(column("steer_fl"), column("steer_fr"))) w l ls 7 t "120 km/h", \
     csv("lane_change", 60, "bushing") u "t":(rw(column("steer_fl"), column("steer_fr"))) w l ls 5 dt 2 notitle, \
     csv("lane_change", 90, "bushing") u "t":(rw(column("steer_fl"), column("steer_fr"))) w l ls 6 dt 2 notitle, \
     csv("lane_change", 120, "bushing") u "t":(rw(column("steer_fl"), column("steer_fr"))) w l ls 7 dt 2 notitle
