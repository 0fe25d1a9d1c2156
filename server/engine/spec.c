/* spec.c: a model under construction, built by hand (tests) or by the YAML loader. */
#include "rb.h"

#include <stdlib.h>
#include <string.h>

rb_spec *rb_spec_new(void)
{
    rb_spec *s = calloc(1, sizeof *s);
    if (!s) return NULL;
    s->gravity[2] = -9.81;
    s->baumgarte_alpha = 10.0;
    s->baumgarte_beta = 10.0;
    s->regularization = 1e-10;
    s->drift_warn = 1e-3;
    s->refine = 1;
    s->spin.body[0] = s->spin.body[1] = s->spin.input = -1;
    rb_road_init(&s->road, 0.0);
    strcpy(s->integ.table, "zonneveld_5_3_4");
    s->integ.dt = 1e-3;
    s->integ.substeps = 1;
    s->integ.safety = 0.8;
    s->integ.rtol = 1e-8;
    s->integ.atol = 1e-10;
    return s;
}

void rb_spec_free(rb_spec *s)
{
    if (!s) return;
    for (int k = 0; k < s->nlaw; k++)
        rb_law_free_table(&s->law[k]);
    rb_road_free(&s->road);
    free(s->body);
    free(s->joint);
    free(s->force);
    free(s->law);
    free(s->input_name);
    free(s);
}

/* Grow an array of elements of size sz to hold n + 1. */
static void *grow(void *arr, int *cap, int n, size_t sz)
{
    if (n < *cap) return arr;
    int nc = *cap ? 2 * *cap : 8;
    void *na = realloc(arr, (size_t)nc * sz);
    if (!na) return NULL;
    memset((char *)na + (size_t)*cap * sz, 0, (size_t)(nc - *cap) * sz);
    *cap = nc;
    return na;
}

static void set_name(char *dst, const char *name)
{
    strncpy(dst, name ? name : "", RB_NAME_MAX - 1);
    dst[RB_NAME_MAX - 1] = 0;
}

rb_body *rb_spec_add_body(rb_spec *s, const char *name)
{
    rb_body *arr = grow(s->body, &s->cap_body, s->nbody, sizeof *arr);
    if (!arr) return NULL;
    s->body = arr;
    rb_body *b = &arr[s->nbody++];
    memset(b, 0, sizeof *b);
    set_name(b->name, name);
    b->mass = 1.0;
    b->inertia[0] = b->inertia[4] = b->inertia[8] = 1.0;
    b->p0[0] = 1.0;
    return b;
}

rb_joint *rb_spec_add_joint(rb_spec *s, const char *name, int type, int model, int bi, int bj)
{
    rb_joint *arr = grow(s->joint, &s->cap_joint, s->njoint, sizeof *arr);
    if (!arr) return NULL;
    s->joint = arr;
    rb_joint *j = &arr[s->njoint++];
    memset(j, 0, sizeof *j);
    set_name(j->name, name);
    j->type = type;
    j->model = model;
    j->bi = bi;
    j->bj = bj;
    j->ai[2] = j->aj[2] = 1.0;
    j->hi[0] = j->hj[0] = 1.0;
    j->length = -1.0;
    j->drive_dir[0] = 1.0;
    for (int k = 0; k < RB_DIR_COUNT; k++)
        j->law[k] = -1;
    j->bushing = -1;
    return j;
}

rb_force *rb_spec_add_force(rb_spec *s, const char *name, int type, int bi, int bj)
{
    rb_force *arr = grow(s->force, &s->cap_force, s->nforce, sizeof *arr);
    if (!arr) return NULL;
    s->force = arr;
    rb_force *f = &arr[s->nforce++];
    memset(f, 0, sizeof *f);
    set_name(f->name, name);
    f->type = type;
    f->bi = bi;
    f->bj = bj;
    f->ai[2] = f->aj[2] = 1.0;
    f->hi[0] = f->hj[0] = 1.0;
    f->spring_law = f->damper_law = -1;
    f->length0 = -1.0;
    f->friction_speed = 1.0;
    f->point_dir[0] = 1.0;
    f->tire_index = -1;
    if (type == RB_FORCE_TIRE) {
        rb_tire_params_paper(&f->tire, 0.0);
        f->ai[0] = 0, f->ai[1] = 1, f->ai[2] = 0;
    }
    return f;
}

rb_law *rb_spec_add_law(rb_spec *s, const char *name, int kind)
{
    rb_law *arr = grow(s->law, &s->cap_law, s->nlaw, sizeof *arr);
    if (!arr) return NULL;
    s->law = arr;
    rb_law *l = &arr[s->nlaw++];
    memset(l, 0, sizeof *l);
    set_name(l->name, name);
    l->kind = kind;
    return l;
}

int rb_spec_add_input(rb_spec *s, const char *name)
{
    int k = rb_spec_find_input(s, name);
    if (k >= 0) return k;
    char(*na)[RB_NAME_MAX] = realloc(s->input_name, (size_t)(s->ninput + 1) * RB_NAME_MAX);
    if (!na) return -1;
    s->input_name = na;
    set_name(s->input_name[s->ninput], name);
    return s->ninput++;
}

int rb_spec_find_body(const rb_spec *s, const char *name)
{
    if (!strcmp(name, "ground") || !strcmp(name, "world")) return RB_GROUND;
    for (int k = 0; k < s->nbody; k++)
        if (!strcmp(s->body[k].name, name)) return k;
    return -2;
}

int rb_spec_find_law(const rb_spec *s, const char *name)
{
    for (int k = 0; k < s->nlaw; k++)
        if (!strcmp(s->law[k].name, name)) return k;
    return -1;
}

int rb_spec_find_input(const rb_spec *s, const char *name)
{
    for (int k = 0; k < s->ninput; k++)
        if (!strcmp(s->input_name[k], name)) return k;
    return -1;
}

int rb_road_copy(rb_road *dst, const rb_road *src)
{
    rb_road_init(dst, src->z0);
    dst->mu_scale = src->mu_scale;
    dst->query = src->query;
    dst->query_ctx = src->query_ctx;
    for (int k = 0; k < src->nbump; k++)
        if (rb_road_add_bump(dst, &src->bump[k])) goto fail;
    if (src->nprofile > 0 && rb_road_set_profile(dst, src->nprofile, src->px, src->pz)) goto fail;
    return 0;
fail:
    rb_road_free(dst);
    return -1;
}

int rb_spec_set_road(rb_spec *s, const rb_road *r)
{
    rb_road copy;
    if (rb_road_copy(&copy, r)) return -1;
    rb_road_free(&s->road);
    s->road = copy;
    return 0;
}

int rb_spec_scale_laws(rb_spec *s, const char *prefix, double factor)
{
    int n = 0;
    size_t lp = strlen(prefix);
    for (int k = 0; k < s->nlaw; k++) {
        rb_law *l = &s->law[k];
        if (strncmp(l->name, prefix, lp)) continue;
        l->k *= factor;
        for (int c = 0; c < l->ncoef; c++)
            l->coef[c] *= factor;
        for (int c = 0; c < l->npts; c++)
            l->y[c] *= factor;
        n++;
    }
    return n;
}
