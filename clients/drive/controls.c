/* controls.c: the axis mapping of rtbush-drive (controls.yaml, libyaml document API) and the
 * shaping of raw axis values (dead zone, curve, gain). Every error names file:line:col. */
#include "controls.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <yaml.h>

#include "rb_yaml.h"

void controls_default(controls_t *c)
{
    memset(c, 0, sizeof *c);
    c->steering = (axis_map_t){.axis = 0,
                               .invert = 1,
                               .dead_zone = 0.05,
                               .gain = 1.0,
                               .curve = 1.5,
                               .max_angle_rad = 1.5,
                               .half_range = 0};
    c->throttle = (axis_map_t){.axis = 5,
                               .invert = 0,
                               .dead_zone = 0.02,
                               .gain = 1.0,
                               .curve = 1.0,
                               .max_angle_rad = 0,
                               .half_range = 0};
    c->brake = (axis_map_t){.axis = 4,
                            .invert = 0,
                            .dead_zone = 0.02,
                            .gain = 1.0,
                            .curve = 1.0,
                            .max_angle_rad = 0,
                            .half_range = 0};
    c->kb_steer_rate = 2.0;
    c->kb_return_time = 0.25;
    c->kb_max_angle_rad = 1.5;
    c->kb_pedal_rate = 4.0;
}

static double dz_curve(double m, const axis_map_t *a)
{
    /* m >= 0 */
    if (m <= a->dead_zone) return 0.0;
    m = (m - a->dead_zone) / (1.0 - a->dead_zone);
    if (m > 1.0) m = 1.0;
    m = pow(m, a->curve) * a->gain;
    return m > 1.0 ? 1.0 : m;
}

double axis_raw_unit(int raw)
{
    double x = raw / 32767.0;
    return x < -1.0 ? -1.0 : x > 1.0 ? 1.0 : x;
}

double controls_steer(const axis_map_t *a, int raw)
{
    double x = axis_raw_unit(raw);
    if (a->invert) x = -x;
    double y = dz_curve(fabs(x), a);
    return (x < 0 ? -y : y) * a->max_angle_rad;
}

double controls_pedal(const axis_map_t *a, int raw)
{
    double x = axis_raw_unit(raw);
    if (a->invert) x = -x;
    double p = a->half_range ? (x > 0 ? x : 0) : 0.5 * (x + 1.0);
    return dz_curve(p, a);
}

int controls_pedal_rest_raw(const axis_map_t *a)
{
    /* the raw value at which the pedal reads 0 */
    if (a->half_range) return 0;
    return a->invert ? 32767 : -32768;
}

/* ---- YAML (the rb_yreader getters of rb_yaml.h: one error style, one number parser) ------- */

static int get_bool(rb_yreader *r, const yaml_node_t *m, const char *key, int *out)
{
    static const char *const words[] = {"false", "no", "true", "yes", NULL};
    int k;
    int rc = rb_yaml_get_enum(r, m, key, 0, words, &k);
    if (rc == 1) *out = k >= 2;
    return rc;
}

static int parse_axis(rb_yreader *r, const yaml_node_t *m, const char *sect, int pedal,
                      axis_map_t *a)
{
    static const char *const wheel_keys[] = {"axis",  "invert",        "dead_zone", "gain",
                                             "curve", "max_angle_rad", NULL};
    static const char *const pedal_keys[] = {"axis",  "invert", "dead_zone", "gain",
                                             "curve", "range",  NULL};
    static const char *const ranges[] = {"full", "half", NULL};
    char in[32];
    snprintf(r->where, sizeof r->where, "%s: ", sect);
    snprintf(in, sizeof in, "in %s", sect);
    if (rb_yaml_check_keys(r, m, in, pedal ? pedal_keys : wheel_keys)) return -1;
    if (rb_yaml_get_int(r, m, "axis", 0, -1, 63, &a->axis) < 0 ||
        get_bool(r, m, "invert", &a->invert) < 0 ||
        rb_yaml_get_range(r, m, "dead_zone", 0, 0, 0.9, &a->dead_zone) < 0 ||
        rb_yaml_get_range(r, m, "gain", 0, 0.01, 100, &a->gain) < 0 ||
        rb_yaml_get_range(r, m, "curve", 0, 0.1, 10, &a->curve) < 0)
        return -1;
    if (!pedal)
        return rb_yaml_get_range(r, m, "max_angle_rad", 0, 0.01, 20, &a->max_angle_rad) < 0 ? -1
                                                                                            : 0;
    return rb_yaml_get_enum(r, m, "range", 0, ranges, &a->half_range) < 0 ? -1 : 0;
}

