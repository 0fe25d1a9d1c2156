/* driver.c: track loading, path follower, speed controller and scoring of rtbush-driver. */
#include "driver.h"

#include <jansson.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <yaml.h>

#include "rb_road.h"
#include "rb_yaml.h"

/* track: {name, vehicle_width, approach, run_out, cone_spacing, sections: [ {k: v, ...}, ... ]},
 * read with the rb_yreader getters of rb_yaml.h (one error style, one number parser). Keys
 * beside track: at the top level are ignored, as they always were. */
static int parse_section(rb_yreader *r, const yaml_node_t *m, int i, drv_section *s)
{
    static const char *const keys[] = {"name", "x0", "length", "width", "y_center", NULL};
    snprintf(s->name, sizeof s->name, "s%d", i + 1);
    snprintf(r->where, sizeof r->where, "track.sections item %d: ", i + 1);
    if (m->type != YAML_MAPPING_NODE)
        return rb_yaml_fail(r, m, "expected a mapping (got %s)", rb_yaml_got(r, m));
    if (rb_yaml_check_keys(r, m, "in a track section", keys)) return -1;
    const char *name;
    int rc = rb_yaml_get_text(r, m, "name", 0, sizeof s->name, &name);
    if (rc < 0) return -1;
    if (rc) {
        snprintf(s->name, sizeof s->name, "%s", name);
        snprintf(r->where, sizeof r->where, "track.sections item %d ('%s'): ", i + 1, s->name);
    }
    return rb_yaml_get_num(r, m, "x0", 1, RB_YAML_ANY, &s->x0) < 0 ||
                   rb_yaml_get_num(r, m, "length", 1, RB_YAML_POSITIVE, &s->length) < 0 ||
                   rb_yaml_get_num(r, m, "width", 1, RB_YAML_POSITIVE, &s->width) < 0 ||
                   rb_yaml_get_num(r, m, "y_center", 0, RB_YAML_ANY, &s->y_center) < 0
               ? -1
               : 0;
}

static int parse_track(rb_yreader *r, const yaml_node_t *root, drv_track *t)
{
    static const char *const keys[] = {"name",         "vehicle_width", "approach", "run_out",
                                       "cone_spacing", "sections",      NULL};
    if (!root || rb_yaml_is_null(root))
        return rb_error_set(r->err, r->path, 1, 1, "no track.sections");
    if (root->type != YAML_MAPPING_NODE)
        return rb_yaml_fail_raw(r, root, "expected a mapping at the top (got %s)",
                                rb_yaml_got(r, root));
    /* duplicate top-level keys are refused, other keys ignored */
    for (const yaml_node_pair_t *p = root->data.mapping.pairs.start;
         p < root->data.mapping.pairs.top; p++) {
        yaml_node_t *k = yaml_document_get_node(r->doc, p->key);
        if (rb_yaml_is_scalar(k) && !strcmp(rb_yaml_text(k), "track") &&
            rb_yaml_find_key(r, root, "track") != k)
            return rb_yaml_fail_raw(r, k, "duplicate key 'track' (first at line %d, col %d)",
                                    rb_yaml_line(rb_yaml_find_key(r, root, "track")),
                                    rb_yaml_col(rb_yaml_find_key(r, root, "track")));
    }
    yaml_node_t *tr;
    int rc = rb_yaml_get_map(r, root, "track", 0, &tr);
    if (rc <= 0) return rc < 0 ? -1 : rb_error_set(r->err, r->path, 1, 1, "no track.sections");
    snprintf(r->where, sizeof r->where, "track: ");
    if (rb_yaml_check_keys(r, tr, "in track", keys)) return -1;
    const char *name;
    if ((rc = rb_yaml_get_text(r, tr, "name", 0, sizeof t->name, &name)) < 0) return -1;
    if (rc) snprintf(t->name, sizeof t->name, "%s", name);
    if (rb_yaml_get_num(r, tr, "vehicle_width", 0, RB_YAML_ANY, &t->vehicle_width) < 0 ||
        rb_yaml_get_num(r, tr, "approach", 0, RB_YAML_NONNEG, &t->approach) < 0 ||
        rb_yaml_get_num(r, tr, "run_out", 0, RB_YAML_NONNEG, &t->run_out) < 0 ||
        rb_yaml_get_num(r, tr, "cone_spacing", 0, RB_YAML_POSITIVE, &t->cone_spacing) < 0)
        return -1;
    yaml_node_t *seq = rb_yaml_find(r, tr, "sections");
    if (!seq) return rb_yaml_fail(r, tr, "no track.sections");
    if (seq->type != YAML_SEQUENCE_NODE)
        return rb_yaml_fail(r, seq, "key 'sections': expected a list (got %s)",
                            rb_yaml_got(r, seq));
    int n = rb_yaml_seq_len(seq);
    if (n < 1) return rb_yaml_fail(r, seq, "no track.sections");
    if (n > DRV_MAX_SECTIONS)
        return rb_yaml_fail(r, seq, "key 'sections': more than %d sections (got %d)",
                            DRV_MAX_SECTIONS, n);
    for (int i = 0; i < n; i++) {
        yaml_node_t *m = rb_yaml_seq_item(r, seq, i);
        if (parse_section(r, m, i, &t->s[i])) return -1;
        if (i && t->s[i].x0 < t->s[i - 1].x0 + t->s[i - 1].length)
            return rb_yaml_fail(r, rb_yaml_find(r, m, "x0"), "section %s overlaps the one before",
                                t->s[i].name);
        t->n = i + 1;
    }
    return 0;
}

