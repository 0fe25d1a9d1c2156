/* run_overrides.c: the parameter overrides of a run (rb_run_opts) applied to the vehicle spec
 * before it is compiled: a factor on the bushings' stiffness, a factor on their damping, and
 * their clearance. rtbush-batch exposes them as options and rtbush-sweep varies them, so both
 * go through this one place.
 *
 * "The bushings' laws" are the laws the variant's bushing joints use, except the stiff_* laws
 * (the compliant variant's stand-ins for ideal joints, which --stiff-scale scales): in
 * paper_car.yaml rb_radial, rb_axial, rb_tilt (RB1-RB3) and top_mount. A law shared by several
 * bushings is changed once. The clearance goes to the laws in a radial or axial slot (metres);
 * the angular laws (tilt, torsion) keep theirs. */
#include "rb_car.h"

#include <string.h>

int rb_run_apply_overrides(rb_spec *s, const rb_run_opts *o)
{
    double kf = o->bushing_stiffness_scale > 0 ? o->bushing_stiffness_scale : 1.0;
    double cf = o->damping_scale > 0 ? o->damping_scale : 1.0;
    int gap = o->clearance >= 0;
    if (kf == 1.0 && cf == 1.0 && !gap) return 0;
    int n = 0;
    for (int l = 0; l < s->nlaw; l++) {
        rb_law *law = &s->law[l];
        if (!strncmp(law->name, "stiff_", 6)) continue;
        int used = 0, translational = 0;
        for (int j = 0; j < s->njoint; j++) {
            const rb_joint *jt = &s->joint[j];
            if (jt->model != RB_BUSHING) continue;
            for (int q = 0; q < RB_DIR_COUNT; q++)
                if (jt->law[q] == l) {
                    used = 1;
                    if (q == RB_DIR_RADIAL || q == RB_DIR_AXIAL) translational = 1;
                }
        }
        if (!used) continue;
        /* stiffness-proportional damping c = b f' follows the force factor by itself */
        law->k *= kf;
        for (int c = 0; c < law->ncoef; c++)
            law->coef[c] *= kf;
        for (int c = 0; c < law->npts; c++)
            law->y[c] *= kf;
        law->damp *= cf;
        if (gap && translational) law->gap = o->clearance;
        n++;
    }
    return n;
}
