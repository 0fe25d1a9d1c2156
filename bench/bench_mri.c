/* bench_mri.c: what SUNDIALS 6.4.1's multirate MRIStep costs and allows at the car's state size
 * (issue 18, docs/performance.md "Multirate: measured, not landed").
 *
 * Trivial right-hand sides (ydot = -1e-3 y, about 0.1 us for the whole vector), so that every
 * figure is the integrator's own work per 1 ms slow step, in thread CPU time (a loaded machine
 * preempts the thread; CPU time leaves that out):
 *   1. MRIStep with each explicit slow coupling and ARKStep as the fast integrator (Heun-Euler,
 *      fixed fast step H / N), N fast steps per slow step;
 *   2. MRIStep with a custom inner stepper that only applies the forcing (MRIStepInnerStepper_
 *      AddForcing into one vector and an axpy per substep): the floor of any inner stepper that
 *      works on whole N_Vectors;
 *   3. the engine's single-rate fixed step for comparison: rb_erk (ERKStep with the engine's
 *      linear combination) with rkc2 at 9 stages, the bushing car's table;
 *   4. the real stability interval of each explicit coupling with the whole problem slow
 *      (y' = lambda y, the inner stepper integrating the forcing with 200 substeps), against
 *      rkc2's beta(s).
 * Usage: bench_mri [--steps N] [--n N]. */
#include "rb.h"
#include "rb_integrator.h"
#include "rb_opt.h"

#include <arkode/arkode_arkstep.h>
#include <arkode/arkode_mristep.h>
#include <math.h>
#include <nvector/nvector_serial.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static const double H = 1e-3; /* the slow step: one 1 kHz tick */
static long nslow, nfast;
static double lambda = -1e-3; /* of the trivial right-hand sides */

static double cpu_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static int f_slow(realtype t, N_Vector y, N_Vector yd, void *u)
{
    (void)t, (void)u;
    nslow++;
    const double *a = N_VGetArrayPointer(y);
    double *b = N_VGetArrayPointer(yd);
    for (long i = 0; i < N_VGetLength(y); i++)
        b[i] = lambda * a[i];
    return 0;
}

static int f_fast(realtype t, N_Vector y, N_Vector yd, void *u)
{
    (void)t, (void)u, (void)y;
    nfast++;
    N_VConst(0.0, yd);
    return 0;
}

static int f_erk(double t, const double *y, double *yd, void *u)
{
    (void)t;
    const int n = *(const int *)u;
    for (int i = 0; i < n; i++)
        yd[i] = -1e-3 * y[i];
    return 0;
}

/* the custom inner stepper: content = the substep count and a work vector */
typedef struct inner {
    int nsub;
    N_Vector tmp;
} inner;

static int inner_evolve(MRIStepInnerStepper s, realtype t0, realtype tout, N_Vector y)
{
    void *c;
    MRIStepInnerStepper_GetContent(s, &c);
    inner *in = c;
    double h = (tout - t0) / (in->nsub > 0 ? in->nsub : 1);
    for (int k = 0; k < in->nsub; k++) {
        N_VConst(0.0, in->tmp);
        MRIStepInnerStepper_AddForcing(s, t0 + k * h, in->tmp);
        N_VLinearSum(1.0, y, h, in->tmp, y);
        nfast++;
    }
    return 0;
}

static int inner_fullrhs(MRIStepInnerStepper s, realtype t, N_Vector y, N_Vector f, int mode)
{
    (void)s, (void)t, (void)y, (void)mode;
    N_VConst(0.0, f);
    return 0;
}

static int inner_reset(MRIStepInnerStepper s, realtype t, N_Vector y)
{
    (void)s, (void)t, (void)y;
    return 0;
}

/* One MRIStep run: nfast_steps > 0 with ARKStep inside (fast step H / nfast_steps), or a custom
 * inner stepper with `custom` substeps per stage interval (custom >= 0). CPU us per slow step,
 * or -1 on failure; *slow and *fast: right-hand sides (or substeps) per slow step. */
