/* steering_car.c: a vehicle file's `steering:` section (rb_car.h, rb_car_steering): read with
 * file:line:col errors, its multibody part added to the spec, bound to the compiled model, and
 * the rack's state and tie-rod force read back from the multibody every tick. */
#include "rb_car.h"
#include "rb_math.h"
#include "rb_yaml.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

/* the chassis end of the torsion bar and of the rack actuator: this far from the rack's centre
 * along -axis, so that both lines stay along the rack axis as the rack travels (m) */
#define RB_STEER_LEVER 10.0

static const char *const top_keys[] = {"mode", "ratio",  "hand_wheel", "torsion_bar",
                                       "rack", "assist", "substeps",   NULL};
static const char *const hw_keys[] = {"inertia",        "damping", "friction",
                                      "friction_speed", "lock",    NULL};
static const char *const tb_keys[] = {"stiffness", "damping", NULL};
static const char *const rack_keys[] = {"body",     "chassis",         "axis",
                                        "tie_rods", "tie_rod_springs", "damping",
                                        "friction", "friction_speed",  NULL};
static const char *const assist_keys[] = {"on", "lag", "torsion_bar_torque", "curves", NULL};
static const char *const curve_keys[] = {"speed_kmh", "assist", NULL};
static const char *const mode_names[] = {"angle", "torque", NULL};

/* a list of n numbers (2 <= n <= cap) */
static int num_list(rb_yreader *L, const yaml_node_t *v, const char *key, int cap, double *out,
                    int *n)
{
    if (!v || v->type != YAML_SEQUENCE_NODE)
        return rb_yaml_fail(L, v, "key '%s': expected a list of numbers (got %s)", key,
                            rb_yaml_got(L, v));
    int len = rb_yaml_seq_len(v);
    if (len < 2 || len > cap)
        return rb_yaml_fail(L, v, "key '%s': expected 2 to %d numbers (got %d)", key, cap, len);
    char label[96];
    for (int k = 0; k < len; k++) {
        snprintf(label, sizeof label, "key '%s', item %d", key, k + 1);
        if (rb_yaml_num(L, rb_yaml_seq_item(L, v, k), label, RB_YAML_NONNEG, &out[k]) < 0)
            return -1;
    }
    *n = len;
    return 0;
}

static int read_assist(rb_yreader *L, const yaml_node_t *a, rb_steer_params *p)
{
    if (rb_yaml_check_keys(L, a, "in steering.assist", assist_keys) < 0) return -1;
    if (rb_yaml_get_bool(L, a, "on", &p->assist_on) < 0 ||
        rb_yaml_get_num(L, a, "lag", 0, RB_YAML_NONNEG, &p->assist_tau) < 0)
        return -1;
    yaml_node_t *tb = rb_yaml_find(L, a, "torsion_bar_torque");
    yaml_node_t *cv = rb_yaml_find(L, a, "curves");
    if (!tb && !cv) return 0; /* the default curves */
    if (!tb || !cv)
        return rb_yaml_fail(L, a, "steering.assist: 'torsion_bar_torque' and 'curves' go together");
    if (num_list(L, tb, "torsion_bar_torque", RB_STEER_MAX_POINTS, p->tb, &p->npoint) < 0)
        return -1;
    if (p->tb[0] != 0)
        return rb_yaml_fail(L, rb_yaml_seq_item(L, tb, 0),
                            "key 'torsion_bar_torque': the first torque must be 0 (got %g)",
                            p->tb[0]);
    for (int k = 1; k < p->npoint; k++)
        if (!(p->tb[k] > p->tb[k - 1]))
            return rb_yaml_fail(L, rb_yaml_seq_item(L, tb, k),
                                "key 'torsion_bar_torque': the torques must increase (got %g "
                                "after %g)",
                                p->tb[k], p->tb[k - 1]);
    if (cv->type != YAML_SEQUENCE_NODE || rb_yaml_seq_len(cv) < 1 ||
        rb_yaml_seq_len(cv) > RB_STEER_MAX_SPEEDS)
        return rb_yaml_fail(L, cv, "key 'curves': expected a list of 1 to %d curves (got %s)",
                            RB_STEER_MAX_SPEEDS, rb_yaml_got(L, cv));
    p->nspeed = rb_yaml_seq_len(cv);
    for (int i = 0; i < p->nspeed; i++) {
        yaml_node_t *c = rb_yaml_seq_item(L, cv, i);
        if (!c || c->type != YAML_MAPPING_NODE)
            return rb_yaml_fail(L, c, "curve %d: expected {speed_kmh, assist} (got %s)", i + 1,
                                rb_yaml_got(L, c));
        if (rb_yaml_check_keys(L, c, "in an assist curve", curve_keys) < 0) return -1;
        double kmh = 0;
        if (rb_yaml_get_num(L, c, "speed_kmh", 1, RB_YAML_NONNEG, &kmh) < 0) return -1;
        p->speed[i] = kmh / 3.6;
        if (i > 0 && !(p->speed[i] > p->speed[i - 1]))
            return rb_yaml_fail(L, rb_yaml_find(L, c, "speed_kmh"),
                                "key 'speed_kmh': the curves' speeds must increase (got %g after "
                                "%g)",
                                kmh, p->speed[i - 1] * 3.6);
        yaml_node_t *av = rb_yaml_find(L, c, "assist");
        int n = 0;
        if (!av) return rb_yaml_fail(L, c, "missing required key 'assist'");
        if (num_list(L, av, "assist", RB_STEER_MAX_POINTS, p->assist[i], &n) < 0) return -1;
        if (n != p->npoint)
            return rb_yaml_fail(L, av, "key 'assist': %d values for the %d torsion-bar torques", n,
                                p->npoint);
        if (p->assist[i][0] != 0)
            return rb_yaml_fail(L, rb_yaml_seq_item(L, av, 0),
                                "key 'assist': the assist at 0 N m must be 0 (got %g)",
                                p->assist[i][0]);
    }
    return 0;
}

