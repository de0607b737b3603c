/* The first crossing of a ray with an isosurface of the trilinear field: a coarse-to-fine walk over
 * the blocks that straddle the isovalue (read from the surface index), and the cubic along the ray
 * in each cell. surface.h, docs/surfaces.md. */
#include "haze/surface.h"

#include "haze/slabs.h"

#include "surface_grid.h"
#include "surface_range.h"
#include "surface_walker.h"

#include <math.h>
#include <string.h>

static void enter_tile(walker *w, const int64_t origin[3], int lg, float value)
{
    w->in_tile = true;
    for (int a = 0; a < 3; ++a) {
        w->tile_lo[a] = origin[a];
        w->tile_end[a] = origin[a] + ((int64_t)1 << lg);
    }
    w->tile_value = value;
}

/* The side of a block of edge 2^lg at origin that no node of the index holds (it is inside a
 * tile): the tile's value when its footprint is inside the tile, else its footprint's range. */
static int tile_block_side(walker *w, int lg, const int64_t origin[3])
{
    const int64_t size = (int64_t)1 << lg;
    if (w->in_tile && origin[0] + 2 * size <= w->tile_end[0] &&
        origin[1] + 2 * size <= w->tile_end[1] && origin[2] + 2 * size <= w->tile_end[2])
        return haze_surface_side(haze_surface_lesser(INFINITY, w->tile_value),
                                 haze_surface_greater(-INFINITY, w->tile_value), w->iso);
    float lo, hi;
    haze_surface_block_range(w->tree, &w->acc, lg, origin, &lo, &hi);
    haze_surface_face_footprint(w->tree, &w->acc, lg, origin, &lo, &hi);
    return haze_surface_side(lo, hi, w->iso);
}

static int mask_side(const uint64_t *straddle, const uint64_t *above, uint32_t n)
{
    if (haze_mask_on(straddle, n))
        return 0;
    return haze_mask_on(above, n) ? 1 : -1;
}

/* The side of the isovalue the cells of the block of edge 2^lg at origin are on (0: they may
 * cross it), and the nodes under it for the walk inside. */
static inline __attribute__((always_inline)) int block_side(walker *w, int lg,
                                                            const int64_t origin[3])
{
    w->st.blocks++;
    const haze_surface_index *ix = w->index;
    if (lg == HAZE_UPPER_TOTAL) {
        const int32_t o[3] = {(int32_t)origin[0], (int32_t)origin[1], (int32_t)origin[2]};
        const haze_surface_root_block *b = NULL;
        if (origin[0] == o[0] && origin[1] == o[1] && origin[2] == o[2])
            b = haze_surface_index_root(ix, o);
        if (b == NULL) /* only the background reaches it */
            return haze_surface_side(w->tree->background, w->tree->background, w->iso);
        if (!b->straddle)
            return b->above ? 1 : -1;
        const haze_root_entry *e = b->entry >= 0 ? &w->tree->roots[b->entry] : NULL;
        w->upper = NULL;
        w->in_tile = false;
        if (e != NULL && e->child != HAZE_NO_CHILD) {
            w->upper = &w->tree->uppers[e->child];
            w->upper_index = e->child;
        } else {
            enter_tile(w, origin, lg, e != NULL ? e->value : w->tree->background);
        }
        return 0;
    }
    /* Below, the nodes and the tile of the block are set only when the walk goes inside it. */
    if (lg == HAZE_LOWER_TOTAL) {
        if (w->upper == NULL) {
            w->lower = NULL;
            return tile_block_side(w, lg, origin);
        }
        const uint32_t n =
            haze_upper_offset((int32_t)origin[0], (int32_t)origin[1], (int32_t)origin[2]);
        const haze_surface_upper_bits *bits = &ix->uppers[w->upper_index];
        const int side = mask_side(bits->straddle, bits->above, n);
        if (side != 0)
            return side;
        if (haze_mask_on(w->upper->child_mask, n)) {
            w->lower_index = w->upper->slots[n].child;
            w->lower = &w->tree->lowers[w->lower_index];
            w->in_tile = false;
        } else {
            w->lower = NULL;
            enter_tile(w, origin, lg, w->upper->slots[n].value);
        }
        return 0;
    }
    if (lg == 1) { /* a 2^3 block of the leaf being walked */
        const haze_surface_leaf_bits *bits = &ix->leaves[w->leaf_index];
        const uint64_t bit = (uint64_t)1
                             << haze_surface_pair_offset(origin[0], origin[1], origin[2]);
        if (bits->straddle & bit)
            return 0;
        return (bits->above & bit) ? 1 : -1;
    }
    if (lg == 5) { /* a superblock of the lower node being walked */
        const haze_surface_lower_bits *bits = &ix->lowers[w->lower_index];
        const uint64_t bit = (uint64_t)1 << haze_super_offset(origin[0], origin[1], origin[2]);
        if (bits->super_straddle & bit)
            return 0;
        return (bits->super_above & bit) ? 1 : -1;
    }
    /* An 8^3 block. */
    if (w->lower == NULL) {
        w->leaf = NULL;
        return tile_block_side(w, lg, origin);
    }
    const uint32_t n =
        haze_lower_offset((int32_t)origin[0], (int32_t)origin[1], (int32_t)origin[2]);
    const haze_surface_lower_bits *bits = &ix->lowers[w->lower_index];
    const int side = mask_side(bits->straddle, bits->above, n);
    if (side != 0)
        return side;
    if (haze_mask_on(w->lower->child_mask, n)) {
        w->leaf_index = w->lower->slots[n].child;
        w->leaf = &w->tree->leaves[w->leaf_index];
        w->in_tile = false;
    } else {
        w->leaf = NULL;
        enter_tile(w, origin, lg, w->lower->slots[n].value);
    }
    return 0;
}

