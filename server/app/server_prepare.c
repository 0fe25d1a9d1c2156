/* server_prepare.c: SET_SCENARIO prepared off the tick thread (server/app by concern:
 * server_int.h).
 *
 * Owns srv_prepare: a worker thread (SCHED_OTHER, off the loop's CPU) confines the path, checks
 * the files, loads, compiles and settles the new run and sizes its buffers while the loop ticks
 * on; srv_prepare_poll takes the result at a tick boundary by swapping pointers (no allocation)
 * or abandons a preparation past control.prepare_timeout_s. What the switch replaced is freed by
 * the worker. The only file besides rb_server.c to write srv_sim (the run, at the switch).
 */
/* pthread_timedjoin_np, pthread_setaffinity_np and the CPU_* macros */
#define _GNU_SOURCE
#include "server_int.h"

#include <errno.h>
#include <limits.h>
#include <sched.h>
#include <stdlib.h>
#include <string.h>
#include <linux/magic.h>
#include <sys/stat.h>
#include <sys/vfs.h>
#include <time.h>
#include <unistd.h>

#include "rb_car.h"

/* ---- SET_SCENARIO: prepared on the worker thread (struct prep), switched at a tick boundary ----
 *
 * The worker confines the path (control.scenario_dirs, control.absolute_paths; symlinks and ".."
 * resolved by realpath before the check), refuses anything but regular files within the size
 * limits (control.max_yaml_bytes, control.max_csv_bytes: a FIFO or a device never blocks it, a
 * huge file is not read), opens the run the way the first was opened (settling included), checks
 * the model's shape, substeps and variants, and sizes a BUSHING_LOADS buffer if the current one
 * is too small. Nothing of a file's content reaches SIM_STATUS: a loader's error (which may quote
 * the line it failed on) is published as FILE:LINE:COL only, its full text going to stderr. The
 * stat-then-open check leaves a window in which a file could be swapped for a FIFO; the worker
 * would then block in the loader's open, and control.prepare_timeout_s abandons it (the loop
 * never waits for the worker). */

/* A loader's error as SIM_STATUS may carry it: where, not what (docs/security.md). */
static void error_where(const rb_error *e, char *out, size_t n)
{
    if (!e->file[0])
        snprintf(out, n, "(no file named)");
    else if (e->line > 0)
        snprintf(out, n, "%.300s:%d:%d", e->file, e->line, e->col);
    else
        snprintf(out, n, "%.300s", e->file);
}

/* stat, never open: a regular file of at most max bytes. 0, or -1 with why. */
static int check_regular(const char *path, int64_t max, const char *key, char *why, size_t n)
{
    struct stat st;
    if (stat(path, &st)) {
        snprintf(why, n, "%.300s: %s", path, strerror(errno));
        return -1;
    }
    if (!S_ISREG(st.st_mode)) {
        snprintf(why, n,
                 "%.300s: not a regular file (a FIFO, device, socket or folder is never "
                 "opened)",
                 path);
        return -1;
    }
    /* pseudo-files (procfs, sysfs, ...) call themselves regular but may block a read (the kernel
     * log) or never end: refused, as are empty files (no scenario or history is empty) */
    struct statfs fs;
    if (statfs(path, &fs) == 0 && (fs.f_type == PROC_SUPER_MAGIC || fs.f_type == SYSFS_MAGIC ||
                                   fs.f_type == DEBUGFS_MAGIC || fs.f_type == TRACEFS_MAGIC)) {
        snprintf(why, n, "%.300s: on a kernel pseudo-file system (never opened)", path);
        return -1;
    }
    if (st.st_size == 0) {
        snprintf(why, n, "%.300s: empty", path);
        return -1;
    }
    if ((int64_t)st.st_size > max) {
        snprintf(why, n, "%.300s: %lld bytes, above %s %lld", path, (long long)st.st_size, key,
                 (long long)max);
        return -1;
    }
    return 0;
}

