/* rtbush-sweep: a parameter sweep over the paper's car, each point one rtbush-batch run.
 *
 * SWEEP.yaml (docs/sweeps.md) names a scenario, a design (a grid, or N points drawn uniformly or
 * by Latin hypercube with a seed) over the run parameters rtbush-batch exposes (bushing
 * stiffness scale, damping scale, clearance, speed, variant, table, substeps, stages, stiff
 * scale: rb_runparams.h) and the summary fields to gather. The points run on GNU parallel (local
 * cores, or the hosts of --sshloginfile), or one per Slurm array task (--point K,
 * tools/slurm_sweep.sh); the gather step writes one CSV row per point and gnuplot plots of each
 * output against each parameter. There is no scheduler here: parallel or Slurm runs the points,
 * each point is a separate process that writes its own files, and the gather step only reads them.
 *
 * Output directory: points.csv (the design), points/pNNNNN.{cmd,out,err,json,status,where}
 * (one point), results.csv, plots/OUTPUT.png, parallel.joblog.
 *
 * Exit status (rb_opt.h): 0 every point ok; 1 a bad sweep file, or the sweep could not run or
 * gather (GNU parallel or gnuplot missing or failing, unwritable output); 2 a usage error; 3 one
 * or more points failed (they are listed with their parameters and error, and marked in the
 * CSV). */
#define _XOPEN_SOURCE 700 /* realpath */
#include "rb.h"
#include "rb_cli.h"
#include "rb_file.h"
#include "rb_opt.h"
#include "rb_runparams.h"
#include "rb_yaml.h"

#include <errno.h>
#include <fcntl.h>
#include <jansson.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>
#include <yaml.h>

#ifndef PATH_MAX
#define PATH_MAX 4096
#endif
/* File names are built with snprintf into PATH_MAX-sized buffers; main refuses an output
 * directory longer than PATH_MAX - 64, so the suffixes added here always fit. */
#pragma GCC diagnostic ignored "-Wformat-truncation"

enum { VAL_MAX = 32, MAX_POINTS = 100000, MAX_OUTPUTS = 64, OUT_MAX = 64 };

/* ---- the parameters a sweep can vary and the summary keys it gathers: rtbush-batch's, listed
 * once in rb_runparams.h (each parameter is one batch option, its value passed as written) ---- */
enum { NPARAM_DEF = RB_NRUNPARAM };
#define param_defs           rb_runparams
#define known_outputs        rb_summary_keys
#define known_bushings       rb_summary_bushings
#define known_bushing_fields rb_summary_bushing_fields
static const char *default_outputs[] = {
    "peaks.lateral_acceleration",  "peaks.roll",     "peaks.roll_acceleration",
    "peaks.vertical_displacement", "peaks.yaw_rate", "bushings.rb1_l.radial",
    "bushings.rb1_r.radial",       "warnings",       NULL};

enum design { GRID, UNIFORM, LHS };
static const char *const design_names[] = {"grid", "uniform", "lhs", NULL};

typedef struct sweep_param {
    int def;       /* index into param_defs (rb_runparams) */
    int line, col; /* of its key */
    int nval;      /* values (a list, or a grid range expanded) */
    char (*val)[VAL_MAX];
    int range; /* random designs: a continuous range min..max */
    double min, max;
    int log; /* range spacing: logarithmic */
} sweep_param;

typedef struct sweep {
    char file[PATH_MAX]; /* the sweep file (absolute) */
    char name[RB_NAME_MAX];
    char scenario[PATH_MAX]; /* absolute */
    double duration;         /* > 0: rtbush-batch --duration */
    int design;              /* enum design */
    int npoints;
    uint64_t seed;
    int nparam;
    sweep_param param[NPARAM_DEF];
    int noutput;
    char output[MAX_OUTPUTS][OUT_MAX];
    int plots;
    char (*point)[VAL_MAX]; /* (npoints x nparam) values as text */
} sweep;

static void sweep_free(sweep *s)
{
    for (int p = 0; p < s->nparam; p++)
        free(s->param[p].val);
    free(s->point);
    s->point = NULL, s->nparam = 0;
}

/* ---- reading SWEEP.yaml (libyaml's document API: every node keeps its line and column) ----- */

/* The rb_yreader getters of rb_yaml.h: one error style and one number parser with the model,
 * scenario, server configuration, controls and track loaders. */
typedef struct reader {
    rb_yreader y; /* first: a reader is its rb_yreader */
    yaml_document_t doc;
} reader;

#define fail_at(r, n, ...) rb_yaml_fail(&(r)->y, (n), __VA_ARGS__)

static const char *scalar(const yaml_node_t *n)
{
    return n && n->type == YAML_SCALAR_NODE ? (const char *)n->data.scalar.value : NULL;
}

static const char *got(reader *r, const yaml_node_t *n)
{
    return rb_yaml_got(&r->y, n);
}

static void set_where(reader *r, const char *fmt, const char *arg)
{
    snprintf(r->y.where, sizeof r->y.where, fmt, arg);
}

/* The shortest %g text that reads back to the same double, so that the value in the CSV, the
 * value on rtbush-batch's command line and the double the run uses are the same number. */
static void format_number(char *buf, size_t n, double v)
{
    char t[64];
    size_t best = 0;
    for (int p = 1; p <= 17; p++) { /* the shortest text: 20, not 2e+01 */
        snprintf(t, sizeof t, "%.*g", p, v);
        if (strtod(t, NULL) != v || (best && strlen(t) >= best)) continue;
        snprintf(buf, n, "%s", t);
        best = strlen(t);
    }
    if (!best) snprintf(buf, n, "%.17g", v);
}

static int read_number(reader *r, const yaml_node_t *n, const char *key, int sign, double *out)
{
    char label[96];
    snprintf(label, sizeof label, "key '%s'", key);
    return rb_yaml_num(&r->y, n, label, sign, out);
}

static int read_int(reader *r, const yaml_node_t *n, const char *key, long lo, long hi, long *out)
{
    char label[96];
    snprintf(label, sizeof label, "key '%s'", key);
    return rb_yaml_int(&r->y, n, label, lo, hi, out);
}

/* One value of parameter def from a list node (item > 0: its position), checked and normalised
 * into buf. */
static int read_value(reader *r, const yaml_node_t *n, const rb_runparam *def, int item, char *buf)
{
    char label[96];
    if (item)
        snprintf(label, sizeof label, "key '%s', item %d", def->key, item);
    else
        snprintf(label, sizeof label, "key '%s'", def->key);
    const char *t = scalar(n);
    if (!t) return fail_at(r, n, "%s: expected a value (got %s)", label, got(r, n));
    if (def->kind == RB_RP_NAME) {
        size_t len = strlen(t);
        if (len == 0 || len >= VAL_MAX)
            return fail_at(r, n, "%s: expected a name of 1..%d characters (got %s)", label,
                           VAL_MAX - 1, got(r, n));
        for (size_t k = 0; k < len; k++)
            if (!(t[k] == '_' || t[k] == '-' || t[k] == '.' || (t[k] >= '0' && t[k] <= '9') ||
                  (t[k] >= 'a' && t[k] <= 'z') || (t[k] >= 'A' && t[k] <= 'Z')))
                return fail_at(r, n, "%s: names are letters, digits, '_', '-', '.' (got %s)", label,
                               got(r, n));
        memcpy(buf, t, len + 1);
        return 0;
    }
    if (def->kind == RB_RP_COUNT_OR_AUTO) {
        if (!strcmp(t, "auto")) return snprintf(buf, VAL_MAX, "auto"), 0;
        long v;
        if (rb_yaml_int(&r->y, n, label, 1, (long)def->max, &v))
            return fail_at(r, n, "%s: expected 'auto' or an integer in [1, %ld] (got %s)", label,
                           (long)def->max, got(r, n));
        snprintf(buf, VAL_MAX, "%ld", v);
        return 0;
    }
    double v;
    int sign = def->kind == RB_RP_POSITIVE ? RB_YAML_POSITIVE
               : def->kind == RB_RP_NONNEG ? RB_YAML_NONNEG
                                           : RB_YAML_ANY;
    if (rb_yaml_num(&r->y, n, label, sign, &v)) return -1;
    if (v > def->max)
        return fail_at(r, n, "%s: expected a number of at most %g (got %s)", label, def->max,
                       got(r, n));
    format_number(buf, VAL_MAX, v);
    return 0;
}

