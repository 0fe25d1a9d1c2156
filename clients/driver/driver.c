/* driver.c: track loading, path follower, speed controller and scoring of rtbush-driver. */
#include "driver.h"

#include <jansson.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <yaml.h>

#include "rb_file.h"
#include "rb_yaml.h"

static int set_num(const char *v, double *out)
{
    char *end;
    double x = strtod(v, &end);
    if (end == v || *end || !isfinite(x)) return -1;
    *out = x;
    return 0;
}

/* A small event walker: track: {scalars..., sections: [ {k: v, ...}, ... ]}. */
int drv_track_load(const char *path, drv_track *t, char *err, size_t errn)
{
    memset(t, 0, sizeof *t);
    snprintf(t->name, sizeof t->name, "track");
    t->vehicle_width = 1.6, t->approach = 30.0, t->run_out = 5.0, t->cone_spacing = 3.0;
    const char *why;
    FILE *f = rb_file_open_read(path, "rb", &why); /* a regular file only: not a FIFO */
    if (!f) {
        snprintf(err, errn, "%s: cannot open: %s", path, why);
        return -1;
    }
    yaml_parser_t p;
    yaml_parser_initialize(&p);
    yaml_parser_set_input_file(&p, f);
    int nest = 0, depth = 0, in_track = 0, in_sections = 0, sec_depth = 0, rc = 0;
    int expect_key = 1;
    char key[64] = "";
    int cur = -1;
    for (;;) {
        yaml_event_t e;
        if (!yaml_parser_parse(&p, &e)) {
            snprintf(err, errn, "%s:%zu: %s", path, p.problem_mark.line + 1,
                     p.problem ? p.problem : "YAML error");
            rc = -1;
            break;
        }
        yaml_event_type_t ty = e.type;
        /* the nesting limit of rb_yaml.h: libyaml's cost grows with the depth per token */
        nest += ty == YAML_MAPPING_START_EVENT || ty == YAML_SEQUENCE_START_EVENT;
        nest -= ty == YAML_MAPPING_END_EVENT || ty == YAML_SEQUENCE_END_EVENT;
        if (nest > RB_YAML_MAX_DEPTH) {
            snprintf(err, errn, "%s:%zu:%zu: nested deeper than %d levels", path,
                     e.start_mark.line + 1, e.start_mark.column + 1, RB_YAML_MAX_DEPTH);
            rc = -1, yaml_event_delete(&e);
            break;
        }
        if (ty == YAML_STREAM_END_EVENT) {
            yaml_event_delete(&e);
            break;
        }
        if (ty == YAML_MAPPING_START_EVENT) {
            depth++;
            if (in_sections && depth == sec_depth + 1) {
                if (t->n >= DRV_MAX_SECTIONS) {
                    snprintf(err, errn, "%s: more than %d sections", path, DRV_MAX_SECTIONS);
                    rc = -1, yaml_event_delete(&e);
                    break;
                }
                cur = t->n++;
                snprintf(t->s[cur].name, sizeof t->s[cur].name, "s%d", cur + 1);
                t->s[cur].width = -1, t->s[cur].length = -1, t->s[cur].x0 = NAN;
            }
            expect_key = 1;
        } else if (ty == YAML_MAPPING_END_EVENT) {
            depth--;
            if (depth == 0) in_track = 0;
            expect_key = 1;
        } else if (ty == YAML_SEQUENCE_START_EVENT) {
            if (in_track && depth == 2 && !strcmp(key, "sections"))
                in_sections = 1, sec_depth = depth;
        } else if (ty == YAML_SEQUENCE_END_EVENT) {
            if (in_sections && depth == sec_depth) in_sections = 0;
            expect_key = 1;
        } else if (ty == YAML_SCALAR_EVENT) {
            const char *v = (const char *)e.data.scalar.value;
            if (expect_key) {
                snprintf(key, sizeof key, "%s", v);
                if (depth == 1 && !strcmp(v, "track")) in_track = 1;
                expect_key = 0;
            } else {
                expect_key = 1;
                int bad = 0;
                if (in_sections && depth == sec_depth + 1 && cur >= 0) {
                    drv_section *s = &t->s[cur];
                    if (!strcmp(key, "name"))
                        snprintf(s->name, sizeof s->name, "%s", v);
                    else if (!strcmp(key, "x0"))
                        bad = set_num(v, &s->x0);
                    else if (!strcmp(key, "length"))
                        bad = set_num(v, &s->length);
                    else if (!strcmp(key, "width"))
                        bad = set_num(v, &s->width);
                    else if (!strcmp(key, "y_center"))
                        bad = set_num(v, &s->y_center);
                    else
                        bad = 2;
                } else if (in_track && depth == 2) {
                    if (!strcmp(key, "name"))
                        snprintf(t->name, sizeof t->name, "%s", v);
                    else if (!strcmp(key, "vehicle_width"))
                        bad = set_num(v, &t->vehicle_width);
                    else if (!strcmp(key, "approach"))
                        bad = set_num(v, &t->approach);
                    else if (!strcmp(key, "run_out"))
                        bad = set_num(v, &t->run_out);
                    else if (!strcmp(key, "cone_spacing"))
                        bad = set_num(v, &t->cone_spacing);
                    else
                        bad = 2;
                }
                if (bad) {
                    snprintf(err, errn, "%s:%zu: %s '%s' (got %s)", path, e.start_mark.line + 1,
                             bad == 2 ? "unknown key" : "not a number for", key, v);
                    rc = -1, yaml_event_delete(&e);
                    break;
                }
            }
        }
        yaml_event_delete(&e);
    }
    yaml_parser_delete(&p);
    fclose(f);
    if (rc) return rc;
    if (t->n < 1) {
        snprintf(err, errn, "%s: no track.sections", path);
        return -1;
    }
    for (int i = 0; i < t->n; i++) {
        drv_section *s = &t->s[i];
        if (!isfinite(s->x0) || s->length <= 0 || s->width <= 0) {
            snprintf(err, errn, "%s: section %s needs x0, length > 0 and width > 0", path, s->name);
            return -1;
        }
        if (i && s->x0 < t->s[i - 1].x0 + t->s[i - 1].length) {
            snprintf(err, errn, "%s: section %s overlaps the one before", path, s->name);
            return -1;
        }
    }
    if (t->approach < 0 || t->run_out < 0 || t->cone_spacing <= 0) {
        snprintf(err, errn, "%s: approach and run_out >= 0, cone_spacing > 0", path);
        return -1;
    }
    drv_track_cones(t);
    return 0;
}