/* real = realpath of a SET_SCENARIO path inside one of the scenario folders. 0, or -1 with why. */
static int confine_path(const rb_server_config *c, const char *path, char *real, char *why,
                        size_t n)
{
    if (path[0] == '/' && !c->absolute_paths) {
        snprintf(why, n,
                 "%.300s: absolute paths are refused (control.absolute_paths: false); "
                 "name it relative to the server's folder or a scenario folder",
                 path);
        return -1;
    }
    char cand[PATH_MAX];
    int found = realpath(path, real) != NULL;
    /* a name relative to a scenario folder ("bumps_90.yaml") */
    for (int k = 0; !found && path[0] != '/' && k < c->nscenario_dirs; k++) {
        snprintf(cand, sizeof cand, "%s/%s", c->scenario_dirs[k], path);
        found = realpath(cand, real) != NULL;
    }
    if (!found) {
        snprintf(why, n, "%.300s: %s", path, strerror(errno));
        return -1;
    }
    for (int k = 0; k < c->nscenario_dirs; k++) {
        char dir[PATH_MAX];
        if (!realpath(c->scenario_dirs[k], dir)) continue;
        size_t len = strlen(dir);
        if (len == 1 || (!strncmp(real, dir, len) && real[len] == '/')) return 0; /* "/": all */
    }
    snprintf(why, n, "%.300s: outside the scenario folders (control.scenario_dirs)", path);
    return -1;
}

/* The worker's part of one request: fills p's result fields (ok, msg). */
static void prep_run(rb_server *s, const char *path, int ny, int nbushing, int loads_size)
{
    srv_prepare *p = &s->prep;
    const rb_server_config *c = &s->cfg; /* the keys read here never change after open */
    char real[PATH_MAX], why[RB_SERVER_MSG_MAX], where[400], full[900];
    rb_error e;
    memset(&e, 0, sizeof e);
    rb_run nr;
    memset(&nr, 0, sizeof nr);
    rb_variant_set vs;
    memset(&vs, 0, sizeof vs);
    uint8_t *buf = NULL;
    int buf_size = 0, substeps = 0, loader_error = 0;
    rb_scenario sc;
    if (confine_path(c, path, real, why, sizeof why) ||
        check_regular(real, c->max_yaml_bytes, "control.max_yaml_bytes", why, sizeof why))
        goto refused;
    if (rb_scenario_load(real, &sc, &e)) {
        loader_error = 1;
        goto refused;
    }
    if (check_regular(sc.vehicle, c->max_yaml_bytes, "control.max_yaml_bytes", why, sizeof why) ||
        (sc.road[0] &&
         check_regular(sc.road, c->max_yaml_bytes, "control.max_yaml_bytes", why, sizeof why)) ||
        (sc.odr[0] &&
         check_regular(sc.odr, c->max_yaml_bytes, "control.max_yaml_bytes", why, sizeof why)) ||
        (sc.crg[0] &&
         check_regular(sc.crg, c->max_yaml_bytes, "control.max_yaml_bytes", why, sizeof why)) ||
        (sc.fmap[0] &&
         check_regular(sc.fmap, c->max_yaml_bytes, "control.max_yaml_bytes", why, sizeof why)) ||
        check_regular(sc.inputs, c->max_csv_bytes, "control.max_csv_bytes", why, sizeof why))
        goto refused;
    rb_run_opts o = s->sim.opts;
    o.cancel = &p->cancel;
    if (rb_run_open(&nr, real, &o, &e)) {
        loader_error = 1;
        goto refused;
    }
    if (nr.m->ny != ny || nr.m->nbushing != nbushing) {
        snprintf(why, sizeof why,
                 "%.200s: another model shape (%d state entries, %d bushings; running %d, %d)",
                 path, nr.m->ny, nr.m->nbushing, ny, nbushing);
        goto refused;
    }
    if (srv_compute_substeps(c, s->sim.dt, &nr, &substeps, &e)) {
        rb_error_str(&e, why, sizeof why); /* numbers only */
        goto refused;
    }
    /* the new scenario's variants, if they fit the buffers sized at open */
    int fits = srv_open_variants_of(c, &s->sim.opts, &nr, &vs, &e) == 0;
    for (int k = 0; fits && k < vs.n; k++)
        fits = vs.v[k].m->nbushing <= s->pub.bl_max;
    if (!fits) {
        rb_variant_set_close(&vs, &nr);
        fprintf(stderr, "rtbush-server: set_scenario %s: no variant switch in this scenario%s%s\n",
                path, e.msg[0] ? ": " : "", e.msg[0] ? rb_error_str(&e, full, sizeof full) : "");
    }
    /* BUSHING_LOADS of the new model and its variants, names included (the row pointers are
     * the ones made at open, never written since: only their count matters for the size) */
    {
        const int nbm = s->pub.bl_max;
        char **nm = calloc((size_t)nbm + 1, sizeof *nm);
        if (!nm) {
            snprintf(why, sizeof why, "out of memory");
            goto refused;
        }
        rtbush_bushing_loads_t bl;
        memset(&bl, 0, sizeof bl);
        bl.name = nm;
        bl.deformation = s->pub.bl_ptr, bl.force = s->pub.bl_ptr + nbm,
        bl.moment = s->pub.bl_ptr + 2 * nbm;
        bl.peak_force = s->pub.bl_rows + 12 * nbm;
        int need = 0;
        for (int k = -1; k < vs.n; k++) {
            const rb_model *vm = k < 0 ? nr.m : vs.v[k].m;
            bl.n = vm->nbushing <= nbm ? vm->nbushing : nbm;
            for (int b = 0; b < nbm; b++)
                nm[b] = (char *)"";
            for (int j = 0; j < vm->njoint; j++)
                if (vm->joint[j].bushing >= 0 && vm->joint[j].bushing < nbm)
                    nm[vm->joint[j].bushing] = (char *)vm->joint[j].name;
            int nk = rtbush_bushing_loads_t_encoded_size(&bl);
            if (nk > need) need = nk;
        }
        free(nm);
        if (need > loads_size) {
            if (!(buf = malloc((size_t)need))) {
                snprintf(why, sizeof why, "out of memory");
                goto refused;
            }
            buf_size = need;
        }
    }
    pthread_mutex_lock(&p->mu);
    p->run = nr, p->vset = vs, p->substeps = substeps;
    p->loads_buf = buf, p->loads_buf_size = buf_size;
    p->ok = 1;
    snprintf(p->msg, sizeof p->msg, "scenario %.400s loaded", path);
    pthread_mutex_unlock(&p->mu);
    return;
refused:
    if (loader_error) { /* the full text (it may quote the file) only here, on stderr */
        fprintf(stderr, "rtbush-server: set_scenario %s: %s\n", path,
                rb_error_str(&e, full, sizeof full));
        error_where(&e, where, sizeof where);
        snprintf(why, sizeof why, "%s (the cause is in the server's log)", where);
    }
    rb_variant_set_close(&vs, &nr);
    if (nr.m) rb_run_close(&nr);
    free(buf);
    pthread_mutex_lock(&p->mu);
    p->ok = 0;
    snprintf(p->msg, sizeof p->msg, "set_scenario failed, scenario kept: %.470s", why);
    pthread_mutex_unlock(&p->mu);
}