static int read_section(rb_yreader *L, const yaml_node_t *root, void *out)
{
    rb_car_steering *st = out;
    yaml_node_t *v = NULL;
    if (!root || root->type != YAML_MAPPING_NODE) return 0; /* the loader says what is wrong */
    int has = rb_yaml_get_map(L, root, "steering", 0, &v);
    if (has <= 0) return has;
    rb_steer_params *p = &st->p;
    st->on = 1;
    st->line = rb_yaml_line(v), st->col = rb_yaml_col(v);
    snprintf(L->where, sizeof L->where, "steering: ");
    if (rb_yaml_check_keys(L, v, "in steering", top_keys) < 0) return -1;
    if (rb_yaml_get_enum(L, v, "mode", 0, mode_names, &p->mode) < 0 ||
        rb_yaml_get_num(L, v, "ratio", 0, RB_YAML_ANY, &p->ratio) < 0 ||
        rb_yaml_get_int(L, v, "substeps", 0, 1, 1000, &p->substeps) < 0)
        return -1;
    if (!(fabs(p->ratio) >= 1e-4 && fabs(p->ratio) <= 0.05))
        return rb_yaml_fail(L, rb_yaml_find(L, v, "ratio"),
                            "key 'ratio': the rack travel per hand-wheel radian is 1e-4 to 0.05 "
                            "m/rad in size (got %g)",
                            p->ratio);
    yaml_node_t *m = NULL;
    if (rb_yaml_get_map(L, v, "hand_wheel", 0, &m) < 0) return -1;
    if (m) {
        if (rb_yaml_check_keys(L, m, "in steering.hand_wheel", hw_keys) < 0 ||
            rb_yaml_get_num(L, m, "inertia", 0, RB_YAML_POSITIVE, &p->J_hw) < 0 ||
            rb_yaml_get_num(L, m, "damping", 0, RB_YAML_NONNEG, &p->c_hw) < 0 ||
            rb_yaml_get_num(L, m, "friction", 0, RB_YAML_NONNEG, &p->fric_hw) < 0 ||
            rb_yaml_get_num(L, m, "friction_speed", 0, RB_YAML_POSITIVE, &p->fric_hw_w) < 0 ||
            rb_yaml_get_num(L, m, "lock", 0, RB_YAML_NONNEG, &p->hw_lock) < 0)
            return -1;
    }
    if (rb_yaml_get_map(L, v, "torsion_bar", 0, &m) < 0) return -1;
    if (m) {
        if (rb_yaml_check_keys(L, m, "in steering.torsion_bar", tb_keys) < 0 ||
            rb_yaml_get_num(L, m, "stiffness", 0, RB_YAML_POSITIVE, &p->k_tb) < 0 ||
            rb_yaml_get_num(L, m, "damping", 0, RB_YAML_NONNEG, &p->c_tb) < 0)
            return -1;
    }
    if (rb_yaml_get_map(L, v, "rack", 1, &m) < 0) return -1;
    const char *body = NULL, *chassis = "chassis";
    if (rb_yaml_check_keys(L, m, "in steering.rack", rack_keys) < 0 ||
        rb_yaml_get_name(L, m, "body", 1, &body) < 0 ||
        rb_yaml_get_name(L, m, "chassis", 0, &chassis) < 0 ||
        rb_yaml_get_num(L, m, "damping", 0, RB_YAML_NONNEG, &p->c_rack) < 0 ||
        rb_yaml_get_num(L, m, "friction", 0, RB_YAML_NONNEG, &p->fric_rack) < 0 ||
        rb_yaml_get_num(L, m, "friction_speed", 0, RB_YAML_POSITIVE, &p->fric_rack_v) < 0)
        return -1;
    snprintf(st->rack, sizeof st->rack, "%s", body);
    snprintf(st->chassis, sizeof st->chassis, "%s", chassis);
    v3_set(st->axis, 0, 1, 0);
    int b = rb_yaml_get_vec(L, m, "axis", 3, 0, st->axis);
    if (b < 0) return -1;
    double n = v3_norm(st->axis);
    if (!(n > 1e-9))
        return rb_yaml_fail(L, rb_yaml_find(L, m, "axis"), "key 'axis': a zero vector");
    v3_scale(st->axis, st->axis, 1.0 / n);
    /* the tie rods: ideal joints on the rack, and (optional) the TSDA springs that stand for
     * them in variants without those joints (the compliant one) */
    static const char *const trk[2] = {"tie_rods", "tie_rod_springs"};
    for (int q = 0; q < 2; q++) {
        yaml_node_t *tr = rb_yaml_find(L, m, trk[q]);
        if (!tr && q == 0) return rb_yaml_fail(L, m, "missing required key 'tie_rods'");
        if (!tr) continue;
        if (tr->type != YAML_SEQUENCE_NODE || rb_yaml_seq_len(tr) != 2)
            return rb_yaml_fail(L, tr, "key '%s': expected the two tie-rod %s (got %s)", trk[q],
                                q ? "springs (tsda forces)" : "joints", rb_yaml_got(L, tr));
        for (int k = 0; k < 2; k++) {
            const char *name = NULL;
            char label[40];
            snprintf(label, sizeof label, "key '%s'", trk[q]);
            if (rb_yaml_name(L, rb_yaml_seq_item(L, tr, k), label, &name) < 0) return -1;
            snprintf(q ? st->tie_spring[k] : st->tie_rod[k], sizeof st->tie_rod[k], "%s", name);
        }
    }
    if (rb_yaml_get_map(L, v, "assist", 0, &m) < 0) return -1;
    if (m && read_assist(L, m, p) < 0) return -1;
    return 0;
}

