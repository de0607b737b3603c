/* Light-space extent of a volume's data for directional shadow rays. See shadow_extent.h. */
#include "haze/shadow_extent.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Cells at most: 2 MiB of doubles. */
#define MAX_CELLS (1 << 18)

/* Plane coordinates are padded by this fraction of a cell, and far values by this many world
 * units per unit of |w|, so rounding never drops a box from a cell it touches. */
#define CELL_MARGIN 1e-3
#define W_MARGIN 1e-9

typedef struct bounds {
    double lo[3], hi[3]; /* u, v, w */
} bounds;

/* The (u, v, w) bounds of the world image of the index box [lo, hi]. */
static void project(const haze_tree *t, const haze_shadow_extent *e, const double lo[3],
                    const double hi[3], bounds *b)
{
    for (int a = 0; a < 3; ++a) {
        b->lo[a] = HUGE_VAL;
        b->hi[a] = -HUGE_VAL;
    }
    const double *axes[3] = {e->u, e->v, e->w};
    for (int c = 0; c < 8; ++c) {
        const double p[3] = {c & 4 ? hi[0] : lo[0], c & 2 ? hi[1] : lo[1], c & 1 ? hi[2] : lo[2]};
        double q[3];
        haze_affine_point((const double(*)[4])t->index_to_world, p, q);
        for (int a = 0; a < 3; ++a) {
            const double s = axes[a][0] * q[0] + axes[a][1] * q[1] + axes[a][2] * q[2];
            b->lo[a] = s < b->lo[a] ? s : b->lo[a];
            b->hi[a] = s > b->hi[a] ? s : b->hi[a];
        }
    }
}

/* The cell range [*c0, *c1] that plane coordinates [lo, hi] touch, clamped to the map. */
static void cell_range(double lo, double hi, double origin, double inv_cell, int n, int *c0,
                       int *c1)
{
    const double a = floor((lo - origin) * inv_cell - CELL_MARGIN);
    const double b = floor((hi - origin) * inv_cell + CELL_MARGIN);
    *c0 = a < 0.0 ? 0 : (a > n - 1 ? n - 1 : (int)a);
    *c1 = b < 0.0 ? 0 : (b > n - 1 ? n - 1 : (int)b);
}

typedef struct mark_ctx {
    const haze_tree *tree;
    haze_shadow_extent *e;
} mark_ctx;

static bool mark(void *ctx, const int64_t lo[3], const int64_t hi[3])
{
    const mark_ctx *mc = ctx;
    haze_shadow_extent *e = mc->e;
    const double l[3] = {(double)lo[0], (double)lo[1], (double)lo[2]};
    const double h[3] = {(double)hi[0], (double)hi[1], (double)hi[2]};
    bounds b;
    project(mc->tree, e, l, h, &b);
    const double far = b.hi[2] + W_MARGIN * (fabs(b.hi[2]) + 1.0);
    int u0, u1, v0, v1;
    cell_range(b.lo[0], b.hi[0], e->u0, e->inv_cell, e->nu, &u0, &u1);
    cell_range(b.lo[1], b.hi[1], e->v0, e->inv_cell, e->nv, &v0, &v1);
    for (int v = v0; v <= v1; ++v)
        for (int u = u0; u <= u1; ++u) {
            double *f = &e->far[(size_t)v * (size_t)e->nu + (size_t)u];
            if (far > *f)
                *f = far;
        }
    return true;
}

static double mean_voxel_size(const haze_tree *t)
{
    double s = 0.0;
    for (int c = 0; c < 3; ++c) {
        const double x = t->index_to_world[0][c], y = t->index_to_world[1][c],
                     z = t->index_to_world[2][c];
        s += sqrt(x * x + y * y + z * z);
    }
    return s / 3.0;
}

