/* rtbush-bushing: bushing laws from rubber and geometry (issue 8). From a bonded cylindrical
 * bush's radii and length and a hyperelastic rubber law, compute the radial, axial, torsional and
 * conical stiffness curves and write them as `laws:` items of a model file (or CSV). Equations,
 * assumptions and a worked example: docs/bushings.md. */
#include "rb_rubber.h"
#include "rb_file.h"
#include "rb_opt.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define PROG     "rtbush-bushing"
#define MAXPTS   10000
#define EXIT_BAD 2 /* bad options */

static int bad(const char *fmt, const char *opt, const char *val)
{
    fprintf(stderr, PROG ": ");
    fprintf(stderr, fmt, opt, val);
    fprintf(stderr, "\ntry '" PROG " --help'\n");
    return -1;
}

/* A finite number for option opt: > 0 (sign 1), >= 0 (sign 0) or any (sign -1). */
static int num(const char *opt, const char *s, int sign, double *out)
{
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (errno || end == s || *end || !isfinite(v))
        return bad("%s expects a number (got '%s')", opt, s);
    if (sign == 1 && !(v > 0)) return bad("%s expects a positive number (got '%s')", opt, s);
    if (sign == 0 && !(v >= 0)) return bad("%s expects a non-negative number (got '%s')", opt, s);
    *out = v;
    return 0;
}

static int mode_index(const char *s)
{
    for (int k = 0; k < RB_BUSH_NMODE; k++)
        if (!strcmp(s, rb_bush_mode_name[k])) return k;
    return -1;
}

/* "M:A,M:A,..." (MPa) into an Ogden law. */
static int parse_ogden(const char *s, rb_rubber *m)
{
    char buf[512];
    if (strlen(s) >= sizeof buf) return bad("%s: the list is too long (got '%s')", "--ogden", s);
    strcpy(buf, s);
    m->kind = RB_RUBBER_OGDEN;
    m->nterm = 0;
    for (char *save = NULL, *tok = strtok_r(buf, ",", &save); tok;
         tok = strtok_r(NULL, ",", &save)) {
        if (m->nterm == RB_RUBBER_OGDEN_MAX)
            return bad("%s takes at most 6 terms mu:alpha (got '%s')", "--ogden", s);
        char *colon = strchr(tok, ':');
        if (!colon)
            return bad("%s expects terms mu:alpha separated by commas (got '%s')", "--ogden", s);
        *colon = 0;
        double mu, al;
        if (num("--ogden (mu)", tok, -1, &mu) < 0 || num("--ogden (alpha)", colon + 1, -1, &al) < 0)
            return -1;
        if (al == 0.0) return bad("%s: alpha must be non-zero (got '%s')", "--ogden", s);
        m->mu[m->nterm] = mu * 1e6;
        m->alpha[m->nterm] = al;
        m->nterm++;
    }
    if (m->nterm == 0) return bad("%s expects at least one term mu:alpha (got '%s')", "--ogden", s);
    return 0;
}

/* "X" (one mode) or "radial=X,axial=X,..." into xmax[] (0: not given). */
static int parse_max(const char *s, int mode, double *xmax)
{
    if (!strchr(s, '=')) {
        if (mode < 0)
            return bad("%s with --mode all needs per-mode values radial=X,axial=X,torsional=X,"
                       "conical=X (got '%s')",
                       "--max-deflection", s);
        return num("--max-deflection", s, 1, &xmax[mode]);
    }
    char buf[256];
    if (strlen(s) >= sizeof buf)
        return bad("%s: the list is too long (got '%s')", "--max-deflection", s);
    strcpy(buf, s);
    for (char *save = NULL, *tok = strtok_r(buf, ",", &save); tok;
         tok = strtok_r(NULL, ",", &save)) {
        char *eq = strchr(tok, '=');
        if (!eq)
            return bad("%s expects mode=X items separated by commas (got '%s')", "--max-deflection",
                       s);
        *eq = 0;
        int k = mode_index(tok);
        if (k < 0)
            return bad("%s: unknown mode '%s' (radial, axial, torsional, conical)",
                       "--max-deflection", tok);
        if (num("--max-deflection", eq + 1, 1, &xmax[k]) < 0) return -1;
    }
    return 0;
}