static int parse_keyboard(rb_yreader *r, const yaml_node_t *m, controls_t *c)
{
    static const char *const keys[] = {"steer_rate", "return_time", "max_angle_rad", "pedal_rate",
                                       NULL};
    snprintf(r->where, sizeof r->where, "keyboard: ");
    if (rb_yaml_check_keys(r, m, "in keyboard", keys)) return -1;
    return rb_yaml_get_range(r, m, "steer_rate", 0, 0.01, 100, &c->kb_steer_rate) < 0 ||
                   rb_yaml_get_range(r, m, "return_time", 0, 0.001, 10, &c->kb_return_time) < 0 ||
                   rb_yaml_get_range(r, m, "max_angle_rad", 0, 0.01, 20, &c->kb_max_angle_rad) <
                       0 ||
                   rb_yaml_get_range(r, m, "pedal_rate", 0, 0.01, 100, &c->kb_pedal_rate) < 0
               ? -1
               : 0;
}

static int parse_controls(rb_yreader *r, const yaml_node_t *root, controls_t *c)
{
    static const char *const top[] = {"steering", "throttle", "brake", "keyboard", "device", NULL};
    if (!root) return rb_error_set(r->err, r->path, 1, 1, "empty document");
    if (root->type != YAML_MAPPING_NODE)
        return rb_yaml_fail_raw(r, root, "expected a mapping at the top (got %s)",
                                rb_yaml_got(r, root));
    if (rb_yaml_check_keys(r, root, "at the top level", top)) return -1;
    const char *dev;
    int rc = rb_yaml_get_text(r, root, "device", 0, sizeof c->device, &dev);
    if (rc < 0) return -1;
    if (rc) snprintf(c->device, sizeof c->device, "%s", dev);
    static const char *const axes[] = {"steering", "throttle", "brake"};
    axis_map_t *maps[] = {&c->steering, &c->throttle, &c->brake};
    for (int k = 0; k < 3; k++) {
        yaml_node_t *m;
        r->where[0] = 0;
        if ((rc = rb_yaml_get_map(r, root, axes[k], 0, &m)) < 0) return -1;
        if (rc && parse_axis(r, m, axes[k], k > 0, maps[k])) return -1;
    }
    yaml_node_t *kb;
    r->where[0] = 0;
    if ((rc = rb_yaml_get_map(r, root, "keyboard", 0, &kb)) < 0) return -1;
    return rc ? parse_keyboard(r, kb, c) : 0;
}

int controls_load(const char *file, controls_t *c, char *err, size_t errlen)
{
    controls_default(c);
    yaml_document_t doc;
    rb_error e;
    /* a regular file only (not a FIFO), nesting limited, one document: rb_yaml.h */
    if (rb_yaml_load(file, "the controls file", &doc, &e)) {
        rb_error_str(&e, err, errlen);
        return -1;
    }
    rb_yreader r = {.path = file, .err = &e, .doc = &doc};
    int rc = parse_controls(&r, yaml_document_get_root_node(&doc), c);
    if (rc) rb_error_str(&e, err, errlen);
    yaml_document_delete(&doc);
    return rc ? -1 : 0;
}