haze_status haze_shadow_extent_build(const haze_tree *tree, const double direction[3],
                                     haze_shadow_extent **out, haze_error *err)
{
    *out = NULL;
    const haze_ibox *db = &tree->data_bbox;
    if (db->min[0] > db->max[0] || db->min[1] > db->max[1] || db->min[2] > db->max[2])
        return HAZE_OK;
    if (!(tree->background <= 0.0f))
        return HAZE_OK; /* a positive (or NaN) background: unstored space has density too */
    const double len = sqrt(direction[0] * direction[0] + direction[1] * direction[1] +
                            direction[2] * direction[2]);
    if (!(len > 0.0) || !isfinite(len))
        return HAZE_OK;
    haze_shadow_extent *e = calloc(1, sizeof *e);
    if (e == NULL)
        return haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "shadow extent: out of memory");
    for (int a = 0; a < 3; ++a)
        e->w[a] = -direction[a] / len;
    /* u: w crossed with the axis it is least aligned with; v = w x u. */
    int least = 0;
    for (int a = 1; a < 3; ++a)
        if (fabs(e->w[a]) < fabs(e->w[least]))
            least = a;
    double axis[3] = {0.0, 0.0, 0.0};
    axis[least] = 1.0;
    e->u[0] = e->w[1] * axis[2] - e->w[2] * axis[1];
    e->u[1] = e->w[2] * axis[0] - e->w[0] * axis[2];
    e->u[2] = e->w[0] * axis[1] - e->w[1] * axis[0];
    const double ul = sqrt(e->u[0] * e->u[0] + e->u[1] * e->u[1] + e->u[2] * e->u[2]);
    for (int a = 0; a < 3; ++a)
        e->u[a] /= ul;
    e->v[0] = e->w[1] * e->u[2] - e->w[2] * e->u[1];
    e->v[1] = e->w[2] * e->u[0] - e->w[0] * e->u[2];
    e->v[2] = e->w[0] * e->u[1] - e->w[1] * e->u[0];

    /* The map covers the data box (grown by the footprint), in cells of about two voxels. */
    const double lo[3] = {(double)db->min[0] - 1.0, (double)db->min[1] - 1.0,
                          (double)db->min[2] - 1.0},
                 hi[3] = {(double)db->max[0] + 1.0, (double)db->max[1] + 1.0,
                          (double)db->max[2] + 1.0};
    bounds all;
    project(tree, e, lo, hi, &all);
    double cell = 2.0 * mean_voxel_size(tree);
    const double su = all.hi[0] - all.lo[0], sv = all.hi[1] - all.lo[1];
    if (!(cell > 0.0) || !isfinite(cell) || !isfinite(su) || !isfinite(sv)) {
        free(e);
        return HAZE_OK;
    }
    while ((su / cell + 2.0) * (sv / cell + 2.0) > (double)MAX_CELLS)
        cell *= 2.0;
    e->inv_cell = 1.0 / cell;
    e->u0 = all.lo[0] - cell;
    e->v0 = all.lo[1] - cell;
    e->nu = (int)ceil(su / cell) + 2;
    e->nv = (int)ceil(sv / cell) + 2;
    const size_t n = (size_t)e->nu * (size_t)e->nv;
    e->far = malloc(n * sizeof *e->far);
    if (e->far == NULL) {
        free(e);
        return haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "shadow extent: out of memory");
    }
    for (size_t i = 0; i < n; ++i)
        e->far[i] = -HUGE_VAL;
    mark_ctx mc = {tree, e};
    haze_tree_field_regions(tree, mark, &mc);
    *out = e;
    return HAZE_OK;
}

void haze_shadow_extent_destroy(haze_shadow_extent *e)
{
    if (e == NULL)
        return;
    free(e->far);
    free(e);
}

double haze_shadow_extent_reach(const haze_shadow_extent *e, const double p[3])
{
    const double pu = e->u[0] * p[0] + e->u[1] * p[1] + e->u[2] * p[2];
    const double pv = e->v[0] * p[0] + e->v[1] * p[1] + e->v[2] * p[2];
    const double cu = floor((pu - e->u0) * e->inv_cell), cv = floor((pv - e->v0) * e->inv_cell);
    if (!(cu >= 0.0 && cu < (double)e->nu && cv >= 0.0 && cv < (double)e->nv))
        return HUGE_VAL; /* off the map (or not finite): no clip */
    const double far = e->far[(size_t)cv * (size_t)e->nu + (size_t)cu];
    if (far == -HUGE_VAL)
        return -HUGE_VAL;
    const double pw = e->w[0] * p[0] + e->w[1] * p[1] + e->w[2] * p[2];
    return far - pw;
}
