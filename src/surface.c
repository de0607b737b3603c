/* The first crossing of a ray with an isosurface of the trilinear field: a coarse-to-fine walk over
 * the blocks that straddle the isovalue, and the cubic along the ray in each cell. surface.h. */
#include "haze/surface.h"

#include "haze/hdda.h"

#include <math.h>
#include <string.h>

/* log2 of the block edge at each walk level: cells, leaves, lower nodes, upper nodes. */
static const int level_log2[4] = {0, 3, 7, 12};

typedef struct walker {
    const haze_tree *tree;
    haze_accessor acc;
    double o[3], d[3]; /* the ray in index space; t stays the world distance */
    double iso;
    int sign;                /* sign of field - iso where the walk is (0: not known yet) */
    const haze_leaf *leaf;   /* the leaf whose cells are being walked, or NULL (a tile's cells) */
    const haze_lower *lower; /* the lower node whose 8^3 blocks are being walked, or NULL */
    bool found;
    bool hit_in_cell; /* the hit came from a cell's cubic (hit_cell, hit_corner) */
    double t_hit;
    int32_t hit_cell[3];
    float hit_corner[8];
    haze_surface_stats st;
} walker;

/* ---- The cubic ---------------------------------------------------------------------------- */

static double cubic_at(const double c[4], double s)
{
    return ((c[3] * s + c[2]) * s + c[1]) * s + c[0];
}

static int sign_of(double v)
{
    return (v > 0.0) - (v < 0.0);
}

/* The root of c in [a, b], where c(a) and c(b) have opposite signs and c is monotone: Newton
 * steps kept inside the shrinking bracket, bisection when a step leaves it. */
static double refine(const double c[4], double a, double b, double fa)
{
    for (int it = 0; it < 100; ++it) {
        const double m = 0.5 * (a + b);
        if (!(b - a > 1e-15 * (fabs(a) + fabs(b))) || m == a || m == b)
            break;
        const double fm = cubic_at(c, m);
        if (fm == 0.0)
            return m;
        if (sign_of(fm) == sign_of(fa)) {
            a = m;
            fa = fm;
        } else {
            b = m;
        }
        /* A Newton step from the new bracket's midpoint, taken when it stays inside. */
        const double x = 0.5 * (a + b);
        const double fx = cubic_at(c, x), dfx = (3.0 * c[3] * x + 2.0 * c[2]) * x + c[1];
        if (dfx != 0.0) {
            const double n = x - fx / dfx;
            if (n > a && n < b) {
                const double fn = cubic_at(c, n);
                if (fn == 0.0)
                    return n;
                if (sign_of(fn) == sign_of(fa)) {
                    a = n;
                    fa = fn;
                } else {
                    b = n;
                }
            }
        }
    }
    return 0.5 * (a + b);
}

double haze_cubic_first_root(const double c[4], double len)
{
    if (!(len >= 0.0))
        return -1.0;
    /* Split [0, len] at the extrema (the derivative's roots), so each piece is monotone. */
    double cuts[4] = {0.0, 0.0, 0.0, 0.0};
    int n = 1;
    const double qa = 3.0 * c[3], qb = 2.0 * c[2], qc = c[1];
    double r[2];
    int nr = 0;
    if (qa != 0.0) {
        const double disc = qb * qb - 4.0 * qa * qc;
        if (disc >= 0.0) {
            /* The cancellation-free pair of roots. */
            const double q = -0.5 * (qb + copysign(sqrt(disc), qb));
            if (q != 0.0) {
                r[nr++] = q / qa;
                r[nr++] = qc / q;
            } else {
                r[nr++] = 0.0;
            }
        }
    } else if (qb != 0.0) {
        r[nr++] = -qc / qb;
    }
    if (nr == 2 && r[0] > r[1]) {
        const double tmp = r[0];
        r[0] = r[1];
        r[1] = tmp;
    }
    for (int i = 0; i < nr; ++i)
        if (r[i] > cuts[n - 1] && r[i] < len)
            cuts[n++] = r[i];
    cuts[n++] = len;
    double fa = cubic_at(c, 0.0);
    if (fa == 0.0)
        return 0.0;
    for (int i = 0; i + 1 < n; ++i) {
        const double a = cuts[i], b = cuts[i + 1];
        const double fb = cubic_at(c, b);
        if (fb == 0.0)
            return b;
        if (sign_of(fa) != sign_of(fb))
            return refine(c, a, b, fa);
        fa = fb;
    }
    return -1.0;
}

/* The cubic in s = t - ta of the trilinear field minus iso along the ray in the cell whose corners
 * are f (ordered dx*4 + dy*2 + dz), where the ray at ta is at local position a in [0, 1]^3. */