int drv_track_load(const char *path, drv_track *t, char *err, size_t errn)
{
    memset(t, 0, sizeof *t);
    snprintf(t->name, sizeof t->name, "track");
    t->vehicle_width = 1.6, t->approach = 30.0, t->run_out = 5.0, t->cone_spacing = 3.0;
    yaml_document_t doc;
    rb_error e;
    /* a regular file only (not a FIFO), nesting limited, one document: rb_yaml.h */
    if (rb_yaml_load(path, "the track", &doc, &e)) {
        rb_error_str(&e, err, errn);
        return -1;
    }
    rb_yreader r = {.path = path, .err = &e, .doc = &doc};
    int rc = parse_track(&r, yaml_document_get_root_node(&doc), t);
    yaml_document_delete(&doc);
    if (rc) {
        rb_error_str(&e, err, errn);
        return -1;
    }
    drv_track_cones(t);
    return 0;
}

/* ---- a lane of an OpenDRIVE road ---------------------------------------------------------- */

void drv_track_free(drv_track *t)
{
    free(t->px), free(t->py);
    t->px = t->py = NULL;
    t->npath = 0;
}

static int path_push(drv_track *t, int *cap, double x, double y)
{
    if (t->npath == *cap) {
        int nc = *cap ? 2 * *cap : 4096;
        double *nx = realloc(t->px, sizeof(double) * (size_t)nc);
        if (nx) t->px = nx;
        double *ny = nx ? realloc(t->py, sizeof(double) * (size_t)nc) : NULL;
        if (!ny) return -1;
        t->py = ny, *cap = nc;
    }
    t->px[t->npath] = x, t->py[t->npath] = y;
    t->npath++;
    return 0;
}

