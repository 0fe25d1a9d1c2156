/* switch.c: the live switch between the variants of a vehicle (rb_switch.h). */
#include "rb_switch.h"
#include "rb_load.h"
#include "rb_math.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

int rb_variant_set_find(const rb_variant_set *vs, const char *name)
{
    for (int k = 0; k < vs->n; k++)
        if (!strcmp(vs->v[k].name, name)) return k;
    return -1;
}

const char *rb_variant_set_names(const rb_variant_set *vs, char *buf, size_t n)
{
    size_t used = 0;
    buf[0] = 0;
    for (int k = 0; k < vs->n && used < n; k++)
        used += (size_t)snprintf(buf + used, n - used, "%s%s", k ? ", " : "", vs->v[k].name);
    return buf;
}

/* The run's inputs (values, rates, hold start) into another variant's data: the vehicle file
 * declares its inputs once for all variants, so they match by name. */
static void copy_inputs(const rb_model *ma, const rb_data *da, const rb_model *mb, rb_data *db)
{
    db->input_t0 = da->input_t0;
    for (int a = 0; a < ma->ninput; a++)
        for (int b = 0; b < mb->ninput; b++)
            if (!strcmp(ma->input_name[a], mb->input_name[b])) {
                db->input[b] = da->input[a];
                db->input_rate[b] = da->input_rate[a];
            }
}

/* State, time and inputs of (ma, da) into (mb, db), projected onto mb's constraints. Returns
 * the Newton iterations (0 without constraints), or -1. */
static int hand_over(const rb_model *ma, const rb_data *da, const rb_model *mb, rb_data *db)
{
    memcpy(db->y, da->y, sizeof(double) * (size_t)mb->ny);
    db->t = da->t;
    copy_inputs(ma, da, mb, db);
    int it = 0;
    if (mb->nconstr > 0 && (it = rb_assemble(mb, db, 1e-10, 30)) < 0) return -1;
    return it;
}

void rb_variant_set_close(rb_variant_set *vs, rb_run *r)
{
    for (int k = 0; k < vs->n; k++) {
        if (r && vs->v[k].m == r->m) continue;
        rb_data_free(vs->v[k].d);
        rb_model_free(vs->v[k].m);
    }
    memset(vs, 0, sizeof *vs);
}

int rb_variant_set_open(rb_variant_set *vs, rb_run *r, const char *const *names, int n,
                        const rb_run_opts *o, rb_error *err)
{
    memset(vs, 0, sizeof *vs);
    if (!names || n < 1)
        return rb_error_set(err, r->sc.vehicle, 0, 0, "variant switch: no variants named");
    rb_spec *rs = r->sc.road[0] ? rb_spec_load(r->sc.road, err) : NULL;
    if (r->sc.road[0] && !rs) return -1;
    /* the run's own first */
    vs->v[0].m = r->m, vs->v[0].d = r->d, vs->v[0].car = r->car;
    snprintf(vs->v[0].name, sizeof vs->v[0].name, "%s", r->m->variant);
    vs->n = 1;
    int rc = 0;
    for (int k = 0; k < n && !rc; k++) {
        if (rb_variant_set_find(vs, names[k]) >= 0) continue;
        if (vs->n == RB_SWITCH_MAX) {
            rc = rb_error_set(err, r->sc.vehicle, 0, 0, "variant switch: more than %d variants",
                              RB_SWITCH_MAX);
            break;
        }
        rb_variant_slot *v = &vs->v[vs->n];
        snprintf(v->name, sizeof v->name, "%s", names[k]);
        rb_run_opts ok = *o;
        ok.variant = names[k];
        ok.powertrain = r->pt_on ? &r->pt : NULL;
        ok.brakes = r->br_on;
        if (!(v->m = rb_run_compile(r->sc.vehicle, names[k], rs ? &rs->road : NULL, &ok, err))) {
            rc = -1;
            break;
        }
        /* an OpenDRIVE network's query (rb_car_road.h) goes with the run to every variant */
        v->m->road.query = r->m->road.query, v->m->road.query_ctx = r->m->road.query_ctx;
        vs->n++;
        if (!(v->d = rb_data_make(v->m))) {
            rc = rb_error_set(err, r->sc.vehicle, 0, 0, "out of memory");
            break;
        }
        if (rb_car_bind(v->m, &v->car, err)) {
            rc = -1;
            break;
        }
        if (v->m->ninput != r->m->ninput || v->m->nbody != r->m->nbody) {
            rc = rb_error_set(err, r->sc.vehicle, 0, 0,
                              "variant '%s' has %d bodies and %d inputs, '%s' %d and %d: no "
                              "live switch between them",
                              names[k], v->m->nbody, v->m->ninput, r->m->variant, r->m->nbody,
                              r->m->ninput);
            break;
        }
        if (hand_over(r->m, r->d, v->m, v->d) < 0) {
            rc = rb_error_set(err, r->sc.vehicle, 0, 0,
                              "variant '%s': the run's state cannot be projected onto its joints",
                              names[k]);
            break;
        }
        if (rb_integrator_init(v->m, v->d, err)) rc = -1;
    }
    rb_spec_free(rs);
    if (rc) {
        rb_variant_set_close(vs, r);
        return -1;
    }
    return 0;
}

