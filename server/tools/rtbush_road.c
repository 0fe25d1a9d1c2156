/* rtbush-road: an OpenDRIVE road network (and an OpenCRG surface) looked at from the command
 * line (issue 16, docs/roads.md).
 *
 *   rtbush-road FILE.xodr [--crg FILE.crg] --st ROAD S T   the world point, heading, normal,
 *                                                          lane and friction at (ROAD, S, T)
 *   rtbush-road FILE.xodr [--crg FILE.crg] --xy X Y        the inverse: road, s, t, lane at (X, Y)
 *   (--friction-map FILE.crg: the friction those report from a friction map)
 *   rtbush-road FILE.xodr --plot OUT.png                   plan view (lanes) and elevation
 *   rtbush-road --crg IN.crg --write-crg OUT.crg [--crg-format KDBI]
 *                                                          the surface in another OpenCRG data
 *                                                          format (LRFI, LDFI, KRBI, KDBI)
 *
 * JSON on standard output (jansson). Exit status: 0, 1 (a file unreadable or malformed, a point
 * on no road, the plot not drawn), 2 (usage). */
#include "rb_road.h"
#include "rb_file.h"
#include "rb_json_file.h"
#include "rb_math.h"
#include "rb_opt.h"

#include <jansson.h>

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#define PROG "rtbush-road"

static int parse_num(const char *what, const char *s, double *out)
{
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (errno || end == s || *end || !isfinite(v)) return -1;
    (void)what;
    *out = v;
    return 0;
}

static json_t *point_json(const rb_odr *net, const rb_odr_point *p)
{
    json_t *o = json_object();
    json_object_set_new(o, "road", json_string(rb_odr_id(net, p->road)));
    json_object_set_new(o, "s", json_real(p->s));
    json_object_set_new(o, "t", json_real(p->t));
    json_object_set_new(o, "x", json_real(p->x));
    json_object_set_new(o, "y", json_real(p->y));
    json_object_set_new(o, "z", json_real(p->z));
    json_object_set_new(o, "heading", json_real(p->heading));
    json_object_set_new(o, "normal", json_pack("[fff]", p->n[0], p->n[1], p->n[2]));
    json_object_set_new(o, "lane", json_integer(p->lane));
    json_object_set_new(o, "lane_type", json_string(rb_lane_type_name[p->lane_type]));
    json_object_set_new(o, "friction", json_real(p->friction));
    return o;
}

static int print_json(json_t *o)
{
    int rc = json_dumpf(o, stdout, RB_JSON_FLAGS);
    json_decref(o);
    putchar('\n');
    if (rc) return RB_EXIT_FAIL;
    return rb_file_check_stdout(PROG) ? RB_EXIT_FAIL : RB_EXIT_OK;
}