/* floor(x), through an integer conversion where that is exact (libm's floor is a call without
 * SSE4.1, and the walks take one per axis and level). */
static inline double floor_fast(double x)
{
    if (!(x > -4.0e15 && x < 4.0e15))
        return floor(x); /* and NaN */
    const double t = (double)(int64_t)x;
    return t > x ? t - 1.0 : t;
}

/* The first block index along the ray at ta, at a level, kept inside [lo, hi]. */
static int64_t first_block(double p, double d, int lg, int64_t lo, int64_t hi)
{
    const double size = (double)((int64_t)1 << lg);
    if (hi - lo == 1) { /* two blocks (a 2^3 block's cells): the same answer by one comparison */
        const double mid = (double)hi * size;
        return p > mid || (p == mid && !(d < 0.0)) ? hi : lo;
    }
    double c = floor_fast(p * (1.0 / size)); /* exact: size is a power of two */
    if (d < 0.0 && c * size == p)
        c -= 1.0; /* on a face going down: the block below */
    if (!(c >= (double)lo))
        return lo;
    if (c > (double)hi)
        return hi;
    return (int64_t)c;
}

/* One walk per level, each the generic walk below with its level a constant (the block lookups
 * and sizes fold). */
static bool walk_roots(walker *w, const int64_t lo[3], const int64_t hi[3], double ta, double tb);
static bool walk_lowers(walker *w, const int64_t lo[3], const int64_t hi[3], double ta, double tb);
static bool walk_supers(walker *w, const int64_t lo[3], const int64_t hi[3], double ta, double tb);
static bool walk_blocks(walker *w, const int64_t lo[3], const int64_t hi[3], double ta, double tb);
static bool walk_pairs(walker *w, const int64_t lo[3], const int64_t hi[3], double ta, double tb);
static bool walk_cells(walker *w, const int64_t lo[3], const int64_t hi[3], double ta, double tb);

/* Walks the children of the straddling block at index cell of edge 2^lg over [ta, tb]:
 * 4096^3 -> 128^3 -> 32^3 (in a lower node) -> 8^3 -> 2^3 (in a leaf) -> cells. */
static inline __attribute__((always_inline)) bool descend(walker *w, int lg, const int64_t cell[3],
                                                          double ta, double tb)
{
    int child;
    if (lg == HAZE_UPPER_TOTAL)
        child = HAZE_LOWER_TOTAL;
    else if (lg == HAZE_LOWER_TOTAL)
        child = w->lower != NULL ? 5 : HAZE_LEAF_LOG2;
    else if (lg == 5)
        child = HAZE_LEAF_LOG2;
    else if (lg == HAZE_LEAF_LOG2)
        child = w->leaf != NULL ? 1 : 0;
    else
        child = 0;
    const int sub = lg - child;
    const int64_t n = (int64_t)1 << sub;
    const int64_t clo[3] = {cell[0] * n, cell[1] * n, cell[2] * n};
    const int64_t chi[3] = {clo[0] + n - 1, clo[1] + n - 1, clo[2] + n - 1};
    switch (child) {
    case HAZE_LOWER_TOTAL:
        return walk_lowers(w, clo, chi, ta, tb);
    case 5:
        return walk_supers(w, clo, chi, ta, tb);
    case HAZE_LEAF_LOG2:
        return walk_blocks(w, clo, chi, ta, tb);
    case 1:
        return walk_pairs(w, clo, chi, ta, tb);
    default:
        return walk_cells(w, clo, chi, ta, tb);
    }
}