static void cell_cubic(const float f[8], double iso, const double a[3], const double d[3],
                       double c[4])
{
    c[0] = c[1] = c[2] = c[3] = 0.0;
    for (int n = 0; n < 8; ++n) {
        /* Each weight is linear in s: w = p + q s (1 - x for the low corner, x for the high). */
        double p[3], q[3];
        for (int ax = 0; ax < 3; ++ax) {
            const int bit = (n >> (2 - ax)) & 1;
            p[ax] = bit ? a[ax] : 1.0 - a[ax];
            q[ax] = bit ? d[ax] : -d[ax];
        }
        const double v = (double)f[n] - iso;
        const double pp = p[0] * p[1], pq = p[0] * q[1] + q[0] * p[1], qq = q[0] * q[1];
        c[0] += v * pp * p[2];
        c[1] += v * (pp * q[2] + pq * p[2]);
        c[2] += v * (pq * q[2] + qq * p[2]);
        c[3] += v * qq * q[2];
    }
}

/* ---- The walk ----------------------------------------------------------------------------- */

/* min and max inline (the libm calls cost more than the walk around them); NaN is dropped. */
static inline float lesser(float a, float b)
{
    return b < a ? b : a;
}

static inline float greater(float a, float b)
{
    return b > a ? b : a;
}

/* The value range of the level-L block at origin (i, j, k) (a leaf, node or tile of its size, or
 * a coarser tile or the background around it). */
static void block_range(walker *w, int level, int64_t i, int64_t j, int64_t k, float *lo, float *hi)
{
    if (i > INT32_MAX || j > INT32_MAX || k > INT32_MAX || i < INT32_MIN || j < INT32_MIN ||
        k < INT32_MIN) {
        *lo = *hi = w->tree->background;
        return;
    }
    const haze_probe p = haze_accessor_probe(&w->acc, (int32_t)i, (int32_t)j, (int32_t)k);
    if ((int)p.level >= level) {
        *lo = *hi = p.value;
    } else if (level == 3) {
        *lo = p.upper->min;
        *hi = p.upper->max;
    } else if (level == 2) {
        *lo = p.lower->min;
        *hi = p.lower->max;
    } else {
        *lo = p.leaf->min;
        *hi = p.leaf->max;
    }
}

/* The range of a slot of an internal node: its child's min/max or its tile value. */
static void slot_range(const haze_tree *t, int level, const uint64_t *child_mask,
                       const haze_slot *slots, uint32_t n, float *lo, float *hi)
{
    if (!haze_mask_on(child_mask, n)) {
        *lo = *hi = slots[n].value;
    } else if (level == 1) {
        *lo = t->leaves[slots[n].child].min;
        *hi = t->leaves[slots[n].child].max;
    } else {
        *lo = t->lowers[slots[n].child].min;
        *hi = t->lowers[slots[n].child].max;
    }
}

/* Whether the cells of the level-L block at origin can reach the isovalue: its values and those
 * of the 7 blocks across its upper faces (which the cells' corners read) straddle it. Where they
 * do not, *side is the sign of the field there. A leaf reads its neighbors without a descent, and
 * a block inside a lower or upper node reads the node's slots for the neighbors it also holds. */
