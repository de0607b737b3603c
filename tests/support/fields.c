/* Test support: see fields.h. */
#include "support/unit.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "support/fields.h"

static int32_t floor_div8(int32_t x)
{
    return x >= 0 ? x / 8 : -((-x + 7) / 8);
}

static haze_tree *finish(haze_tree_builder *b, const double m[4][4])
{
    if (m != NULL)
        assert_int_equal(haze_tree_builder_set_transform(b, m, NULL), HAZE_OK);
    haze_tree *t = NULL;
    assert_int_equal(haze_tree_builder_finish(b, NULL, &t, NULL), HAZE_OK);
    return t;
}

haze_tree *fields_leaf_tree(const int32_t lo[3], const int32_t hi[3], field_fn fn, const void *ctx,
                            const double index_to_world[4][4], bool skip_zero)
{
    haze_tree_builder *b = NULL;
    assert_int_equal(haze_tree_builder_create(0.0f, &b, NULL), HAZE_OK);
    int32_t blo[3], bhi[3];
    for (int a = 0; a < 3; ++a) {
        blo[a] = floor_div8(lo[a]);
        bhi[a] = floor_div8(hi[a]);
    }
    float values[HAZE_LEAF_SIZE];
    for (int32_t x = blo[0]; x <= bhi[0]; ++x)
        for (int32_t y = blo[1]; y <= bhi[1]; ++y)
            for (int32_t z = blo[2]; z <= bhi[2]; ++z) {
                const int32_t o[3] = {x * 8, y * 8, z * 8};
                bool any = false;
                for (int v = 0; v < HAZE_LEAF_SIZE; ++v) {
                    values[v] =
                        (float)fn(ctx, o[0] + (v >> 6), o[1] + ((v >> 3) & 7), o[2] + (v & 7));
                    any = any || values[v] != 0.0f;
                }
                if (skip_zero && !any)
                    continue;
                uint32_t li;
                assert_int_equal(haze_tree_builder_add_leaf(b, o, &li, NULL), HAZE_OK);
                haze_leaf *leaf = haze_tree_builder_leaf(b, li);
                memcpy(leaf->values, values, sizeof values);
                memset(haze_tree_builder_leaf_mask(b, leaf), 0xff, HAZE_LEAF_MASK_WORDS * 8);
            }
    return finish(b, index_to_world);
}

void fields_add_box_leaves(haze_tree_builder *b, const int32_t lo[3], const int32_t hi[3], float v)
{
    for (int32_t x = lo[0]; x < hi[0]; x += 8)
        for (int32_t y = lo[1]; y < hi[1]; y += 8)
            for (int32_t z = lo[2]; z < hi[2]; z += 8) {
                uint32_t li;
                assert_int_equal(haze_tree_builder_add_leaf(b, (int32_t[3]){x, y, z}, &li, NULL),
                                 HAZE_OK);
                haze_leaf *leaf = haze_tree_builder_leaf(b, li);
                for (int n = 0; n < HAZE_LEAF_SIZE; ++n)
                    leaf->values[n] = v;
                memset(haze_tree_builder_leaf_mask(b, leaf), 0xff, HAZE_LEAF_MASK_WORDS * 8);
            }
}

haze_tree *fields_box_tree(const int32_t lo[3], const int32_t hi[3], float v, int level,
                           const double index_to_world[4][4])
{
    haze_tree_builder *b = NULL;
    assert_int_equal(haze_tree_builder_create(0.0f, &b, NULL), HAZE_OK);
    if (level == 0)
        fields_add_box_leaves(b, lo, hi, v);
    const int32_t step = level == 2 ? 128 : 8;
    for (int32_t x = lo[0]; level > 0 && x < hi[0]; x += step)
        for (int32_t y = lo[1]; y < hi[1]; y += step)
            for (int32_t z = lo[2]; z < hi[2]; z += step)
                assert_int_equal(haze_tree_builder_add_tile(b, (haze_level)level,
                                                            (int32_t[3]){x, y, z}, v, true, NULL),
                                 HAZE_OK);
    return finish(b, index_to_world);
}

double fields_tree_voxel(const void *ctx, int32_t i, int32_t j, int32_t k)
{
    return (double)haze_tree_value((const haze_tree *)ctx, i, j, k);
}

static long double clean(double v)
{
    return v > 0.0 && v <= DBL_MAX ? (long double)v : 0.0L;
}

/* Next integer crossing of axis a after index n (n counts crossings from the start). */
typedef struct axis_walk {
    bool moves;
    double o, d;
    int64_t next, last, step; /* the next integer plane to cross, the last one, +-1 */
} axis_walk;

static double walk_t(const axis_walk *w)
{
    return w->moves && (w->step > 0 ? w->next <= w->last : w->next >= w->last)
               ? ((double)w->next - w->o) / w->d
               : HUGE_VAL;
}