static const char *law_label(const rb_rubber *m)
{
    return m->kind == RB_RUBBER_POLYNOMIAL ? "polynomial"
           : m->kind == RB_RUBBER_OGDEN    ? "Ogden"
                                           : "neo-Hookean";
}

/* Linear stiffnesses of a pair of bushes S apart, as one bushing at their midpoint: radial,
 * axial and torsional twice one bush's; the tilt twice the conical plus the radial rubber of both
 * at the lever S / 2 (2 K_r (S / 2)^2). Gr is the modulus of the radial mode's law. */
static void pair_stiffness(double Gr, const rb_bush_geom *g, double S, double Kf[RB_BUSH_NMODE],
                           double Kl[RB_BUSH_NMODE])
{
    double Rf[RB_BUSH_NMODE], Rl[RB_BUSH_NMODE];
    rb_bush_finite(Gr, g, Rf);
    rb_bush_long(Gr, g, Rl);
    for (int k = 0; k < RB_BUSH_NMODE; k++)
        Kf[k] *= 2.0, Kl[k] *= 2.0;
    Kf[RB_BUSH_CONICAL] += 0.5 * Rf[RB_BUSH_RADIAL] * S * S;
    Kl[RB_BUSH_CONICAL] += 0.5 * Rl[RB_BUSH_RADIAL] * S * S;
}

/* The single-bush curves in xs/fs turned into the pair's (see --pair): forces doubled, and the
 * tilt moment at theta given the radial forces of both bushes at the deflection S theta / 2 and
 * the lever S / 2. */
static int pair_curves(const rb_rubber *const mat[RB_BUSH_NMODE], const rb_bush_geom *g,
                       const rb_bush_opts *o, int mode, double S, int npts, double xs[][MAXPTS],
                       double fs[][MAXPTS], char *msg, size_t n)
{
    for (int k = 0; k < RB_BUSH_NMODE; k++) {
        if (mode >= 0 && k != mode) continue;
        for (int i = 0; i < npts; i++) {
            fs[k][i] *= 2.0;
            if (k != RB_BUSH_CONICAL) continue;
            double fr;
            if (rb_bush_force(mat[RB_BUSH_RADIAL], g, o, RB_BUSH_RADIAL, 0.5 * S * xs[k][i], &fr,
                              msg, n) < 0)
                return -1;
            fs[k][i] += S * fr;
        }
    }
    return 0;
}

/* --name P: the law name prefix, 1 to 50 characters without blanks or YAML punctuation */
static int parse_name(const char *v, void *dest, char *err, size_t errn)
{
    int okname = strlen(v) >= 1 && strlen(v) <= 50;
    for (const char *c = v; *c; c++)
        if (*c <= ' ' || *c == ':' || *c == '#' || *c == ',' || *c == '[' || *c == ']' ||
            *c == '{' || *c == '}')
            okname = 0;
    if (!okname) {
        snprintf(err, errn, "expects 1 to 50 characters without blanks or YAML punctuation");
        return -1;
    }
    *(const char **)dest = v;
    return 0;
}

static const char *const law_names[] = {"paper", "polynomial", "ogden", "neo-hookean", NULL};
static const char *const mode_names[] = {"radial", "axial", "torsional", "conical", "all", NULL};
static const char *const closed_names[] = {"finite", "long", NULL};
static const char *const format_names[] = {"yaml", "csv", NULL};
static const char *const type_names[] = {"pchip", "pwl", NULL};
/* the polynomial coefficients C_ij, i + j = 1..3, as --Cij */
static const char *const coef_names[9] = {"C10", "C01", "C20", "C11", "C02",
                                          "C30", "C21", "C12", "C03"};