/* the plot: data files in a temporary folder, then gnuplot */
static int plot(const rb_odr *net, const char *out, double step)
{
    char dir[] = "/tmp/rtbush-road-XXXXXX";
    if (!mkdtemp(dir)) {
        fprintf(stderr, PROG ": cannot make a temporary folder: %s\n", strerror(errno));
        return RB_EXIT_FAIL;
    }
    char ref[600], edge[600], elev[600], script[8192];
    snprintf(ref, sizeof ref, "%s/ref.dat", dir);
    snprintf(edge, sizeof edge, "%s/edge.dat", dir);
    snprintf(elev, sizeof elev, "%s/elev.dat", dir);
    FILE *fr = fopen(ref, "w"), *fe = fopen(edge, "w"), *fz = fopen(elev, "w");
    int rc = RB_EXIT_FAIL;
    double zlo = INFINITY, zhi = -INFINITY, blo = INFINITY, bhi = -INFINITY;
    double xlo = INFINITY, xhi = -INFINITY, ylo = INFINITY, yhi = -INFINITY;
    if (!fr || !fe || !fz) {
        fprintf(stderr, PROG ": cannot write in %s\n", dir);
        goto done;
    }
    for (int r = 0; r < rb_odr_count(net); r++) {
        double len = rb_odr_length(net, r);
        int n = (int)ceil(len / step);
        if (n < 2) n = 2;
        /* lane edges: one block per edge index, left and right */
        double L[32], R[32];
        int nr0, nl0 = rb_odr_lane_edges(net, r, 0, L, R, 32, &nr0);
        for (int side = 0; side < 2; side++) {
            int ne = side ? nr0 : nl0;
            for (int e = 0; e < ne; e++) {
                for (int k = 0; k <= n; k++) {
                    double s = len * k / n;
                    int nrt, nl = rb_odr_lane_edges(net, r, s, L, R, 32, &nrt);
                    double t;
                    if (side == 0 && e < nl)
                        t = L[e];
                    else if (side == 1 && e < nrt)
                        t = R[e];
                    else
                        continue;
                    rb_odr_point p;
                    rb_odr_st_to_world(net, r, s, t, &p);
                    fprintf(fe, "%.4f %.4f\n", p.x, p.y);
                }
                fprintf(fe, "\n\n");
            }
        }
        for (int k = 0; k <= n; k++) {
            rb_odr_point p;
            double s = len * k / n;
            rb_odr_st_to_world(net, r, s, 0, &p);
            fprintf(fr, "%.4f %.4f\n", p.x, p.y);
            xlo = fmin(xlo, p.x);
            xhi = fmax(xhi, p.x);
            ylo = fmin(ylo, p.y);
            yhi = fmax(yhi, p.y);
            /* bank: the roll of the surface about the heading, left side up positive */
            double nl = -p.n[0] * sin(p.heading) + p.n[1] * cos(p.heading);
            double bank = atan2(-nl, p.n[2]) * 180 / M_PI;
            fprintf(fz, "%.4f %.5f %.5f\n", s, p.z, bank);
            zlo = fmin(zlo, p.z);
            zhi = fmax(zhi, p.z);
            blo = fmin(blo, bank);
            bhi = fmax(bhi, bank);
        }
        fprintf(fr, "\n\n");
        fprintf(fz, "\n\n");
    }
    if (rb_file_close_checked(fr) | rb_file_close_checked(fe) | rb_file_close_checked(fz)) {
        fr = fe = fz = NULL;
        fprintf(stderr, PROG ": writing the plot data in %s failed\n", dir);
        goto done;
    }
    fr = fe = fz = NULL;
    char eplot[2400] = "";
    size_t el = 0;
    for (int r = 0; r < rb_odr_count(net) && el + 300 < sizeof eplot; r++) {
        char id[40];
        const char *src = rb_odr_id(net, r);
        size_t k = 0;
        for (; *src && k + 1 < sizeof id; src++) /* no quotes in a gnuplot title */
            if (*src != '\'' && *src != '\\' && *src != '"') id[k++] = *src;
        id[k] = 0;
        el +=
            (size_t)snprintf(eplot + el, sizeof eplot - el,
                             "%s'%s' index %d using 1:2 with lines lw 2 lc %d title 'z, road %s', "
                             "'%s' index %d using 1:3 axes x1y2 with lines dt 2 lc %d title "
                             "'bank, road %s'",
                             r ? ", " : "", elev, r, r + 1, id, elev, r, r + 1, id);
    }
    snprintf(script, sizeof script,
             "set terminal pngcairo size 1000,1100 noenhanced\n"
             "set output '%s'\n"
             "set multiplot layout 2,1\n"
             "set title 'plan view: reference lines (red), lane edges (grey)'\n"
             "%s\nset xlabel 'x (m)'\nset ylabel 'y (m)'\nset grid\n"
             "plot '%s' with lines lc rgb '#999999' title 'lane edges', "
             "'%s' with lines lw 2 lc rgb '#cc0000' title 'reference lines'\n"
             "set size noratio\nset title 'elevation (t = 0) and bank angle along each road'\n"
             "set xlabel 's (m)'\nset ylabel 'z (m)'\nset y2label 'bank (deg, left side up)'\n"
             "set y2tics\nset ytics nomirror\nset yrange [%g:%g]\nset y2range [%g:%g]\n"
             "plot %s\nunset multiplot\n",
             out,
             /* a long narrow network keeps its true aspect only up to 1:8, then y is stretched */
             (xhi - xlo) > 8 * (yhi - ylo + 10) || (yhi - ylo) > 8 * (xhi - xlo + 10)
                 ? "set title 'plan view (y stretched): reference lines (red), lane edges (grey)'"
                 : "set size ratio -1",
             edge, ref, zlo - 0.5 - 0.05 * (zhi - zlo), zhi + 0.5 + 0.05 * (zhi - zlo), blo - 0.5,
             bhi + 0.5, eplot);
    FILE *g = popen("gnuplot", "w");
    if (!g) {
        fprintf(stderr, PROG ": cannot run gnuplot\n");
        goto done;
    }
    fputs(script, g);
    int st = pclose(g);
    if (st == -1 || !WIFEXITED(st) || WEXITSTATUS(st) != 0) {
        fprintf(stderr, PROG ": gnuplot failed drawing %s\n", out);
        goto done;
    }
    rc = RB_EXIT_OK;
done:
    if (fr) fclose(fr);
    if (fe) fclose(fe);
    if (fz) fclose(fz);
    unlink(ref);
    unlink(edge);
    unlink(elev);
    rmdir(dir);
    return rc;
}

