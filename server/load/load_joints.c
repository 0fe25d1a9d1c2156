/* load_joints.c: the model loader's joints (ideal and bushing models, a law per direction) and
 * their drives (format: config/models/README.md; the loader's files: load_internal.h). */
#include "load_internal.h"

/* ---- drives ---------------------------------------------------------------------------------- */

static const char *const drive_keys[] = {"target", "direction", "type",  "value",
                                         "rate",   "amplitude", "omega", "phase",
                                         "input",  "gain",      NULL};
static const char *const drive_types[] = {"const", "ramp", "sine", "input", NULL};
static const char *const drive_targets[] = {"point", "length", "angle", NULL};
static const char *const drive_keys_type[4][8] = {
    {"target", "direction", "type", "value", NULL},
    {"target", "direction", "type", "value", "rate", NULL},
    {"target", "direction", "type", "value", "amplitude", "omega", "phase"},
    {"target", "direction", "type", "input", "value", "gain", NULL},
};

/* A drive. For joints (jtype >= 0, jmodel) also its target and direction; for forces
 * (jtype < 0) it only scales the actuator or the load. */
int rb_ld_load_drive(loader *L, const yaml_node_t *v, int jtype, int jmodel, rb_drive *dr,
                     int *target, double dir[3])
{
    if (v->type != YAML_MAPPING_NODE)
        return rb_yaml_fail(&L->y, v, "key 'drive': expected a mapping (got %s)",
                            rb_yaml_got(&L->y, v));
    if (rb_yaml_check_keys(&L->y, v, "in drive", drive_keys) < 0) return -1;
    if (jtype < 0) {
        yaml_node_t *k = rb_yaml_find_key(&L->y, v, "target");
        if (!k) k = rb_yaml_find_key(&L->y, v, "direction");
        if (k)
            return rb_yaml_fail(&L->y, k,
                                "key '%s' is not used by a force drive (it scales the actuator or "
                                "the load)",
                                rb_yaml_text(k));
    }
    int type;
    if (rb_yaml_get_enum(&L->y, v, "type", 1, drive_types, &type) < 0) return -1;
    const char *allowed[9] = {0};
    for (int k = 0; k < 8 && drive_keys_type[type][k]; k++)
        allowed[k] = drive_keys_type[type][k];
    char what[32];
    snprintf(what, sizeof what, "a%s %s drive", type == 3 ? "n" : "", drive_types[type]);
    if (rb_yaml_check_type_keys(&L->y, v, allowed, what) < 0) return -1;

    memset(dr, 0, sizeof *dr);
    dr->kind = RB_DRIVE_CONST + type;
    if (type == 0 && rb_yaml_get_num(&L->y, v, "value", 1, RB_YAML_ANY, &dr->a[0]) < 0) return -1;
    if (type == 1 && (rb_yaml_get_num(&L->y, v, "value", 0, RB_YAML_ANY, &dr->a[0]) < 0 ||
                      rb_yaml_get_num(&L->y, v, "rate", 1, RB_YAML_ANY, &dr->a[1]) < 0))
        return -1;
    if (type == 2 && (rb_yaml_get_num(&L->y, v, "value", 0, RB_YAML_ANY, &dr->a[0]) < 0 ||
                      rb_yaml_get_num(&L->y, v, "amplitude", 1, RB_YAML_ANY, &dr->a[1]) < 0 ||
                      rb_yaml_get_num(&L->y, v, "omega", 1, RB_YAML_ANY, &dr->a[2]) < 0 ||
                      rb_yaml_get_num(&L->y, v, "phase", 0, RB_YAML_ANY, &dr->a[3]) < 0))
        return -1;
    if (type == 3) {
        /* u = value + gain * input(t) */
        dr->a[1] = 1.0;
        if (rb_yaml_get_num(&L->y, v, "value", 0, RB_YAML_ANY, &dr->a[0]) < 0 ||
            rb_yaml_get_num(&L->y, v, "gain", 0, RB_YAML_ANY, &dr->a[1]) < 0)
            return -1;
        const char *in = NULL;
        if (rb_yaml_get_name(&L->y, v, "input", 1, &in) < 0) return -1;
        dr->channel = rb_spec_find_input(L->s, in);
        if (dr->channel < 0) {
            char list[256] = "none";
            for (int k = 0, used = 0; k < L->s->ninput && used < (int)sizeof list; k++)
                used += snprintf(list + used, sizeof list - (size_t)used, "%s%s", k ? ", " : "",
                                 L->s->input_name[k]);
            return rb_yaml_fail(&L->y, rb_yaml_find(&L->y, v, "input"),
                                "unknown input '%s' (declared inputs: %s)", in, list);
        }
    }
    if (jtype < 0) return 0;

    if (rb_yaml_get_enum(&L->y, v, "target", 1, drive_targets, target) < 0) return -1;
    yaml_node_t *tv = rb_yaml_find(&L->y, v, "target");
    if (*target == RB_DRIVE_LENGTH && jtype != RB_JOINT_DISTANCE)
        return rb_yaml_fail(&L->y, tv, "drive target 'length' needs a distance joint");
    if (*target == RB_DRIVE_ANGLE &&
        ((jtype != RB_JOINT_REVOLUTE && jtype != RB_JOINT_CYLINDRICAL) || jmodel != RB_IDEAL))
        return rb_yaml_fail(&L->y, tv,
                            "drive target 'angle' needs an ideal revolute or cylindrical joint");
    if (*target == RB_DRIVE_POINT) return rb_ld_get_dir(L, v, "direction", 1, dir) < 0 ? -1 : 0;
    yaml_node_t *dk = rb_yaml_find_key(&L->y, v, "direction");
    if (dk) return rb_yaml_fail(&L->y, dk, "key 'direction' is only used with target: point");
    return 0;
}