int rb_car_steering_read(const char *vehicle, rb_car_steering *st, rb_error *err)
{
    memset(st, 0, sizeof *st);
    rb_steer_params_default(&st->p);
    if (rb_yaml_read_file(vehicle, "model file", read_section, st, err)) return -1;
    return 0;
}

static int find_spec_joint(const rb_spec *s, const char *name)
{
    for (int j = 0; j < s->njoint; j++)
        if (!strcmp(s->joint[j].name, name)) return j;
    return -1;
}

static int find_spec_force(const rb_spec *s, const char *name)
{
    for (int f = 0; f < s->nforce; f++)
        if (!strcmp(s->force[f].name, name)) return f;
    return -1;
}

/* The tie rod k of the variant in s: its ideal joint on the rack, or else its TSDA spring
 * between the rack and another body (tie_rod_springs). 0, or -1 with err saying why not. */
static int check_tie_rod(const rb_spec *s, const rb_car_steering *st, int k, int rack,
                         rb_error *err)
{
    const char *in_var = s->variant[0] ? " in variant " : "";
    int j = find_spec_joint(s, st->tie_rod[k]);
    if (j >= 0) {
        const rb_joint *J = &s->joint[j];
        if (J->model != RB_IDEAL || (J->bi != rack && J->bj != rack))
            return rb_error_set(err, s->source, st->line, st->col,
                                "steering: tie rod '%s' must be an ideal joint on the rack '%s'",
                                st->tie_rod[k], st->rack);
        return 0;
    }
    if (!st->tie_spring[k][0])
        return rb_error_set(err, s->source, st->line, st->col,
                            "steering: tie rod '%s' is not a joint of the model%s%s, and "
                            "steering.rack names no tie_rod_springs to use instead (the rack "
                            "force is the tie rods' force on the rack)",
                            st->tie_rod[k], in_var, s->variant);
    int f = find_spec_force(s, st->tie_spring[k]);
    if (f < 0)
        return rb_error_set(err, s->source, st->line, st->col,
                            "steering: neither the tie rod joint '%s' nor the tie rod spring '%s' "
                            "is in the model%s%s",
                            st->tie_rod[k], st->tie_spring[k], in_var, s->variant);
    const rb_force *F = &s->force[f];
    if (F->type != RB_FORCE_TSDA || (F->bi != rack && F->bj != rack) || F->bi == F->bj ||
        F->point_drive.kind != RB_DRIVE_NONE)
        return rb_error_set(err, s->source, st->line, st->col,
                            "steering: tie rod spring '%s' must be a tsda between the rack '%s' "
                            "and another body, its points not driven (the rack moves them)",
                            st->tie_spring[k], st->rack);
    return 0;
}

