/* bench_mjcf: the paper car written as MuJoCo MJCF without MuJoCo (bench/mjcf/mjcf_car.c), for
 * a user's MuJoCo viewer and for the ctest test_mjcf_car (tests/test_mjcf_car.py):
 *
 *   bench_mjcf ROOT OUTDIR [VARIANT...]      (default: ideal bushing)
 *
 * opens config/scenarios/lane_change_90.yaml as rtbush-batch does (the settled start at 90
 * km/h) and writes OUTDIR/paper_car_<variant>.xml; prints one line per variant. bench_mujoco
 * writes the same files and simulates them. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "mjcf/mjcf_car.h"
#include "rb_car.h"

int main(int argc, char **argv)
{
    if (argc < 3) {
        fprintf(stderr, "usage: bench_mjcf ROOT OUTDIR [VARIANT...]\n");
        return 2;
    }
    const char *def[2] = {"ideal", "bushing"};
    int nv = argc > 3 ? argc - 3 : 2;
    mkdir(argv[2], 0777);
    for (int i = 0; i < nv; i++) {
        const char *v = argc > 3 ? argv[3 + i] : def[i];
        char path[1200], xml[1200], msg[512];
        snprintf(path, sizeof path, "%s/config/scenarios/lane_change_90.yaml", argv[1]);
        rb_run *r = calloc(1, sizeof *r);
        rb_run_opts o = rb_run_opts_default();
        o.variant = v;
        rb_error e;
        if (!r || rb_run_open(r, path, &o, &e)) {
            fprintf(stderr, "bench_mjcf: %s: %s\n", v, r ? e.msg : "out of memory");
            return 1;
        }
        mjcf_opts mo = mjcf_opts_default();
        mo.variant = v;
        mjcf_info info;
        snprintf(xml, sizeof xml, "%s/paper_car_%s.xml", argv[2], v);
        FILE *f = fopen(xml, "w");
        if (!f) {
            fprintf(stderr, "bench_mjcf: %s: %s\n", xml, strerror(errno));
            return 1;
        }
        int rc = mjcf_car_write(r->m, r->d->y, &mo, f, &info, msg, sizeof msg);
        fclose(f);
        if (rc) {
            fprintf(stderr, "bench_mjcf: %s: %s\n", v, msg);
            return 1;
        }
        printf("%s: %s: %d bodies (the model's %d and the rack), mass %.3f kg, %d tires, %d drive "
               "torques, %d brakes left out, rack %.6g m/rad, coaxial springs within %.3f mm\n",
               v, xml, info.nbody, r->m->nbody, info.total_mass, info.ntire, info.ndrive,
               info.nunmapped, info.rack_gain, 1e3 * info.max_coaxial_offset);
        rb_run_close(r);
        free(r);
    }
    return 0;
}