void drv_track_cones(drv_track *t)
{
    t->ncones = 0;
    for (int i = 0; i < t->n; i++) {
        const drv_section *s = &t->s[i];
        /* in double first: a long section over a fine spacing exceeds an int (UB in the
         * conversion, fuzz/regress/track); past 1e9 the cones run out (DRV_MAX_CONES) anyway */
        double q = ceil(s->length / t->cone_spacing - 1e-9);
        int m = q >= 1e9 ? 1000000000 : (q >= 1 ? (int)q : 1);
        for (int side = -1; side <= 1; side += 2)
            for (int k = 0; k <= m && t->ncones < DRV_MAX_CONES; k++) {
                t->cone_x[t->ncones] = s->x0 + s->length * k / m;
                t->cone_y[t->ncones] = s->y_center + side * s->width / 2;
                t->cone_section[t->ncones] = i;
                t->ncones++;
            }
    }
}

/* Smooth step 0..1 with zero slope and curvature at both ends. */
static double smooth(double u)
{
    if (u <= 0) return 0;
    if (u >= 1) return 1;
    return u * u * u * (10 + u * (-15 + 6 * u));
}

double drv_track_yref(const drv_track *t, double x)
{
    if (x <= t->s[0].x0 + t->s[0].length) return t->s[0].y_center;
    for (int i = 1; i < t->n; i++) {
        const drv_section *a = &t->s[i - 1], *b = &t->s[i];
        double xa = a->x0 + a->length, xb = b->x0;
        if (x < xb) return a->y_center + (b->y_center - a->y_center) * smooth((x - xa) / (xb - xa));
        if (x <= b->x0 + b->length) return b->y_center;
    }
    return t->s[t->n - 1].y_center;
}

drv_params drv_params_default(void)
{
    drv_params p = {0};
    p.wheelbase = 2.45;
    p.steer_ratio = 16.0;
    p.preview_min = 3.0;
    p.preview_time = 0.42;
    p.steer_lock = 7.85;
    p.kp_speed = 2.0, p.ki_speed = 1.0, p.kb_speed = 0.3;
    p.throttle_ff = 7e-4;
    p.body_length = 4.0, p.body_width = 1.6;
    return p;
}

void drv_init(drv_driver *d, const drv_track *t, const drv_params *p, double target_speed)
{
    memset(d, 0, sizeof *d);
    d->p = p ? *p : drv_params_default();
    d->track = t;
    d->target_speed = target_speed;
    d->r.target_speed = target_speed;
    d->r.entry_speed = -1, d->r.exit_speed = -1;
}

static double clampd(double v, double lo, double hi)
{
    return v < lo ? lo : v > hi ? hi : v;
}

static void score(drv_driver *d, double x, double y, double yaw)
{
    const drv_track *t = d->track;
    double c = cos(yaw), s = sin(yaw), hl = d->p.body_length / 2, hw = d->p.body_width / 2;
    /* cones inside the body rectangle */
    for (int k = 0; k < t->ncones; k++) {
        double dx = t->cone_x[k] - x, dy = t->cone_y[k] - y;
        if (fabs(dx) > hl + hw + 0.5) continue;
        double lx = c * dx + s * dy, ly = -s * dx + c * dy;
        if (fabs(lx) <= hl && fabs(ly) <= hw) d->cone_hit[k] = 1;
    }
    /* body corners beyond a gate edge within its section */
    for (int q = 0; q < 4; q++) {
        double lx = (q & 1) ? hl : -hl, ly = (q & 2) ? hw : -hw;
        double cx = x + c * lx - s * ly, cy = y + s * lx + c * ly;
        for (int i = 0; i < t->n; i++) {
            const drv_section *sec = &t->s[i];
            if (cx < sec->x0 || cx > sec->x0 + sec->length) continue;
            double ex = fabs(cy - sec->y_center) - sec->width / 2;
            if (ex > 0) {
                d->section_violated[i] = 1;
                if (ex > d->r.max_lateral_excess) d->r.max_lateral_excess = ex;
            }
        }
    }
}