/* Free what a switch retired (under p->mu). */
static void prep_free_retired(srv_prepare *p)
{
    if (!p->retired) return;
    rb_variant_set_close(&p->old_vset, &p->old_run);
    if (p->old_run.m) rb_run_close(&p->old_run);
    free(p->old_buf);
    p->old_buf = NULL;
    p->retired = 0;
}

/* Free a result nobody will take (under p->mu). */
static void prep_free_result(srv_prepare *p)
{
    if (!p->done) return;
    if (p->ok) {
        rb_variant_set_close(&p->vset, &p->run);
        if (p->run.m) rb_run_close(&p->run);
        free(p->loads_buf);
        p->loads_buf = NULL;
    }
    p->done = 0;
}

static void *prep_worker(void *arg)
{
    rb_server *s = arg;
    srv_prepare *p = &s->prep;
    pthread_mutex_lock(&p->mu);
    for (;;) {
        while (!p->pending && !p->quit)
            pthread_cond_wait(&p->cv, &p->mu);
        if (p->quit) break;
        prep_free_retired(p);
        prep_free_result(p); /* an abandoned one, never taken */
        char path[RB_SERVER_MSG_MAX];
        snprintf(path, sizeof path, "%s", p->path);
        uint64_t gen = p->gen;
        int ny = p->ny, nb = p->nbushing, ls = p->loads_size;
        p->pending = 0, p->busy = 1;
        atomic_store(&p->cancel, 0);
        pthread_mutex_unlock(&p->mu);
        prep_run(s, path, ny, nb, ls);
        pthread_mutex_lock(&p->mu);
        p->busy = 0, p->done = 1, p->done_gen = gen;
        if (gen != p->gen) prep_free_result(p); /* abandoned meanwhile */
    }
    pthread_mutex_unlock(&p->mu);
    return NULL;
}

