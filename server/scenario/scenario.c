/* scenario.c: the scenario file (rb_scenario.h; format config/scenarios/README.md), read with
 * the one YAML reader (rb_yaml.h) and its file:line:col errors. Paths are resolved against the
 * scenario's folder; the files they name are read by whoever runs the scenario. */
#include "rb_scenario.h"
#include "rb_yaml.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

/* ---- scenarios ------------------------------------------------------------------------------ */

/* `road:` names an OpenDRIVE network when it ends in .xodr (any case); else a road file */
static int road_is_xodr(const char *path)
{
    size_t n = strlen(path);
    return n > 5 && !strcasecmp(path + n - 5, ".xodr");
}

/* start: {road, s, lane[, speed | speed_kmh]}: the values and where they are (the car checks
 * them against the network and reports there) */
static int load_start(rb_yreader *L, const yaml_node_t *st, rb_scenario *sc, double *kmh,
                      double *ms)
{
    static const char *const keys[] = {"road", "s", "lane", "speed", "speed_kmh", NULL};
    snprintf(L->where, sizeof L->where, "scenario.start: ");
    if (st->type != YAML_MAPPING_NODE)
        return rb_yaml_fail(L, st, "expected a mapping {road, s, lane, speed} (got %s)",
                            rb_yaml_got(L, st));
    if (rb_yaml_check_keys(L, st, "in start", keys) < 0) return -1;
    const char *id = NULL;
    if (rb_yaml_get_text(L, st, "road", 1, sizeof sc->start_road, &id) < 0 ||
        rb_yaml_get_num(L, st, "s", 1, RB_YAML_NONNEG, &sc->start_s) < 0 ||
        rb_yaml_get_int(L, st, "lane", 1, -1000, 1000, &sc->start_lane) < 0 ||
        rb_yaml_get_num(L, st, "speed", 0, RB_YAML_NONNEG, ms) < 0 ||
        rb_yaml_get_num(L, st, "speed_kmh", 0, RB_YAML_NONNEG, kmh) < 0)
        return -1;
    if (*ms >= 0 && *kmh >= 0) return rb_yaml_fail(L, st, "give at most one of speed, speed_kmh");
    if (sc->start_lane == 0)
        return rb_yaml_fail(L, rb_yaml_find(L, st, "lane"),
                            "key 'lane': 0 is OpenDRIVE's centre lane, which has no width: give "
                            "a lane id (< 0 right of the reference line, > 0 left)");
    snprintf(sc->start_road, sizeof sc->start_road, "%s", id);
    static const char *const at[3] = {"road", "s", "lane"};
    for (int k = 0; k < 3; k++) {
        const yaml_node_t *n = rb_yaml_find(L, st, at[k]);
        sc->start_line[k] = rb_yaml_line(n), sc->start_col[k] = rb_yaml_col(n);
    }
    sc->has_start = 1;
    return 0;
}