int drv_track_load_road(const char *xodr, const char *road_id, int lane, drv_track *t, char *err,
                        size_t errn)
{
    memset(t, 0, sizeof *t);
    t->run_out = 0, t->approach = 0, t->cone_spacing = 3.0, t->vehicle_width = 1.6;
    rb_error e;
    rb_odr *net = rb_odr_load(xodr, &e);
    if (!net) {
        rb_error_str(&e, err, errn);
        return -1;
    }
    int ri = road_id && road_id[0] ? rb_odr_find(net, road_id) : 0;
    int rc = -1;
    if (ri < 0 || ri >= rb_odr_count(net)) {
        snprintf(err, errn, "%s: no road '%s'", xodr, road_id ? road_id : "");
        goto out;
    }
    double tr, tl;
    if (lane == 0 ||
        rb_odr_lane_span(net, ri, lane < 0 ? 0 : rb_odr_length(net, ri), lane, &tr, &tl, NULL)) {
        snprintf(err, errn, "%s: road '%s' has no lane %d at its %s", xodr, rb_odr_id(net, ri),
                 lane, lane < 0 ? "start" : "end (where its lanes > 0 are entered)");
        goto out;
    }
    snprintf(t->name, sizeof t->name, "road %.24s lane %d", rb_odr_id(net, ri), lane);
    t->lane = lane;
    int cap = 0, nroad = rb_odr_count(net);
    unsigned char *seen = calloc((size_t)nroad, 1);
    if (!seen) {
        snprintf(err, errn, "out of memory");
        goto out;
    }
    /* right-hand traffic: lanes < 0 along s, > 0 against s */
    int dir = lane < 0 ? 1 : -1, ok = 1;
    while (ri >= 0 && !seen[ri] && ok) {
        seen[ri] = 1;
        double len = rb_odr_length(net, ri);
        int n = (int)ceil(len / DRV_PATH_STEP);
        if (n < 1) n = 1;
        for (int k = t->npath ? 1 : 0; k <= n; k++) { /* the joint point once */
            double s = dir > 0 ? len * k / n : len * (n - k) / n;
            rb_odr_point p;
            if (rb_odr_lane_span(net, ri, s, lane, &tr, &tl, NULL) ||
                rb_odr_st_to_world(net, ri, s, 0.5 * (tr + tl), &p)) {
                ok = 0; /* the lane ends */
                break;
            }
            if (t->npath >= DRV_PATH_MAX || path_push(t, &cap, p.x, p.y)) {
                ok = 0;
                break;
            }
        }
        int contact;
        int next = rb_odr_next(net, ri, dir, &contact);
        if (next < 0) break;
        int ndir = contact == 0 ? 1 : -1; /* entered at its start: along s */
        if (ndir != dir) lane = -lane;
        dir = ndir, ri = next;
    }
    free(seen);
    if (t->npath < 2) {
        snprintf(err, errn, "%s: lane %d gives no centre line", xodr, t->lane);
        drv_track_free(t);
        goto out;
    }
    for (int k = 1; k < t->npath; k++)
        t->path_length += hypot(t->px[k] - t->px[k - 1], t->py[k] - t->py[k - 1]);
    rc = 0;
out:
    rb_odr_free(net);
    return rc;
}

