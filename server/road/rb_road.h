/* rb_road.h: road networks and road surfaces (server/road, rtbush_road; uses base and io only:
 * knows no engine, no car, no bus). docs/roads.md.
 *
 *   - ASAM OpenDRIVE 1.6 / 1.7 (.xodr, read through libxml2): plan view geometry (line, arc,
 *     spiral, poly3, paramPoly3), elevation, superelevation, lane offset, lane sections with
 *     widths, types and material friction, road links and junction connections.
 *   - ASAM OpenCRG (.crg; the formatted ASCII formats LRFI and LDFI and the binary formats KRBI
 *     and KDBI, read and written): a u/v elevation grid along
 *     a reference line, standalone or attached to an OpenDRIVE road (<surface><CRG>).
 *
 * Coordinates (docs/roads.md "Conventions"): world x, y, z in m (z up), heading in rad from the
 * world x axis counter-clockwise; road coordinates (road, s, t): s along the road's reference
 * line from its start, t the horizontal lateral offset, positive to the left of the reference
 * line. Superelevation (roll) raises the left side for a positive angle.
 *
 * Loading allocates; every query (rb_odr_st_to_world, rb_odr_world_to_st, rb_odr_query) does
 * not, and is safe to call from several threads at once with a hint of each caller's own. */
#ifndef RB_ROAD_H
#define RB_ROAD_H

#include "rb_base.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct rb_odr rb_odr; /* an OpenDRIVE network (+ attached CRG surfaces) */
typedef struct rb_crg rb_crg; /* an OpenCRG surface */

/* lane types of OpenDRIVE (e_laneType); unknown spellings read as RB_LANE_OTHER */
typedef enum rb_lane_type {
    RB_LANE_NONE,
    RB_LANE_DRIVING,
    RB_LANE_SHOULDER,
    RB_LANE_BORDER,
    RB_LANE_SIDEWALK,
    RB_LANE_BIKING,
    RB_LANE_PARKING,
    RB_LANE_MEDIAN,
    RB_LANE_STOP,
    RB_LANE_RESTRICTED,
    RB_LANE_CURB,
    RB_LANE_OTHER,
    RB_LANE_NTYPE
} rb_lane_type;
extern const char *const rb_lane_type_name[RB_LANE_NTYPE];

/* A point of the road surface. */
typedef struct rb_odr_point {
    int road;        /* index of the road in the network (rb_odr_id gives its id) */
    double s, t;     /* road coordinates */
    double x, y, z;  /* world point */
    double heading;  /* of the reference line at s (rad) */
    double n[3];     /* unit surface normal (grade, superelevation, CRG included), n[2] > 0 */
    int lane;        /* OpenDRIVE lane id (> 0 left, < 0 right); 0: outside every lane */
    int lane_type;   /* rb_lane_type of that lane (RB_LANE_NONE outside) */
    double friction; /* lane material friction (1.0 when the file gives none), or the friction
                        map's value there (rb_odr_set_friction_map) */
} rb_odr_point;

/* A caller's hint for the inverse: the road and the segment of the spatial index found last.
 * Zero-initialise (or rb_odr_hint_init) before the first query. */
typedef struct rb_odr_hint {
    int road, seg; /* -1: none */
} rb_odr_hint;
static inline void rb_odr_hint_init(rb_odr_hint *h)
{
    h->road = -1;
    h->seg = -1;
}

/* ---- OpenDRIVE ---------------------------------------------------------------------------- */

/* Read FILE.xodr. NULL on failure with err filled (file:line of the offending element). */
rb_odr *rb_odr_load(const char *path, rb_error *err);
/* The same from a buffer (name: the file name in errors). */
rb_odr *rb_odr_load_mem(const char *buf, size_t len, const char *name, rb_error *err);
void rb_odr_free(rb_odr *net);

int rb_odr_count(const rb_odr *net);
const char *rb_odr_id(const rb_odr *net, int road);
int rb_odr_find(const rb_odr *net, const char *id); /* index, or -1 */
double rb_odr_length(const rb_odr *net, int road);

/* Attach a CRG surface to every road of net (as the OpenDRIVE <surface><CRG mode="attached">
 * would: u = s, v = t, z added to the road's). The network takes ownership of crg. */
void rb_odr_attach_crg(rb_odr *net, rb_crg *crg);

/* A friction map (docs/roads.md "Friction"): an OpenCRG grid on its own straight reference line
 * (world x, y through REFERENCE_LINE_START_X/_Y/_PHI; a curved line is refused) whose values are
 * the tire-road friction coefficient. Inside the grid, where it has a value (not NaN), the value
 * replaces the lane's material friction in every point and query; outside, the lane's stays.
 * The network takes ownership of map (freed on failure too). 0, or -1 with err set (name: the
 * map's file) for a value outside [0, 10], naming its row, column, u and v. */
int rb_odr_set_friction_map(rb_odr *net, rb_crg *map, const char *name, rb_error *err);

