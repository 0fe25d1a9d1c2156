/* bench_mujoco: MuJoCo's side of issue 18's work-precision comparison (docs/performance.md,
 * "MuJoCo on an MJCF model of the car"). Built only when CMake finds Debian's libmujoco-dev
 * (mujoco/mujoco.h, libmujoco); bench/bench_accuracy.py runs it when it is there.
 *
 *   bench_mujoco ROOT OUTDIR [--quick] [--variants ideal,bushing] [--duration T]
 *
 * For each variant the paper car is opened as rtbush-batch opens it (config/scenarios/
 * lane_change_90.yaml through the loader and server/car: the model, its settled start at 90
 * km/h, the input history), written as MJCF (bench/mjcf/mjcf_car.c) to
 * OUTDIR/paper_car_<variant>.xml and loaded into MuJoCo. The tires are the engine's own
 * rb_tire_eval on each wheel's MuJoCo state, applied through mjcb_control as xfrc_applied; the
 * steering input moves the rack through a joint equality whose reference the callback sets from
 * the scenario's input at d->time (every stage of RK4); the drive torque likewise. Then the
 * lane change for T s (10; --quick 3) with each integrator (Euler, RK4) at several timesteps and
 * the reference (RK4 at 0.05 ms): the chassis CoM x, y and the front road-wheel angles
 * (steer_fl, steer_fr as rb_car_outputs: the tire heading about the chassis z) every 10 ms to
 * OUTDIR/mj_<variant>_<integrator>_<dt us>.csv and, per run, the thread CPU time of the stepping
 * loop per simulated second, to OUTDIR/mujoco.json. bench_accuracy.py computes the deviations. */
#include <errno.h>
#include <math.h>
#include <mujoco/mujoco.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

#include "mjcf/mjcf_car.h"
#include "rb_car.h"

#define EVERY_S 0.01 /* trajectory rows (s) */

typedef struct sim {
    const rb_model *rm;
    rb_run *run;
    mjcf_info info;
    int tire_b[MJCF_MAX_TIRE];
    rb_tire_params tp[MJCF_MAX_TIRE];
    int drive_i[MJCF_MAX_DRIVE], drive_j[MJCF_MAX_DRIVE];
    int eq_steer;
    double steer0;
    double heading[MJCF_MAX_TIRE][3]; /* the tires' x_c at the last callback (world) */
    int front[2];                     /* the tires on wheel_front_r (FL), wheel_front_l (FR) */
} sim;

static sim g_sim;    /* the callback's context (mjcb_control has none) */
static long g_calls; /* callback calls (the runs print them per step) */

static void die(const char *what, const char *msg)
{
    fprintf(stderr, "bench_mujoco: %s: %s\n", what, msg);
    exit(1);
}

/* MuJoCo's warnings (a diverging run) to stderr, not to MUJOCO_LOG.TXT in the working directory */
static void warning(const char *msg)
{
    fprintf(stderr, "bench_mujoco: MuJoCo: %s\n", msg);
}

