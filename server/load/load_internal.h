/* load_internal.h: what the model loader's files share (server/load, private): the loader's
 * state, the element kinds, and the functions one section's file gives the others. The files:
 *   load.c         the loader's state, names, variants, mirroring, top-level sections, files
 *   load_laws.c    force-deformation laws (linear, polynomial, tables; damping)
 *   load_bodies.c  bodies (mass, inertia, pose) and the geometry joints and forces share
 *                  (body references, axes, reference frames)
 *   load_joints.c  joints (ideal and bushing models, laws per direction) and their drives
 *   load_forces.c  force elements (springs, dampers, tires) and roads
 * Each section's function reads one element of its section (`item` its index in the list) and
 * returns 0, or -1 with the loader's error filled (file:line:col, rb_yaml.h). */
#ifndef RB_LOAD_INTERNAL_H
#define RB_LOAD_INTERNAL_H

#include "rb_load.h"
#include "rb_math.h"
#include "rb_yaml.h"

#include <ctype.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <yaml.h>

static const double pi = 3.14159265358979323846;

/* The largest mass and inertia a body may have (config/models/README.md): far above any vehicle
 * (a loaded ship is about 1e8 kg), far below where m g or the inertia forces overflow. */
#define RB_MAX_MASS    1e9
#define RB_MAX_INERTIA 1e15

typedef struct loader {
    rb_yreader y; /* the document, its path, the error and its prefix (rb_yaml.h) */
    rb_spec *s;
    char from[RB_NAME_MAX], to[RB_NAME_MAX]; /* mirror suffixes */
    const char *variant;                     /* requested variant, NULL: the file's default */
    int nvariant;                            /* variants the file declares */
    char variants[16][RB_NAME_MAX];
    int selected; /* index of the variant in use, -1: none */
    /* the names defined so far, per kind (enum kind): an open-addressing hash set of indices
     * into the spec's arrays, so that checking a new name costs O(1), not O(elements) (a file
     * of 32000 bodies took 3.7 s) */
    struct name_set {
        int *slot; /* index + 1, 0: empty */
        size_t cap;
        int n; /* elements of the spec's array inserted so far */
    } names[4];
} loader;

_Static_assert(RB_YAML_NAME_MAX == RB_NAME_MAX, "names: the YAML reader and the engine agree");

/* the kinds of named elements (loader.names) */
enum kind { K_LAW = 0, K_BODY, K_JOINT, K_FORCE };

/* load.c */
int rb_ld_get_dir(loader *L, const yaml_node_t *map, const char *key, int req, double *out);
int rb_ld_check_free_name(loader *L, int kind, const char *name, const yaml_node_t *at,
                          const char *mirror_of);
int rb_ld_mirror_body(const loader *L, int b);
int rb_ld_check_mirror_ends(loader *L, const yaml_node_t *map, int bi, int bj);
int rb_ld_get_mirror(loader *L, const yaml_node_t *map, int kind, const char *name,
                     char mname[RB_NAME_MAX], int *mirror);
void rb_ld_mirror_vec(double *v);
void rb_ld_mirror_pseudo(double *v);
int rb_ld_elem_begin(loader *L, const yaml_node_t *map, const char *section, int item, int kind,
                     const char *const *keys, const char **name);
int rb_ld_load_joint_models(loader *L, const yaml_node_t *map, int *model);

/* load_laws.c */
int rb_ld_load_law(loader *L, const yaml_node_t *map, int item);
int rb_ld_law_ref(loader *L, const yaml_node_t *v, const char *key, const char *owner,
                  const char *suffix, int *out);

/* load_bodies.c */
int rb_ld_load_body(loader *L, const yaml_node_t *map, int item);
int rb_ld_load_body_refs(loader *L, const yaml_node_t *map, int n, int *b);
int rb_ld_load_axis(loader *L, const yaml_node_t *map, char c, const double *P, int hasP,
                    double a[3]);
int rb_ld_load_refs(loader *L, const yaml_node_t *map, int bi, int bj, const double ai[3],
                    const double aj[3], double hi[3], double hj[3]);

/* load_joints.c */
int rb_ld_load_drive(loader *L, const yaml_node_t *v, int jtype, int jmodel, rb_drive *dr,
                     int *target, double dir[3]);
int rb_ld_load_joint(loader *L, const yaml_node_t *map, int item);

/* load_forces.c */
int rb_ld_load_road(loader *L, const yaml_node_t *v, rb_road *r);
int rb_ld_load_force(loader *L, const yaml_node_t *map, int item);

#endif