/* Road coordinates to world: the point at (road, s, t) with heading, normal, lane, friction.
 * s is clamped to [0, length]. 0, or -1 for a bad road index. */
int rb_odr_st_to_world(const rb_odr *net, int road, double s, double t, rb_odr_point *p);

/* World (x, y) to road coordinates: the road whose reference line is nearest to (x, y) among
 * those whose lanes (or, outside every lane, a band of 5 m beyond the outermost) contain it,
 * and the point on it (p filled as rb_odr_st_to_world does, z is the surface height under
 * (x, y)). hint (may be NULL) is tried first. 0, or -1 when (x, y) is on no road. */
int rb_odr_world_to_st(const rb_odr *net, double x, double y, rb_odr_hint *hint, rb_odr_point *p);

/* The query of a tire: height, unit normal and friction of the surface under (x, y). 0, or -1
 * off every road (then z = 0, n = (0, 0, 1), friction = 1: the plane the car started on). */
int rb_odr_query(const rb_odr *net, double x, double y, rb_odr_hint *hint, double *z, double n[3],
                 double *friction);

/* Links: the road and contact that follow road's end (dir = +1) or precede its start (-1),
 * through a junction when the link names one (the first connection from this road; lane links
 * are not followed). Returns the road index and *contact (0: its start, 1: its end), or -1. */
int rb_odr_next(const rb_odr *net, int road, int dir, int *contact);

/* Lane boundaries at (road, s): the t of the outer edge of lanes 1..nleft and -1..-nright,
 * relative to the reference line (lane offset included). Returns the number of left lanes
 * written to left[] (at most max) and sets *nright. */
int rb_odr_lane_edges(const rb_odr *net, int road, double s, double *left, double *right, int max,
                      int *nright);

/* One lane at (road, s): the t of its right and left edges (t_right <= t_left; lane offset
 * included, relative to the reference line's direction, not the lane's driving direction) and
 * its rb_lane_type (type may be NULL). 0, or -1 when the road or the lane does not exist at s
 * (lane 0, the centre lane, has no span). A lane of zero width there has t_right == t_left. */
int rb_odr_lane_span(const rb_odr *net, int road, double s, int lane, double *t_right,
                     double *t_left, int *type);

/* ---- OpenCRG ------------------------------------------------------------------------------ */

typedef enum rb_crg_interp {
    RB_CRG_BILINEAR,
    RB_CRG_SMOOTH /* Catmull-Rom bicubic */
} rb_crg_interp;

/* Read FILE.crg (LRFI, LDFI, KRBI, KDBI). NULL on failure with err filled (file:line). */
rb_crg *rb_crg_load(const char *path, rb_error *err);
rb_crg *rb_crg_load_mem(const char *buf, size_t len, const char *name, rb_error *err);
void rb_crg_free(rb_crg *crg);
void rb_crg_set_interp(rb_crg *crg, rb_crg_interp mode);

/* Write c as an OpenCRG file in format "LRFI", "LDFI" (formatted ASCII, 10 or 20 characters
 * per value) or "KRBI", "KDBI" (binary, 4- or 8-byte big-endian IEEE 754): the grid as loaded
 * (NaN handling and offsets applied, the NaN left stay NaN), the reference line (u range,
 * start point, heading and the phi channel of a curved line, the reference-line z), the border
 * modes. KDBI and LDFI read back equal (KDBI bit for bit), LRFI and KRBI to their precision.
 * 0, or -1 with err set (an unknown format, a file that cannot be written). */
int rb_crg_write(const rb_crg *crg, const char *path, const char *format, rb_error *err);

/* Grid size and ranges (u along the reference line, v to its left). */
void rb_crg_extent(const rb_crg *crg, int *nu, int *nv, double *u0, double *u1, double *v0,
                   double *v1);
/* The stored grid value (after NaN handling) at row iu, column iv. */
double rb_crg_grid(const rb_crg *crg, int iu, int iv);
/* Elevation at (u, v) of the grid (border modes outside); dz_du, dz_dv may be NULL. */
double rb_crg_z_uv(const rb_crg *crg, double u, double v, double *dz_du, double *dz_dv);
/* Standalone: world (x, y) to (u, v) on the CRG's own reference line; 0, or -1 off it. */
int rb_crg_xy_to_uv(const rb_crg *crg, double x, double y, double *u, double *v);
/* World (u, v) to (x, y) on the CRG's reference line. */
void rb_crg_uv_to_xy(const rb_crg *crg, double u, double v, double *x, double *y);

/* ---- numerics shared with the tests ------------------------------------------------------- */

/* Fresnel integrals C(x) = int_0^x cos(pi t^2 / 2) dt, S(x) = int_0^x sin(pi t^2 / 2) dt. */
void rb_fresnel(double x, double *C, double *S);

#ifdef __cplusplus
}
#endif
#endif
