/* rtbush-run: load a model file, check its stable step, integrate it tick by tick with the
 * fixed-step integrator and report what happened (timing, energy, bushing loads, drift).
 * Optionally compares the end state with the variable-step reference integrator. Options:
 * rb_opt.h (--duration S is the simulated time; --time S, its old name, still works). */
#include "rb.h"
#include "rb_load.h"
#include "rb_cli.h"
#include "rb_car.h"
#include "rb_file.h"
#include "rb_opt.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

/* An early exit after the model and its data were made: everything released (the sanitizer
 * build's leak check runs the error paths too), rc returned. */
static int quit(rb_model *m, rb_data *d, FILE *out, int rc)
{
    if (out) fclose(out);
    rb_data_free(d);
    rb_model_free(m);
    return rc;
}

int main(int argc, char **argv)
{
    setvbuf(stdout, NULL, _IOLBF, 0);
    const char *csv = NULL, *table = NULL, *variant = NULL;
    double tend = 2.0, dt = -1.0;
    int substeps = -1, stages = -1, reference = 0;
    const rb_opt opts[] = {
        RB_POSNUM("duration", 0, &tend, "S", "simulated seconds (default 2, at most 1e6)",
                  RB_MAX_DURATION_S),
        RB_POSNUM("time", 0, &tend, "S", "the same as --duration", RB_MAX_DURATION_S),
        RB_STR("variant", 0, &variant, "NAME", "model variant (files that declare variants)"),
        RB_STR("table", 0, &table, "NAME", "integrator table (default: the model file's)"),
        RB_POSNUM("dt", 0, &dt, "H", "tick length in s (default: the model file's)", 10.0),
        RB_INT_AUTO("substeps", 0, &substeps, "N|auto", "substeps per tick (default: the file's)",
                    1, 100000),
        RB_INT_AUTO("stages", 0, &stages, "S|auto", "stages of an rkc table (default: the file's)",
                    1, 100000),
        RB_STR("csv", 0, &csv, "FILE", "write a time history (one row per tick)"),
        RB_FLAG("reference", 0, &reference,
                "also integrate with the variable-step reference and compare"),
        RB_OPT_END};
    const rb_opt_prog prog = {
        .name = "rtbush-run",
        .usage = "[options] MODEL.yaml",
        .about = "Load a model file, check its stable step, integrate it tick by tick with the\n"
                 "fixed-step integrator and report timing, energy, bushing loads and drift.",
        .footer = "Exit status: 0 ok; 1 a bad model, or the CSV could not be written in full\n"
                  "(e.g. a full disk: the message names the file); 2 a usage error; 3 a step\n"
                  "failed. The tick-time percentiles are taken over at most 10 million ticks\n"
                  "(evenly spaced) of a longer run.",
        .min_pos = 1,
        .max_pos = 1};
    int first = rb_opt_parse(&prog, opts, argc, argv);
    if (first < 0) return RB_OPT_EXIT(first);
    const char *path = argv[first];

    rb_error err;
    char buf[1024];
    rb_spec *s = rb_spec_load_variant(path, variant, &err);
    if (!s) {
        fprintf(stderr, "%s\n", rb_error_str(&err, buf, sizeof buf));
        return 1;
    }
    if (table) snprintf(s->integ.table, sizeof s->integ.table, "%s", table);
    if (dt > 0) s->integ.dt = dt;
    if (substeps >= 0) s->integ.substeps = substeps;
    if (stages >= 0) s->integ.stages = stages;
    rb_model *m = rb_model_compile(s, &err);
    rb_spec_free(s);
    if (!m) {
        fprintf(stderr, "%s\n", rb_error_str(&err, buf, sizeof buf));
        return 1;
    }
    rb_data *d = rb_data_make(m);
    if (!d) {
        fprintf(stderr, "rtbush-run: out of memory\n");
        return quit(m, NULL, NULL, 1);
    }
    printf("model %s: %d bodies, %d joints (%d constraint rows, %d bushings), %d force "
           "elements, %d laws\n",
           path, m->nbody, m->njoint, m->nconstr, m->nbushing, m->nforce, m->nlaw);
    if (m->nconstr > 0) {
        int it = rb_assemble(m, d, 1e-10, 20);
        if (it < 0) {
            fprintf(stderr,
                    "%s: assembly failed: the constraints cannot be satisfied from the "
                    "initial pose\n",
                    path);
            return quit(m, d, NULL, 1);
        }
        printf("assembly: %d Newton iterations, |Phi| < 1e-10\n", it);
    }

    rb_stability st;
    if (rb_stable_step(m, d, &st) == 0)
        printf("stable step: spectral radius %.4g 1/s, table '%s' real interval %.3f, "
               "largest stable step %.4g s\n",
               st.rho, m->integ.table, st.interval, st.h_stable);
    if (rb_integrator_init(m, d, &err)) {
        fprintf(stderr, "%s\n", rb_error_str(&err, buf, sizeof buf));
        return quit(m, d, NULL, 1);
    }
    rb_stability chosen;
    rb_integrator_chosen(d, &chosen);
    printf("integrator: table %s, stages %d, tick %.4g s in %d substeps\n", m->integ.table,
           chosen.stages, m->integ.dt, chosen.substeps);

    FILE *out = NULL;
    if (csv) {
        out = rb_file_open_write("rtbush-run", csv);
        if (!out) return quit(m, d, NULL, 1);
        fprintf(out, "t");
        for (int b = 0; b < m->nbody; b++)
            fprintf(out, ",%s.x,%s.y,%s.z", m->body[b].name, m->body[b].name, m->body[b].name);
        for (int j = 0; j < m->njoint; j++)
            if (m->joint[j].model == RB_BUSHING)
                fprintf(out, ",%s.radial,%s.axial,%s.tilt,%s.force", m->joint[j].name,
                        m->joint[j].name, m->joint[j].name, m->joint[j].name);
        fprintf(out, "\n");
    }

    rb_energy_t e0, e1;
    rb_energy(m, d, &e0);
    /* tend <= RB_MAX_DURATION_S: the count fits int64_t; the tick times of at most MAX_SAMPLES
     * ticks (every stride-th) are kept for the percentiles */
    enum { MAX_SAMPLES = 10000000 };
    int64_t nt = 0, done = 0;
    if (rb_tick_count(tend, m->integ.dt, &nt)) {
        fprintf(stderr, "rtbush-run: %g s at a %g s tick is more than %g ticks\n", tend,
                m->integ.dt, RB_MAX_TICKS);
        return quit(m, d, out, 2);
    }
    int64_t stride = nt > MAX_SAMPLES ? (nt + MAX_SAMPLES - 1) / MAX_SAMPLES : 1;
    size_t nsamp = 0;
    double *tick = malloc(sizeof(double) * (size_t)(nt > 0 ? (nt + stride - 1) / stride : 1));
    double *peak = calloc((size_t)m->nbushing + 1, sizeof(double));
    double *ysave = malloc(sizeof(double) * (size_t)m->ny);
    long rhs0 = d->nrhs;
    int fault = 0;
    if (!tick || !peak || !ysave) {
        fprintf(stderr, "rtbush-run: out of memory\n");
        free(tick), free(peak), free(ysave);
        return quit(m, d, out, 1);
    }
    memcpy(ysave, d->y, sizeof(double) * (size_t)m->ny);
    double wall0 = rb_cli_now();
    for (int64_t k = 0; k < nt; k++) {
        double t0 = rb_cli_now();
        int rc = rb_step(m, d, m->integ.dt, 0);
        if (k % stride == 0) tick[nsamp++] = rb_cli_now() - t0;
        done = k + 1;
        if (rc) {
            fprintf(stderr, "step fault %d at t = %.4f s\n", rc, d->t);
            fault = rc;
            break;
        }
        for (int b = 0; b < m->nbushing; b++) {
            double f = sqrt(d->bushing[b].force[0] * d->bushing[b].force[0] +
                            d->bushing[b].force[1] * d->bushing[b].force[1] +
                            d->bushing[b].force[2] * d->bushing[b].force[2]);
            if (f > peak[b]) peak[b] = f;
        }
        if (out) {
            fprintf(out, "%.6f", d->t);
            for (int b = 0; b < m->nbody; b++)
                fprintf(out, ",%.9g,%.9g,%.9g", d->y[7 * b], d->y[7 * b + 1], d->y[7 * b + 2]);
            for (int b = 0; b < m->nbushing; b++) {
                const rb_bushing_out *o = &d->bushing[b];
                fprintf(out, ",%.9g,%.9g,%.9g,%.9g", o->radial, o->axial, o->tilt,
                        sqrt(o->force[0] * o->force[0] + o->force[1] * o->force[1] +
                             o->force[2] * o->force[2]));
            }
            fprintf(out, "\n");
        }
    }
    double wall = rb_cli_now() - wall0;
    int write_failed = rb_file_close_write(out, "rtbush-run", csv) != 0;
    rb_energy(m, d, &e1);
    qsort(tick, nsamp, sizeof(double), rb_cli_cmp_double);
    printf("ran %.3f s of simulated time in %lld ticks: %.1f rhs per tick, real-time factor "
           "%.1f\n",
           d->t, (long long)done, done ? (double)(d->nrhs - rhs0) / (double)done : 0.0,
           wall > 0 ? d->t / wall : 0);
    int ns = (int)nsamp;
    printf("tick compute: median %.1f us, p99 %.1f us, max %.1f us (budget %.0f us)\n",
           1e6 * rb_cli_percentile(tick, ns, 0.5), 1e6 * rb_cli_percentile(tick, ns, 0.99),
           1e6 * rb_cli_percentile(tick, ns, 1.0), 1e6 * m->integ.dt);
    printf("energy: start %.6g J, end %.6g J (kinetic %.4g, gravity %.4g, elastic %.4g)\n",
           e0.kinetic + e0.gravity + e0.elastic, e1.kinetic + e1.gravity + e1.elastic, e1.kinetic,
           e1.gravity, e1.elastic);
    for (int j = 0; j < m->njoint; j++) {
        const rb_joint *jt = &m->joint[j];
        if (jt->model != RB_BUSHING) continue;
        const rb_bushing_out *o = &d->bushing[jt->bushing];
        printf(
            "bushing %-12s radial %.4g mm, axial %.4g mm, tilt %.4g deg; |force| %.4g N, "
            "peak %.4g N\n",
            jt->name, 1e3 * o->radial, 1e3 * o->axial, o->tilt * 180.0 / M_PI,
            sqrt(o->force[0] * o->force[0] + o->force[1] * o->force[1] + o->force[2] * o->force[2]),
            peak[jt->bushing]);
    }
    if (m->nconstr) printf("constraint drift: max |Phi| %.3g\n", d->max_drift);
    rb_integ_status is;
    rb_integrator_status(d, &is);
    if (is.stages > 0 || is.jvps > 0) /* a stabilized table, or a running estimate */
        printf("stages: start %d, end %d, peak %d (ladder to %d), %ld raises, %ld lowers, %ld "
               "saturated; spectral radius start %.4g, end %.4g, peak %.4g 1/s (%ld products)\n",
               is.start_stages, is.stages, is.peak_stages, is.max_stages, is.raises, is.lowers,
               is.saturated, is.rho_start, is.rho, is.rho_peak, is.jvps);
    long nw = 0;
    for (int w = 0; w < RB_WARN_COUNT; w++)
        nw += d->warning[w];
    printf("warnings: %ld (non-finite %ld, drift %ld, solve %ld, table range %ld, integrator "
           "%ld)\n",
           nw, d->warning[RB_WARN_NONFINITE], d->warning[RB_WARN_CONSTRAINT_DRIFT],
           d->warning[RB_WARN_SOLVE], d->warning[RB_WARN_LAW_RANGE],
           d->warning[RB_WARN_INTEGRATOR]);

    if (reference && !fault) {
        rb_data *r = rb_data_make(m);
        memcpy(r->y, ysave, sizeof(double) * (size_t)m->ny);
        double w0 = rb_cli_now();
        int rc = rb_reference_integrate(m, r, d->t, m->integ.rtol, m->integ.atol);
        double dev = 0.0;
        for (int b = 0; b < m->nbody; b++)
            for (int q = 0; q < 3; q++) {
                double e = fabs(r->y[7 * b + q] - d->y[7 * b + q]);
                if (e > dev) dev = e;
            }
        printf("reference (variable step, rtol %.0e): rc %d, %.2f s wall; max position "
               "difference of the fixed-step run %.3g m\n",
               m->integ.rtol, rc, rb_cli_now() - w0, dev);
        rb_data_free(r);
    }
    free(tick), free(peak), free(ysave);
    rb_data_free(d);
    rb_model_free(m);
    if (rb_file_check_stdout("rtbush-run")) write_failed = 1;
    if (write_failed) return 1;
    return fault ? 3 : 0;
}
