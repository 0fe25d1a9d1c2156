/* car_road.c: the car on an OpenDRIVE / OpenCRG road (rb_car_road.h, docs/roads.md). */
#include "rb_car_road.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "rb_math.h"

void rb_car_road_init(rb_car_road *cr, const rb_odr *net)
{
    memset(cr, 0, sizeof *cr);
    cr->net = net;
    for (int k = 0; k < RB_CAR_ROAD_HINTS; k++)
        rb_odr_hint_init(&cr->hint[k]);
}

int rb_car_road_query(void *ctx, double x, double y, double *z, double n[3], double *mu)
{
    rb_car_road *cr = ctx;
    /* the hint last used nearest (x, y); a new one when none is within 0.5 m (a tire moves 3
     * cm per 1 ms tick at 100 km/h; the wheels of a car are more than a metre apart) */
    int best = -1;
    double bd = 0.25; /* m^2 */
    for (int k = 0; k < cr->nh; k++) {
        double d = (x - cr->lx[k]) * (x - cr->lx[k]) + (y - cr->ly[k]) * (y - cr->ly[k]);
        if (d < bd) {
            bd = d;
            best = k;
        }
    }
    if (best < 0) best = cr->nh < RB_CAR_ROAD_HINTS ? cr->nh++ : (int)(cr->queries % cr->nh);
    cr->lx[best] = x;
    cr->ly[best] = y;
    cr->queries++;
    int rc = rb_odr_query(cr->net, x, y, &cr->hint[best], z, n, mu);
    if (rc) cr->off_road++;
    return rc;
}

void rb_run_use_road(rb_run *run, rb_car_road *cr)
{
    run->m->road.query = rb_car_road_query;
    run->m->road.query_ctx = cr;
}

/* ---- a scenario on an OpenDRIVE road (rb_scenario's odr, crg, start) ------------------------- */

/* The start of sc on net: the lane centre's point and the lane's driving direction. Errors at
 * the start's keys in the scenario file. */
static int start_point(const rb_odr *net, const rb_scenario *sc, rb_odr_point *p, double *heading,
                       rb_error *err)
{
    const char *f = sc->source[0] ? sc->source : sc->name;
    int ri = rb_odr_find(net, sc->start_road);
    if (ri < 0) {
        char ids[256] = "";
        for (int i = 0; i < rb_odr_count(net) && strlen(ids) < 200; i++)
            snprintf(ids + strlen(ids), sizeof ids - strlen(ids), "%s'%s'", i ? ", " : "",
                     rb_odr_id(net, i));
        return rb_error_set(err, f, sc->start_line[0], sc->start_col[0],
                            "scenario.start: key 'road': no road '%s' in %s (its roads: %s)",
                            sc->start_road, sc->odr, ids);
    }
    double len = rb_odr_length(net, ri);
    if (sc->start_s > len)
        return rb_error_set(err, f, sc->start_line[1], sc->start_col[1],
                            "scenario.start: key 's': %g m is beyond the length of road '%s' "
                            "(%g m)",
                            sc->start_s, sc->start_road, len);
    double tr, tl;
    int type;
    if (rb_odr_lane_span(net, ri, sc->start_s, sc->start_lane, &tr, &tl, &type) || tl - tr <= 0)
        return rb_error_set(err, f, sc->start_line[2], sc->start_col[2],
                            "scenario.start: key 'lane': road '%s' has no lane %d at s = %g m",
                            sc->start_road, sc->start_lane, sc->start_s);
    if (type != RB_LANE_DRIVING)
        return rb_error_set(err, f, sc->start_line[2], sc->start_col[2],
                            "scenario.start: key 'lane': lane %d of road '%s' at s = %g m is a "
                            "'%s' lane, not a driving lane",
                            sc->start_lane, sc->start_road, sc->start_s, rb_lane_type_name[type]);
    if (rb_odr_st_to_world(net, ri, sc->start_s, 0.5 * (tr + tl), p))
        return rb_error_set(err, sc->odr, 0, 0, "the start point is on no road");
    /* right-hand traffic (OpenDRIVE's default rule): lanes right of the reference line (< 0)
     * are driven along s, those left of it against s */
    *heading = p->heading + (sc->start_lane > 0 ? M_PI : 0.0);
    return 0;
}

/* Turn the settled car (chassis at x = 0 heading +x on the plane z0) about the world z through
 * its chassis and move it to the start point: positions, orientations and the world-frame
 * velocities of every body (angular velocities are in the body frames, unchanged). */
static void place(rb_run *r, const rb_odr_point *p, double heading)
{
    rb_model *m = r->m;
    double *y = r->d->y, c = cos(heading), s = sin(heading);
    const double *pc = y + 7 * r->car.chassis;
    double ox = pc[0], oy = pc[1];
    double qh[4] = {cos(0.5 * heading), 0, 0, sin(0.5 * heading)};
    for (int b = 0; b < m->nbody; b++) {
        double *q = y + 7 * b, *v = y + m->nq + 6 * b;
        double dx = q[0] - ox, dy = q[1] - oy;
        q[0] = p->x + c * dx - s * dy;
        q[1] = p->y + s * dx + c * dy;
        q[2] += p->z; /* heights relative to z0 on both */
        double qq[4];
        quat_mul(qq, qh, q + 3);
        memcpy(q + 3, qq, sizeof qq);
        double vx = v[0], vy = v[1];
        v[0] = c * vx - s * vy;
        v[1] = s * vx + c * vy;
    }
    rb_kinematics(m, r->d, y);
}

