/* brakes_load.c: the brake-system file (config/vehicles/family_car_brakes.yaml, format in
 * docs/vehicle.md "Brakes") into rb_brake_params, with file:line:col errors. Pressures in the
 * file are bar, piston diameters mm. */
#include "rb_car.h"
#include "rb_yaml.h"

#include <stdio.h>
#include <string.h>

#define BAR 1e5

static int read_axle(rb_yreader *L, const yaml_node_t *v, const char *name, double *gain)
{
    static const char *const keys[] = {"piston_diameter_mm", "pistons", "pad_mu",
                                       "effective_radius", NULL};
    yaml_node_t *a = NULL;
    snprintf(L->where, sizeof L->where, "brakes %s: ", name);
    if (rb_yaml_get_map(L, v, name, 1, &a) < 0) return -1;
    if (rb_yaml_check_keys(L, a, name, keys) < 0) return -1;
    double d, mu, r;
    int n = 1;
    if (rb_yaml_get_range(L, a, "piston_diameter_mm", 1, 10, 100, &d) < 0 ||
        rb_yaml_get_int(L, a, "pistons", 0, 1, 8, &n) < 0 ||
        rb_yaml_get_range(L, a, "pad_mu", 1, 0.05, 1.5, &mu) < 0 ||
        rb_yaml_get_range(L, a, "effective_radius", 1, 0.03, 0.3, &r) < 0)
        return -1;
    double area = 3.14159265358979323846 * 0.25 * (d * 1e-3) * (d * 1e-3);
    *gain = 2.0 * mu * area * n * r; /* two pad faces */
    return 0;
}