int main(int argc, char **argv)
{
    rb_bush_geom g = {0.010, 0.025, 0.045};
    rb_rubber poly, ogden, neo;
    rb_rubber_paper_polynomial(&poly);
    rb_rubber_paper_ogden(&ogden);
    double mu = -1.0, damping = 0.01, glim = 3.0, xmax[RB_BUSH_NMODE] = {0}, pair = 0.0;
    int mode_ix = 4, npts = 41, closed_ix = 0, format_ix = 0, type_ix = 0, law_ix = 0;
    const char *out_path = NULL, *prefix = "rb", *max_arg = NULL, *ogden_arg = NULL;
    double coef[9];
    for (int k = 0; k < 9; k++)
        coef[k] = NAN;
    rb_opt opts[40];
    const rb_opt head[] = {
        RB_POSNUM("inner", 0, &g.a, "A", "inner (bonded sleeve) radius a, m (default 0.010)",
                  RB_BUSH_MAX_DIM),
        RB_POSNUM("outer", 0, &g.b, "B", "outer radius b, m, > a (default 0.025)", RB_BUSH_MAX_DIM),
        RB_POSNUM("length", 0, &g.L, "L", "rubber length, m (default 0.045)", RB_BUSH_MAX_DIM),
        RB_CHOICE("law", 0, &law_ix, "NAME",
                  "paper (default: Table 1 polynomial radial and axial, Table 2 Ogden torsional "
                  "and conical) | polynomial | ogden | neo-hookean for every mode",
                  law_names),
        RB_STR("ogden", 0, &ogden_arg, "M:A[,M:A...]",
               "Ogden terms mu_i:alpha_i (MPa), 1 to 6 (default Table 2)"),
        RB_POSNUM("mu", 0, &mu, "V",
                  "neo-Hookean shear modulus, MPa (default 2 (C10 + C01) of Table 1 = 1.050122)",
                  1e6),
        RB_POSNUM("gamma-limit", 0, &glim, "G",
                  "largest shear strain the law may be used at; it must increase monotonically "
                  "up to there (default 3)",
                  1e3),
        RB_CHOICE("mode", 0, &mode_ix, "M", "radial | axial | torsional | conical | all (default)",
                  mode_names),
        RB_STR("max-deflection", 0, &max_arg, "X",
               "largest deflection of the table, m or rad; with --mode all per mode: "
               "radial=X,axial=X,torsional=X,conical=X (any subset). Defaults: radial, axial "
               "0.5 (b - a); torsional 0.5 rad; conical min((b - a) / L, 0.5) rad"),
        RB_INT("points", 0, &npts, "N", "table points per curve, including x = 0 (default 41)", 2,
               MAXPTS),
        RB_CHOICE("closed", 0, &closed_ix, "K",
                  "finite (default): linear stiffnesses with the finite-length factors of "
                  "tech-reference d.1; long: the long-bush formulas",
                  closed_names),
        RB_POSNUM("pair", 0, &pair, "S",
                  "two such bushes on one axis, centres S m apart (below 10): the laws of the "
                  "equivalent single bushing at the midpoint (docs/bushings.md)",
                  10.0),
        RB_CHOICE("format", 0, &format_ix, "F",
                  "yaml (default): `laws:` items; csv: mode,x,f,f_linear", format_names),
        RB_CHOICE("type", 0, &type_ix, "T",
                  "pchip (default) | pwl: the law type of the YAML tables", type_names),
        RB_CALL("name", 0, &prefix, "P",
                "law name prefix (default rb): P_radial, P_axial, P_torsion, P_tilt", parse_name),
        RB_NUM("damping", 0, &damping, "B",
               "stiffness-proportional damping b, s, >= 0, on the radial and axial laws (default "
               "0.01; 0: none)",
               0, 1e3),
        RB_STR("out", 0, &out_path, "FILE", "write to FILE (default standard output)"),
    };
    int nopt = 0;
    for (size_t k = 0; k < sizeof head / sizeof head[0]; k++)
        opts[nopt++] = head[k];
    for (int k = 0; k < 9; k++)
        opts[nopt++] = (rb_opt)RB_NUM(coef_names[k], 0, &coef[k], "V",
                                      k ? "polynomial coefficient (MPa; default Table 1, C03 = 0)"
                                        : "polynomial coefficient C_ij, MPa, i + j <= 3 (default "
                                          "Table 1)",
                                      0, 0);
    opts[nopt] = (rb_opt)RB_OPT_END;
    const rb_opt_prog prog = {
        .name = PROG,
        .usage = "[options]",
        .about = "Bushing laws from rubber and geometry: the radial, axial, torsional and conical\n"
                 "(tilt) force-deflection curves of a bonded cylindrical rubber bush, written as\n"
                 "the `laws:` items of a model file (config/models/README.md). See\n"
                 "docs/bushings.md. Geometry in m (defaults: the M10 bush of paper-data.md);\n"
                 "rubber coefficients in MPa, as in the paper's Tables 1-2.",
        .footer = "With --pair the tilt table ends where S theta / 2 reaches the radial table's\n"
                  "end, and the tilt carries the damping b too (it is mostly radial rubber).\n"
                  "Exit status: 0 ok, 1 the curve could not be computed or written, 2 bad options.",
        .min_pos = 0,
        .max_pos = 0};
    int first = rb_opt_parse(&prog, opts, argc, argv);
    if (first < 0) return RB_OPT_EXIT(first);
    const char *law = law_names[law_ix], *type = type_names[type_ix];
    int mode = mode_ix == 4 ? -1 : mode_index(mode_names[mode_ix]);
    int finite = closed_ix == 0, csv = format_ix == 1, have_max = max_arg != NULL;
    int poly_given = 0, ogden_given = ogden_arg != NULL;
    for (int k = 0; k < 9; k++)
        if (!isnan(coef[k])) {
            poly.c[coef_names[k][1] - '0'][coef_names[k][2] - '0'] = coef[k] * 1e6;
            poly_given = 1;
        }
    if (ogden_arg && parse_ogden(ogden_arg, &ogden) < 0) return EXIT_BAD;
    if (!(pair < 10.0)) {
        fprintf(stderr, PROG ": --pair expects a spacing below 10 m (got %g)\n", pair);
        return EXIT_BAD;
    }

    char msg[512];
    if (rb_bush_geom_check(&g, msg, sizeof msg) < 0) {
        fprintf(stderr, PROG ": --inner/--outer/--length: %s\n", msg);
        return EXIT_BAD;
    }
    if (have_max && parse_max(max_arg, mode, xmax) < 0) return EXIT_BAD;
    if (mu > 0 && strcmp(law, "neo-hookean")) {
        fprintf(stderr, PROG ": --mu applies to --law neo-hookean (got --law %s)\n", law);
        return EXIT_BAD;
    }
    if (mu < 0) { /* G0 of Table 1, whatever --Cij say */
        rb_rubber table1;
        rb_rubber_paper_polynomial(&table1);
        mu = rb_rubber_modulus(&table1) * 1e-6;
    }
    rb_rubber_neo_hookean(&neo, mu * 1e6);
    if (poly_given && (!strcmp(law, "ogden") || !strcmp(law, "neo-hookean"))) {
        fprintf(stderr,
                PROG ": --Cij coefficients apply to --law polynomial or paper (got --law %s)\n",
                law);
        return EXIT_BAD;
    }
    if (ogden_given && (!strcmp(law, "polynomial") || !strcmp(law, "neo-hookean"))) {
        fprintf(stderr, PROG ": --ogden applies to --law ogden or paper (got --law %s)\n", law);
        return EXIT_BAD;
    }

    /* The law of each mode. */
    const rb_rubber *mat[RB_BUSH_NMODE];
    for (int k = 0; k < RB_BUSH_NMODE; k++) {
        if (!strcmp(law, "paper"))
            mat[k] = (k == RB_BUSH_RADIAL || k == RB_BUSH_AXIAL) ? &poly : &ogden;
        else if (!strcmp(law, "polynomial"))
            mat[k] = &poly;
        else if (!strcmp(law, "ogden"))
            mat[k] = &ogden;
        else
            mat[k] = &neo;
    }
    double t = g.b - g.a;
    const double xdef[RB_BUSH_NMODE] = {0.5 * t, 0.5 * t, 0.5, fmin(t / g.L, 0.5)};
    for (int k = 0; k < RB_BUSH_NMODE; k++)
        if (!(xmax[k] > 0)) xmax[k] = xdef[k];
    if (!(xmax[RB_BUSH_RADIAL] < t)) {
        fprintf(stderr,
                PROG ": --max-deflection: a radial deflection of %g m closes the rubber wall "
                     "(b - a = %g m)\n",
                xmax[RB_BUSH_RADIAL], t);
        return EXIT_BAD;
    }
    /* a pair tilts by bending its bushes radially at the lever S / 2: the tilt table ends where
     * that radial deflection reaches the radial table's end */
    if (pair > 0 && xmax[RB_BUSH_CONICAL] > 2.0 * xmax[RB_BUSH_RADIAL] / pair)
        xmax[RB_BUSH_CONICAL] = 2.0 * xmax[RB_BUSH_RADIAL] / pair;
    for (int k = 0; k < RB_BUSH_NMODE; k++) {
        if (mode >= 0 && k != mode && !(pair > 0 && mode == RB_BUSH_CONICAL && k == RB_BUSH_RADIAL))
            continue;
        if (rb_rubber_check(mat[k], glim, msg, sizeof msg) < 0) {
            fprintf(stderr, PROG ": the %s law (%s mode): %s; lower --gamma-limit (got %g)\n",
                    law_label(mat[k]), rb_bush_mode_name[k], msg, glim);
            return EXIT_BAD;
        }
    }
    double beta = g.b / g.a;
    if (finite && (beta < 2.0 || beta > 3.2))
        fprintf(stderr,
                PROG ": note: the finite-length factors were measured at b/a = 2.5 (got %.3g); "
                     "treat the finite-length stiffnesses as estimates\n",
                beta);

    rb_bush_opts o = {finite, glim};
    static double xs[RB_BUSH_NMODE][MAXPTS], fs[RB_BUSH_NMODE][MAXPTS];
    for (int k = 0; k < RB_BUSH_NMODE; k++) {
        if (mode >= 0 && k != mode) continue;
        if (rb_bush_curve(mat[k], &g, &o, k, xmax[k], npts, xs[k], fs[k], msg, sizeof msg) < 0) {
            fprintf(stderr, PROG ": %s curve: %s\n", rb_bush_mode_name[k], msg);
            return 1;
        }
    }
    if (pair > 0 && pair_curves(mat, &g, &o, mode, pair, npts, xs, fs, msg, sizeof msg) < 0) {
        fprintf(stderr, PROG ": --pair %g: %s\n", pair, msg);
        return 1;
    }

    FILE *out = stdout;
    if (out_path && !(out = fopen(out_path, "w"))) {
        fprintf(stderr, PROG ": --out %s: %s\n", out_path, strerror(errno));
        return 1;
    }
    double Kf[RB_BUSH_NMODE], Kl[RB_BUSH_NMODE], K[RB_BUSH_NMODE];
    int werr = 0;
    if (csv) {
        werr |= fprintf(out, "mode,x,f,f_linear\n") < 0;
        for (int k = 0; k < RB_BUSH_NMODE; k++) {
            if (mode >= 0 && k != mode) continue;
            (finite ? rb_bush_finite : rb_bush_long)(rb_rubber_modulus(mat[k]), &g, K);
            if (pair > 0) {
                double Kx[RB_BUSH_NMODE];
                memcpy(Kx, K, sizeof Kx);
                pair_stiffness(rb_rubber_modulus(mat[RB_BUSH_RADIAL]), &g, pair, K, Kx);
                if (!finite) memcpy(K, Kx, sizeof K);
            }
            for (int i = 0; i < npts; i++)
                werr |= fprintf(out, "%s,%.9g,%.9g,%.9g\n", rb_bush_mode_name[k], xs[k][i],
                                fs[k][i], K[k] * xs[k][i]) < 0;
        }
    } else {
        werr |=
            fprintf(out, "# Bushing laws from " PROG " (docs/bushings.md). Paste the items under a "
                         "model file's `laws:`\n# section and name them in a bushing joint's "
                         "`laws: {radial: ..., axial: ..., tilt: ...}`.\n") < 0;
        werr |= fprintf(out,
                        "# bush: a = %.6g m, b = %.6g m, L = %.6g m (b/a = %.4g, L/(b-a) = %.4g)\n",
                        g.a, g.b, g.L, beta, g.L / t) < 0;
        if (pair > 0)
            werr |= fprintf(out,
                            "# a pair of these bushes on one axis, %.6g m apart: the laws and "
                            "stiffnesses below are\n# those of the equivalent single bushing at "
                            "their midpoint\n",
                            pair) < 0;
        werr |= fprintf(out, "# law: %s; closed forms: %s\n", law,
                        finite ? "finite-length (tech-reference d.1 factors)" : "long bush") < 0;
        werr |=
            fprintf(
                out,
                "# linear stiffness (N/m, N/m, N m/rad, N m/rad) | long-bush formula | factor\n") <
            0;
        const char *dir[RB_BUSH_NMODE] = {"radial", "axial", "torsion", "tilt"};
        for (int k = 0; k < RB_BUSH_NMODE; k++) {
            if (mode >= 0 && k != mode) continue;
            double G = rb_rubber_modulus(mat[k]);
            rb_bush_finite(G, &g, Kf);
            rb_bush_long(G, &g, Kl);
            if (pair > 0) pair_stiffness(rb_rubber_modulus(mat[RB_BUSH_RADIAL]), &g, pair, Kf, Kl);
            werr |=
                fprintf(out, "#   %-9s %s G = %.6g MPa: K = %.6g | %.6g | %.3f; table to %.6g %s\n",
                        rb_bush_mode_name[k], law_label(mat[k]), G * 1e-6, finite ? Kf[k] : Kl[k],
                        Kl[k], finite ? Kf[k] / Kl[k] : 1.0, xmax[k],
                        k < RB_BUSH_TORSIONAL ? "m" : "rad") < 0;
        }
        werr |= fprintf(out, "laws:\n") < 0;
        for (int k = 0; k < RB_BUSH_NMODE; k++) {
            if (mode >= 0 && k != mode) continue;
            char name[64];
            snprintf(name, sizeof name, "%s_%s", prefix, dir[k]);
            double b =
                (k == RB_BUSH_RADIAL || k == RB_BUSH_AXIAL || (pair > 0 && k == RB_BUSH_CONICAL))
                    ? damping
                    : 0.0;
            werr |= rb_bush_write_law_yaml(out, name, type, npts, xs[k], fs[k], b) < 0;
        }
    }
    /* every fprintf's result is in werr; the close (or stdout's flush) checks the rest and names
     * the file with the reason (a full disk: "No space left on device") */
    if (out != stdout ? rb_file_close_write(out, PROG, out_path) : rb_file_check_stdout(PROG))
        return 1;
    if (werr) {
        fprintf(stderr, PROG ": writing %s failed\n", out_path ? out_path : "standard output");
        return 1;
    }
    return 0;
}