/* The mirror image of an angle drive turns the other way about the mirrored axis. An input
 * drive keeps its sign: a steering input turns both sides the same way (config/models/README.md).
 */
static void mirror_angle_drive(rb_drive *dr)
{
    if (dr->kind == RB_DRIVE_CONST || dr->kind == RB_DRIVE_RAMP || dr->kind == RB_DRIVE_SINE) {
        dr->a[0] = -dr->a[0];
        dr->a[1] = -dr->a[1];
    }
}

/* ---- joints ---------------------------------------------------------------------------------- */

static const char *const joint_types[] = {"spherical",     "cylindrical", "revolute",
                                          "translational", "distance",    NULL};
static const char *const joint_models[] = {"ideal", "bushing", NULL};
static const char *const joint_keys[] = {
    "name",  "type",  "model",  "bodies", "point_i", "point_j", "axis_i",   "axis_j", "q_i", "q_j",
    "ref_i", "ref_j", "length", "laws",   "drive",   "mirror",  "variants", "models", NULL};
static const char *const joint_keys_spherical[] = {"name",    "type",     "model",  "bodies",
                                                   "point_i", "point_j",  "laws",   "drive",
                                                   "mirror",  "variants", "models", NULL};
static const char *const joint_keys_axis[] = {
    "name", "type",  "model", "bodies", "point_i", "point_j", "axis_i",   "axis_j", "q_i",
    "q_j",  "ref_i", "ref_j", "laws",   "drive",   "mirror",  "variants", "models", NULL};
static const char *const joint_keys_distance[] = {"name",    "type",     "model",  "bodies",
                                                  "point_i", "point_j",  "length", "drive",
                                                  "mirror",  "variants", NULL};
static const char *const dir_names[] = {"radial", "axial", "tilt", "torsion", NULL};
/* Bushing directions each joint type uses (bit RB_DIR_*), as rb.h defines them. */
static const unsigned dir_used[RB_JOINT_TYPE_COUNT] = {
    1u << RB_DIR_RADIAL,
    1u << RB_DIR_RADIAL | 1u << RB_DIR_TILT,
    1u << RB_DIR_RADIAL | 1u << RB_DIR_AXIAL | 1u << RB_DIR_TILT,
    1u << RB_DIR_RADIAL | 1u << RB_DIR_AXIAL | 1u << RB_DIR_TILT | 1u << RB_DIR_TORSION,
    0,
};

static int load_joint_laws(loader *L, const yaml_node_t *v, int type, const char *jname,
                           int law[RB_DIR_COUNT])
{
    if (v->type != YAML_MAPPING_NODE)
        return rb_yaml_fail(&L->y, v, "key 'laws': expected a mapping {radial: ..., ...} (got %s)",
                            rb_yaml_got(&L->y, v));
    if (rb_yaml_check_keys(&L->y, v, "in laws", dir_names) < 0) return -1;
    if (v->data.mapping.pairs.top == v->data.mapping.pairs.start)
        return rb_yaml_fail(&L->y, v, "key 'laws': a bushing needs at least one law");
    const char *used[RB_DIR_COUNT + 1] = {0};
    for (int d = 0, n = 0; d < RB_DIR_COUNT; d++)
        if (dir_used[type] >> d & 1u) used[n++] = dir_names[d];
    for (int d = 0; d < RB_DIR_COUNT; d++) {
        yaml_node_t *lv = rb_yaml_find(&L->y, v, dir_names[d]);
        if (!lv) continue;
        if (!(dir_used[type] >> d & 1u)) {
            char list[64];
            rb_yaml_join(list, sizeof list, used);
            return rb_yaml_fail(&L->y, rb_yaml_find_key(&L->y, v, dir_names[d]),
                                "bushing direction '%s' is not used by a %s joint (it uses: %s)",
                                dir_names[d], joint_types[type], list);
        }
        if (rb_ld_law_ref(L, lv, dir_names[d], jname, dir_names[d], &law[d]) < 0) return -1;
    }
    return 0;
}