static int read_brakes(rb_yreader *L, const yaml_node_t *root, void *out)
{
    rb_brake_params *p = out;
    static const char *const top[] = {"brakes", NULL};
    static const char *const keys[] = {"p_max_bar", "lag", "knee_bar", "prop_slope", "front",
                                       "rear",      "abs", "esc",      "reference",  NULL};
    static const char *const akeys[] = {"slip_dump",       "slip_rise", "dump_rate_bar_s",
                                        "rise_rate_bar_s", "min_speed", NULL};
    static const char *const ekeys[] = {"wheelbase",   "understeer_gradient", "mu",
                                        "steer_ratio", "threshold",           "gain_bar_per_rad_s",
                                        "max_bar",     "min_speed",           NULL};
    if (root->type != YAML_MAPPING_NODE)
        return rb_yaml_fail_raw(L, root, "expected a mapping at the top level (got %s)",
                                rb_yaml_got(L, root));
    if (rb_yaml_check_keys(L, root, "at the top level", top) < 0) return -1;
    yaml_node_t *v = NULL, *a = NULL, *e = NULL;
    if (rb_yaml_get_map(L, root, "brakes", 1, &v) < 0) return -1;
    snprintf(L->where, sizeof L->where, "brakes: ");
    if (rb_yaml_check_keys(L, v, "in brakes", keys) < 0) return -1;
    double pmax, knee;
    if (rb_yaml_get_range(L, v, "p_max_bar", 1, 1, 300, &pmax) < 0 ||
        rb_yaml_get_range(L, v, "lag", 1, 1e-3, 1, &p->tau) < 0 ||
        rb_yaml_get_range(L, v, "knee_bar", 1, 0, 300, &knee) < 0 ||
        rb_yaml_get_range(L, v, "prop_slope", 1, 0, 1, &p->prop_slope) < 0)
        return -1;
    p->p_max = pmax * BAR, p->knee = knee * BAR;
    if (read_axle(L, v, "front", &p->gain[0]) < 0 || read_axle(L, v, "rear", &p->gain[1]) < 0)
        return -1;
    if (rb_yaml_get_map(L, v, "abs", 1, &a) < 0) return -1;
    snprintf(L->where, sizeof L->where, "brakes abs: ");
    double dr, rr;
    if (rb_yaml_check_keys(L, a, "abs", akeys) < 0 ||
        rb_yaml_get_range(L, a, "slip_dump", 1, 0.01, 0.9, &p->abs_slip_dump) < 0 ||
        rb_yaml_get_range(L, a, "slip_rise", 1, 0.0, 0.9, &p->abs_slip_rise) < 0 ||
        rb_yaml_get_range(L, a, "dump_rate_bar_s", 1, 1, 1e5, &dr) < 0 ||
        rb_yaml_get_range(L, a, "rise_rate_bar_s", 1, 1, 1e5, &rr) < 0 ||
        rb_yaml_get_range(L, a, "min_speed", 1, 0, 50, &p->abs_min_speed) < 0)
        return -1;
    if (!(p->abs_slip_rise < p->abs_slip_dump))
        return rb_yaml_fail(L, rb_yaml_find(L, a, "slip_rise"),
                            "key 'slip_rise': must be below slip_dump (%g)", p->abs_slip_dump);
    p->abs_dump_rate = dr * BAR, p->abs_rise_rate = rr * BAR;
    if (rb_yaml_get_map(L, v, "esc", 1, &e) < 0) return -1;
    snprintf(L->where, sizeof L->where, "brakes esc: ");
    double eg, em;
    if (rb_yaml_check_keys(L, e, "esc", ekeys) < 0 ||
        rb_yaml_get_range(L, e, "wheelbase", 1, 1, 6, &p->wheelbase) < 0 ||
        rb_yaml_get_range(L, e, "understeer_gradient", 1, -0.05, 0.05, &p->understeer_k) < 0 ||
        rb_yaml_get_range(L, e, "mu", 1, 0.05, 2, &p->mu) < 0 ||
        rb_yaml_get_range(L, e, "steer_ratio", 1, 1, 50, &p->steer_ratio) < 0 ||
        rb_yaml_get_range(L, e, "threshold", 1, 0, 2, &p->esc_threshold) < 0 ||
        rb_yaml_get_range(L, e, "gain_bar_per_rad_s", 1, 0, 1e5, &eg) < 0 ||
        rb_yaml_get_range(L, e, "max_bar", 1, 0, 300, &em) < 0 ||
        rb_yaml_get_range(L, e, "min_speed", 1, 0, 50, &p->esc_min_speed) < 0)
        return -1;
    p->esc_gain = eg * BAR, p->esc_max = em * BAR;
    /* B9: the reference-speed estimator (optional section) */
    static const char *const rkeys[] = {"source", "down_time", "down_rate", "follow_time", NULL};
    static const char *const sources[] = {"estimate", "chassis", NULL};
    yaml_node_t *rf = NULL;
    p->ref_source = RB_BRAKE_REF_ESTIMATE, p->ref_down_time = 1.0, p->ref_follow_time = 0.05;
    p->ref_down_rate = 0.5;
    if (rb_yaml_get_map(L, v, "reference", 0, &rf) < 0) return -1;
    if (rf) {
        snprintf(L->where, sizeof L->where, "brakes reference: ");
        if (rb_yaml_check_keys(L, rf, "reference", rkeys) < 0 ||
            rb_yaml_get_enum(L, rf, "source", 0, sources, &p->ref_source) < 0 ||
            rb_yaml_get_range(L, rf, "down_time", 0, 0, 10, &p->ref_down_time) < 0 ||
            rb_yaml_get_range(L, rf, "down_rate", 0, 0, 20, &p->ref_down_rate) < 0 ||
            rb_yaml_get_range(L, rf, "follow_time", 0, 0, 10, &p->ref_follow_time) < 0)
            return -1;
    }
    const char *why = rb_brake_check(p);
    if (why) return rb_yaml_fail_raw(L, v, "brakes: %s", why);
    return 0;
}

int rb_brakes_load(const char *path, rb_brake_params *p, rb_error *err)
{
    memset(p, 0, sizeof *p);
    return rb_yaml_read_file(path, "brake-system file", read_brakes, p, err);
}