int rb_car_steering_add(rb_spec *s, const rb_car_steering *st, rb_error *err)
{
    if (!st->on) return 0;
    int rack = rb_spec_find_body(s, st->rack), ch = rb_spec_find_body(s, st->chassis);
    if (rack < 0)
        return rb_error_set(err, s->source, st->line, st->col,
                            "steering: rack body '%s' is not a body of the model", st->rack);
    if (ch < 0)
        return rb_error_set(err, s->source, st->line, st->col,
                            "steering: chassis body '%s' is not a body of the model", st->chassis);
    for (int k = 0; k < 2; k++)
        if (check_tie_rod(s, st, k, rack, err)) return -1;
    const rb_body *C = &s->body[ch];
    if (C->p0[1] != 0 || C->p0[2] != 0 || C->p0[3] != 0)
        return rb_error_set(err, s->source, st->line, st->col,
                            "steering: the chassis '%s' must start unrotated", st->chassis);
    if (rb_spec_find_input(s, "steer") < 0)
        return rb_error_set(err, s->source, st->line, st->col,
                            "steering: the model has no input 'steer' (the hand-wheel angle)");
    if (rb_spec_find_input(s, "steer_force") >= 0)
        return rb_error_set(err, s->source, st->line, st->col,
                            "steering: the input 'steer_force' is the steering system's own");
    int in_steer = rb_spec_find_input(s, "steer");
    int in_force = rb_spec_add_input(s, "steer_force");
    if (in_force < 0) return rb_error_set(err, s->source, 0, 0, "out of memory");
    /* the rack's centre in the chassis frame, and the chassis end of both lines */
    double c[3], far[3];
    v3_sub(c, s->body[rack].r0, C->r0);
    v3_copy(far, c);
    v3_axpy(far, -RB_STEER_LEVER, st->axis);
    const rb_steer_params *p = &st->p;
    rb_force *f = rb_spec_add_force(s, "steering_torsion_bar", RB_FORCE_TSDA, ch, rack);
    if (!f) return rb_error_set(err, s->source, 0, 0, "out of memory");
    v3_copy(f->si, far);
    v3_zero(f->sj);
    f->k = p->k_tb / (p->ratio * p->ratio);
    f->c = p->c_tb / (p->ratio * p->ratio);
    f->length0 = RB_STEER_LEVER;
    f->point_drive.kind = RB_DRIVE_INPUT;
    f->point_drive.a[0] = 0.0, f->point_drive.a[1] = p->ratio;
    f->point_drive.channel = in_steer;
    v3_copy(f->point_dir, st->axis);
    f->src_line = st->line, f->src_col = st->col;
    f = rb_spec_add_force(s, "steering_rack", RB_FORCE_TSDA, ch, rack);
    if (!f) return rb_error_set(err, s->source, 0, 0, "out of memory");
    v3_copy(f->si, far);
    v3_zero(f->sj);
    f->c = p->c_rack;
    if (p->fric_rack > 0) f->friction = p->fric_rack, f->friction_speed = p->fric_rack_v;
    f->length0 = RB_STEER_LEVER;
    f->actuator = 1.0; /* pushes the rack along +axis by steer_force (N) */
    f->drive.kind = RB_DRIVE_INPUT;
    f->drive.a[0] = 0.0, f->drive.a[1] = 1.0;
    f->drive.channel = in_force;
    f->src_line = st->line, f->src_col = st->col;
    return 0;
}