int rb_run_open_odr(rb_run *r, rb_error *err)
{
    const rb_scenario *sc = &r->sc;
    if (!sc->odr[0]) return 0;
    rb_odr *net = rb_odr_load(sc->odr, err);
    if (!net) return -1;
    if (sc->crg[0]) {
        rb_crg *crg = rb_crg_load(sc->crg, err);
        if (!crg) {
            rb_odr_free(net);
            return -1;
        }
        rb_odr_attach_crg(net, crg);
    }
    if (sc->fmap[0]) {
        rb_crg *map = rb_crg_load(sc->fmap, err);
        if (!map || rb_odr_set_friction_map(net, map, sc->fmap, err)) {
            rb_odr_free(net);
            return -1;
        }
    }
    rb_car_road *cr = malloc(sizeof *cr);
    if (!cr) {
        rb_odr_free(net);
        return rb_error_set(err, sc->odr, 0, 0, "out of memory");
    }
    rb_car_road_init(cr, net);
    r->odr = net, r->odr_road = cr;
    if (sc->has_start) {
        rb_odr_point p;
        double h = 0;
        if (start_point(net, sc, &p, &h, err)) return -1;
        place(r, &p, h);
    }
    rb_run_use_road(r, cr);
    return 0;
}

void rb_run_close_odr(rb_run *r)
{
    free(r->odr_road);
    rb_odr_free(r->odr);
    r->odr_road = NULL, r->odr = NULL;
}

/* ---- lane-relative state --------------------------------------------------------------------- */

void rb_lane_tracker_init(rb_lane_tracker *lt, const rb_odr *net)
{
    memset(lt, 0, sizeof *lt);
    lt->net = net;
    lt->road = -1;
    for (int k = 0; k < 5; k++)
        rb_odr_hint_init(&lt->hint[k]);
}

/* lane `lane` of road `from` continued on road `to` through their link: the same id when the
 * link keeps the direction of s, the opposite when it turns it; 0 when they are not linked */
static int lane_on(const rb_odr *net, int from, int lane, int to)
{
    if (to == from) return lane;
    int c;
    if (rb_odr_next(net, from, +1, &c) == to) return c == 0 ? lane : -lane;
    if (rb_odr_next(net, from, -1, &c) == to) return c == 1 ? lane : -lane;
    return 0;
}

/* (s, t) on road to the edges of its lane `lane`, along the lane's driving direction */
static int lane_dist(const rb_odr *net, int road, double s, double t, int lane, double *left,
                     double *right, double *width)
{
    double tr, tl;
    if (!lane || rb_odr_lane_span(net, road, s, lane, &tr, &tl, NULL)) return -1;
    if (lane < 0)
        *left = tl - t, *right = t - tr;
    else
        *left = t - tr, *right = tl - t;
    *width = tl - tr;
    return 0;
}

void rb_lane_state_eval(rb_lane_tracker *lt, const double pos[3], double yaw, const double cp[4][3],
                        rb_lane_state *o)
{
    memset(o, 0, sizeof *o);
    o->road_id = "";
    const rb_odr *net = lt->net;
    rb_odr_point p;
    if (!net || rb_odr_world_to_st(net, pos[0], pos[1], &lt->hint[0], &p)) return;
    o->on_road = 1;
    o->road = p.road, o->road_id = rb_odr_id(net, p.road), o->s = p.s, o->t = p.t,
    o->friction = p.friction;
    /* the car's lane: the one under the CoM, else the last one seen (carried across a link) */
    int lane = p.lane;
    if (!lane && lt->lane && lt->road >= 0) lane = lane_on(net, lt->road, lt->lane, p.road);
    if (lane) lt->road = p.road, lt->lane = lane;
    o->lane = lane;
    double w = 0;
    if (lane_dist(net, p.road, p.s, p.t, lane, &o->left, &o->right, &w) == 0) {
        int type = RB_LANE_NONE;
        double tr, tl;
        rb_odr_lane_span(net, p.road, p.s, lane, &tr, &tl, &type);
        o->lane_type = type, o->lane_width = w;
    }
    double dir = p.heading + (lane > 0 ? M_PI : 0.0), dh = yaw - dir;
    o->heading = atan2(sin(dh), cos(dh));
    for (int k = 0; k < 4; k++) {
        rb_odr_point q;
        if (rb_odr_world_to_st(net, cp[k][0], cp[k][1], &lt->hint[1 + k], &q)) continue;
        o->tire_on_road[k] = 1;
        o->tire_friction[k] = q.friction;
        int lk = lane ? lane_on(net, p.road, lane, q.road) : 0;
        if (!lk) lk = q.lane; /* not linked to the car's road: the tire's own lane */
        double wk;
        if (lane_dist(net, q.road, q.s, q.t, lk, &o->tire_left[k], &o->tire_right[k], &wk))
            o->tire_left[k] = o->tire_right[k] = 0;
    }
}

void rb_run_lane_state(const rb_run *r, rb_lane_tracker *lt, rb_lane_state *o)
{
    if (lt->net != r->odr) rb_lane_tracker_init(lt, r->odr);
    if (!r->odr) {
        memset(o, 0, sizeof *o);
        o->road_id = "";
        return;
    }
    const rb_data *d = r->d;
    int c = r->car.chassis;
    const double *R = d->R + 9 * c;
    double cp[4][3];
    for (int k = 0; k < 4; k++) {
        const rb_tire_out *t = &d->tire[r->car.tire[k]];
        memcpy(cp[k], t->contact ? t->point : d->y + 7 * r->car.wheel[k], sizeof cp[k]);
    }
    rb_lane_state_eval(lt, d->y + 7 * c, atan2(R[3], R[0]), cp, o);
}