/* Walks the blocks of edge 2^lg of the region [lo, hi] (block indices) over t in [ta, tb]. */
static inline __attribute__((always_inline)) bool walk_at(walker *w, int lg, const int64_t lo[3],
                                                          const int64_t hi[3], double ta, double tb)
{
    const double size = (double)((int64_t)1 << lg);
    int64_t cell[3];
    double t_next[3];
    for (int a = 0; a < 3; ++a) {
        cell[a] = first_block(w->o[a] + w->d[a] * ta, w->d[a], lg, lo[a], hi[a]);
        t_next[a] = w->step[a] == 0 ? HUGE_VAL
                                    : ((double)(cell[a] + w->up[a]) * size - w->o[a]) * w->inv[a];
    }
    double t = ta;
    for (;;) {
        int ax = t_next[1] < t_next[0] ? 1 : 0;
        ax = t_next[2] < t_next[ax] ? 2 : ax;
        const double t_exit = t_next[ax] < tb ? t_next[ax] : tb;
        if (t_exit >= t) {
            if (lg == 0) {
                if (haze_walker_visit_cell(w, cell, t, t_exit))
                    return true;
            } else {
                /* Multiplied, not shifted: cells have negative coordinates. */
                const int64_t scale = (int64_t)1 << lg;
                const int64_t origin[3] = {cell[0] * scale, cell[1] * scale, cell[2] * scale};
                const int side = block_side(w, lg, origin);
                if (side == 0) {
                    if (descend(w, lg, cell, t, t_exit))
                        return true;
                } else if (w->sign != 0 && side != w->sign) {
                    /* Only rounding at a face can flip the sign between straddling blocks. */
                    w->found = true;
                    w->t_hit = t;
                    return true;
                } else {
                    w->sign = side;
                }
            }
        }
        if (t_exit >= tb)
            return false;
        cell[ax] += w->step[ax];
        if (cell[ax] < lo[ax] || cell[ax] > hi[ax])
            return false;
        t = t_exit;
        t_next[ax] = ((double)(cell[ax] + w->up[ax]) * size - w->o[ax]) * w->inv[ax];
    }
}

static bool walk_roots(walker *w, const int64_t lo[3], const int64_t hi[3], double ta, double tb)
{
    return walk_at(w, HAZE_UPPER_TOTAL, lo, hi, ta, tb);
}

static bool walk_lowers(walker *w, const int64_t lo[3], const int64_t hi[3], double ta, double tb)
{
    return walk_at(w, HAZE_LOWER_TOTAL, lo, hi, ta, tb);
}

static bool walk_supers(walker *w, const int64_t lo[3], const int64_t hi[3], double ta, double tb)
{
    return walk_at(w, 5, lo, hi, ta, tb);
}

static bool walk_blocks(walker *w, const int64_t lo[3], const int64_t hi[3], double ta, double tb)
{
    return walk_at(w, HAZE_LEAF_LOG2, lo, hi, ta, tb);
}

static bool walk_pairs(walker *w, const int64_t lo[3], const int64_t hi[3], double ta, double tb)
{
    return walk_at(w, 1, lo, hi, ta, tb);
}

static bool walk_cells(walker *w, const int64_t lo[3], const int64_t hi[3], double ta, double tb)
{
    return walk_at(w, 0, lo, hi, ta, tb);
}

/* The walk over the index's block grid from ta to tb: a DDA whose step is the cube of blocks
 * around the current one that the grid's distance proves off the surface (one block where it is
 * near), down the leaf's levels in each straddling block. The faces it stops at are those a walk
 * down the tree's levels would cross, with the same times. */