int rb_car_steering_bind(const rb_model *m, rb_car_steering *st, rb_error *err)
{
    if (!st->on) return 0;
    st->rack_body = rb_model_find_body(m, st->rack);
    st->chassis_body = rb_model_find_body(m, st->chassis);
    st->force_input = -1;
    for (int k = 0; k < m->ninput; k++)
        if (!strcmp(m->input_name[k], "steer_force")) st->force_input = k;
    int tie_ok = 1;
    for (int k = 0; k < 2; k++) {
        st->tie_joint[k] = rb_model_find_joint(m, st->tie_rod[k]);
        st->tie_force[k] = -1;
        for (int f = 0; st->tie_joint[k] < 0 && st->tie_spring[k][0] && f < m->nforce; f++)
            if (!strcmp(m->force[f].name, st->tie_spring[k])) st->tie_force[k] = f;
        tie_ok &= st->tie_joint[k] >= 0 || st->tie_force[k] >= 0;
    }
    if (st->rack_body < 0 || st->chassis_body < 0 || st->force_input < 0 || !tie_ok)
        return rb_error_set(err, m->source, st->line, st->col,
                            "steering: the compiled model lacks the steering system's parts");
    v3_sub(st->rack0, m->body[st->rack_body].r0, m->body[st->chassis_body].r0);
    st->p.m_rack = m->body[st->rack_body].mass;
    return 0;
}

void rb_car_steering_rack(const rb_model *m, const rb_car_steering *st, rb_data *d,
                          rb_steer_rack *rk)
{
    int c = st->chassis_body, b = st->rack_body;
    const double *Rc = d->R + 9 * c, *pc = d->pos + 3 * c, *pb = d->pos + 3 * b;
    double dp[3], loc[3], ax[3], w[3], vrel[3];
    v3_sub(dp, pb, pc);
    m3_tmulv(loc, Rc, dp);
    v3_sub(loc, loc, st->rack0);
    rk->x = v3_dot(loc, st->axis);
    m3_mulv(ax, Rc, st->axis);
    /* the rack's velocity relative to the chassis point it is at */
    v3_cross(w, d->omega + 3 * c, dp);
    v3_sub(vrel, d->vel + 3 * b, d->vel + 3 * c);
    v3_sub(vrel, vrel, w);
    rk->v = v3_dot(vrel, ax);
    /* the tie rods' forces on the rack: the joints' constraint forces (reaction: on each
     * joint's body j), or the springs' */
    double F = 0.0;
    for (int k = 0; k < 2; k++) {
        if (st->tie_joint[k] >= 0) {
            const rb_joint *J = &m->joint[st->tie_joint[k]];
            double s = J->bj == b ? 1.0 : -1.0;
            F += s * v3_dot(d->reaction + 6 * st->tie_joint[k], ax);
        } else {
            double fi[3];
            rb_force_tsda(m, d, st->tie_force[k], d->t, fi);
            F += (m->force[st->tie_force[k]].bi == b ? 1.0 : -1.0) * v3_dot(fi, ax);
        }
    }
    rk->force = F;
    rk->speed = v3_norm(d->vel + 3 * c);
}