/* A range {min, max, n (grid only), spacing: linear|log}. */
static int read_range(reader *r, const yaml_node_t *n, sweep_param *sp, int design)
{
    const rb_runparam *def = &param_defs[sp->def];
    if (def->kind == RB_RP_NAME || def->kind == RB_RP_COUNT_OR_AUTO)
        return fail_at(r, n, "key '%s': takes a list of values, not a range", def->key);
    static const char *const range_keys[] = {"min", "max", "n", "spacing", NULL};
    static const char *const spacings[] = {"linear", "log", NULL};
    set_where(r, "sweep.parameters.%s: ", def->key);
    if (rb_yaml_check_keys(&r->y, n, "in a range", range_keys)) return -1;
    const yaml_node_t *nmin = rb_yaml_find(&r->y, n, "min"), *nmax = rb_yaml_find(&r->y, n, "max"),
                      *nn = rb_yaml_find(&r->y, n, "n");
    if (!nmin || !nmax) return fail_at(r, n, "a range needs min and max");
    int sign = def->kind == RB_RP_POSITIVE ? RB_YAML_POSITIVE : RB_YAML_NONNEG;
    if (read_number(r, nmin, "min", sign, &sp->min) ||
        read_number(r, nmax, "max", RB_YAML_ANY, &sp->max) ||
        rb_yaml_get_enum(&r->y, n, "spacing", 0, spacings, &sp->log) < 0)
        return -1;
    char tmp[VAL_MAX];
    if (sp->max > def->max)
        return fail_at(r, nmax, "key 'max': expected a number of at most %g (got %s)", def->max,
                       got(r, nmax));
    if (sp->log && !(sp->min > 0))
        return fail_at(r, nmin, "key 'min': log spacing needs min > 0 (got %s)", got(r, nmin));
    long count = 0;
    if (design == GRID) {
        if (!nn) return fail_at(r, n, "a grid range needs n (the number of values)");
        if (read_int(r, nn, "n", 1, 10000, &count)) return -1;
    } else if (nn) {
        return fail_at(r, nn, "key 'n': n is for grids; a %s design draws sweep.points values",
                       design_names[design]);
    }
    if (sp->max < sp->min || (sp->max == sp->min && count != 1))
        return fail_at(r, nmax, "key 'max': max must be above min (got min %g, max %g)", sp->min,
                       sp->max);
    if (design != GRID) {
        sp->range = 1;
        return 0;
    }
    sp->val = calloc((size_t)count, VAL_MAX);
    if (!sp->val) return fail_at(r, n, "out of memory");
    sp->nval = (int)count;
    for (long k = 0; k < count; k++) {
        double a = count > 1 ? (double)k / (double)(count - 1) : 0.0;
        double v =
            sp->log ? sp->min * pow(sp->max / sp->min, a) : sp->min + a * (sp->max - sp->min);
        if (k == count - 1 && count > 1) v = sp->max; /* the end points exactly */
        if (k == 0) v = sp->min;
        format_number(tmp, sizeof tmp, v);
        memcpy(sp->val[k], tmp, VAL_MAX);
    }
    return 0;
}

static int read_parameters(reader *r, const yaml_node_t *n, sweep *s)
{
    r->y.where[0] = 0;
    if (n->type != YAML_MAPPING_NODE)
        return fail_at(r, n,
                       "sweep: key 'parameters': expected a mapping of parameter: values (got %s)",
                       got(r, n));
    for (yaml_node_pair_t *pr = n->data.mapping.pairs.start; pr < n->data.mapping.pairs.top; pr++) {
        const yaml_node_t *k = yaml_document_get_node(&r->doc, pr->key);
        const yaml_node_t *v = yaml_document_get_node(&r->doc, pr->value);
        const char *key = scalar(k);
        int def = -1;
        set_where(r, "%s", "sweep.parameters: ");
        for (int q = 0; q < NPARAM_DEF && key; q++)
            if (!strcmp(key, param_defs[q].key)) def = q;
        if (def < 0) {
            char list[400] = "";
            for (int q = 0; q < NPARAM_DEF; q++)
                snprintf(list + strlen(list), sizeof list - strlen(list), "%s%s", q ? ", " : "",
                         param_defs[q].key);
            return rb_yaml_fail_raw(&r->y, k,
                                    "unknown parameter '%s' in sweep.parameters "
                                    "(expected one of: %s)",
                                    key ? key : "?", list);
        }
        for (int p = 0; p < s->nparam; p++) {
            const char *other = param_defs[s->param[p].def].key;
            if (s->param[p].def == def)
                return fail_at(r, k, "duplicate key '%s' (first at line %d, col %d)", key,
                               s->param[p].line, s->param[p].col);
            if (param_defs[s->param[p].def].group == param_defs[def].group)
                return fail_at(r, k, "'%s' and '%s' set the same value; give one", key, other);
        }
        sweep_param *sp = &s->param[s->nparam++];
        memset(sp, 0, sizeof *sp);
        sp->def = def, sp->line = (int)k->start_mark.line + 1,
        sp->col = (int)k->start_mark.column + 1;
        if (v->type == YAML_MAPPING_NODE) {
            if (read_range(r, v, sp, s->design)) return -1;
        } else if (v->type == YAML_SEQUENCE_NODE) {
            int nv = (int)(v->data.sequence.items.top - v->data.sequence.items.start);
            if (nv == 0) return fail_at(r, v, "key '%s': the list of values is empty", key);
            sp->val = calloc((size_t)nv, VAL_MAX);
            if (!sp->val) return fail_at(r, v, "out of memory");
            for (int q = 0; q < nv; q++) {
                const yaml_node_t *it =
                    yaml_document_get_node(&r->doc, v->data.sequence.items.start[q]);
                if (read_value(r, it, &param_defs[def], q + 1, sp->val[q])) return -1;
                for (int o = 0; o < q; o++)
                    if (!strcmp(sp->val[o], sp->val[q]))
                        return fail_at(r, it, "key '%s', item %d: value '%s' is listed twice", key,
                                       q + 1, sp->val[q]);
                sp->nval = q + 1;
            }
        } else {
            /* a single value: the parameter is fixed */
            sp->val = calloc(1, VAL_MAX);
            if (!sp->val) return fail_at(r, v, "out of memory");
            if (read_value(r, v, &param_defs[def], 0, sp->val[0])) return -1;
            sp->nval = 1;
        }
    }
    r->y.where[0] = 0;
    if (s->nparam == 0)
        return fail_at(r, n, "sweep: key 'parameters': give at least one parameter");
    return 0;
}

static int output_known(const char *o)
{
    for (int k = 0; known_outputs[k]; k++)
        if (!strcmp(o, known_outputs[k])) return 1;
    if (strncmp(o, "bushings.", 9)) return 0;
    for (int b = 0; known_bushings[b]; b++) {
        size_t lb = strlen(known_bushings[b]);
        if (strncmp(o + 9, known_bushings[b], lb) || o[9 + lb] != '.') continue;
        for (int f = 0; known_bushing_fields[f]; f++)
            if (!strcmp(o + 10 + lb, known_bushing_fields[f])) return 1;
    }
    return 0;
}