static bool walk_grid(walker *w, double ta, double tb)
{
    const haze_surface_index *ix = w->index;
    const int64_t *lo = ix->grid_lo, *hi = ix->grid_hi;
    const int lg = ix->grid_lg;
    const double size = (double)((int64_t)1 << lg);
    int64_t b[3];
    for (int a = 0; a < 3; ++a)
        b[a] = first_block(w->o[a] + w->d[a] * ta, w->d[a], lg, lo[a], hi[a]);
    double t = ta;
    for (;;) {
        const uint8_t v = haze_surface_grid_at(ix, b);
        const int dist = v & HAZE_SURFACE_GRID_DIST;
        const int64_t r = dist > 1 ? dist - 1 : 0; /* the cube [b - r, b + r] is off it */
        double t_face[3];
        for (int a = 0; a < 3; ++a)
            t_face[a] =
                w->step[a] == 0
                    ? HUGE_VAL
                    : ((double)(w->up[a] ? b[a] + r + 1 : b[a] - r) * size - w->o[a]) * w->inv[a];
        int ax = t_face[1] < t_face[0] ? 1 : 0;
        ax = t_face[2] < t_face[ax] ? 2 : ax;
        const double t_exit = t_face[ax] < tb ? t_face[ax] : tb;
        if (t_exit >= t) {
            if (dist == 0) {
                const haze_leaf *leaf;
                if (ix->leaf_of != NULL) {
                    const uint32_t li = haze_surface_grid_leaf(ix, b);
                    leaf = li != HAZE_SURFACE_NO_LEAF ? &w->tree->leaves[li] : NULL;
                } else {
                    leaf = haze_accessor_leaf(&w->acc, (int32_t)b[0] * (1 << lg),
                                              (int32_t)b[1] * (1 << lg), (int32_t)b[2] * (1 << lg));
                }
                w->leaf = leaf;
                w->leaf_index = leaf != NULL ? (uint32_t)(leaf - w->tree->leaves) : 0;
                w->in_tile = false;
                if (descend(w, lg, b, t, t_exit))
                    return true;
            } else {
                const int side = v & HAZE_SURFACE_GRID_ABOVE ? 1 : -1;
                w->st.blocks++;
                if (w->sign != 0 && side != w->sign) {
                    /* Only rounding at a face can flip the sign between straddling blocks. */
                    w->found = true;
                    w->t_hit = t;
                    return true;
                }
                w->sign = side;
            }
        }
        if (t_exit >= tb)
            return false;
        const int64_t next = w->up[ax] ? b[ax] + r + 1 : b[ax] - r - 1;
        if (next < lo[ax] || next > hi[ax])
            return false;
        if (r > 0)
            for (int a = 0; a < 3; ++a) /* where on the cube's face the ray leaves it */
                if (a != ax)
                    b[a] = first_block(w->o[a] + w->d[a] * t_exit, w->d[a], lg,
                                       b[a] - r > lo[a] ? b[a] - r : lo[a],
                                       b[a] + r < hi[a] ? b[a] + r : hi[a]);
        b[ax] = next;
        t = t_exit;
    }
}

/* The part [ta, tb] of [t0, t1] where the index-space ray is inside the closed box [lo, hi]. The
 * face times are (face - o) * inv, as the walk computes its block faces (the same face always
 * gets the same time), so the first cell starts exactly where a walk from further out would have
 * started it. */
static bool clip_to_box(const walker *w, const int64_t lo[3], const int64_t hi[3], double t0,
                        double t1, double *ta, double *tb)
{
    for (int ax = 0; ax < 3; ++ax)
        if (!isfinite(w->o[ax]) || !isfinite(w->d[ax]))
            return false;
    const double l[3] = {(double)lo[0], (double)lo[1], (double)lo[2]};
    const double h[3] = {(double)hi[0], (double)hi[1], (double)hi[2]};
    double a = t0, b = t1;
    if (!haze_slabs(w->o, w->inv, w->o, l, h, &a, &b) || !isfinite(a) || !isfinite(b) || !(b >= a))
        return false;
    *ta = a;
    *tb = b;
    return true;
}

/* Sets the walker up for the world ray and walks [t0, t1]: whether it met the surface. Inside the
 * block grid the walk starts at t_skip when that is later (the ray meets no straddling block of
 * the grid before it). */
