/* web_road.h: the road the cockpit page draws (clients/web/README.md "The road"), sampled once
 * at the bridge's start-up into a compact JSON mesh that rtbush-web serves at /road.json.
 *
 *   - OpenDRIVE (.xodr, server/road): every road sampled along s every `step` metres, each
 *     sample a row of lane edges (the t of each lane boundary, outermost right first) as world
 *     points (elevation, superelevation and attached CRG included), with the lane type of each
 *     gap and a verge band either side; markings derived from the lane types (docs/roads.md has
 *     no road marks: a boundary between driving lanes is dashed, one between a driving lane and
 *     anything else solid).
 *   - The engine's road description (config/roads/NAME.yaml, `road:` with z0, profile, bumps,
 *     paper_bumps): z0 + the PCHIP profile (server/base rb_pchip.h, the engine's own) + the
 *     1 - cos / half-sine bumps, evaluated as server/engine/road.c does (a client may not link
 *     the engine: the bumps' few lines are written here again, and test_web_road checks the two
 *     against each other), on the page's two 3.5 m lanes (y = -1.75 .. 5.25), rows along x
 *     dense over each bump and each profile interval.
 *
 * Mesh JSON: {"type":"road","file":F,"format":"xodr"|"yaml","ground_z":Z,
 *   "strips":[{"road":ID,"types":[T...],"rows":N,"edges":E,"xyz":[N*E*3 numbers]}...],
 *   "marks":[{"kind":"solid"|"dashed","xyz":[x,y,z,...]}...]}
 * A strip's row k, edge e is xyz[3 (k E + e) ..]; gap e (between edges e and e + 1) has lane
 * type types[e] (rb_lane_type_name, or "verge"). Coordinates in m to 1 mm. */
#ifndef RB_WEB_ROAD_H
#define RB_WEB_ROAD_H

#include <stddef.h>

#include "rb_base.h"

#define RBW_YROAD_MAX_BUMPS 256

/* The engine's road description as the bridge reads it (server/load's `road:` keys). */
typedef struct rbw_ybump {
    int half_sine; /* 0: 1 - cos */
    double x0, length, height, y_center, width;
} rbw_ybump;
typedef struct rbw_yroad {
    double z0;
    int nbump;
    rbw_ybump bump[RBW_YROAD_MAX_BUMPS];
    int nprofile;
    double *px, *pz; /* malloc'd (rbw_yroad_free) */
} rbw_yroad;

/* Read the top-level `road:` map of a road (or vehicle) YAML file. 0, or -1 with err at
 * file:line:col. */
int rbw_yroad_load(const char *path, rbw_yroad *r, rb_error *err);
void rbw_yroad_free(rbw_yroad *r);
/* z(x, y): z0 + profile(x) + the bumps (server/engine/road.c's rb_road_height). */
double rbw_yroad_height(const rbw_yroad *r, double x, double y);

/* The mesh JSON of FILE (.xodr, or a YAML road file), OpenDRIVE rows every step m (> 0).
 * A malloc'd NUL-terminated string (its length in *len), or NULL with err filled. */
char *rbw_road_mesh(const char *path, double step, size_t *len, rb_error *err);

#endif