static double mri_run(SUNContext ctx, int n, int coupling, int nfast_steps, int custom, int steps,
                      double *slow, double *fast, double *y_end)
{
    N_Vector y = N_VNew_Serial(n, ctx);
    N_VConst(1.0, y);
    void *ark = NULL, *mem = NULL;
    MRIStepInnerStepper st = NULL;
    inner in = {custom, NULL};
    int ok = 1;
    if (custom < 0) {
        ark = ARKStepCreate(f_fast, NULL, 0.0, y, ctx);
        ok = ark && !ARKStepSetTableNum(ark, -1, ARKODE_HEUN_EULER_2_1_2) &&
             !ARKStepSetFixedStep(ark, H / nfast_steps) &&
             !ARKStepCreateMRIStepInnerStepper(ark, &st);
    } else {
        in.tmp = N_VClone(y);
        ok = !MRIStepInnerStepper_Create(ctx, &st) && !MRIStepInnerStepper_SetContent(st, &in) &&
             !MRIStepInnerStepper_SetEvolveFn(st, inner_evolve) &&
             !MRIStepInnerStepper_SetFullRhsFn(st, inner_fullrhs) &&
             !MRIStepInnerStepper_SetResetFn(st, inner_reset);
    }
    MRIStepCoupling C = ok ? MRIStepCoupling_LoadTable(coupling) : NULL;
    if (ok && C) mem = MRIStepCreate(f_slow, NULL, 0.0, y, st, ctx);
    ok = ok && C && mem && !MRIStepSetCoupling(mem, C) && !MRIStepSetFixedStep(mem, H);
    double us = -1, t = 0;
    if (ok) {
        nslow = nfast = 0;
        double t0 = cpu_now();
        for (int k = 0; k < steps && ok; k++)
            ok = MRIStepEvolve(mem, t + H, y, &t, ARK_ONE_STEP) >= 0;
        us = ok ? 1e6 * (cpu_now() - t0) / steps : -1;
        *slow = (double)nslow / steps, *fast = (double)nfast / steps;
        *y_end = NV_Ith_S(y, 0);
    }
    if (mem) MRIStepFree(&mem);
    if (ark) ARKStepFree(&ark);
    if (st) MRIStepInnerStepper_Free(&st);
    if (C) MRIStepCoupling_Free(C);
    if (in.tmp) N_VDestroy(in.tmp);
    N_VDestroy(y);
    return us;
}

/* 1 when y' = -(z / H) y grows (or fails) over 400 slow steps of the coupling, all slow. */
static int mri_grows(SUNContext ctx, int coupling, double z)
{
    N_Vector y = N_VNew_Serial(1, ctx);
    NV_Ith_S(y, 0) = 1.0;
    lambda = -z / H;
    void *ark = ARKStepCreate(f_fast, NULL, 0.0, y, ctx), *mem = NULL;
    MRIStepInnerStepper st = NULL;
    MRIStepCoupling C = MRIStepCoupling_LoadTable(coupling);
    int bad = !ark || ARKStepSetTableNum(ark, -1, ARKODE_ZONNEVELD_5_3_4) ||
              ARKStepSetFixedStep(ark, H / 200) || ARKStepCreateMRIStepInnerStepper(ark, &st) ||
              !C || !(mem = MRIStepCreate(f_slow, NULL, 0.0, y, st, ctx)) ||
              MRIStepSetCoupling(mem, C) || MRIStepSetFixedStep(mem, H);
    double t = 0;
    for (int k = 0; k < 400 && !bad; k++)
        bad = MRIStepEvolve(mem, t + H, y, &t, ARK_ONE_STEP) < 0 || !(fabs(NV_Ith_S(y, 0)) <= 1.0);
    if (mem) MRIStepFree(&mem);
    if (ark) ARKStepFree(&ark);
    if (st) MRIStepInnerStepper_Free(&st);
    if (C) MRIStepCoupling_Free(C);
    N_VDestroy(y);
    lambda = -1e-3;
    return bad;
}

static double mri_interval(SUNContext ctx, int coupling)
{
    double lo = 0.1, hi = 0.1;
    while (!mri_grows(ctx, coupling, hi) && hi < 1e3)
        lo = hi, hi *= 1.5;
    for (int k = 0; k < 40; k++) {
        double mid = 0.5 * (lo + hi);
        if (mri_grows(ctx, coupling, mid))
            hi = mid;
        else
            lo = mid;
    }
    return lo;
}