static bool block_straddles(walker *w, int level, const int64_t origin[3], int *side)
{
    float lo = INFINITY, hi = -INFINITY;
    const int64_t size = (int64_t)1 << level_log2[level];
    if (level == 1 && w->lower != NULL) {
        /* A block of the lower node being walked: its slot, without a descent. */
        const haze_lower *ln = w->lower;
        const uint32_t n =
            haze_lower_offset((int32_t)origin[0], (int32_t)origin[1], (int32_t)origin[2]);
        if (haze_mask_on(ln->child_mask, n)) {
            const haze_leaf *leaf = &w->tree->leaves[ln->slots[n].child];
            w->leaf = leaf;
            lo = leaf->min;
            hi = leaf->max;
            for (int c = 0; c < 7; ++c) {
                const haze_leaf *nb = &w->tree->leaves[leaf->neighbors[c]];
                lo = lesser(lo, nb->min);
                hi = greater(hi, nb->max);
            }
            goto decide;
        }
        w->leaf = NULL;
        if (haze_mask_on(ln->uniform_mask, n)) {
            lo = hi = ln->slots[n].value;
            goto decide;
        }
    }
    if (level <= 2) {
        const haze_probe p = haze_accessor_probe(&w->acc, (int32_t)origin[0], (int32_t)origin[1],
                                                 (int32_t)origin[2]);
        if (level == 2)
            w->lower = p.level < HAZE_LEVEL_UPPER ? p.lower : NULL;
        if (level == 1)
            w->leaf = p.level == HAZE_LEVEL_LEAF ? p.leaf : NULL;
        if (level == 1 && p.level == HAZE_LEVEL_LEAF) {
            lo = p.leaf->min;
            hi = p.leaf->max;
            for (int c = 0; c < 7; ++c) {
                const haze_leaf *nb = &w->tree->leaves[p.leaf->neighbors[c]];
                lo = lesser(lo, nb->min);
                hi = greater(hi, nb->max);
            }
            goto decide;
        }
        /* A tile whose footprint holds only its own value (tree.h: uniform_mask). */
        if (level == 1 && p.lower != NULL &&
            haze_mask_on(
                p.lower->uniform_mask,
                haze_lower_offset((int32_t)origin[0], (int32_t)origin[1], (int32_t)origin[2]))) {
            lo = hi = p.value;
            goto decide;
        }
        /* The parent node holding the block, when the probe went through one. */
        const int32_t *po = NULL;
        const uint64_t *cm = NULL;
        const haze_slot *slots = NULL;
        int64_t span = 0;
        if (level == 1 && p.lower != NULL) {
            po = p.lower->origin;
            cm = p.lower->child_mask;
            slots = p.lower->slots;
            span = 128;
        } else if (level == 2 && p.upper != NULL) {
            po = p.upper->origin;
            cm = p.upper->child_mask;
            slots = p.upper->slots;
            span = 4096;
        }
        for (int c = 0; c < 8; ++c) {
            const int64_t q[3] = {origin[0] + size * (c & 1), origin[1] + size * ((c >> 1) & 1),
                                  origin[2] + size * (c >> 2)};
            float a, b;
            if (po != NULL && q[0] - po[0] < span && q[1] - po[1] < span && q[2] - po[2] < span) {
                const uint32_t n =
                    level == 1 ? haze_lower_offset((int32_t)q[0], (int32_t)q[1], (int32_t)q[2])
                               : haze_upper_offset((int32_t)q[0], (int32_t)q[1], (int32_t)q[2]);
                slot_range(w->tree, level, cm, slots, n, &a, &b);
            } else {
                block_range(w, level, q[0], q[1], q[2], &a, &b);
            }
            lo = lesser(lo, a);
            hi = greater(hi, b);
        }
        goto decide;
    }
    for (int c = 0; c < 8; ++c) {
        float a, b;
        block_range(w, level, origin[0] + size * (c & 1), origin[1] + size * ((c >> 1) & 1),
                    origin[2] + size * (c >> 2), &a, &b);
        lo = lesser(lo, a);
        hi = greater(hi, b);
    }
decide:
    w->st.blocks++;
    if ((double)lo > w->iso) {
        *side = 1;
        return false;
    }
    if ((double)hi < w->iso) {
        *side = -1;
        return false;
    }
    /* NaN bounds straddle nothing: treat the block as outside. */
    if (!(lo <= hi)) {
        *side = w->sign;
        return false;
    }
    return true;
}

/* The cell at integer corner (i, j, k) over t in [ta, tb]. */
static bool visit_cell(walker *w, const int64_t cell[3], double ta, double tb)
{
    float f[8];
    float lo = INFINITY, hi = -INFINITY;
    for (int n = 0; n < 8; ++n) {
        f[n] =
            haze_accessor_value(&w->acc, (int32_t)(cell[0] + ((n >> 2) & 1)),
                                (int32_t)(cell[1] + ((n >> 1) & 1)), (int32_t)(cell[2] + (n & 1)));
        lo = lesser(lo, f[n]);
        hi = greater(hi, f[n]);
    }
    /* The field is a convex combination of the corners: all on one side, no crossing. */
    if ((double)lo > w->iso || (double)hi < w->iso) {
        w->sign = (double)lo > w->iso ? 1 : -1;
        return false;
    }
    w->st.cells++;
    double a[3];
    for (int ax = 0; ax < 3; ++ax)
        a[ax] = (w->o[ax] - (double)cell[ax]) + w->d[ax] * ta;
    double c[4];
    cell_cubic(f, w->iso, a, w->d, c);
    const int s0 = sign_of(c[0]);
    double s = -1.0;
    if (w->sign != 0 && s0 != 0 && s0 != w->sign)
        s = 0.0; /* the sign flipped on the face between the last cell and this one */
    else
        s = haze_cubic_first_root(c, tb - ta);
    if (s < 0.0) {
        const int s1 = sign_of(cubic_at(c, tb - ta));
        if (s1 != 0)
            w->sign = s1;
        return false;
    }
    w->found = true;
    w->hit_in_cell = true;
    w->t_hit = ta + s;
    memcpy(w->hit_cell, (int32_t[3]){(int32_t)cell[0], (int32_t)cell[1], (int32_t)cell[2]},
           sizeof w->hit_cell);
    memcpy(w->hit_corner, f, sizeof f);
    return true;
}