static int load_scenario_doc(rb_yreader *L, const yaml_node_t *root, rb_scenario *sc)
{
    static const char *const top[] = {"scenario", NULL};
    static const char *const keys[] = {
        "name",       "vehicle", "road",     "inputs", "variant",
        "speed_kmh",  "speed",   "duration", "settle", "max_drive_torque",
        "powertrain", "brakes",  "crg",      "start",  "friction_map",
        NULL};
    if (root->type != YAML_MAPPING_NODE)
        return rb_yaml_fail_raw(L, root, "expected a mapping at the top level (got %s)",
                                rb_yaml_got(L, root));
    if (rb_yaml_check_keys(L, root, "at the top level", top) < 0) return -1;
    yaml_node_t *v = rb_yaml_find(L, root, "scenario");
    if (!v || v->type != YAML_MAPPING_NODE)
        return rb_yaml_fail_raw(L, v ? v : root, "expected a 'scenario' mapping");
    snprintf(L->where, sizeof L->where, "scenario: ");
    if (rb_yaml_check_keys(L, v, "in scenario", keys) < 0) return -1;
    const char *name = NULL, *veh = NULL, *road = NULL, *in = NULL, *var = NULL;
    if (rb_yaml_get_name(L, v, "name", 1, &name) < 0) return -1;
    yaml_node_t *n;
    if (!(n = rb_yaml_find(L, v, "vehicle")) || rb_yaml_str(L, n, "key 'vehicle'", &veh) < 0)
        return n ? -1 : rb_yaml_fail(L, v, "missing required key 'vehicle'");
    if (!(n = rb_yaml_find(L, v, "road")) || rb_yaml_str(L, n, "key 'road'", &road) < 0)
        return n ? -1 : rb_yaml_fail(L, v, "missing required key 'road'");
    if (!(n = rb_yaml_find(L, v, "inputs")) || rb_yaml_str(L, n, "key 'inputs'", &in) < 0)
        return n ? -1 : rb_yaml_fail(L, v, "missing required key 'inputs'");
    if (rb_yaml_get_name(L, v, "variant", 0, &var) < 0) return -1;
    const char *pt = NULL; /* optional: the powertrain file (docs/vehicle.md, "Powertrain") */
    if ((n = rb_yaml_find(L, v, "powertrain")) && rb_yaml_str(L, n, "key 'powertrain'", &pt) < 0)
        return -1;
    if (pt && rb_yaml_resolve_path(sc->powertrain, sizeof sc->powertrain, L->path, pt))
        return rb_yaml_fail(L, n, "key 'powertrain': the path is too long");
    const char *bk = NULL; /* optional: the brake-system file (docs/vehicle.md, "Brakes") */
    if ((n = rb_yaml_find(L, v, "brakes")) && rb_yaml_str(L, n, "key 'brakes'", &bk) < 0) return -1;
    if (bk && rb_yaml_resolve_path(sc->brakes, sizeof sc->brakes, L->path, bk))
        return rb_yaml_fail(L, n, "key 'brakes': the path is too long");
    int odr = 0;
    if (road_is_xodr(road)) {
        odr = 1;
        if (rb_yaml_resolve_path(sc->odr, sizeof sc->odr, L->path, road))
            return rb_yaml_fail(L, rb_yaml_find(L, v, "road"), "key 'road': the path is too long");
    }
    const char *crg = NULL;
    if ((n = rb_yaml_find(L, v, "crg"))) {
        if (!odr) return rb_yaml_fail(L, n, "key 'crg': needs an OpenDRIVE road (road: FILE.xodr)");
        if (rb_yaml_str(L, n, "key 'crg'", &crg) < 0) return -1;
        if (rb_yaml_resolve_path(sc->crg, sizeof sc->crg, L->path, crg))
            return rb_yaml_fail(L, n, "key 'crg': the path is too long");
    }
    const char *fm = NULL; /* optional: a friction map (docs/roads.md "Friction") */
    if ((n = rb_yaml_find(L, v, "friction_map"))) {
        if (!odr)
            return rb_yaml_fail(L, n,
                                "key 'friction_map': needs an OpenDRIVE road (road: FILE.xodr)");
        if (rb_yaml_str(L, n, "key 'friction_map'", &fm) < 0) return -1;
        if (rb_yaml_resolve_path(sc->fmap, sizeof sc->fmap, L->path, fm))
            return rb_yaml_fail(L, n, "key 'friction_map': the path is too long");
    }
    double kmh = -1, ms = -1;
    if ((n = rb_yaml_find(L, v, "start"))) {
        if (!odr)
            return rb_yaml_fail(L, n, "key 'start': needs an OpenDRIVE road (road: FILE.xodr)");
        if (load_start(L, n, sc, &kmh, &ms) < 0) return -1;
        snprintf(L->where, sizeof L->where, "scenario: ");
    }
    sc->duration = 0, sc->settle = 1.0, sc->max_drive_torque = 200.0;
    if ((kmh >= 0 || ms >= 0) && (rb_yaml_find(L, v, "speed_kmh") || rb_yaml_find(L, v, "speed")))
        return rb_yaml_fail(L, v, "give exactly one of speed_kmh, speed (in start or here)");
    if ((kmh < 0 && rb_yaml_get_num(L, v, "speed_kmh", 0, RB_YAML_NONNEG, &kmh) < 0) ||
        (ms < 0 && rb_yaml_get_num(L, v, "speed", 0, RB_YAML_NONNEG, &ms) < 0) ||
        rb_yaml_get_num(L, v, "duration", 1, RB_YAML_POSITIVE, &sc->duration) < 0 ||
        rb_yaml_get_num(L, v, "settle", 0, RB_YAML_NONNEG, &sc->settle) < 0 ||
        rb_yaml_get_num(L, v, "max_drive_torque", 0, RB_YAML_NONNEG, &sc->max_drive_torque) < 0)
        return -1;
    if (sc->duration > RB_MAX_DURATION_S)
        return rb_yaml_fail(L, rb_yaml_find(L, v, "duration"),
                            "key 'duration': at most %g s (got %s)", RB_MAX_DURATION_S,
                            rb_yaml_text(rb_yaml_find(L, v, "duration")));
    if (sc->settle > RB_MAX_SETTLE_S)
        return rb_yaml_fail(L, rb_yaml_find(L, v, "settle"), "key 'settle': at most %g s (got %s)",
                            RB_MAX_SETTLE_S, rb_yaml_text(rb_yaml_find(L, v, "settle")));
    if ((kmh < 0) == (ms < 0)) return rb_yaml_fail(L, v, "give exactly one of speed_kmh, speed");
    sc->speed = kmh >= 0 ? kmh / 3.6 : ms;
    snprintf(sc->name, sizeof sc->name, "%s", name);
    snprintf(sc->variant, sizeof sc->variant, "%s", var ? var : "");
    static const char *const pkeys[3] = {"vehicle", "road", "inputs"};
    char *dst[3] = {sc->vehicle, sc->road, sc->inputs};
    const char *rel[3] = {veh, road, in};
    if (odr) rel[1] = NULL; /* the network is sc->odr; the vehicle file's own road under it */
    for (int k = 0; k < 3; k++)
        if (rel[k] && rb_yaml_resolve_path(dst[k], sizeof sc->vehicle, L->path, rel[k]))
            return rb_yaml_fail(
                L, rb_yaml_find(L, v, pkeys[k]),
                "key '%s': the path is longer than %d characters (resolved against the "
                "scenario's directory)",
                pkeys[k], (int)sizeof sc->vehicle - 1);
    snprintf(sc->source, sizeof sc->source, "%s", L->path);
    return 0;
}

static int read_scenario(rb_yreader *L, const yaml_node_t *root, void *out)
{
    return load_scenario_doc(L, root, out);
}

int rb_scenario_load(const char *path, rb_scenario *sc, rb_error *err)
{
    memset(sc, 0, sizeof *sc);
    return rb_yaml_read_file(path, "scenario", read_scenario, sc, err);
}