/* Start the worker: SCHED_OTHER whatever the loop has, off the loop's CPU. 0, or -1. */
static int prep_start(rb_server *s, int avoid_cpu)
{
    srv_prepare *p = &s->prep;
    if (pthread_mutex_init(&p->mu, NULL)) return -1;
    if (pthread_cond_init(&p->cv, NULL)) {
        pthread_mutex_destroy(&p->mu);
        return -1;
    }
    pthread_attr_t at;
    struct sched_param sp = {0};
    pthread_attr_init(&at);
    pthread_attr_setinheritsched(&at, PTHREAD_EXPLICIT_SCHED);
    pthread_attr_setschedpolicy(&at, SCHED_OTHER);
    pthread_attr_setschedparam(&at, &sp);
    int bad = pthread_create(&p->thread, &at, prep_worker, s);
    pthread_attr_destroy(&at);
    if (bad) {
        pthread_cond_destroy(&p->cv), pthread_mutex_destroy(&p->mu);
        return -1;
    }
    p->made = 1;
    cpu_set_t set;
    if (avoid_cpu >= 0 && sched_getaffinity(0, sizeof set, &set) == 0 && CPU_COUNT(&set) > 1) {
        CPU_ZERO(&set);
        for (int k = 0; k < (int)sysconf(_SC_NPROCESSORS_ONLN) && k < CPU_SETSIZE; k++)
            if (k != avoid_cpu) CPU_SET(k, &set);
        pthread_setaffinity_np(p->thread, sizeof set, &set);
    }
    return 0;
}

/* Stop the worker; a worker stuck in a loader's open (a file swapped for a FIFO) is cancelled
 * after 2 s. */
static void prep_stop(rb_server *s)
{
    srv_prepare *p = &s->prep;
    if (!p->made) return;
    pthread_mutex_lock(&p->mu);
    p->quit = 1;
    atomic_store(&p->cancel, 1);
    pthread_cond_signal(&p->cv);
    pthread_mutex_unlock(&p->mu);
    struct timespec until;
    clock_gettime(CLOCK_REALTIME, &until);
    until.tv_sec += 2;
    if (pthread_timedjoin_np(p->thread, NULL, &until)) {
        fprintf(stderr, "rtbush-server: the SET_SCENARIO worker is blocked (in an open?): "
                        "cancelled\n");
        pthread_cancel(p->thread);
        pthread_join(p->thread, NULL);
        /* cancelled inside a loader: its half-made run is lost, the mutex may be held */
        p->made = 0;
        return;
    }
    prep_free_retired(p);
    prep_free_result(p);
    pthread_cond_destroy(&p->cv);
    pthread_mutex_destroy(&p->mu);
    p->made = 0;
}

/* SET_SCENARIO from SIM_CONTROL: hand the path to the worker; the loop goes on as it is. */
void srv_request_scenario(rb_server *s, const char *path)
{
    srv_prepare *p = &s->prep;
    if (!path[0] || strlen(path) >= RB_SERVER_MSG_MAX) {
        snprintf(s->ctl.message, sizeof s->ctl.message,
                 "set_scenario: expected a scenario path (got %zu characters)", strlen(path));
        return srv_publish_status(s);
    }
    if (!p->made) {
        snprintf(s->ctl.message, sizeof s->ctl.message, "set_scenario: no preparation thread");
        return srv_publish_status(s);
    }
    if (p->active) {
        snprintf(s->ctl.message, sizeof s->ctl.message,
                 "set_scenario %.200s refused: %.200s is being prepared", path, p->active_path);
        return srv_publish_status(s);
    }
    if (pthread_mutex_trylock(&p->mu)) {
        snprintf(s->ctl.message, sizeof s->ctl.message,
                 "set_scenario %.200s refused: busy, send again", path);
        return srv_publish_status(s);
    }
    if (p->busy) { /* an abandoned one still running */
        pthread_mutex_unlock(&p->mu);
        snprintf(s->ctl.message, sizeof s->ctl.message,
                 "set_scenario %.200s refused: an abandoned preparation has not ended yet", path);
        return srv_publish_status(s);
    }
    snprintf(p->path, sizeof p->path, "%s", path);
    p->gen++;
    p->pending = 1;
    const rb_model *m0 = s->sim.vset.n ? s->sim.vset.v[s->sim.vset.initial].m : s->sim.run.m;
    if (s->sim.vset.n && s->sim.vset.current == s->sim.vset.initial) m0 = s->sim.run.m;
    p->ny = m0->ny, p->nbushing = m0->nbushing;
    p->loads_size = s->pub.buf_size[CH_LOADS];
    pthread_cond_signal(&p->cv);
    pthread_mutex_unlock(&p->mu);
    p->active = 1;
    p->start_ns = rb_monotonic_ns();
    snprintf(p->active_path, sizeof p->active_path, "%s", path);
    snprintf(s->ctl.message, sizeof s->ctl.message, "preparing scenario %.400s (the loop runs on)",
             path);
    srv_publish_status(s);
}