int drv_track_open(const char *track, const char *road, const char *road_id, int lane,
                   const char *sc_odr, const char *sc_road, int sc_lane, drv_track *t, char *err,
                   size_t errn)
{
    if (!road && !lane) return drv_track_load(track, t, err, errn);
    if (!road && !(sc_odr && sc_odr[0])) {
        snprintf(err, errn, "--lane without --road needs a scenario with road: FILE.xodr");
        return -1;
    }
    return drv_track_load_road(road ? road : sc_odr, road_id ? road_id : sc_road,
                               lane ? lane : (sc_lane ? sc_lane : -1), t, err, errn);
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
    d->r.road = t && t->npath > 0;
    d->path_i = -1;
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

/* a road track: the centre line's point nearest (x, y), walking from the last one (a global
 * search at the first step) */
static int path_nearest(const drv_track *t, int from, double x, double y)
{
    int best = 0;
    double bd = INFINITY;
    int lo = 0, hi = t->npath - 1;
    if (from >= 0) lo = from > 40 ? from - 40 : 0, hi = from + 400 < hi ? from + 400 : hi;
    for (int k = lo; k <= hi; k++) {
        double dd = (t->px[k] - x) * (t->px[k] - x) + (t->py[k] - y) * (t->py[k] - y);
        if (dd < bd) bd = dd, best = k;
    }
    return best;
}

/* the point at arc length L ahead of point i along the centre line (its end beyond) */
static void path_ahead(const drv_track *t, int i, double L, double *x, double *y)
{
    while (i + 1 < t->npath) {
        double l = hypot(t->px[i + 1] - t->px[i], t->py[i + 1] - t->py[i]);
        if (l >= L) {
            double u = l > 0 ? L / l : 0;
            *x = t->px[i] + u * (t->px[i + 1] - t->px[i]);
            *y = t->py[i] + u * (t->py[i + 1] - t->py[i]);
            return;
        }
        L -= l, i++;
    }
    *x = t->px[t->npath - 1], *y = t->py[t->npath - 1];
}

/* the speed controller: PI on throttle with the drag feed-forward, P on brake */
static void speed_control(drv_driver *d, double v, double dt, drv_input *in)
{
    const drv_params *p = &d->p;
    double e = d->target_speed - v;
    d->i_err = clampd(d->i_err + e * dt, -2.0, 5.0);
    double u = p->throttle_ff * v * v + p->kp_speed * e + p->ki_speed * d->i_err;
    in->throttle = clampd(u, 0, 1);
    in->brake = clampd(-p->kb_speed * e, 0, 1);
    if (e > -0.3) in->brake = 0;
}

/* pure pursuit towards (xp, yp): the hand-wheel angle */
static double pursue(drv_driver *d, double x, double y, double yaw, double xp, double yp)
{
    const drv_params *p = &d->p;
    double dx = xp - x, dy = yp - y;
    double ly = -sin(yaw) * dx + cos(yaw) * dy;
    double l2 = dx * dx + dy * dy;
    double kappa = 2.0 * ly / (l2 > 1e-6 ? l2 : 1e-6);
    double sw = clampd(p->steer_ratio * atan(p->wheelbase * kappa), -p->steer_lock, p->steer_lock);
    if (fabs(sw) > d->r.max_steer) d->r.max_steer = fabs(sw);
    return sw;
}

static drv_input road_step(drv_driver *d, const drv_state *st)
{
    const drv_track *t = d->track;
    double dt = st->t - d->t_prev;
    if (dt < 0 || dt > 0.1) dt = 0;
    d->t_prev = st->t;
    d->r.time = st->t;
    int first = !d->started;
    d->started = 1;
    int i = path_nearest(t, first ? -1 : d->path_i, st->x, st->y);
    /* the CoM's distance from the centre line: to the nearer of the segments at i */
    double off = INFINITY;
    for (int k = i > 0 ? i - 1 : 0; k <= i && k + 1 < t->npath; k++) {
        double ax = t->px[k], ay = t->py[k], bx = t->px[k + 1] - ax, by = t->py[k + 1] - ay;
        double l2 = bx * bx + by * by,
               u = l2 > 0 ? ((st->x - ax) * bx + (st->y - ay) * by) / l2 : 0;
        u = clampd(u, 0, 1);
        off = fmin(off, hypot(st->x - ax - u * bx, st->y - ay - u * by));
    }
    if (first) {
        d->path_s0 = i * DRV_PATH_STEP;
        d->r.entry_speed = st->speed;
    } else if (isfinite(off) && off > d->r.max_offset) {
        d->r.max_offset = off;
    }
    d->path_i = i;
    d->r.s_travelled = i * DRV_PATH_STEP - d->path_s0;
    d->v_sum += st->speed, d->n_steps++;
    drv_input in = {0, 0, 0};
    double L = fmax(d->p.preview_min, d->p.preview_time * st->speed), xp, yp;
    /* the end: the preview and 5 m short of the line's last point */
    if ((t->npath - 1 - i) * DRV_PATH_STEP < L + 5.0) {
        d->done = 1;
        d->r.completed = 1;
        d->r.exit_speed = st->speed;
    }
    path_ahead(t, i, L, &xp, &yp);
    in.steering_wheel_angle = pursue(d, st->x, st->y, st->yaw, xp, yp);
    speed_control(d, st->speed, dt, &in);
    return in;
}

void drv_note_margin(drv_driver *d, double t, int tire, double margin)
{
    if (!d->r.margin_known || margin < d->r.min_margin) {
        d->r.min_margin = margin, d->r.min_margin_tire = tire, d->r.min_margin_t = t;
        d->r.margin_known = 1;
    }
}

drv_input driver_step(drv_driver *d, const drv_state *st)
{
    if (d->track->npath > 0) return road_step(d, st);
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
    if (r.road) {
        r.mean_speed = d->n_steps ? d->v_sum / (double)d->n_steps : 0;
        r.passed = r.completed && (!r.margin_known || r.min_margin > 0);
        return r;
    }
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
    if (r->road) { /* lane following (docs/roads.md "Following a lane") */
        bad |= json_object_set_new(o, "mean_speed_kmh", drv_json_round(r->mean_speed * 3.6, 3));
        bad |= json_object_set_new(o, "distance_m", drv_json_round(r->s_travelled, 2));
        bad |= json_object_set_new(o, "max_lane_offset_m", drv_json_round(r->max_offset, 4));
        bad |=
            json_object_set_new(o, "min_tire_margin_m",
                                r->margin_known ? drv_json_round(r->min_margin, 4) : json_null());
    }
    if (bad) {
        json_decref(o);
        return NULL;
    }
    return o;
}
