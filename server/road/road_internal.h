/* road_internal.h: what the OpenDRIVE and OpenCRG halves of server/road share (private to the
 * layer). */
#ifndef RB_ROAD_INTERNAL_H
#define RB_ROAD_INTERNAL_H

#include "rb_road.h"

/* CRG elevation at (u, v) with its derivatives; 0, or -1 where the border mode gives no value
 * (border mode 0) or a NaN was kept (grid NaN mode 0). */
int rb_crg_eval(const rb_crg *crg, double u, double v, double *z, double *dz_du, double *dz_dv);

/* reference-line heading of a CRG at u (its own reference line) */
double rb_crg_phi(const rb_crg *crg, double u);
/* 1 when the reference line is curved (a phi channel), 0 when straight. */
int rb_crg_curved(const rb_crg *crg);

#endif
