# Shared settings of the figure scripts; each script is run from the repository root as
#   gnuplot -e "dir='BUILD/figures'; out='docs/figures/NAME.png'" tools/figures/NAME.gp
set datafile separator ","
set terminal pngcairo size 800,600 font "sans,9" linewidth 1.2
set output out
set grid lc rgb "#dddddd"
set key top right samplen 2 spacing 0.9 font "sans,8" opaque
set style line 1 lc rgb "#000000" lw 1.3 dt 1     # ideal joints
set style line 2 lc rgb "#d62728" lw 1.3 dt 2     # bushing joints
set style line 3 lc rgb "#1f77b4" lw 1.3 dt 1     # paper-right (y > 0)
set style line 4 lc rgb "#ff7f0e" lw 1.3 dt 2     # paper-left (y < 0)
set style line 5 lc rgb "#1f77b4" lw 1.3 dt 1     # 60 km/h
set style line 6 lc rgb "#2ca02c" lw 1.3 dt 1     # 90 km/h
set style line 7 lc rgb "#d62728" lw 1.3 dt 1     # 120 km/h
csv(sc, v, var) = sprintf("%s/%s_%d_%s.csv", dir, sc, v, var)
# three stacked panels sharing the time axis
panel(k) = sprintf("set origin 0,%g; set size 1,%g", 0.66 - 0.31 * k + (k == 2 ? -0.02 : 0), (k == 2 ? 0.33 : 0.31))