long double fields_ray_integral(field_fn fn, const void *ctx, const double o[3], const double d[3],
                                double t0, double t1)
{
    static const long double gx[3] = {-0.774596669241483377035853079956479922L, 0.0L,
                                      0.774596669241483377035853079956479922L};
    static const long double gw[3] = {5.0L / 9.0L, 8.0L / 9.0L, 5.0L / 9.0L};
    axis_walk w[3];
    for (int a = 0; a < 3; ++a) {
        w[a].moves = d[a] != 0.0;
        w[a].o = o[a];
        w[a].d = d[a];
        if (!w[a].moves)
            continue;
        const double p0 = o[a] + t0 * d[a], p1 = o[a] + t1 * d[a];
        if (d[a] > 0.0) {
            w[a].step = 1;
            w[a].next = (int64_t)floor(p0) + 1;
            w[a].last = (int64_t)ceil(p1) - 1;
        } else {
            w[a].step = -1;
            w[a].next = (int64_t)ceil(p0) - 1;
            w[a].last = (int64_t)floor(p1) + 1;
        }
    }
    long double sum = 0.0L;
    double ta = t0;
    while (ta < t1) {
        int axis = 0;
        double tn = walk_t(&w[0]);
        for (int a = 1; a < 3; ++a)
            if (walk_t(&w[a]) < tn) {
                tn = walk_t(&w[a]);
                axis = a;
            }
        const double tb = tn < t1 ? tn : t1;
        if (tb > ta) {
            const long double tm = 0.5L * ((long double)ta + (long double)tb),
                              half = 0.5L * ((long double)tb - (long double)ta);
            int32_t cell[3];
            for (int a = 0; a < 3; ++a)
                cell[a] = (int32_t)floorl((long double)o[a] + tm * (long double)d[a]);
            long double c[8];
            for (int n = 0; n < 8; ++n)
                c[n] =
                    clean(fn(ctx, cell[0] + (n >> 2), cell[1] + ((n >> 1) & 1), cell[2] + (n & 1)));
            long double piece = 0.0L;
            for (int g = 0; g < 3; ++g) {
                const long double t = tm + half * gx[g];
                long double f[3];
                for (int a = 0; a < 3; ++a)
                    f[a] = (long double)o[a] + t * (long double)d[a] - cell[a];
                const long double c00 = c[0] + (c[1] - c[0]) * f[2],
                                  c01 = c[2] + (c[3] - c[2]) * f[2];
                const long double c10 = c[4] + (c[5] - c[4]) * f[2],
                                  c11 = c[6] + (c[7] - c[6]) * f[2];
                const long double c0 = c00 + (c01 - c00) * f[1], c1 = c10 + (c11 - c10) * f[1];
                piece += gw[g] * (c0 + (c1 - c0) * f[0]);
            }
            sum += piece * half;
            ta = tb;
        }
        if (!(tn < t1))
            break;
        w[axis].next += w[axis].step;
    }
    return sum;
}

void fields_to_index(const haze_tree *t, const double o[3], const double d[3], double io[3],
                     double id[3])
{
    for (int r = 0; r < 3; ++r) {
        const double *m = t->world_to_index[r];
        io[r] = m[0] * o[0] + m[1] * o[1] + m[2] * o[2] + m[3];
        id[r] = m[0] * d[0] + m[1] * d[1] + m[2] * d[2];
    }
}

float fields_round_half(float v)
{
    if (!isfinite(v) || v == 0.0f)
        return v;
    int e;
    (void)frexpf(v, &e); /* |v| = m 2^e, m in [0.5, 1) */
    /* Half has 11 significant bits down to 2^-14, then a fixed quantum of 2^-24. */
    int q = e - 11;
    if (q < -24)
        q = -24;
    const double r = rint(ldexp((double)v, -q));
    const double h = ldexp(r, q);
    return fabs(h) > 65504.0 ? copysignf(INFINITY, v) : (float)h;
}

void stats_add(stats *s, double x)
{
    s->n += 1.0;
    const double delta = x - s->mean;
    s->mean += delta / s->n;
    s->m2 += delta * (x - s->mean);
}

double stats_stderr(const stats *s)
{
    return s->n > 1.0 ? sqrt(s->m2 / (s->n - 1.0) / s->n) : HUGE_VAL;
}

haze_volume fields_volume(const haze_tree *t, haze_model model, double sigma)
{
    haze_volume v = {.density = t, .material = HAZE_MATERIAL_DEFAULT};
    v.material.model = model;
    v.material.sigma = sigma;
    return v;
}

haze_integrate_options fields_options(haze_estimator e)
{
    haze_integrate_options o = HAZE_INTEGRATE_OPTIONS_DEFAULT;
    o.estimator = e;
    o.t_min = 0.0;
    return o;
}

void fields_unit(double d[3])
{
    const double n = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    for (int a = 0; a < 3; ++a)
        d[a] /= n;
}

double fields_sigma_tau(const haze_tree *t, field_fn fn, const void *ctx, const haze_ray *ray,
                        double sigma, double t0, double t1)
{
    double io[3], id[3];
    fields_to_index(t, ray->origin, ray->dir, io, id);
    return sigma * (double)fields_ray_integral(fn, ctx, io, id, t0, t1);
}

double box_fn(const void *ctx, int32_t i, int32_t j, int32_t k)
{
    const box_ctx *b = ctx;
    const int32_t p[3] = {i, j, k};
    for (int a = 0; a < 3; ++a)
        if (p[a] < b->lo[a] || p[a] >= b->hi[a])
            return 0.0;
    return b->v;
}