static double thread_cpu(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static void mat_vec(const mjtNum *R, const double *v, double *o)
{
    for (int i = 0; i < 3; i++)
        o[i] = R[3 * i] * v[0] + R[3 * i + 1] * v[1] + R[3 * i + 2] * v[2];
}

/* the scenario's inputs at t: steering-wheel angle and drive torque (rb_run_set_inputs) */
static void inputs(double t, double *steer, double *drive)
{
    double v[4], rate[4];
    rb_inputs_at(&g_sim.run->in, t, v, rate);
    *steer = v[0];
    *drive = v[3] + v[1] * g_sim.run->sc.max_drive_torque;
}

/* mjcb_control: the project's tires and drive torques as xfrc_applied, the rack's reference */
static void control(const mjModel *m, mjData *d)
{
    sim *s = &g_sim;
    g_calls++;
    const rb_model *rm = s->rm;
    double steer, drive;
    inputs(d->time, &steer, &drive);
    ((mjModel *)m)->eq_data[s->eq_steer * mjNEQDATA] = s->info.rack_gain * (steer - s->steer0);
    mju_zero(d->xfrc_applied, 6 * m->nbody);
    for (int k = 0; k < s->info.ntire; k++) {
        const rb_force *f = &rm->force[s->info.tire_force[k]];
        int b = s->tire_b[k];
        const mjtNum *R = d->xmat + 9 * b;
        double C[3], arm[3], a[3], vC[3], vel[6], wxr[3];
        mat_vec(R, f->si, arm);
        for (int i = 0; i < 3; i++)
            C[i] = d->xpos[3 * b + i] + arm[i];
        mat_vec(R, f->ai, a);
        mj_objectVelocity(m, d, mjOBJ_BODY, b, vel, 0); /* [angular, linear] world, at xpos */
        mju_cross(wxr, vel, arm);
        for (int i = 0; i < 3; i++)
            vC[i] = vel[3 + i] + wxr[i];
        rb_tire_out o;
        rb_tire_eval(&s->tp[k], &rm->road, C, a, vC, vel, &o);
        memcpy(s->heading[k], o.heading, sizeof o.heading);
        double t[3];
        mju_cross(t, arm, o.force);
        for (int i = 0; i < 3; i++) {
            d->xfrc_applied[6 * b + i] += o.force[i];
            d->xfrc_applied[6 * b + 3 + i] += o.moment[i] + t[i];
        }
    }
    for (int k = 0; k < s->info.ndrive; k++) { /* RSDA actuator: T = -actuator u on i about w */
        const rb_force *f = &rm->force[s->info.drive_force[k]];
        double us = f->drive.a[0] + f->drive.a[1] * drive, w[3];
        mat_vec(d->xmat + 9 * s->drive_i[k], f->ai, w);
        for (int i = 0; i < 3; i++) {
            d->xfrc_applied[6 * s->drive_i[k] + 3 + i] += -f->actuator * us * w[i];
            if (s->drive_j[k] > 0)
                d->xfrc_applied[6 * s->drive_j[k] + 3 + i] -= -f->actuator * us * w[i];
        }
    }
}

/* rtbush body of MuJoCo body b (the rack moves with the chassis) */
static int rb_of(const mjModel *m, int b)
{
    const char *n = mj_id2name(m, mjOBJ_BODY, b);
    int k = rb_model_find_body(g_sim.rm, n);
    return k >= 0 ? k : rb_model_find_body(g_sim.rm, "chassis");
}

/* world velocity of the point x of rtbush body k at state y */
static void rb_point_vel(const rb_model *rm, const double *y, int k, const double *x, double *v,
                         double *w)
{
    const double *r = y + 7 * k, *p = r + 3, *vc = y + rm->nq + 6 * k, *wl = vc + 3;
    double e0 = p[0], e1 = p[1], e2 = p[2], e3 = p[3],
           n = sqrt(e0 * e0 + e1 * e1 + e2 * e2 + e3 * e3);
    e0 /= n, e1 /= n, e2 /= n, e3 /= n;
    double R[9] = {
        1 - 2 * (e2 * e2 + e3 * e3), 2 * (e1 * e2 - e0 * e3),     2 * (e1 * e3 + e0 * e2),
        2 * (e1 * e2 + e0 * e3),     1 - 2 * (e1 * e1 + e3 * e3), 2 * (e2 * e3 - e0 * e1),
        2 * (e1 * e3 - e0 * e2),     2 * (e2 * e3 + e0 * e1),     1 - 2 * (e1 * e1 + e2 * e2)};
    mat_vec(R, wl, w);
    double d[3] = {x[0] - r[0], x[1] - r[1], x[2] - r[2]}, wxd[3];
    mju_cross(wxd, w, d);
    for (int i = 0; i < 3; i++)
        v[i] = vc[i] + wxd[i];
}

/* MuJoCo's qvel from rtbush's body velocities at the settled start (MJ7): each joint's rate is
 * the relative motion of its body and its parent projected on it. Returns the largest
 * difference of a body's CoM velocity in MuJoCo from rtbush's (m/s). */
static double set_state(const mjModel *m, mjData *d, const double *y)
{
    const rb_model *rm = g_sim.rm;
    mj_resetData(m, d);
    mj_kinematics(m, d);
    for (int j = 0; j < m->njnt; j++) {
        int b = m->jnt_bodyid[j], p = m->body_parentid[b], kb = rb_of(m, b);
        int a = m->jnt_dofadr[j];
        double vb[3], wb[3], vp[3] = {0, 0, 0}, wp[3] = {0, 0, 0};
        const double *x = d->xanchor + 3 * j, *ax = d->xaxis + 3 * j;
        rb_point_vel(rm, y, kb, x, vb, wb);
        if (p > 0) rb_point_vel(rm, y, rb_of(m, p), x, vp, wp);
        switch (m->jnt_type[j]) {
        case mjJNT_FREE:
            for (int i = 0; i < 3; i++)
                d->qvel[a + i] = y[rm->nq + 6 * kb + i];
            for (int i = 0; i < 3; i++)
                d->qvel[a + 3 + i] = y[rm->nq + 6 * kb + 3 + i];
            break;
        case mjJNT_BALL: {
            double dw[3] = {wb[0] - wp[0], wb[1] - wp[1], wb[2] - wp[2]};
            mju_mulMatTVec(d->qvel + a, d->xmat + 9 * b, dw, 3, 3);
            break;
        }
        case mjJNT_SLIDE:
            d->qvel[a] =
                (vb[0] - vp[0]) * ax[0] + (vb[1] - vp[1]) * ax[1] + (vb[2] - vp[2]) * ax[2];
            if (!strcmp(mj_id2name(m, mjOBJ_JOINT, j), "rack")) d->qvel[a] = 0;
            break;
        case mjJNT_HINGE:
            d->qvel[a] =
                (wb[0] - wp[0]) * ax[0] + (wb[1] - wp[1]) * ax[1] + (wb[2] - wp[2]) * ax[2];
            break;
        }
    }
    mj_forward(m, d);
    double err = 0;
    for (int b = 1; b < m->nbody; b++) {
        double vel[6], v[3], w[3];
        mj_objectVelocity(m, d, mjOBJ_BODY, b, vel, 0);
        rb_point_vel(rm, y, rb_of(m, b), d->xpos + 3 * b, v, w);
        for (int i = 0; i < 3; i++)
            err = fmax(err, fabs(vel[3 + i] - v[i]));
    }
    return err;
}

/* road-wheel angle of a front tire: its heading about the chassis z, as rb_car_outputs (rad) */
static double road_wheel(const mjData *d, int k)
{
    double hb[3];
    mju_mulMatTVec(hb, d->xmat + 9, g_sim.heading[g_sim.front[k]], 3, 3);
    return atan2(hb[1], hb[0]);
}

typedef struct result {
    int diverged;
    double cost, t_end, mean_iter, mean_efc, calls; /* calls: callback calls per step */
    long steps;
} result;

static result run(const mjModel *m, mjData *d, const double *y, double T, const char *csv)
{
    result r = {0};
    set_state(m, d, y);
    long n = lround(T / m->opt.timestep), every = lround(EVERY_S / m->opt.timestep);
    long nrow = n / every + 1;
    enum { NC = 5 }; /* t, x, y, steer_fl, steer_fr */
    double *buf = malloc(NC * (size_t)nrow * sizeof *buf);
    if (!buf) die("run", "out of memory");
    long row = 0;
    double iters = 0, efc = 0;
    buf[0] = d->time, buf[1] = d->qpos[0], buf[2] = d->qpos[1];
    buf[3] = road_wheel(d, 0), buf[4] = road_wheel(d, 1);
    row = 1;
    g_calls = 0;
    double c0 = thread_cpu();
    for (long k = 1; k <= n; k++) {
        /* the rack's reference at the step's start: MuJoCo builds the constraint rows before it
         * calls mjcb_control, so without this the reference would be the previous call's (MJ6) */
        double steer, drive;
        inputs(d->time, &steer, &drive);
        ((mjModel *)m)->eq_data[g_sim.eq_steer * mjNEQDATA] =
            g_sim.info.rack_gain * (steer - g_sim.steer0);
        mj_step(m, d);
        iters += d->solver_iter;
        efc += d->nefc;
        if (k % every == 0) {
            double *b = buf + NC * row;
            b[0] = k * m->opt.timestep, b[1] = d->qpos[0], b[2] = d->qpos[1];
            b[3] = road_wheel(d, 0), b[4] = road_wheel(d, 1);
            row++;
            if (!isfinite(d->qpos[0]) || !isfinite(d->qpos[1]) ||
                d->warning[mjWARN_BADQACC].number > 0 || d->warning[mjWARN_BADQPOS].number > 0 ||
                d->warning[mjWARN_BADQVEL].number > 0 || fabs(d->qpos[1]) > 100) {
                r.diverged = 1;
                r.steps = k;
                break;
            }
        }
        r.steps = k;
    }
    r.cost = (thread_cpu() - c0) / (r.steps * m->opt.timestep);
    r.t_end = r.steps * m->opt.timestep;
    r.mean_iter = iters / r.steps;
    r.mean_efc = efc / r.steps;
    r.calls = (double)g_calls / r.steps;
    FILE *f = fopen(csv, "w");
    if (!f) die(csv, strerror(errno));
    fprintf(f, "t,x,y,steer_fl,steer_fr\n");
    for (long i = 0; i < row; i++) {
        const double *b = buf + NC * i;
        fprintf(f, "%.6f,%.9f,%.9f,%.9g,%.9g\n", b[0], b[1], b[2], b[3], b[4]);
    }
    fclose(f);
    free(buf);
    return r;
}

int main(int argc, char **argv)
{
    if (argc < 3) {
        fprintf(stderr, "usage: bench_mujoco ROOT OUTDIR [--quick] [--variants ideal,bushing] "
                        "[--duration T] [--solref T] [--solimp D] [--top-mount-bushing] "
                        "[--one euler|rk4:DT]\n");
        return 2;
    }
    const char *root = argv[1], *out = argv[2];
    int quick = 0;
    double T = 10.0;
    char variants[128] = "ideal,bushing";
    double solref = 0, one_dt = 0; /* --solref T: the equalities' time constant; --one INTEG:DT */
    double solimp = 0;             /* --solimp D: their impedance d0 = d_width = D */
    int top_mount = 0;             /* --top-mount-bushing: MJ3's sprung top mount */
    int one_rk4 = 0;
    for (int i = 3; i < argc; i++) {
        if (!strcmp(argv[i], "--quick"))
            quick = 1, T = 3.0;
        else if (!strcmp(argv[i], "--variants") && i + 1 < argc)
            snprintf(variants, sizeof variants, "%s", argv[++i]);
        else if (!strcmp(argv[i], "--solref") && i + 1 < argc)
            solref = atof(argv[++i]);
        else if (!strcmp(argv[i], "--top-mount-bushing"))
            top_mount = 1;
        else if (!strcmp(argv[i], "--solimp") && i + 1 < argc)
            solimp = atof(argv[++i]);
        else if (!strcmp(argv[i], "--one") && i + 1 < argc) {
            const char *a = argv[++i];
            one_rk4 = !strncmp(a, "rk4:", 4);
            one_dt = atof(strchr(a, ':') ? strchr(a, ':') + 1 : a);
        } else if (!strcmp(argv[i], "--duration") && i + 1 < argc)
            T = atof(argv[++i]);
        else
            die(argv[i], "unknown option");
    }
    mju_user_warning = warning;
    mkdir(out, 0777);
    char jpath[1200];
    snprintf(jpath, sizeof jpath, "%s/mujoco.json", out);
    FILE *js = fopen(jpath, "w");
    if (!js) die(jpath, strerror(errno));
    fprintf(js, "{\"mujoco_version\": %d, \"duration_s\": %g, \"csv_every_s\": %g, \"variants\": {",
            mj_version(), T, EVERY_S);
    const double steps_full[] = {1e-3, 5e-4, 2.5e-4}, steps_quick[] = {1e-3, 5e-4};
    const double *steps = quick ? steps_quick : steps_full;
    int nsteps = quick ? 2 : 3;
    const double ref_dt = 5e-5;
    int first_v = 1;
    for (char *v = strtok(variants, ","); v; v = strtok(NULL, ",")) {
        char path[1200];
        snprintf(path, sizeof path, "%s/config/scenarios/lane_change_90.yaml", root);
        rb_run *rr = calloc(1, sizeof *rr);
        rb_run_opts o = rb_run_opts_default();
        o.variant = v;
        rb_error e;
        if (rb_run_open(rr, path, &o, &e)) die(v, e.msg);
        memset(&g_sim, 0, sizeof g_sim);
        g_sim.rm = rr->m;
        g_sim.run = rr;
        mjcf_opts mo = mjcf_opts_default();
        mo.variant = v;
        if (solref > 0) mo.eq_timeconst = solref;
        if (solimp > 0) mo.eq_imp[0] = mo.eq_imp[1] = solimp;
        mo.top_mount_bushing = top_mount;
        char xml[1200], msg[512];
        snprintf(xml, sizeof xml, "%s/paper_car_%s.xml", out, v);
        FILE *f = fopen(xml, "w");
        if (!f) die(xml, strerror(errno));
        if (mjcf_car_write(rr->m, rr->d->y, &mo, f, &g_sim.info, msg, sizeof msg)) die(v, msg);
        fclose(f);
        char lerr[1000] = "";
        mjModel *m = mj_loadXML(xml, NULL, lerr, sizeof lerr);
        if (!m) die(xml, lerr);
        mjData *d = mj_makeData(m);
        for (int k = 0; k < g_sim.info.ntire; k++) {
            g_sim.tire_b[k] = mj_name2id(m, mjOBJ_BODY, g_sim.info.tire_body[k]);
            g_sim.tp[k] = rr->m->force[g_sim.info.tire_force[k]].tire;
            if (g_sim.tp[k].mass <= 0)
                g_sim.tp[k].mass = rr->m->body[rr->m->force[g_sim.info.tire_force[k]].bi].mass;
        }
        for (int k = 0; k < g_sim.info.ndrive; k++) {
            g_sim.drive_i[k] = mj_name2id(m, mjOBJ_BODY, g_sim.info.drive_body_i[k]);
            g_sim.drive_j[k] = mj_name2id(m, mjOBJ_BODY, g_sim.info.drive_body_j[k]);
        }
        g_sim.eq_steer = mj_name2id(m, mjOBJ_EQUALITY, "steer");
        for (int k = 0; k < g_sim.info.ntire; k++) { /* FL is the paper's right (rb_car.h) */
            if (!strcmp(g_sim.info.tire_body[k], "wheel_front_r")) g_sim.front[0] = k;
            if (!strcmp(g_sim.info.tire_body[k], "wheel_front_l")) g_sim.front[1] = k;
        }
        double dr;
        inputs(0.0, &g_sim.steer0, &dr);
        mjcb_control = control;
        double verr = set_state(m, d, rr->d->y);
        printf("mujoco %s: %s: %d bodies, %d dof, %d equalities (%d constraint rows at the start), "
               "mass %.3f kg; qvel from rtbush's start: CoM velocities within %.2g m/s; coaxial "
               "springs within %.2g mm of their slides\n",
               v, xml, m->nbody - 1, m->nv, m->neq, d->nefc, g_sim.info.total_mass, verr,
               1e3 * g_sim.info.max_coaxial_offset);
        fprintf(js,
                "%s\"%s\": {\"mjcf\": \"%s\", \"bodies\": %d, \"dof\": %d, \"equalities\": %d, "
                "\"constraint_rows\": %d, \"mass_kg\": %.6f, \"qvel_error_m_s\": %.3g, "
                "\"eq_solref\": [%g, %g], \"eq_solimp\": [%g, %g, %g], \"runs\": [",
                first_v ? "" : ", ", v, xml, m->nbody - 1, m->nv, m->neq, d->nefc,
                g_sim.info.total_mass, verr, mo.eq_timeconst, mo.eq_dampratio, mo.eq_imp[0],
                mo.eq_imp[1], mo.eq_imp[2]);
        first_v = 0;
        int first_r = 1;
        for (int integ = -1; integ < 2; integ++) {
            int ns = integ < 0 ? 1 : nsteps;
            if (one_dt > 0) ns = integ == 0 ? 1 : 0; /* --one: that run alone */
            for (int s = 0; s < ns; s++) {
                int rk4 = integ < 0 ? 1 : integ;
                double dt = integ < 0 ? ref_dt : steps[s];
                if (one_dt > 0) rk4 = one_rk4, dt = one_dt;
                m->opt.integrator = rk4 ? mjINT_RK4 : mjINT_EULER;
                m->opt.timestep = dt;
                char csv[1300];
                snprintf(csv, sizeof csv, "%s/mj_%s_%s_%ldus.csv", out, v, rk4 ? "rk4" : "euler",
                         lround(dt * 1e6));
                result r = run(m, d, rr->d->y, T, csv);
                printf(
                    "mujoco %-8s %-5s dt %6.3f ms%s: %8.2f ms CPU per simulated s (%5.1f x real), "
                    "%.1f solver iterations, %.0f constraint rows, %.0f callbacks per step%s\n",
                    v, rk4 ? "RK4" : "Euler", 1e3 * dt, integ < 0 ? " (reference)" : "",
                    1e3 * r.cost, 1.0 / r.cost, r.mean_iter, r.mean_efc, r.calls,
                    r.diverged ? " DIVERGED" : "");
                fprintf(js,
                        "%s{\"integrator\": \"%s\", \"timestep_s\": %g, \"reference\": %s, "
                        "\"csv\": \"%s\", \"cost_per_sim_s\": %.6g, \"real_time_factor\": %.4g, "
                        "\"diverged\": %s, \"t_end\": %.6g, \"solver_iterations\": %.3g, "
                        "\"constraint_rows\": %.4g}",
                        first_r ? "" : ", ", rk4 ? "rk4" : "euler", dt,
                        integ < 0 ? "true" : "false", csv, r.cost, 1.0 / r.cost,
                        r.diverged ? "true" : "false", r.t_end, r.mean_iter, r.mean_efc);
                first_r = 0;
                fflush(stdout);
            }
        }
        fprintf(js, "]}");
        mjcb_control = NULL;
        mj_deleteData(d);
        mj_deleteModel(m);
        rb_run_close(rr);
        free(rr);
    }
    fprintf(js, "}}\n");
    fclose(js);
    return 0;
}
