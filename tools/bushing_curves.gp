# Bushing curves from rtbush-bushing CSV (mode,x,f,f_linear); run by tools/bushing_figures.sh:
#   gnuplot -e "dir='BUILD/bushing'; law='polynomial'; out='docs/figures/bushing_polynomial.png'" tools/bushing_curves.gp
# law = polynomial | ogden | neo-hookean | paper: the four curves of that law (nonlinear with the
# finite-length stiffness, its linear limit, the long-bush linear formula); law = secant: the
# secant stiffness f / (K x) of every law and mode.
set datafile separator ","
set terminal pngcairo size 900,700 font "sans,9" linewidth 1.2
set output out
set grid lc rgb "#dddddd"
set key bottom right samplen 2 spacing 0.9 font "sans,8" opaque
set style line 1 lc rgb "#d62728" lw 1.6 dt 1     # nonlinear, finite length
set style line 2 lc rgb "#000000" lw 1.0 dt 2     # linear, finite length
set style line 3 lc rgb "#7f7f7f" lw 1.0 dt 3     # linear, long-bush formula
set style line 4 lc rgb "#1f77b4" lw 1.4 dt 1     # polynomial
set style line 5 lc rgb "#2ca02c" lw 1.4 dt 1     # Ogden
set style line 6 lc rgb "#000000" lw 1.0 dt 2     # neo-Hookean
set style line 7 lc rgb "#ff7f0e" lw 1.4 dt 4     # paper
modes = "radial axial torsional conical"
xs(k) = (k <= 2 ? 1e3 : 180 / pi)                  # x in mm or deg
fs(k) = (k <= 2 ? 1e-3 : 1.0)                      # f in kN or N m
xl(k) = (k <= 2 ? word(modes, k)." deflection (mm)" : word(modes, k)." rotation (deg)")
yl(k) = (k <= 2 ? "force (kN)" : "moment (N m)")
sel(k, c) = (strcol(1) eq word(modes, k) ? column(c) : NaN)
rb1(k) = (k == 1 ? 2.13 : (k == 2 ? 1.34 : (k == 4 ? 1.34 : NaN)))   # paper's RB1 maxima (Fig. 19)
csv(l, c) = sprintf("%s/%s_%s.csv", dir, l, c)
if (law eq "secant") {
    set multiplot layout 2,2 title "rtbush-bushing: secant stiffness f / (K x) of the default bush (a = 10 mm, b = 25 mm, L = 45 mm)"
    do for [k = 1:4] {
        set xlabel xl(k); set ylabel "f / (K_{linear} x)"
        plot csv("polynomial", "finite") u (xs(k)*sel(k, 2)):(sel(k, 3)/sel(k, 4)) w l ls 4 t "polynomial (Table 1)", \
             csv("ogden", "finite") u (xs(k)*sel(k, 2)):(sel(k, 3)/sel(k, 4)) w l ls 5 t "Ogden (Table 2)", \
             csv("neo-hookean", "finite") u (xs(k)*sel(k, 2)):(sel(k, 3)/sel(k, 4)) w l ls 6 t "neo-Hookean"
    }
    unset multiplot
} else {
    set multiplot layout 2,2 title sprintf("rtbush-bushing: %s law, default bush (a = 10 mm, b = 25 mm, L = 45 mm); bar: the paper's RB1 maxima", law)
    do for [k = 1:4] {
        set xlabel xl(k); set ylabel yl(k)
        unset arrow
        if (rb1(k) == rb1(k)) { set arrow from rb1(k), graph 0 to rb1(k), graph 1 nohead lc rgb "#bbbbbb" lw 1 }
        plot csv(law, "finite") u (xs(k)*sel(k, 2)):(fs(k)*sel(k, 3)) w l ls 1 t "nonlinear (finite length)", \
             csv(law, "finite") u (xs(k)*sel(k, 2)):(fs(k)*sel(k, 4)) w l ls 2 t "linear, finite length", \
             csv(law, "long") u (xs(k)*sel(k, 2)):(fs(k)*sel(k, 4)) w l ls 3 t "linear, long-bush formula"
    }
    unset multiplot
}