static int read_outputs(reader *r, const yaml_node_t *n, sweep *s)
{
    set_where(r, "%s", "sweep: ");
    if (n->type != YAML_SEQUENCE_NODE)
        return fail_at(r, n, "key 'outputs': expected a list of summary fields (got %s)",
                       got(r, n));
    for (yaml_node_item_t *it = n->data.sequence.items.start; it < n->data.sequence.items.top;
         it++) {
        const yaml_node_t *v = yaml_document_get_node(&r->doc, *it);
        const char *t = scalar(v);
        if (!t) return fail_at(r, v, "key 'outputs': expected a field name (got %s)", got(r, v));
        if (!output_known(t))
            return fail_at(r, v,
                           "key 'outputs': '%s' is not a field of rtbush-batch's summary (e.g. "
                           "peaks.lateral_acceleration, peaks.roll, bushings.rb1_l.radial, "
                           "warnings; docs/sweeps.md lists them)",
                           t);
        for (int o = 0; o < s->noutput; o++)
            if (!strcmp(s->output[o], t))
                return fail_at(r, v, "key 'outputs': '%s' listed twice", t);
        if (s->noutput == MAX_OUTPUTS)
            return fail_at(r, v, "key 'outputs': at most %d", MAX_OUTPUTS);
        snprintf(s->output[s->noutput++], OUT_MAX, "%s", t);
    }
    if (s->noutput == 0) return fail_at(r, n, "key 'outputs': the list is empty");
    return 0;
}

/* splitmix64: a small generator with a fixed sequence for a seed on every platform, so that a
 * random design is the same points on every host that regenerates it (each Slurm task does). */