/* At a tick boundary: take a prepared run (pointer swaps, no allocation) or abandon one that
 * took too long. */
void srv_prepare_poll(rb_server *s)
{
    srv_prepare *p = &s->prep;
    if (!p->active) return;
    if (pthread_mutex_trylock(&p->mu)) return; /* the worker is handing over: next pass */
    if (p->done && p->done_gen == p->gen && !p->retired) {
        p->done = 0;
        p->active = 0;
        if (!p->ok) {
            srv_lock(s);
            snprintf(s->ctl.message, sizeof s->ctl.message, "%s", p->msg);
            pthread_mutex_unlock(&p->mu);
            srv_publish_status(s);
            srv_unlock(s);
            return;
        }
        srv_lock(s);
        p->old_run = s->sim.run, p->old_vset = s->sim.vset, p->old_buf = NULL, p->retired = 1;
        s->sim.run = p->run, s->sim.vset = p->vset, s->sim.substeps = p->substeps;
        rb_lane_tracker_init(&s->pub.lt, NULL); /* ROAD_STATE: on the new run's network */
        memset(&p->run, 0, sizeof p->run), memset(&p->vset, 0, sizeof p->vset);
        if (p->loads_buf) {
            p->old_buf = s->pub.buf[CH_LOADS];
            s->pub.buf[CH_LOADS] = p->loads_buf, s->pub.buf_size[CH_LOADS] = p->loads_buf_size;
            p->loads_buf = NULL;
        }
        snprintf(s->ctl.message, sizeof s->ctl.message, "%s", p->msg);
        pthread_mutex_unlock(&p->mu);
        const rb_model *m = s->sim.run.m;
        srv_bind_bushing_rows(s);
        memcpy(s->sim.y0, s->sim.run.d->y, sizeof(double) * (size_t)m->ny);
        snprintf(s->cfg.scenario, sizeof s->cfg.scenario, "%s", p->active_path);
        snprintf(s->sim.model_name, sizeof s->sim.model_name, "%s", m->name);
        snprintf(s->sim.variant_name, sizeof s->sim.variant_name, "%s", m->variant);
        char keep[RB_SERVER_MSG_MAX];
        snprintf(keep, sizeof keep, "%s", s->ctl.message);
        srv_reset(s);
        snprintf(s->ctl.message, sizeof s->ctl.message, "%s", keep);
        srv_set_state(s, SRV_READY, 1); /* always announced */
        srv_publish_state(s);
        srv_unlock(s);
        return;
    }
    double waited = (double)(rb_monotonic_ns() - p->start_ns) * 1e-9;
    if (waited > s->cfg.prepare_timeout_s) {
        p->gen++; /* its result, whenever it comes, is freed by the worker */
        atomic_store(&p->cancel, 1);
        p->active = 0;
        pthread_mutex_unlock(&p->mu);
        srv_lock(s);
        snprintf(s->ctl.message, sizeof s->ctl.message,
                 "set_scenario failed, scenario kept: %.300s: abandoned after %.3g s "
                 "(control.prepare_timeout_s)",
                 p->active_path, waited);
        srv_publish_status(s);
        srv_unlock(s);
        return;
    }
    pthread_mutex_unlock(&p->mu);
}

int srv_prepare_open(rb_server *s, rb_error *err)
{
    if (prep_start(s, s->sim.loop_cpu))
        return rb_error_set(err, "server", 0, 0, "cannot start the SET_SCENARIO worker thread");
    return 0;
}

void srv_prepare_close(rb_server *s)
{
    prep_stop(s);
}

int rb_server_prepared(rb_server *s)
{
    srv_prepare *p = &s->prep;
    if (!p->active || !p->made) return 0;
    pthread_mutex_lock(&p->mu);
    int r = p->done && p->done_gen == p->gen;
    pthread_mutex_unlock(&p->mu);
    return r;
}