drv_input driver_step(drv_driver *d, const drv_state *st)
{
    const drv_track *t = d->track;
    const drv_params *p = &d->p;
    if (!d->started) {
        d->started = 1;
        d->x_origin = st->x + t->approach;
        d->y_origin = st->y;
        d->t_prev = st->t;
    }
    double dt = st->t - d->t_prev;
    if (dt < 0 || dt > 0.1) dt = 0;
    d->t_prev = st->t;
    double x = st->x - d->x_origin, y = st->y - d->y_origin, yaw = st->yaw, v = st->speed;
    d->r.time = st->t;

    /* scoring and the run's milestones */
    score(d, x, y, yaw);
    const drv_section *first = &t->s[0], *last = &t->s[t->n - 1];
    if (!d->released && x >= first->x0) {
        d->released = 1;
        d->r.entry_speed = v;
    }
    if (d->r.exit_speed < 0 && x >= last->x0 + last->length)
        d->r.exit_speed = v, d->r.completed = 1;
    if (x >= last->x0 + last->length + t->run_out) d->done = 1;

    /* steering: pure pursuit on the reference path, preview scaled with speed */
    double L = fmax(p->preview_min, p->preview_time * v);
    double xp = x + L * cos(yaw), yp = drv_track_yref(t, xp);
    double dx = xp - x, dy = yp - y;
    double ly = -sin(yaw) * dx + cos(yaw) * dy;
    double l2 = dx * dx + dy * dy;
    double kappa = 2.0 * ly / (l2 > 1e-6 ? l2 : 1e-6);
    double delta = atan(p->wheelbase * kappa);
    drv_input in;
    in.steering_wheel_angle = clampd(p->steer_ratio * delta, -p->steer_lock, p->steer_lock);
    if (fabs(in.steering_wheel_angle) > d->r.max_steer)
        d->r.max_steer = fabs(in.steering_wheel_angle);

    /* speed: PI on throttle, P on brake, until the first gate; then the throttle released */
    if (!d->released) {
        double e = d->target_speed - v;
        d->i_err = clampd(d->i_err + e * dt, -2.0, 5.0);
        double u = p->throttle_ff * v * v + p->kp_speed * e + p->ki_speed * d->i_err;
        in.throttle = clampd(u, 0, 1);
        in.brake = clampd(-p->kb_speed * e, 0, 1);
        if (e > -0.3) in.brake = 0;
    } else {
        in.throttle = 0, in.brake = 0;
    }
    return in;
}

drv_result drv_finish(drv_driver *d, double tol)
{
    drv_result r = d->r;
    r.cones_hit = 0, r.edge_violations = 0;
    for (int k = 0; k < d->track->ncones; k++)
        r.cones_hit += d->cone_hit[k];
    for (int i = 0; i < d->track->n; i++)
        r.edge_violations += d->section_violated[i];
    int speed_ok = tol < 0 || (r.entry_speed >= 0 && fabs(r.entry_speed - r.target_speed) <= tol);
    r.passed = r.completed && speed_ok && r.cones_hit == 0 && r.edge_violations == 0;
    return r;
}

json_t *drv_json_round(double v, int decimals)
{
    double s = pow(10.0, decimals);
    return json_real(round(v * s) / s);
}

json_t *drv_result_json(const drv_result *r)
{
    json_t *o = json_object();
    if (!o) return NULL;
    int bad = 0;
    bad |= json_object_set_new(o, "target_speed_kmh", drv_json_round(r->target_speed * 3.6, 3));
    bad |= json_object_set_new(o, "entry_speed_kmh",
                               r->entry_speed >= 0 ? drv_json_round(r->entry_speed * 3.6, 3)
                                                   : json_null());
    bad |= json_object_set_new(o, "exit_speed_kmh",
                               r->exit_speed >= 0 ? drv_json_round(r->exit_speed * 3.6, 3)
                                                  : json_null());
    bad |= json_object_set_new(o, "cones_hit", json_integer(r->cones_hit));
    bad |= json_object_set_new(o, "edge_violations", json_integer(r->edge_violations));
    bad |= json_object_set_new(o, "max_lateral_excess_m", drv_json_round(r->max_lateral_excess, 4));
    bad |= json_object_set_new(o, "max_steering_wheel_angle_rad", drv_json_round(r->max_steer, 4));
    bad |= json_object_set_new(o, "completed", json_boolean(r->completed));
    bad |= json_object_set_new(o, "passed", json_boolean(r->passed));
    bad |= json_object_set_new(o, "time_s", drv_json_round(r->time, 3));
    if (bad) {
        json_decref(o);
        return NULL;
    }
    return o;
}