static bool walk_ray(walker *w, const haze_surface_index *index, bool any, const haze_ray *ray,
                     double t0, double t1, double t_skip, haze_surface_stats *stats)
{
    const haze_tree *tree = index->tree;
    w->st.blocks = w->st.cells = 0;
    w->upper = NULL;
    w->lower = NULL;
    w->leaf = NULL;
    w->in_tile = false;
    w->found = false;
    w->hit_in_cell = false;
    w->sign = 0;
    w->index = index;
    w->tree = tree;
    w->iso = index->isovalue;
    w->any = any;
    if (index->box_min[0] > index->box_max[0])
        return false;
    haze_accessor_init(&w->acc, tree);
    for (int r = 0; r < 3; ++r) {
        const double *m = tree->world_to_index[r];
        w->o[r] = m[0] * ray->origin[0] + m[1] * ray->origin[1] + m[2] * ray->origin[2] + m[3];
        w->d[r] = m[0] * ray->dir[0] + m[1] * ray->dir[1] + m[2] * ray->dir[2];
        w->inv[r] = 1.0 / w->d[r];
        if (!isfinite(w->inv[r])) { /* 0 or subnormal: the ray is parallel to that axis */
            w->d[r] = 0.0;
            w->inv[r] = 0.0;
        }
        w->step[r] = w->d[r] > 0.0 ? 1 : (w->d[r] < 0.0 ? -1 : 0);
        w->up[r] = w->d[r] > 0.0;
    }
    /* Only the box of the straddling blocks can hold a crossing. */
    double ta, tb;
    if (!clip_to_box(w, index->box_min, index->box_max, t0, t1, &ta, &tb))
        return false;
    int64_t rlo[3], rhi[3];
    for (int a = 0; a < 3; ++a) {
        rlo[a] = index->box_min[a] >> 12;
        rhi[a] = index->box_max[a] >> 12;
    }
    /* Entering the box from outside: that is the sign before it. */
    if (ta > t0)
        w->sign = index->outside_side;
    bool found;
    double ga, gb;
    if (index->grid == NULL ||
        !clip_to_box(w, index->grid_box_min, index->grid_box_max, ta, tb, &ga, &gb)) {
        found = walk_roots(w, rlo, rhi, ta, tb);
    } else { /* down the levels before and after the grid's box */
        /* The grid's blocks before t_skip are off the surface: skipped, the walk keeps its sign
         * and enters the first straddling block through the face, at the time, it always does. */
        const double gs = t_skip > ga ? t_skip : ga;
        found = (ga > ta && walk_roots(w, rlo, rhi, ta, ga)) ||
                (gs <= gb && walk_grid(w, gs, gb)) || (gb < tb && walk_roots(w, rlo, rhi, gb, tb));
    }
    if (stats != NULL) {
        stats->blocks += w->st.blocks;
        stats->cells += w->st.cells;
    }
    return found;
}

bool haze_surface_occluded(const haze_surface_index *index, const haze_ray *ray, double t0,
                           double t1, haze_surface_stats *stats)
{
    walker w;
    return index != NULL && walk_ray(&w, index, true, ray, t0, t1, -HUGE_VAL, stats);
}

bool haze_surface_index_intersect(const haze_surface_index *index, const haze_ray *ray, double t0,
                                  double t1, haze_surface_hit *hit, haze_surface_stats *stats)
{
    return haze_surface_index_intersect_from(index, ray, t0, t1, -HUGE_VAL, hit, stats);
}

bool haze_surface_index_intersect_from(const haze_surface_index *index, const haze_ray *ray,
                                       double t0, double t1, double t_skip, haze_surface_hit *hit,
                                       haze_surface_stats *stats)
{
    walker w;
    if (index == NULL || !walk_ray(&w, index, false, ray, t0, t1, t_skip, stats))
        return false;
    const haze_tree *tree = index->tree;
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
    haze_cell_gradient(f, a, gi);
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

bool haze_surface_intersect(const haze_tree *tree, double isovalue, const haze_ray *ray, double t0,
                            double t1, haze_surface_hit *hit, haze_surface_stats *stats)
{
    haze_surface_index *index = NULL;
    if (tree == NULL || haze_surface_index_build(tree, isovalue, NULL, &index, NULL) != HAZE_OK)
        return false;
    const bool found = haze_surface_index_intersect(index, ray, t0, t1, hit, stats);
    haze_surface_index_destroy(index);
    return found;
}