int main(int argc, char **argv)
{
    const char *crg_path = NULL, *plot_out = NULL, *crg_out = NULL, *fmap_path = NULL;
    int crg_fmt = 3;
    static const char *const crg_fmts[] = {"LRFI", "LDFI", "KRBI", "KDBI", NULL};
    int st = 0, xy = 0, interp = 0;
    double step = 1.0;
    static const char *const interps[] = {"bilinear", "smooth", NULL};
    /* --st ROAD S T and --xy X Y take several values (negative ones too): taken out of argv here,
     * the flags stay for the parser and --help */
    const char *stv[3] = {0}, *xyv[2] = {0};
    char **av = calloc((size_t)argc + 1, sizeof *av);
    if (!av) return RB_EXIT_FAIL;
    int ac = 0;
    for (int i = 0; i < argc; i++) {
        av[ac++] = argv[i];
        if (!strcmp(argv[i], "--")) {
            for (i++; i < argc; i++)
                av[ac++] = argv[i];
            break;
        }
        int nv = !strcmp(argv[i], "--st") ? 3 : !strcmp(argv[i], "--xy") ? 2 : 0;
        if (nv && i + nv < argc) {
            for (int k = 0; k < nv; k++)
                (nv == 3 ? stv : xyv)[k] = argv[i + 1 + k];
            i += nv;
        } else if (nv) {
            fprintf(stderr, PROG ": %s expects %s\ntry '" PROG " --help'\n", argv[i],
                    nv == 3 ? "ROAD S T" : "X Y");
            free(av);
            return RB_EXIT_USAGE;
        }
    }
    av[ac] = NULL;
    const rb_opt opts[] = {
        RB_STR("crg", 0, &crg_path, "FILE.crg",
               "an OpenCRG surface laid on every road (u = s, v = t, its z added)"),
        RB_STR("friction-map", 0, &fmap_path, "FILE.crg",
               "a friction map: an OpenCRG grid of friction values in world x, y (docs/roads.md)"),
        RB_FLAG("st", 0, &st, "--st ROAD S T: the world point at road ROAD (its id), s, t"),
        RB_FLAG("xy", 0, &xy, "--xy X Y: the road point under world (X, Y)"),
        RB_STR("plot", 0, &plot_out, "OUT.png", "draw plan view (lanes) and elevation (gnuplot)"),
        RB_POSNUM("step", 0, &step, "M", "sampling step of the plot along s (default 1 m)", 1000),
        RB_STR("write-crg", 0, &crg_out, "OUT.crg",
               "write the --crg surface to OUT.crg (no FILE.xodr needed) in --crg-format"),
        RB_CHOICE("crg-format", 0, &crg_fmt, "F",
                  "OpenCRG data format of --write-crg: LRFI | LDFI (ASCII) | KRBI | KDBI "
                  "(binary, the default)",
                  crg_fmts),
        RB_CHOICE("interp", 0, &interp, "MODE",
                  "CRG interpolation: bilinear (default) | smooth (Catmull-Rom)", interps),
        RB_OPT_END};
    const rb_opt_prog prog = {
        .name = PROG,
        .usage = "[options] FILE.xodr (--st ROAD S T | --xy X Y | --plot OUT.png)\n"
                 "       --crg IN.crg --write-crg OUT.crg [--crg-format F]",
        .about = "An OpenDRIVE road network (and an OpenCRG surface) from the command line: road\n"
                 "coordinates to world and back as JSON, or a plot (docs/roads.md).",
        .footer = "Exit status: 0, 1 (a file unreadable or malformed, the point on no road, the\n"
                  "plot not drawn), 2 (usage).",
        .min_pos = 0,
        .max_pos = 1};
    int k = rb_opt_parse(&prog, opts, ac, av);
    if (k < 0) {
        free(av);
        return RB_OPT_EXIT(k);
    }
    const char *xodr = k < ac ? av[k] : NULL;
    free(av);
    if (crg_out) {
        if (!crg_path || xodr || st || xy || plot_out)
            return RB_OPT_EXIT(rb_opt_usage_error(
                &prog, "--write-crg takes --crg IN.crg and no FILE.xodr, --st, --xy or --plot"));
        rb_error err;
        char buf[1200];
        rb_crg *c = rb_crg_load(crg_path, &err);
        if (!c || rb_crg_write(c, crg_out, crg_fmts[crg_fmt], &err)) {
            fprintf(stderr, PROG ": %s\n", rb_error_str(&err, buf, sizeof buf));
            rb_crg_free(c);
            return RB_EXIT_FAIL;
        }
        rb_crg_free(c);
        return RB_EXIT_OK;
    }
    if (!xodr) return RB_OPT_EXIT(rb_opt_usage_error(&prog, "no FILE.xodr given"));
    if (st + xy + (plot_out != NULL) != 1)
        return RB_OPT_EXIT(rb_opt_usage_error(&prog, "give one of --st, --xy and --plot"));
    if (plot_out && strpbrk(plot_out, "'\\\n"))
        return RB_OPT_EXIT(rb_opt_usage_error(&prog,
                                              "--plot %s: a quote, backslash or newline "
                                              "in the file name",
                                              plot_out));
    double s = 0, t = 0, x = 0, y = 0;
    if (st && (parse_num("S", stv[1], &s) || parse_num("T", stv[2], &t)))
        return RB_OPT_EXIT(rb_opt_usage_error(&prog, "--st %s %s %s: S and T must be numbers",
                                              stv[0], stv[1], stv[2]));
    if (xy && (parse_num("X", xyv[0], &x) || parse_num("Y", xyv[1], &y)))
        return RB_OPT_EXIT(
            rb_opt_usage_error(&prog, "--xy %s %s: X and Y must be numbers", xyv[0], xyv[1]));
    rb_error err;
    char buf[1200];
    rb_odr *net = rb_odr_load(xodr, &err);
    if (!net) {
        fprintf(stderr, PROG ": %s\n", rb_error_str(&err, buf, sizeof buf));
        return RB_EXIT_FAIL;
    }
    if (crg_path) {
        rb_crg *c = rb_crg_load(crg_path, &err);
        if (!c) {
            fprintf(stderr, PROG ": %s\n", rb_error_str(&err, buf, sizeof buf));
            rb_odr_free(net);
            return RB_EXIT_FAIL;
        }
        rb_crg_set_interp(c, interp ? RB_CRG_SMOOTH : RB_CRG_BILINEAR);
        rb_odr_attach_crg(net, c);
    }
    if (fmap_path) {
        rb_crg *c = rb_crg_load(fmap_path, &err);
        if (!c || rb_odr_set_friction_map(net, c, fmap_path, &err)) {
            fprintf(stderr, PROG ": %s\n", rb_error_str(&err, buf, sizeof buf));
            rb_odr_free(net);
            return RB_EXIT_FAIL;
        }
    }
    int rc;
    if (st) {
        int r = rb_odr_find(net, stv[0]);
        rb_odr_point p;
        if (r < 0) {
            fprintf(stderr, PROG ": %s has no road '%s'\n", xodr, stv[0]);
            rc = RB_EXIT_FAIL;
        } else if (s < 0 || s > rb_odr_length(net, r)) {
            fprintf(stderr, PROG ": road '%s' runs from s = 0 to %g m, not to %g\n", stv[0],
                    rb_odr_length(net, r), s);
            rc = RB_EXIT_FAIL;
        } else {
            rb_odr_st_to_world(net, r, s, t, &p);
            rc = print_json(point_json(net, &p));
        }
    } else if (xy) {
        rb_odr_point p;
        if (rb_odr_world_to_st(net, x, y, NULL, &p) != 0) {
            fprintf(stderr, PROG ": (%g, %g) is on no road of %s\n", x, y, xodr);
            rc = RB_EXIT_FAIL;
        } else {
            rc = print_json(point_json(net, &p));
        }
    } else {
        rc = plot(net, plot_out, step);
    }
    rb_odr_free(net);
    return rc;
}