int main(int argc, char **argv)
{
    int steps = 2000, n = 230;
    const rb_opt opts[] = {
        RB_INT("steps", 0, &steps, "N", "1 ms slow steps timed per case (default 2000)", 1,
               100000000),
        RB_INT("n", 0, &n, "N",
               "state size (default 230, about the paper car's: 17 bodies x 13 and the tire "
               "states)",
               1, 1000000),
        RB_OPT_END};
    const rb_opt_prog prog = {
        .name = "bench_mri",
        .usage = "[options]",
        .about = "SUNDIALS MRIStep's own cost per 1 ms slow step at the car's state size, and the "
                 "real stability\ninterval of its explicit slow couplings (issue 18).",
        .footer = "Exit status: 0 done, 1 a case failed, 2 bad options.",
        .min_pos = 0,
        .max_pos = 0};
    int pos = rb_opt_parse(&prog, opts, argc, argv);
    if (pos < 0) return RB_OPT_EXIT(pos);
    SUNContext ctx;
    if (SUNContext_Create(NULL, &ctx)) return 1;
    const struct {
        int id;
        const char *name;
    } cpl[] = {{ARKODE_MIS_KW3, "mis_kw3"},
               {ARKODE_MRI_GARK_ERK33a, "mri_gark_erk33a"},
               {ARKODE_MRI_GARK_ERK45a, "mri_gark_erk45a"}};
    const int ncpl = (int)(sizeof cpl / sizeof cpl[0]);
    printf("MRIStep (SUNDIALS %s), n = %d, slow step 1 ms, trivial right-hand sides; thread CPU "
           "time\n",
           SUNDIALS_VERSION, n);
    printf("%-16s %-28s %10s %10s %12s\n", "coupling", "fast integrator", "slow rhs", "fast",
           "us per step");
    int fail = 0;
    /* per coupling: ARKStep inside at H/8, H/16, H/32, then the custom stepper at 0, 1, 4, 8
     * substeps per stage interval */
    const int nfast_steps[7] = {8, 16, 32, 0, 0, 0, 0}, ncustom[7] = {-1, -1, -1, 0, 1, 4, 8};
    for (int c = 0; c < ncpl; c++)
        for (int k = 0; k < 7; k++) {
            char what[40];
            if (ncustom[k] < 0)
                snprintf(what, sizeof what, "arkstep heun_euler H/%d", nfast_steps[k]);
            else
                snprintf(what, sizeof what, "custom, %d substeps/stage", ncustom[k]);
            double s = 0, f = 0, ye = 0;
            double us = mri_run(ctx, n, cpl[c].id, nfast_steps[k], ncustom[k], steps, &s, &f, &ye);
            if (us < 0) {
                fail = 1;
                printf("%-16s %-28s failed\n", cpl[c].name, what);
            } else {
                printf("%-16s %-28s %10.2f %10.1f %12.2f\n", cpl[c].name, what, s, f, us);
            }
        }
    /* the engine's single-rate step with the bushing car's table, on the same vector size */
    double *y = malloc(sizeof(double) * (size_t)n);
    for (int i = 0; i < n; i++)
        y[i] = 1.0;
    rb_error err;
    rb_erk *e = rb_erk_create(n, y, 0.0, "rkc2", 9, H, f_erk, NULL, &n, &err);
    if (!e) {
        fprintf(stderr, "bench_mri: %s\n", err.msg);
        return 1;
    }
    double t = 0, t0 = cpu_now();
    long r0 = rb_erk_nrhs(e);
    for (int k = 0; k < steps; k++)
        if (rb_erk_step(e, H, &t)) return 1;
    printf("%-16s %-28s %10.2f %10s %12.2f\n", "(single rate)", "rb_erk rkc2 9 stages",
           (double)(rb_erk_nrhs(e) - r0) / steps, "-", 1e6 * (cpu_now() - t0) / steps);
    rb_erk_free(e);
    free(y);
    printf("\nreal stability interval with everything slow (|h lambda| on the negative axis):\n");
    for (int c = 0; c < ncpl; c++)
        printf("  %-16s %.3f\n", cpl[c].name, mri_interval(ctx, cpl[c].id));
    for (int s = 3; s <= 10; s++) {
        ARKodeButcherTable B;
        if (rb_table_create("rkc2", s, &B, &err)) return 1;
        printf("  rkc2 %2d stages  %.3f\n", s, rb_table_real_stability(B));
        ARKodeButcherTable_Free(B);
    }
    SUNContext_Free(&ctx);
    return fail;
}