static double energy_total(const rb_model *m, rb_data *d, double *elastic)
{
    rb_energy_t e;
    rb_energy(m, d, &e);
    *elastic = e.elastic;
    return e.kinetic + e.gravity + e.elastic;
}

int rb_run_switch(rb_variant_set *vs, rb_run *r, const char *name, rb_switch_report *rep,
                  rb_error *err)
{
    memset(rep, 0, sizeof *rep);
    int k = rb_variant_set_find(vs, name);
    if (k < 0) {
        char names[256];
        return rb_error_set(err, r->sc.vehicle, 0, 0, "unknown variant '%s' (prepared: %s)", name,
                            rb_variant_set_names(vs, names, sizeof names));
    }
    snprintf(rep->from, sizeof rep->from, "%s", vs->v[vs->current].name);
    snprintf(rep->to, sizeof rep->to, "%s", name);
    rep->t = r->d->t;
    if (k == vs->current) return 0;
    rb_variant_slot *to = &vs->v[k];
    rep->energy_before = energy_total(r->m, r->d, &rep->elastic_before);
    int it = hand_over(r->m, r->d, to->m, to->d);
    if (it < 0)
        return rb_error_set(err, r->sc.vehicle, 0, 0,
                            "switch %s -> %s at t = %.3f s: projection onto the joints failed",
                            rep->from, name, r->d->t);
    rep->iterations = it;
    for (int b = 0; b < to->m->nbody; b++) {
        double dr[3], dv[3];
        v3_sub(dr, to->d->y + 7 * b, r->d->y + 7 * b);
        v3_sub(dv, to->d->y + to->m->nq + 6 * b, r->d->y + r->m->nq + 6 * b);
        double a = v3_norm(dr), c = v3_norm(dv);
        if (b == r->car.chassis) rep->chassis_dpos = a, rep->chassis_dvel = c;
        if (a > rep->max_dpos) rep->max_dpos = a;
        if (c > rep->max_dvel) rep->max_dvel = c;
    }
    rep->energy_after = energy_total(to->m, to->d, &rep->elastic_after);
    /* outputs (accelerations, loads) at the new state, and a fresh first stage */
    rb_rhs(to->m, to->d, to->d->t, to->d->y, to->d->ydot);
    rb_integrator_state_loaded(to->m, to->d); /* hand_over projected with these inputs */
    rb_integrator_inputs_changed(to->m, to->d);
    vs->v[vs->current].m = r->m, vs->v[vs->current].d = r->d, vs->v[vs->current].car = r->car;
    r->m = to->m, r->d = to->d, r->car = to->car;
    if (r->steer.on) rb_car_steering_bind(r->m, &r->steer, NULL); /* the same names, this model */
    vs->current = k;
    return 0;
}

void rb_run_restore_initial(rb_variant_set *vs, rb_run *r)
{
    if (vs->n == 0 || vs->current == vs->initial) return;
    rb_variant_slot *to = &vs->v[vs->initial];
    vs->v[vs->current].m = r->m, vs->v[vs->current].d = r->d, vs->v[vs->current].car = r->car;
    r->m = to->m, r->d = to->d, r->car = to->car;
    if (r->steer.on) rb_car_steering_bind(r->m, &r->steer, NULL);
    vs->current = vs->initial;
}

const char *rb_switch_report_str(const rb_switch_report *rep, char *buf, size_t n)
{
    snprintf(buf, n,
             "%s -> %s at t = %.3f s: chassis jump %.3g mm, %.3g mm/s (largest body %.3g mm, "
             "%.3g mm/s; %d projection iterations); energy %+.4g J (elastic %.4g -> %.4g J)",
             rep->from, rep->to, rep->t, 1e3 * rep->chassis_dpos, 1e3 * rep->chassis_dvel,
             1e3 * rep->max_dpos, 1e3 * rep->max_dvel, rep->iterations,
             rep->energy_after - rep->energy_before, rep->elastic_before, rep->elastic_after);
    return buf;
}