/* The first block index along the ray at ta, at a level, kept inside [lo, hi]. */
static int64_t first_block(double p, double d, int lg, int64_t lo, int64_t hi)
{
    const double size = ldexp(1.0, lg);
    double c = floor(p / size);
    if (d < 0.0 && c * size == p)
        c -= 1.0; /* on a face going down: the block below */
    if (!(c >= (double)lo))
        return lo;
    if (c > (double)hi)
        return hi;
    return (int64_t)c;
}

/* Walks the level-L blocks of the region [lo, hi] (block indices) over t in [ta, tb]. */
static bool walk(walker *w, int level, const int64_t lo[3], const int64_t hi[3], double ta,
                 double tb)
{
    const int lg = level_log2[level];
    const double size = ldexp(1.0, lg);
    int64_t cell[3];
    double t_next[3];
    int step[3];
    for (int a = 0; a < 3; ++a) {
        cell[a] = first_block(w->o[a] + w->d[a] * ta, w->d[a], lg, lo[a], hi[a]);
        step[a] = w->d[a] > 0.0 ? 1 : (w->d[a] < 0.0 ? -1 : 0);
        t_next[a] = step[a] == 0 ? HUGE_VAL
                                 : ((double)(cell[a] + (step[a] > 0)) * size - w->o[a]) / w->d[a];
    }
    double t = ta;
    for (;;) {
        int ax = 0;
        if (t_next[1] < t_next[ax])
            ax = 1;
        if (t_next[2] < t_next[ax])
            ax = 2;
        const double t_exit = t_next[ax] < tb ? t_next[ax] : tb;
        if (t_exit >= t) {
            if (level == 0) {
                if (visit_cell(w, cell, t, t_exit))
                    return true;
            } else {
                /* Multiplied, not shifted: cells have negative coordinates. */
                const int64_t scale = (int64_t)1 << lg;
                const int64_t origin[3] = {cell[0] * scale, cell[1] * scale, cell[2] * scale};
                int side = 0;
                if (block_straddles(w, level, origin, &side)) {
                    const int sub = lg - level_log2[level - 1];
                    const int64_t sub_scale = (int64_t)1 << sub;
                    const int64_t clo[3] = {cell[0] * sub_scale, cell[1] * sub_scale,
                                            cell[2] * sub_scale};
                    const int64_t chi[3] = {clo[0] + (1 << sub) - 1, clo[1] + (1 << sub) - 1,
                                            clo[2] + (1 << sub) - 1};
                    if (walk(w, level - 1, clo, chi, t, t_exit))
                        return true;
                } else if (w->sign != 0 && side != 0 && side != w->sign) {
                    /* Only rounding at a face can flip the sign between straddling blocks. */
                    w->found = true;
                    w->t_hit = t;
                    return true;
                } else if (side != 0) {
                    w->sign = side;
                }
            }
        }
        if (t_exit >= tb)
            return false;
        cell[ax] += step[ax];
        if (cell[ax] < lo[ax] || cell[ax] > hi[ax])
            return false;
        t = t_exit;
        t_next[ax] = ((double)(cell[ax] + (step[ax] > 0)) * size - w->o[ax]) / w->d[ax];
    }
}

/* The trilinear field's gradient in index space at local position a of the cell with corners f. */
static void cell_gradient(const float f[8], const double a[3], double g[3])
{
    double u = a[0], v = a[1], s = a[2];
    u = u < 0.0 ? 0.0 : (u > 1.0 ? 1.0 : u);
    v = v < 0.0 ? 0.0 : (v > 1.0 ? 1.0 : v);
    s = s < 0.0 ? 0.0 : (s > 1.0 ? 1.0 : s);
    double F[8];
    for (int n = 0; n < 8; ++n)
        F[n] = (double)f[n];
        /* Bilinear in the other two coordinates of the differences along each axis. */
#define BL(a00, a01, a10, a11, x, y)                                                               \
    ((a00) * (1 - (x)) * (1 - (y)) + (a01) * (1 - (x)) * (y) + (a10) * (x) * (1 - (y)) +           \
     (a11) * (x) * (y))
    g[0] = BL(F[4] - F[0], F[5] - F[1], F[6] - F[2], F[7] - F[3], v, s);
    g[1] = BL(F[2] - F[0], F[3] - F[1], F[6] - F[4], F[7] - F[5], u, s);
    g[2] = BL(F[1] - F[0], F[3] - F[2], F[5] - F[4], F[7] - F[6], u, v);
#undef BL
}