int rb_ld_load_joint(loader *L, const yaml_node_t *map, int item)
{
    const char *name = NULL;
    if (rb_ld_elem_begin(L, map, "joints", item, K_JOINT, joint_keys, &name) < 0) return -1;
    int type = 0, model = RB_IDEAL, b[2];
    if (rb_yaml_get_enum(&L->y, map, "type", 1, joint_types, &type) < 0) return -1;
    if (rb_yaml_get_enum(&L->y, map, "model", 0, joint_models, &model) < 0) return -1;
    if (rb_ld_load_joint_models(L, map, &model) < 0) return -1;
    const char *const *keys = type == RB_JOINT_SPHERICAL  ? joint_keys_spherical
                              : type == RB_JOINT_DISTANCE ? joint_keys_distance
                                                          : joint_keys_axis;
    char what[48];
    snprintf(what, sizeof what, "a %s joint", joint_types[type]);
    if (rb_yaml_check_type_keys(&L->y, map, keys, what) < 0) return -1;
    if (model == RB_BUSHING && type == RB_JOINT_DISTANCE)
        return rb_yaml_fail(&L->y, rb_yaml_find(&L->y, map, "model"),
                            "a distance joint is ideal only (got model %s)",
                            rb_yaml_got(&L->y, rb_yaml_find(&L->y, map, "model")));
    yaml_node_t *lk = rb_yaml_find_key(&L->y, map, "laws");
    if (model == RB_IDEAL && lk && !rb_yaml_find_key(&L->y, map, "models"))
        return rb_yaml_fail(&L->y, lk,
                            "key 'laws' needs model: bushing (or a bushing in `models`)");
    if (model == RB_BUSHING && !lk)
        return rb_yaml_fail(&L->y, map,
                            "missing required key 'laws' (a bushing needs at least one law)");
    if (rb_ld_load_body_refs(L, map, 2, b) < 0) return -1;

    double si[3], sj[3], ai[3] = {0, 0, 1}, aj[3] = {0, 0, 1}, hi[3] = {1, 0, 0}, hj[3] = {1, 0, 0},
                         length = -1.0, ddir[3] = {1, 0, 0};
    if (rb_yaml_get_vec(&L->y, map, "point_i", 3, 1, si) < 0 ||
        rb_yaml_get_vec(&L->y, map, "point_j", 3, 1, sj) < 0)
        return -1;
    if (type != RB_JOINT_SPHERICAL && type != RB_JOINT_DISTANCE) {
        if (rb_ld_load_axis(L, map, 'i', si, 1, ai) < 0 ||
            rb_ld_load_axis(L, map, 'j', sj, 1, aj) < 0)
            return -1;
        if (rb_ld_load_refs(L, map, b[0], b[1], ai, aj, hi, hj) < 0) return -1;
    }
    if (rb_yaml_get_num(&L->y, map, "length", 0, RB_YAML_POSITIVE, &length) < 0) return -1;
    int law[RB_DIR_COUNT] = {-1, -1, -1, -1};
    if (lk && load_joint_laws(L, rb_yaml_find(&L->y, map, "laws"), type, name, law) < 0) return -1;
    if (model == RB_IDEAL) /* laws kept for the variants that make it a bushing */
        for (int q = 0; q < RB_DIR_COUNT; q++)
            law[q] = -1;
    rb_drive drive = {0};
    int target = RB_DRIVE_POINT;
    yaml_node_t *dv = rb_yaml_find(&L->y, map, "drive");
    if (dv && rb_ld_load_drive(L, dv, type, model, &drive, &target, ddir) < 0) return -1;
    char mname[RB_NAME_MAX];
    int mirror;
    if (rb_ld_get_mirror(L, map, K_JOINT, name, mname, &mirror) < 0) return -1;
    if (mirror && rb_ld_check_mirror_ends(L, map, b[0], b[1]) < 0) return -1;

    rb_joint *j = rb_spec_add_joint(L->s, name, type, model, b[0], b[1]);
    if (!j) return rb_yaml_oom(&L->y, map);
    v3_copy(j->si, si);
    v3_copy(j->sj, sj);
    v3_copy(j->ai, ai);
    v3_copy(j->aj, aj);
    v3_copy(j->hi, hi);
    v3_copy(j->hj, hj);
    j->length = length;
    j->drive = drive;
    j->drive_target = target;
    v3_copy(j->drive_dir, ddir);
    memcpy(j->law, law, sizeof law);
    j->src_line = rb_yaml_line(map);
    j->src_col = rb_yaml_col(map);
    if (!mirror) return 0;

    int k = L->s->njoint - 1;
    rb_joint *m = rb_spec_add_joint(L->s, mname, type, model, b[0], b[1]);
    if (!m) return rb_yaml_oom(&L->y, map);
    rb_joint orig = L->s->joint[k];
    *m = orig;
    memcpy(m->name, mname, sizeof mname);
    m->bi = rb_ld_mirror_body(L, orig.bi);
    m->bj = rb_ld_mirror_body(L, orig.bj);
    double *vecs[] = {m->si, m->sj, m->ai, m->aj, m->hi, m->hj, m->drive_dir};
    for (size_t v = 0; v < sizeof vecs / sizeof vecs[0]; v++)
        rb_ld_mirror_vec(vecs[v]);
    if (m->drive_target == RB_DRIVE_ANGLE) mirror_angle_drive(&m->drive);
    return 0;
}