static uint64_t rng_next(uint64_t *st)
{
    uint64_t z = (*st += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}
static double rng_uniform(uint64_t *st) /* [0, 1) */
{
    return (double)(rng_next(st) >> 11) * 0x1.0p-53;
}

/* The value of parameter p at the unit coordinate u in [0, 1). */
static void value_at(const sweep_param *sp, double u, char *buf)
{
    if (sp->range) {
        double v =
            sp->log ? sp->min * pow(sp->max / sp->min, u) : sp->min + u * (sp->max - sp->min);
        /* 6 significant digits: a legible CSV, and the run uses exactly the number it shows */
        char r6[VAL_MAX];
        snprintf(r6, sizeof r6, "%.6g", v);
        v = fmin(sp->max, fmax(sp->min, strtod(r6, NULL)));
        format_number(buf, VAL_MAX, v);
    } else {
        int k = (int)(u * sp->nval);
        memcpy(buf, sp->val[k < sp->nval ? k : sp->nval - 1], VAL_MAX);
    }
}

static int make_design(reader *r, const yaml_node_t *where, sweep *s)
{
    if (s->design == GRID) {
        long n = 1;
        for (int p = 0; p < s->nparam; p++) {
            n *= s->param[p].nval;
            if (n > MAX_POINTS)
                return fail_at(r, where, "the grid has more than %d points", MAX_POINTS);
        }
        s->npoints = (int)n;
    }
    s->point = calloc((size_t)s->npoints * (size_t)s->nparam, VAL_MAX);
    if (!s->point) return fail_at(r, where, "out of memory");
    uint64_t st = s->seed;
    if (s->design == GRID) { /* nested loops in the file's order: the last parameter fastest */
        for (int i = 0; i < s->npoints; i++) {
            int rest = i;
            for (int p = s->nparam - 1; p >= 0; p--) {
                const sweep_param *sp = &s->param[p];
                memcpy(s->point[i * s->nparam + p], sp->val[rest % sp->nval], VAL_MAX);
                rest /= sp->nval;
            }
        }
    } else if (s->design == UNIFORM) {
        for (int i = 0; i < s->npoints; i++)
            for (int p = 0; p < s->nparam; p++)
                value_at(&s->param[p], rng_uniform(&st), s->point[i * s->nparam + p]);
    } else { /* Latin hypercube: one point in each of N strata per parameter, strata shuffled */
        int *perm = malloc(sizeof(int) * (size_t)s->npoints);
        if (!perm) return fail_at(r, where, "out of memory");
        for (int p = 0; p < s->nparam; p++) {
            for (int i = 0; i < s->npoints; i++)
                perm[i] = i;
            for (int i = s->npoints - 1; i > 0; i--) {
                int j = (int)(rng_next(&st) % (uint64_t)(i + 1)), t = perm[i];
                perm[i] = perm[j], perm[j] = t;
            }
            for (int i = 0; i < s->npoints; i++) {
                double u = ((double)perm[i] + rng_uniform(&st)) / (double)s->npoints;
                value_at(&s->param[p], u, s->point[i * s->nparam + p]);
            }
        }
        free(perm);
    }
    return 0;
}

/* Read and check SWEEP.yaml and make its design. 0, or -1 with err (file:line:col). */
static int sweep_load(const char *path, sweep *s, rb_error *err)
{
    memset(s, 0, sizeof *s);
    s->plots = 1, s->seed = 1;
    reader r;
    memset(&r, 0, sizeof r);
    r.y.path = path, r.y.err = err, r.y.doc = &r.doc;
    /* a regular file, nesting limited, one document (rb_yaml.h) */
    if (rb_yaml_load(path, "the sweep file", &r.doc, err)) return -1;
    if (!realpath(path, s->file)) snprintf(s->file, sizeof s->file, "%s", path);
    int rc = -1;
    const yaml_node_t *root = yaml_document_get_root_node(&r.doc), *sw = NULL;
    const yaml_node_t *nscen = NULL, *nparams = NULL, *nout = NULL, *npoints = NULL,
                      *ndesign = NULL;
    const yaml_node_t *nseed = NULL;
    static const char *const top[] = {"sweep", NULL};
    if (!root || root->type != YAML_MAPPING_NODE) {
        rb_error_set(err, path, root ? rb_yaml_line(root) : 1, root ? rb_yaml_col(root) : 1,
                     "expected a mapping with the key 'sweep'");
        goto done;
    }
    if (rb_yaml_check_keys(&r.y, root, "at the top level", top)) goto done;
    sw = rb_yaml_find(&r.y, root, "sweep");
    if (!sw || sw->type != YAML_MAPPING_NODE) {
        fail_at(&r, sw ? sw : root, "key 'sweep': expected a mapping (got %s)", got(&r, sw));
        goto done;
    }
    /* the keys; design and points first, since the parameters' form depends on the design */
    static const char *const keys[] = {"name", "scenario",   "duration", "design", "points",
                                       "seed", "parameters", "outputs",  "plots",  NULL};
    if (rb_yaml_check_keys(&r.y, sw, "in sweep", keys)) goto done;
    const yaml_node_t *val[9] = {0}, *keynode[9] = {0};
    for (int q = 0; keys[q]; q++)
        val[q] = rb_yaml_find(&r.y, sw, keys[q]), keynode[q] = rb_yaml_find_key(&r.y, sw, keys[q]);
    nscen = val[1], ndesign = val[3], npoints = val[4], nseed = val[5], nparams = val[6];
    nout = val[7];
    set_where(&r, "%s", "sweep: ");
    if (val[0]) {
        const char *t = scalar(val[0]);
        if (!t || !*t || strlen(t) >= RB_NAME_MAX || strchr(t, '/')) {
            fail_at(&r, val[0], "key 'name': expected a short name without '/' (got %s)",
                    got(&r, val[0]));
            goto done;
        }
        snprintf(s->name, sizeof s->name, "%s", t);
    } else { /* the file's name without .yaml */
        const char *b = strrchr(path, '/');
        snprintf(s->name, sizeof s->name, "%s", b ? b + 1 : path);
        char *dot = strrchr(s->name, '.');
        if (dot && dot != s->name) *dot = 0;
    }
    if (!nscen) {
        fail_at(&r, sw,
                "missing required key 'scenario' (a scenario file, e.g. "
                "../scenarios/lane_change_90.yaml)");
        goto done;
    }
    {
        const char *t = scalar(nscen);
        if (!t || !*t) {
            fail_at(&r, nscen, "key 'scenario': expected a file name (got %s)", got(&r, nscen));
            goto done;
        }
        char rel[PATH_MAX];
        if (t[0] == '/') {
            snprintf(rel, sizeof rel, "%s", t);
        } else { /* relative to the sweep file, like the paths inside a scenario file */
            const char *slash = strrchr(s->file, '/');
            int dl = slash ? (int)(slash - s->file) : 1;
            snprintf(rel, sizeof rel, "%.*s/%s", dl, slash ? s->file : ".", t);
        }
        if (!realpath(rel, s->scenario) || access(s->scenario, R_OK)) {
            fail_at(&r, nscen,
                    "key 'scenario': cannot read '%s' (%s; paths are relative to the sweep "
                    "file)",
                    rel, strerror(errno ? errno : ENOENT));
            goto done;
        }
    }
    if (rb_yaml_get_num(&r.y, sw, "duration", 0, RB_YAML_POSITIVE, &s->duration) < 0) goto done;
    if (rb_yaml_get_enum(&r.y, sw, "design", 0, design_names, &s->design) < 0) goto done;
    if (s->design == GRID) {
        if (npoints || nseed) {
            fail_at(&r, npoints ? keynode[4] : keynode[5],
                    "key '%s' is for the random designs (design: uniform or lhs); a grid runs "
                    "every combination",
                    npoints ? "points" : "seed");
            goto done;
        }
    } else {
        long v;
        if (!npoints) {
            fail_at(&r, ndesign, "design %s needs 'points' (how many)", design_names[s->design]);
            goto done;
        }
        if (read_int(&r, npoints, "points", 1, MAX_POINTS, &v)) goto done;
        s->npoints = (int)v;
        if (nseed) {
            if (read_int(&r, nseed, "seed", 0, LONG_MAX, &v)) goto done;
            s->seed = (uint64_t)v;
        }
    }
    if (!nparams) {
        fail_at(&r, sw, "missing required key 'parameters'");
        goto done;
    }
    if (read_parameters(&r, nparams, s)) goto done;
    if (nout) {
        if (read_outputs(&r, nout, s)) goto done;
    } else {
        for (int k = 0; default_outputs[k]; k++)
            snprintf(s->output[s->noutput++], OUT_MAX, "%s", default_outputs[k]);
    }
    set_where(&r, "%s", "sweep: ");
    {
        static const char *const tf[] = {"false", "true", NULL};
        int plots = 1;
        if (rb_yaml_get_enum(&r.y, sw, "plots", 0, tf, &plots) < 0) goto done;
        s->plots = plots;
    }
    r.y.where[0] = 0;
    rc = make_design(&r, nparams, s);
done:
    yaml_document_delete(&r.doc);
    if (rc) sweep_free(s);
    return rc;
}

/* ---- files and processes ----------------------------------------------------------------- */

static int mkdir_p(const char *dir)
{
    char tmp[PATH_MAX];
    snprintf(tmp, sizeof tmp, "%s", dir);
    for (char *p = tmp + 1; *p; p++)
        if (*p == '/') {
            *p = 0;
            if (mkdir(tmp, 0777) && errno != EEXIST) return -1;
            *p = '/';
        }
    return mkdir(tmp, 0777) && errno != EEXIST ? -1 : 0;
}

static void point_base(char *buf, size_t n, const char *out, int k)
{
    snprintf(buf, n, "%s/points/p%05d", out, k);
}

/* "name=value, name=value" of point k */
static void point_params(const sweep *s, int k, char *buf, size_t n)
{
    buf[0] = 0;
    for (int p = 0; p < s->nparam; p++)
        snprintf(buf + strlen(buf), n - strlen(buf), "%s%s=%s", p ? " " : "",
                 param_defs[s->param[p].def].key, s->point[k * s->nparam + p]);
}

/* The rtbush-batch command of point k (argv, NULL-terminated; strings in store). */
enum { MAX_ARGS = 2 * NPARAM_DEF + 8 };
static void point_argv(const sweep *s, int k, const char *batch, const char *json,
                       char store[MAX_ARGS][PATH_MAX], char *argv[MAX_ARGS + 1])
{
    int n = 0;
    snprintf(store[n++], PATH_MAX, "%s", batch);
    snprintf(store[n++], PATH_MAX, "%s", s->scenario);
    snprintf(store[n++], PATH_MAX, "--summary-json");
    snprintf(store[n++], PATH_MAX, "%s", json);
    if (s->duration > 0) {
        snprintf(store[n++], PATH_MAX, "--duration");
        format_number(store[n++], PATH_MAX, s->duration);
    }
    for (int p = 0; p < s->nparam; p++) {
        const rb_runparam *def = &param_defs[s->param[p].def];
        snprintf(store[n++], PATH_MAX, "--%s", def->option);
        snprintf(store[n++], PATH_MAX, "%s", s->point[k * s->nparam + p]);
    }
    for (int q = 0; q < n; q++)
        argv[q] = store[q];
    argv[n] = NULL;
}

/* Run argv with stdout and stderr to files (NULL: inherited); the exit status as waitpid's. */
static int run_program(char *const argv[], const char *out, const char *errf, int search_path)
{
    fflush(stdout), fflush(stderr);
    pid_t pid = fork();
    if (pid < 0) return -1;
    if (pid == 0) {
        if (out) {
            int fd = open(out, O_WRONLY | O_CREAT | O_TRUNC, 0666);
            if (fd < 0 || dup2(fd, 1) < 0) _exit(126);
            close(fd);
        }
        if (errf) {
            int fd = open(errf, O_WRONLY | O_CREAT | O_TRUNC, 0666);
            if (fd < 0 || dup2(fd, 2) < 0) _exit(126);
            close(fd);
        }
        if (search_path)
            execvp(argv[0], argv);
        else
            execv(argv[0], argv);
        fprintf(stderr, "rtbush-sweep: cannot run '%s': %s\n", argv[0], strerror(errno));
        _exit(127);
    }
    int st;
    while (waitpid(pid, &st, 0) < 0)
        if (errno != EINTR) return -1;
    return st;
}

/* The last non-empty line of a file into buf ("" when none). */
static void last_line(const char *path, char *buf, size_t n)
{
    buf[0] = 0;
    FILE *f = fopen(path, "r");
    if (!f) return;
    char line[1024];
    while (fgets(line, sizeof line, f)) {
        size_t l = strlen(line);
        while (l && (line[l - 1] == '\n' || line[l - 1] == '\r'))
            line[--l] = 0;
        if (l) snprintf(buf, n, "%s", line);
    }
    fclose(f);
}

/* ---- the batch's JSON summary, read with jansson ------------------------------------------ */

typedef struct summary {
    json_t *root;
    char text[64]; /* the last number summary_get formatted */
} summary;

static int summary_load(const char *path, summary *sm)
{
    memset(sm, 0, sizeof *sm);
    const char *why = NULL;
    FILE *f = rb_file_open_read(path, "rb", &why); /* a regular file only */
    if (!f) return -1;
    sm->root = json_loadf(f, JSON_REJECT_DUPLICATES, NULL);
    fclose(f);
    if (!json_is_object(sm->root)) {
        json_decref(sm->root);
        sm->root = NULL;
        return -1;
    }
    return 0;
}

/* The value at a dotted path as text, or NULL (absent, or an object or array). Numbers as
 * rtbush-batch wrote them (jansson's text of the same double: the CSV copies the summary's
 * text unchanged), strings unescaped, true, false, null. Valid until the next call. */
static const char *summary_get(summary *sm, const char *path)
{
    json_t *n = sm->root;
    char key[OUT_MAX];
    const char *p = path;
    while (n && *p) {
        const char *dot = strchr(p, '.');
        size_t l = dot ? (size_t)(dot - p) : strlen(p);
        snprintf(key, sizeof key, "%.*s", (int)l, p);
        p += l + (dot ? 1 : 0);
        n = json_is_object(n) ? json_object_get(n, key) : NULL;
    }
    if (!n) return NULL;
    if (json_is_string(n)) return json_string_value(n);
    if (json_is_true(n)) return "true";
    if (json_is_false(n)) return "false";
    if (json_is_null(n)) return "null";
    if (!json_is_number(n)) return NULL;
    char *t = json_dumps(n, JSON_ENCODE_ANY | JSON_REAL_PRECISION(17));
    if (!t) return NULL;
    snprintf(sm->text, sizeof sm->text, "%s", t);
    free(t);
    return sm->text;
}

static void summary_free(summary *sm)
{
    json_decref(sm->root);
    sm->root = NULL;
}

/* ---- one point (a parallel job or a Slurm array task) ----------------------------------- */

/* Why point k failed, from its files (status text st, exit code rc). */
static void point_error(const char *base, const char *st, char *buf, size_t n)
{
    char path[PATH_MAX + 16], line[600];
    snprintf(path, sizeof path, "%s.err", base);
    last_line(path, line, sizeof line);
    summary sm;
    snprintf(path, sizeof path, "%s.json", base);
    const char *w = NULL;
    if (!summary_load(path, &sm)) w = summary_get(&sm, "warnings");
    if (line[0])
        snprintf(buf, n, "rtbush-batch %s: %s", st, line);
    else if (w && strcmp(w, "0"))
        snprintf(buf, n, "rtbush-batch %s: %s warnings counted (see %s.out)", st, w, base);
    else
        snprintf(buf, n, "rtbush-batch %s", st);
    summary_free(&sm);
}

/* Where point k runs (base.where): the host name and the variables that ssh's and Slurm's
 * daemons set for the processes they start, so that a sweep's files show which host, which
 * ssh session or which array task ran each point (docs/sweeps.md). */
static void write_where(const char *base)
{
    static const char *vars[] = {"SSH_CONNECTION",      "SLURM_JOB_ID",    "SLURM_ARRAY_JOB_ID",
                                 "SLURM_ARRAY_TASK_ID", "SLURMD_NODENAME", NULL};
    char path[PATH_MAX + 16], host[256] = "";
    snprintf(path, sizeof path, "%s.where", base);
    FILE *f = fopen(path, "w");
    if (!f) return; /* only a record: the run itself reports an unwritable directory */
    if (gethostname(host, sizeof host - 1)) snprintf(host, sizeof host, "?");
    fprintf(f, "host=%s\n", host);
    for (int q = 0; vars[q]; q++) {
        const char *v = getenv(vars[q]);
        if (v) fprintf(f, "%s=%s\n", vars[q], v);
    }
    fclose(f);
}

static int run_point(const sweep *s, int k, const char *out, const char *batch)
{
    char base[PATH_MAX], path[PATH_MAX + 16], json[PATH_MAX + 16];
    point_base(base, sizeof base, out, k);
    snprintf(path, sizeof path, "%s/points", out);
    if (mkdir_p(path)) {
        fprintf(stderr, "rtbush-sweep: cannot create '%s': %s\n", path, strerror(errno));
        return RB_EXIT_FAIL;
    }
    snprintf(json, sizeof json, "%s.json", base);
    snprintf(path, sizeof path, "%s.status", base);
    remove(path), remove(json); /* a rerun leaves no stale result */
    write_where(base);
    static char store[MAX_ARGS][PATH_MAX];
    char *argv[MAX_ARGS + 1];
    point_argv(s, k, batch, json, store, argv);
    snprintf(path, sizeof path, "%s.cmd", base);
    FILE *f = fopen(path, "w");
    if (f) {
        for (int q = 0; argv[q]; q++)
            fprintf(f, "%s'%s'", q ? " " : "", argv[q]); /* no value holds a quote */
        fprintf(f, "\n");
        if (rb_file_close_write(f, "rtbush-sweep", path)) return RB_EXIT_FAIL;
    }
    char outp[PATH_MAX + 16], errp[PATH_MAX + 16];
    snprintf(outp, sizeof outp, "%s.out", base);
    snprintf(errp, sizeof errp, "%s.err", base);
    double t0 = rb_cli_now();
    int st = run_program(argv, outp, errp, 0);
    double wall = rb_cli_now() - t0;
    char status[64];
    if (st == -1)
        snprintf(status, sizeof status, "error %d", errno);
    else if (WIFEXITED(st))
        snprintf(status, sizeof status, "exit %d", WEXITSTATUS(st));
    else
        snprintf(status, sizeof status, "signal %d", WIFSIGNALED(st) ? WTERMSIG(st) : 0);
    snprintf(path, sizeof path, "%s.status", base);
    if (!(f = fopen(path, "w"))) {
        fprintf(stderr, "rtbush-sweep: cannot write '%s': %s\n", path, strerror(errno));
        return RB_EXIT_FAIL;
    }
    fprintf(f, "%s\n", status);
    if (rb_file_close_write(f, "rtbush-sweep", path)) return RB_EXIT_FAIL;
    char params[1024], why[1200];
    point_params(s, k, params, sizeof params);
    if (!strcmp(status, "exit 0")) {
        printf("point %d ok (%.2f s): %s\n", k, wall, params);
        return 0;
    }
    point_error(base, status, why, sizeof why);
    printf("point %d FAILED (%.2f s): %s: %s\n", k, wall, params, why);
    return 3;
}

/* ---- gather: one CSV row per point, plots ------------------------------------------------ */

static void csv_field(FILE *f, const char *v)
{
    if (!strpbrk(v, ",\"\n")) {
        fputs(v, f);
        return;
    }
    fputc('"', f);
    for (; *v; v++) {
        if (*v == '"') fputc('"', f);
        fputc(*v == '\n' ? ' ' : *v, f);
    }
    fputc('"', f);
}

static int varies(const sweep_param *sp)
{
    return sp->range || sp->nval > 1;
}

static int is_categorical(const sweep_param *sp)
{
    int kind = param_defs[sp->def].kind;
    return kind == RB_RP_NAME || kind == RB_RP_COUNT_OR_AUTO;
}

/* Position of point value v of a categorical parameter in its list. */
static int category_index(const sweep_param *sp, const char *v)
{
    for (int q = 0; q < sp->nval; q++)
        if (!strcmp(sp->val[q], v)) return q;
    return -1;
}

static int write_plots(const sweep *s, const char *out, const int *ok)
{
    char dir[PATH_MAX + 16], data[PATH_MAX + 32], gp[PATH_MAX + 32];
    snprintf(dir, sizeof dir, "%s/plots", out);
    if (mkdir_p(dir)) {
        fprintf(stderr, "rtbush-sweep: cannot create '%s': %s\n", dir, strerror(errno));
        return -1;
    }
    snprintf(data, sizeof data, "%s/data.tsv", dir);
    snprintf(gp, sizeof gp, "%s/plots.gp", dir);
    FILE *fd = fopen(data, "w"), *fg = fopen(gp, "w");
    if (!fd || !fg) {
        fprintf(stderr, "rtbush-sweep: cannot write into '%s': %s\n", dir, strerror(errno));
        if (fd) fclose(fd);
        if (fg) fclose(fg);
        return -1;
    }
    /* data: point, the parameters (categorical ones as their list index), the outputs; ok
     * points only ("?" where a field is absent, e.g. the bushings of the ideal variant) */
    int nok = 0;
    for (int k = 0; k < s->npoints; k++) {
        if (!ok[k]) continue;
        char base[PATH_MAX], path[PATH_MAX + 16];
        point_base(base, sizeof base, out, k);
        snprintf(path, sizeof path, "%s.json", base);
        summary sm;
        if (summary_load(path, &sm)) continue;
        fprintf(fd, "%d", k);
        for (int p = 0; p < s->nparam; p++) {
            const sweep_param *sp = &s->param[p];
            const char *v = s->point[k * s->nparam + p];
            if (is_categorical(sp))
                fprintf(fd, "\t%d", category_index(sp, v));
            else
                fprintf(fd, "\t%s", v);
        }
        for (int o = 0; o < s->noutput; o++) {
            const char *v = summary_get(&sm, s->output[o]);
            char *end = NULL;
            if (v) strtod(v, &end);
            fprintf(fd, "\t%s",
                    v && end != v && !*end
                        ? v
                        : (v && !strcmp(v, "true") ? "1" : (v && !strcmp(v, "false") ? "0" : "?")));
        }
        fprintf(fd, "\n");
        summary_free(&sm);
        nok++;
    }
    if (rb_file_close_write(fd, "rtbush-sweep", data)) {
        fclose(fg);
        return -1;
    }
    int nvary = 0;
    for (int p = 0; p < s->nparam; p++)
        nvary += varies(&s->param[p]);
    int panels = nvary ? nvary : 1, cols = panels <= 3 ? panels : (panels == 4 ? 2 : 3);
    int rows = (panels + cols - 1) / cols;
    fprintf(fg, "# rtbush-sweep %s: each output against each parameter (data.tsv)\n", s->name);
    fprintf(fg, "set terminal pngcairo size %d,%d noenhanced font \"sans,9\"\n", 380 * cols,
            300 * rows + 30);
    fprintf(fg, "set datafile separator \"\\t\"\nset datafile missing \"?\"\n");
    fprintf(fg,
            "set grid\nset key off\nset offsets graph 0.05, graph 0.05, graph 0.05, graph 0.05\n");
    for (int o = 0; o < s->noutput; o++) {
        char file[OUT_MAX];
        snprintf(file, sizeof file, "%s", s->output[o]);
        for (char *c = file; *c; c++)
            if (*c == '.') *c = '_';
        fprintf(fg, "\nset output '%s/%s.png'\n", dir, file);
        fprintf(fg, "set multiplot layout %d,%d title \"%s: %s (%d points)\"\n", rows, cols,
                s->name, s->output[o], nok);
        int col_out = 2 + s->nparam + o;
        if (!nvary) {
            fprintf(fg, "set xlabel \"point\"\nset ylabel \"%s\"\n", s->output[o]);
            fprintf(fg, "plot '%s' using 1:%d with points pt 7 ps 0.8\n", data, col_out);
        }
        for (int p = 0; p < s->nparam; p++) {
            const sweep_param *sp = &s->param[p];
            if (!varies(sp)) continue;
            fprintf(fg, "set xlabel \"%s\"\nset ylabel \"%s\"\n", param_defs[sp->def].key,
                    s->output[o]);
            if (is_categorical(sp)) {
                fprintf(fg, "set xtics (");
                for (int q = 0; q < sp->nval; q++)
                    fprintf(fg, "%s\"%s\" %d", q ? ", " : "", sp->val[q], q);
                fprintf(fg, ")\nset xrange [-0.5:%d.5]\n", sp->nval - 1);
            }
            if (sp->log) /* the offsets would stretch a log axis by decades */
                fprintf(fg,
                        "set logscale x\nset xrange [%.17g:%.17g]\nset xtics add (%.17g, %.17g)\n",
                        sp->min / 1.15, sp->max * 1.15, sp->min, sp->max);
            fprintf(fg, "plot '%s' using %d:%d with points pt 7 ps 0.8\n", data, 2 + p, col_out);
            fprintf(fg, "unset logscale x\nset xtics autofreq\nset autoscale x\n");
        }
        fprintf(fg, "unset multiplot\n");
    }
    if (rb_file_close_write(fg, "rtbush-sweep", gp)) return -1;
    if (nok == 0) {
        fprintf(stderr, "rtbush-sweep: no point succeeded: no plots\n");
        return 0;
    }
    char *argv[] = {"gnuplot", gp, NULL};
    char log[PATH_MAX + 32];
    snprintf(log, sizeof log, "%s/gnuplot.log", dir);
    int st = run_program(argv, NULL, log, 1);
    if (st == -1 || !WIFEXITED(st) || WEXITSTATUS(st)) {
        char line[600];
        last_line(log, line, sizeof line);
        fprintf(stderr, "rtbush-sweep: gnuplot %s failed: %s\n", gp,
                line[0] ? line : "(see gnuplot.log)");
        return -1;
    }
    return 0;
}

/* Why point k left no status, from GNU parallel's job log of the run (DIR/parallel.joblog:
 * Seq, Host, Starttime, JobRuntime, Send, Receive, Exitval, Signal, Command; written by a run
 * on parallel, removed by --plan). 0 and a message in buf when the log has the point's job. */
static int joblog_why(const char *out, int k, char *buf, size_t n)
{
    char path[PATH_MAX + 32], line[8192], tail[32];
    snprintf(path, sizeof path, "%s/parallel.joblog", out);
    snprintf(tail, sizeof tail, " --point %d", k);
    FILE *f = fopen(path, "r");
    if (!f) return -1;
    int found = -1;
    while (found && fgets(line, sizeof line, f)) {
        line[strcspn(line, "\n")] = 0;
        char *field[9];
        int nf = 0;
        for (char *c = line; nf < 9; nf++) {
            field[nf] = c;
            char *tab = strchr(c, '\t');
            if (!tab) {
                nf++;
                break;
            }
            *tab = 0, c = tab + 1;
        }
        size_t lc, lt = strlen(tail);
        if (nf < 9 || (lc = strlen(field[8])) < lt || strcmp(field[8] + lc - lt, tail)) continue;
        int ev = atoi(field[6]), sig = atoi(field[7]);
        if (ev == 255)
            snprintf(buf, n,
                     "no result: parallel's job on '%s' exited 255: ssh could not log in or "
                     "start the command there (parallel.joblog; try that ssh command by hand)",
                     field[1]);
        else if (ev == 127)
            snprintf(buf, n,
                     "no result: parallel's job on '%s' exited 127: the command was not found "
                     "there (are rtbush-sweep and rtbush-batch at the same paths on that host?)",
                     field[1]);
        else
            snprintf(buf, n,
                     "no result: parallel ran the point on '%s' (exit %d, signal %d) but no "
                     "status file came back: does that host see %s at the same path (a shared "
                     "file system)?",
                     field[1], ev, sig, out);
        found = 0;
    }
    fclose(f);
    return found;
}

/* 0 every point ok, 3 some failed or missing, 1 when the CSV or the plots cannot be written. */
static int gather(const sweep *s, const char *out)
{
    char path[PATH_MAX + 32];
    snprintf(path, sizeof path, "%s/results.csv", out);
    FILE *f = fopen(path, "w");
    if (!f) {
        fprintf(stderr, "rtbush-sweep: cannot write '%s': %s\n", path, strerror(errno));
        return RB_EXIT_FAIL;
    }
    int *ok = calloc((size_t)s->npoints, sizeof(int)), nfail = 0;
    if (!ok) {
        fclose(f);
        return RB_EXIT_FAIL;
    }
    fprintf(f, "point");
    for (int p = 0; p < s->nparam; p++)
        fprintf(f, ",%s", param_defs[s->param[p].def].key);
    for (int o = 0; o < s->noutput; o++)
        fprintf(f, ",%s", s->output[o]);
    fprintf(f, ",status,error\n");
    for (int k = 0; k < s->npoints; k++) {
        char base[PATH_MAX], st[64] = "", why[1200] = "", p2[PATH_MAX + 16];
        point_base(base, sizeof base, out, k);
        snprintf(p2, sizeof p2, "%s.status", base);
        last_line(p2, st, sizeof st);
        summary sm;
        snprintf(p2, sizeof p2, "%s.json", base);
        int have = !summary_load(p2, &sm);
        const char *status = "ok";
        if (!st[0]) {
            status = "missing";
            if (joblog_why(out, k, why, sizeof why))
                snprintf(why, sizeof why, "no result: the point did not run (or is still running)");
        } else if (strcmp(st, "exit 0")) {
            status = "failed";
            point_error(base, st, why, sizeof why);
        } else if (!have) {
            status = "failed";
            snprintf(why, sizeof why, "the summary %s.json is missing or unreadable", base);
        }
        ok[k] = !strcmp(status, "ok");
        fprintf(f, "%d", k);
        for (int p = 0; p < s->nparam; p++)
            fprintf(f, ",%s", s->point[k * s->nparam + p]);
        for (int o = 0; o < s->noutput; o++) {
            const char *v = have ? summary_get(&sm, s->output[o]) : NULL;
            fputc(',', f);
            if (v) csv_field(f, v);
        }
        fprintf(f, ",%s,", status);
        csv_field(f, why);
        fputc('\n', f);
        if (!ok[k]) {
            char params[1024];
            point_params(s, k, params, sizeof params);
            fprintf(stderr, "rtbush-sweep: point %d %s (%s): %s\n", k, status, params, why);
            nfail++;
        }
        if (have) summary_free(&sm);
    }
    if (rb_file_close_write(f, "rtbush-sweep", path)) return free(ok), RB_EXIT_FAIL;
    printf("gathered %d points (%d ok, %d failed) into %s\n", s->npoints, s->npoints - nfail, nfail,
           path);
    int rc = nfail ? 3 : 0;
    if (s->plots) {
        if (write_plots(s, out, ok))
            rc = RB_EXIT_FAIL;
        else if (nfail < s->npoints)
            printf("plots: %s/plots/*.png\n", out);
    }
    free(ok);
    return rc;
}

/* ---- the whole sweep on GNU parallel ----------------------------------------------------- */

/* The points and their rtbush-batch commands (--list; DIR/plan.txt). */
static void print_plan(FILE *f, const sweep *s, const char *batch)
{
    fprintf(f, "sweep %s: %d points (%s) of %s\n", s->name, s->npoints, design_names[s->design],
            s->scenario);
    static char store[MAX_ARGS][PATH_MAX];
    char *av[MAX_ARGS + 1], params[1024];
    for (int k = 0; k < s->npoints; k++) {
        point_params(s, k, params, sizeof params);
        point_argv(s, k, batch, "OUT.json", store, av);
        fprintf(f, "%d: %s\n   ", k, params);
        for (int q = 0; av[q]; q++)
            fprintf(f, " %s", av[q]);
        fprintf(f, "\n");
    }
}

/* A point run or a gather on a directory planned from another design (the sweep file edited
 * while its Slurm array runs, another sweep's directory) would mix results: DIR/plan.txt, when
 * present, must be what this sweep file plans. 0 ok, -1 with a message. */
static int check_plan(const sweep *s, const char *out, const char *batch)
{
    char path[PATH_MAX + 32];
    snprintf(path, sizeof path, "%s/plan.txt", out);
    FILE *f = fopen(path, "rb");
    if (!f) return 0;
    char *want = NULL, *have = NULL;
    size_t nwant = 0, nhave = 0;
    FILE *m = open_memstream(&want, &nwant), *h = open_memstream(&have, &nhave);
    int same = 0;
    if (m && h) {
        print_plan(m, s, batch);
        char chunk[4096];
        size_t n;
        while ((n = fread(chunk, 1, sizeof chunk, f)) > 0)
            fwrite(chunk, 1, n, h);
        fflush(m), fflush(h);
        same = nwant == nhave && !memcmp(want, have, nwant);
    }
    if (m) fclose(m);
    if (h) fclose(h);
    fclose(f);
    free(want), free(have);
    if (!same)
        fprintf(stderr,
                "rtbush-sweep: %s was planned from another design than %s (the sweep file, "
                "the scenario path or rtbush-batch changed since): use a new --out directory, "
                "or run the whole sweep again there\n",
                out, s->file);
    return same ? 0 : -1;
}

static int write_plan(const sweep *s, const char *out, const char *batch)
{
    char path[PATH_MAX + 32];
    snprintf(path, sizeof path, "%s/plan.txt", out);
    FILE *fp = fopen(path, "w");
    if (!fp) {
        fprintf(stderr, "rtbush-sweep: cannot write '%s': %s\n", path, strerror(errno));
        return -1;
    }
    print_plan(fp, s, batch);
    if (rb_file_close_write(fp, "rtbush-sweep", path)) return -1;
    snprintf(path, sizeof path, "%s/points.csv", out);
    FILE *f = fopen(path, "w");
    if (!f) {
        fprintf(stderr, "rtbush-sweep: cannot write '%s': %s\n", path, strerror(errno));
        return -1;
    }
    fprintf(f, "point");
    for (int p = 0; p < s->nparam; p++)
        fprintf(f, ",%s", param_defs[s->param[p].def].key);
    fprintf(f, "\n");
    for (int k = 0; k < s->npoints; k++) {
        fprintf(f, "%d", k);
        for (int p = 0; p < s->nparam; p++)
            fprintf(f, ",%s", s->point[k * s->nparam + p]);
        fprintf(f, "\n");
    }
    if (rb_file_close_write(f, "rtbush-sweep", path)) return -1;
    snprintf(path, sizeof path, "%s/parallel.joblog", out);
    remove(path); /* an earlier run's log would explain this run's missing points */
    snprintf(path, sizeof path, "%s/ids.txt", out);
    if (!(f = fopen(path, "w"))) {
        fprintf(stderr, "rtbush-sweep: cannot write '%s': %s\n", path, strerror(errno));
        return -1;
    }
    for (int k = 0; k < s->npoints; k++)
        fprintf(f, "%d\n", k);
    return rb_file_close_write(f, "rtbush-sweep", path);
}

static int run_parallel(const sweep *s, const char *self, const char *batch, const char *out,
                        const char *jobs, const char *sshlogins)
{
    char ids[PATH_MAX + 16], joblog[PATH_MAX + 32];
    snprintf(ids, sizeof ids, "%s/ids.txt", out);
    snprintf(joblog, sizeof joblog, "%s/parallel.joblog", out);
    char *argv[32];
    int n = 0;
    argv[n++] = "parallel";
    argv[n++] = "--will-cite";
    argv[n++] = "--halt", argv[n++] = "never";
    argv[n++] = "--joblog", argv[n++] = joblog;
    if (jobs) argv[n++] = "--jobs", argv[n++] = (char *)jobs;
    if (sshlogins) argv[n++] = "--sshloginfile", argv[n++] = (char *)sshlogins;
    /* -q: parallel quotes the command, so no shell (local or remote) reinterprets the paths */
    argv[n++] = "-q";
    argv[n++] = (char *)self;
    argv[n++] = "--batch", argv[n++] = (char *)batch;
    argv[n++] = "--out", argv[n++] = (char *)out;
    argv[n++] = (char *)s->file;
    argv[n++] = "--point", argv[n++] = "{}";
    argv[n++] = "::::", argv[n++] = ids;
    argv[n] = NULL;
    int st = run_program(argv, NULL, NULL, 1);
    if (st == -1 || !WIFEXITED(st)) {
        fprintf(stderr, "rtbush-sweep: GNU parallel did not run\n");
        return -1;
    }
    int code = WEXITSTATUS(st);
    if (code == 127) {
        fprintf(stderr, "rtbush-sweep: GNU parallel is not installed (tools/deps.sh installs "
                        "it)\n");
        return -1;
    }
    if (code == 255) { /* parallel's own error (bad option, unreachable hosts, ...) */
        fprintf(stderr, "rtbush-sweep: GNU parallel failed (exit 255)\n");
        return -1;
    }
    return 0; /* 1..100: that many points failed; their files say why */
}

/* --jobs: a count as GNU parallel takes it (N, +N, -N, N%) */
static int parse_jobs(const char *v, void *dest, char *err, size_t errn)
{
    if (!*v || strspn(v, "0123456789+-%") != strlen(v)) {
        snprintf(err, errn, "expects a count as parallel takes it (N, +N, -N, N%%)");
        return -1;
    }
    *(const char **)dest = v;
    return 0;
}

/* --parameters: the run parameters (rb_runparams.h), one a line: key, rtbush-batch option, kind,
 * largest value, help */
static void print_parameters(void)
{
    static const char *kinds[] = {"number>0", "number>=0", "count|auto", "name"};
    for (int k = 0; k < NPARAM_DEF; k++) {
        const rb_runparam *p = &param_defs[k];
        printf("%s\t--%s\t%s\t%g\t%s\n", p->key, p->option, kinds[p->kind],
               p->kind == RB_RP_NAME ? 0.0 : p->max, p->help);
    }
}

/* --outputs: the summary keys a sweep may gather, one a line */
static void print_outputs(void)
{
    for (int k = 0; known_outputs[k]; k++)
        printf("%s\n", known_outputs[k]);
    for (int b = 0; known_bushings[b]; b++)
        for (int f = 0; known_bushing_fields[f]; f++)
            printf("bushings.%s.%s\n", known_bushings[b], known_bushing_fields[f]);
}

int main(int argc, char **argv)
{
    setvbuf(stdout, NULL, _IOLBF, 0);
    const char *out_arg = NULL, *jobs = NULL, *ssh = NULL, *batch_arg = NULL;
    int list = 0, count = 0, gather_only = 0, plan = 0, point = -1, params = 0, outputs = 0;
    const rb_opt opts[] = {
        RB_STR("out", 0, &out_arg, "DIR", "output directory (default ./sweep-NAME)"),
        RB_CALL("jobs", 0, &jobs, "N",
                "points at a time (parallel --jobs; default one per core, per host)", parse_jobs),
        RB_STR("sshloginfile", 0, &ssh, "FILE",
               "run the points on the hosts of FILE (parallel's format; ':' is this machine)"),
        RB_STR("batch", 0, &batch_arg, "PATH",
               "the rtbush-batch to run (default: the one beside rtbush-sweep)"),
        RB_FLAG("list", 0, &list, "print the points and their rtbush-batch commands; run nothing"),
        RB_FLAG("count", 0, &count, "print the number of points (Slurm: --array=0-(count-1))"),
        RB_FLAG("plan", 0, &plan, "write DIR/plan.txt and DIR/points.csv only (before Slurm)"),
        RB_INT("point", 0, &point, "K", "run point K only (0-based; a parallel job or Slurm task)",
               0, MAX_POINTS - 1),
        RB_FLAG("gather", 0, &gather_only,
                "write results.csv and the plots from the points' files"),
        RB_FLAG("parameters", 0, &params,
                "print the parameters (key, rtbush-batch option, kind, maximum, help); no file"),
        RB_FLAG("outputs", 0, &outputs, "print the summary keys a sweep may gather; no file"),
        RB_OPT_END};
    const rb_opt_prog prog = {
        .name = "rtbush-sweep",
        .usage = "[options] SWEEP.yaml",
        .about = "Runs every point of the sweep (docs/sweeps.md) as one rtbush-batch run on GNU\n"
                 "parallel, then gathers DIR/results.csv (one row per point: parameters, outputs,\n"
                 "status, error) and DIR/plots/<output>.png (gnuplot). With --sshloginfile the\n"
                 "binaries, the config files and DIR must be at the same paths on every host.",
        .footer = "--point and --gather refuse a DIR whose plan.txt another design wrote.\n"
                  "Exit status: 0 every point ok; 1 a bad sweep file, or the sweep could not run\n"
                  "or gather (GNU parallel or gnuplot missing or failing, a file not written in\n"
                  "full: the message names it); 2 a usage error; 3 one or more points failed.",
        .min_pos = 0,
        .max_pos = 1};
    int first = rb_opt_parse(&prog, opts, argc, argv);
    if (first < 0) return RB_OPT_EXIT(first);
    if (params || outputs) {
        if (params) print_parameters();
        if (outputs) print_outputs();
        return rb_file_check_stdout("rtbush-sweep") ? RB_EXIT_FAIL : RB_EXIT_OK;
    }
    if (list + count + plan + gather_only + (point >= 0) > 1)
        return RB_OPT_EXIT(rb_opt_usage_error(
            &prog, "--list, --count, --plan, --point and --gather exclude each other"));
    if (first >= argc) return RB_OPT_EXIT(rb_opt_usage_error(&prog, "missing argument SWEEP.yaml"));
    const char *file = argv[first];
    /* 0 run all, 1 list, 2 count, 3 point, 4 gather, 5 plan */
    int mode = list ? 1 : count ? 2 : point >= 0 ? 3 : gather_only ? 4 : plan ? 5 : 0;
    sweep s;
    rb_error err;
    char buf[1200];
    if (sweep_load(file, &s, &err)) {
        fprintf(stderr, "%s\n", rb_error_str(&err, buf, sizeof buf));
        return 1;
    }
    char self[PATH_MAX], batch[PATH_MAX], out[PATH_MAX];
    ssize_t ls = readlink("/proc/self/exe", self, sizeof self - 1);
    self[ls > 0 ? ls : 0] = 0;
    if (batch_arg) {
        if (!realpath(batch_arg, batch)) snprintf(batch, sizeof batch, "%s", batch_arg);
    } else {
        char *slash = strrchr(self, '/');
        snprintf(batch, sizeof batch, "%.*s/rtbush-batch", slash ? (int)(slash - self) : 1,
                 slash ? self : ".");
    }
    if (mode == 2) {
        printf("%d\n", s.npoints);
        sweep_free(&s);
        return 0;
    }
    if (mode == 1) {
        print_plan(stdout, &s, batch);
        sweep_free(&s);
        return 0;
    }
    if (access(batch, X_OK) && mode != 4) {
        fprintf(stderr, "rtbush-sweep: cannot run rtbush-batch '%s' (--batch PATH)\n", batch);
        sweep_free(&s);
        return RB_EXIT_FAIL;
    }
    if (out_arg)
        snprintf(buf, sizeof buf, "%s", out_arg);
    else
        snprintf(buf, sizeof buf, "sweep-%s", s.name);
    if (strlen(buf) > PATH_MAX - 64 || mkdir_p(buf) || !realpath(buf, out) ||
        strlen(out) > PATH_MAX - 64) {
        fprintf(stderr, "rtbush-sweep: cannot create the output directory '%s': %s\n", buf,
                strerror(errno));
        sweep_free(&s);
        return RB_EXIT_FAIL;
    }
    int rc;
    if ((mode == 3 || mode == 4) && check_plan(&s, out, batch)) {
        rc = 1;
    } else if (mode == 5) {
        rc = write_plan(&s, out, batch) ? RB_EXIT_FAIL : 0;
        if (!rc) printf("planned %d points into %s (plan.txt, points.csv)\n", s.npoints, out);
    } else if (mode == 3) {
        if (point >= s.npoints) {
            fprintf(stderr, "rtbush-sweep: --point %d: the sweep has %d points (0..%d)\n", point,
                    s.npoints, s.npoints - 1);
            rc = 1;
        } else {
            rc = run_point(&s, point, out, batch);
        }
    } else if (mode == 4) {
        rc = gather(&s, out);
    } else {
        printf("sweep %s: %d points (%s design, %d parameters) of %s into %s\n", s.name, s.npoints,
               design_names[s.design], s.nparam, s.scenario, out);
        double t0 = rb_cli_now();
        if (write_plan(&s, out, batch) || run_parallel(&s, self, batch, out, jobs, ssh)) {
            rc = RB_EXIT_FAIL;
        } else {
            printf("ran %d points in %.2f s wall\n", s.npoints, rb_cli_now() - t0);
            rc = gather(&s, out);
        }
    }
    sweep_free(&s);
    if (rb_file_check_stdout("rtbush-sweep") && !rc) rc = RB_EXIT_FAIL;
    return rc;
}