bool haze_surface_intersect(const haze_tree *tree, double isovalue, const haze_ray *ray, double t0,
                            double t1, haze_surface_hit *hit, haze_surface_stats *stats)
{
    if (tree == NULL || !isfinite(isovalue) || tree->data_bbox.min[0] > tree->data_bbox.max[0])
        return false;
    walker w;
    memset(&w, 0, sizeof w);
    w.tree = tree;
    w.iso = isovalue;
    haze_accessor_init(&w.acc, tree);
    haze_iray ir;
    for (int r = 0; r < 3; ++r) {
        const double *m = tree->world_to_index[r];
        ir.origin[r] = m[0] * ray->origin[0] + m[1] * ray->origin[1] + m[2] * ray->origin[2] + m[3];
        ir.dir[r] = m[0] * ray->dir[0] + m[1] * ray->dir[1] + m[2] * ray->dir[2];
        w.o[r] = ir.origin[r];
        w.d[r] = ir.dir[r];
    }
    /* Outside the data box grown by the cell a corner reaches, the field is the background. */
    double lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
        lo[a] = (double)tree->data_bbox.min[a] - 1.0;
        hi[a] = (double)tree->data_bbox.max[a] + 1.0;
    }
    double ta, tb;
    if (!haze_ray_box(&ir, lo, hi, t0, t1, &ta, &tb) || !isfinite(ta) || !(tb >= ta))
        return false;
    if (!isfinite(tb))
        return false;
    const int64_t rlo[3] = {((int64_t)tree->data_bbox.min[0] - 1) >> 12,
                            ((int64_t)tree->data_bbox.min[1] - 1) >> 12,
                            ((int64_t)tree->data_bbox.min[2] - 1) >> 12};
    const int64_t rhi[3] = {((int64_t)tree->data_bbox.max[0] + 1) >> 12,
                            ((int64_t)tree->data_bbox.max[1] + 1) >> 12,
                            ((int64_t)tree->data_bbox.max[2] + 1) >> 12};
    /* Entering the box from the background: that is the sign before it. */
    if (ta > t0)
        w.sign = sign_of((double)tree->background - isovalue);
    const bool found = walk(&w, 3, rlo, rhi, ta, tb);
    if (stats != NULL) {
        stats->blocks += w.st.blocks;
        stats->cells += w.st.cells;
    }
    if (!found)
        return false;
    hit->t = w.t_hit;
    for (int a = 0; a < 3; ++a) {
        hit->position[a] = ray->origin[a] + w.t_hit * ray->dir[a];
        hit->index_pos[a] = w.o[a] + w.t_hit * w.d[a];
    }
    /* The gradient of the cell's field at the hit, into world space: grad_world = M^T grad_index
     * for index = M world + b. A hit from a flipped sign on a face has no cell: probe one. */
    int32_t cell[3];
    float f[8];
    if (!w.hit_in_cell) {
        for (int a = 0; a < 3; ++a)
            cell[a] = (int32_t)floor(hit->index_pos[a]);
        for (int n = 0; n < 8; ++n)
            f[n] = haze_accessor_value(&w.acc, cell[0] + ((n >> 2) & 1), cell[1] + ((n >> 1) & 1),
                                       cell[2] + (n & 1));
    } else {
        memcpy(cell, w.hit_cell, sizeof cell);
        memcpy(f, w.hit_corner, sizeof f);
    }
    double a[3], gi[3], gw[3];
    for (int ax = 0; ax < 3; ++ax)
        a[ax] = hit->index_pos[ax] - (double)cell[ax];
    cell_gradient(f, a, gi);
    double len = 0.0;
    for (int c = 0; c < 3; ++c) {
        gw[c] = tree->world_to_index[0][c] * gi[0] + tree->world_to_index[1][c] * gi[1] +
                tree->world_to_index[2][c] * gi[2];
        len += gw[c] * gw[c];
    }
    len = sqrt(len);
    double along = 0.0;
    for (int c = 0; c < 3; ++c) {
        hit->normal[c] = len > 0.0 && isfinite(len) ? gw[c] / len : -ray->dir[c];
        along += hit->normal[c] * ray->dir[c];
    }
    hit->entering = along < 0.0;
    return true;
}
