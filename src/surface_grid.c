/* The block grid of a surface index: each 8^3 block classified as the tree's levels classify it,
 * then a chessboard distance transform. surface_grid.h, docs/surfaces.md. */
#include "surface_grid.h"

#include "surface_range.h"

#include <stdlib.h>
#include <string.h>

typedef struct grid_ctx {
    haze_surface_index *index;
} grid_ctx;

static uint8_t side_byte(int side)
{
    if (side == 0)
        return 0;
    return (uint8_t)(HAZE_SURFACE_GRID_FAR | (side > 0 ? HAZE_SURFACE_GRID_ABOVE : 0));
}

/* The byte of the 8^3 block at origin o: 0 when it straddles, else HAZE_SURFACE_GRID_FAR with
 * HAZE_SURFACE_GRID_ABOVE when its cells are above the isovalue. Inside a lower node the index's
 * bits say it; elsewhere (tiles, background) the block's footprint range does. Either is what the
 * walk down the levels finds: a coarser block that does not straddle has a wider footprint. With
 * pairs, a 2^3 block of a straddling leaf reads the leaf's bits; any other straddling 8^3 block
 * straddles in all its 2^3 blocks (the walk then tests its every cell, as the levels' walk does).
 */
static uint8_t classify(const haze_surface_index *ix, haze_accessor *acc, const int64_t o[3],
                        int lg)
{
    const haze_tree *t = ix->tree;
    for (int a = 0; a < 3; ++a)
        if (o[a] < INT32_MIN || o[a] > INT32_MAX - 16)
            return side_byte(haze_surface_side(t->background, t->background, ix->isovalue));
    const haze_probe pr = haze_accessor_probe(acc, (int32_t)o[0], (int32_t)o[1], (int32_t)o[2]);
    if (pr.lower != NULL && pr.level <= HAZE_LEVEL_LOWER) {
        const uint32_t n = haze_lower_offset((int32_t)o[0], (int32_t)o[1], (int32_t)o[2]);
        const haze_surface_lower_bits *bits = &ix->lowers[pr.lower - t->lowers];
        if (!haze_mask_on(bits->straddle, n))
            return side_byte(haze_mask_on(bits->above, n) ? 1 : -1);
        if (lg == 1 && pr.leaf != NULL) {
            const haze_surface_leaf_bits *lb = &ix->leaves[pr.leaf - t->leaves];
            const uint64_t bit = (uint64_t)1 << haze_surface_pair_offset(o[0], o[1], o[2]);
            return (lb->straddle & bit) ? 0 : side_byte((lb->above & bit) ? 1 : -1);
        }
        return 0;
    }
    int64_t b[3];
    for (int a = 0; a < 3; ++a)
        b[a] = o[a] & ~(int64_t)7; /* the 8^3 block */
    float lo, hi;
    haze_surface_block_range(t, acc, HAZE_LEAF_LOG2, b, &lo, &hi);
    haze_surface_face_footprint(t, acc, HAZE_LEAF_LOG2, b, &lo, &hi);
    return side_byte(haze_surface_side(lo, hi, ix->isovalue));
}

static void classify_slabs(void *ctx, int64_t begin, int64_t end)
{
    haze_surface_index *ix = ((grid_ctx *)ctx)->index;
    haze_accessor acc;
    haze_accessor_init(&acc, ix->tree);
    const int64_t *n = ix->grid_n;
    for (int64_t x = begin; x < end; ++x)
        for (int64_t y = 0; y < n[1]; ++y)
            for (int64_t z = 0; z < n[2]; ++z) {
                const int lg = ix->grid_lg;
                const int64_t size = (int64_t)1 << lg; /* multiplied: blocks may be negative */
                const int64_t o[3] = {(ix->grid_lo[0] + x) * size, (ix->grid_lo[1] + y) * size,
                                      (ix->grid_lo[2] + z) * size};
                ix->grid[(x * n[1] + y) * n[2] + z] = classify(ix, &acc, o, lg);
            }
}

/* The two-pass chamfer transform with unit weights over the 26 neighbours, which is exact for the
 * chessboard distance: forward, each block takes the least of its 13 neighbours before it in x,
 * y, z order plus one; backward, of the 13 after it. It runs on a copy of the distances padded by
 * one block of HAZE_SURFACE_GRID_FAR all round (a neighbour outside the grid never lowers a
 * distance), so a row's 12 neighbours in the rows before it are a branch-free minimum and only
 * the one before it in the row is sequential. */
static bool chamfer(haze_surface_index *ix)
{
    const int64_t *n = ix->grid_n;
    const int64_t p2 = n[2] + 2, p1 = (n[1] + 2) * p2; /* padded strides of y and x */
    uint8_t *d = malloc((size_t)((n[0] + 2) * p1) + (size_t)p2);
    uint8_t *near = malloc((size_t)p2);
    if (d == NULL || near == NULL) {
        free(d);
        free(near);
        return false;
    }
    memset(d, HAZE_SURFACE_GRID_FAR, (size_t)((n[0] + 2) * p1));
    uint8_t *g = ix->grid;
    for (int64_t x = 0; x < n[0]; ++x)
        for (int64_t y = 0; y < n[1]; ++y)
            for (int64_t z = 0; z < n[2]; ++z)
                d[(x + 1) * p1 + (y + 1) * p2 + z + 1] =
                    g[(x * n[1] + y) * n[2] + z] & HAZE_SURFACE_GRID_DIST;
    for (int dir = 1; dir >= -1; dir -= 2) {
        /* The 12 neighbours in earlier rows (in the pass's order): the 9 of the slab before and
         * the 3 of the row before, as offsets from a block. */
        int64_t off[12];
        int k = 0;
        for (int dy = -1; dy <= 1; ++dy)
            for (int dz = -1; dz <= 1; ++dz)
                off[k++] = dir * (-p1 + dy * p2 + dz);
        for (int dz = -1; dz <= 1; ++dz)
            off[k++] = dir * (-p2 + dz);
        for (int64_t xi = 0; xi < n[0]; ++xi)
            for (int64_t yi = 0; yi < n[1]; ++yi) {
                const int64_t x = dir > 0 ? xi + 1 : n[0] - xi, y = dir > 0 ? yi + 1 : n[1] - yi;
                uint8_t *row = d + x * p1 + y * p2;
                for (int64_t z = 1; z <= n[2]; ++z) {
                    uint8_t m = row[z + off[0]];
                    for (int e = 1; e < 12; ++e)
                        m = row[z + off[e]] < m ? row[z + off[e]] : m;
                    near[z] = m;
                }
                for (int64_t zi = 0; zi < n[2]; ++zi) {
                    const int64_t z = dir > 0 ? zi + 1 : n[2] - zi;
                    const int v = row[z];
                    if (v == 0)
                        continue;
                    int e = near[z] < row[z - dir] ? near[z] : row[z - dir];
                    e += 1;
                    row[z] = (uint8_t)(e < v ? e : v);
                }
            }
    }
    for (int64_t x = 0; x < n[0]; ++x)
        for (int64_t y = 0; y < n[1]; ++y)
            for (int64_t z = 0; z < n[2]; ++z) {
                uint8_t *v = &g[(x * n[1] + y) * n[2] + z];
                *v = (uint8_t)((*v & HAZE_SURFACE_GRID_ABOVE) |
                               d[(x + 1) * p1 + (y + 1) * p2 + z + 1]);
            }
    free(d);
    free(near);
    return true;
}

/* The grid's extent at blocks of edge 2^lg over the voxel box [lo, hi]: false when it is larger
 * than max blocks. */
static bool grid_extent(haze_surface_index *ix, const int64_t lo[3], const int64_t hi[3], int lg,
                        int64_t max)
{
    int64_t total = 1;
    for (int a = 0; a < 3; ++a) {
        ix->grid_lo[a] = lo[a] >> lg; /* floor: the box may be negative */
        ix->grid_hi[a] = hi[a] >> lg;
        ix->grid_n[a] = ix->grid_hi[a] - ix->grid_lo[a] + 1;
        if (ix->grid_n[a] > max)
            return false;
        total *= ix->grid_n[a];
        if (total > max)
            return false;
    }
    ix->grid_lg = lg;
    for (int a = 0; a < 3; ++a) {
        ix->grid_box_min[a] = ix->grid_lo[a] * ((int64_t)1 << lg);
        ix->grid_box_max[a] = (ix->grid_hi[a] + 1) * ((int64_t)1 << lg);
    }
    return true;
}

/* The leaf (or none) of each 8^3 block over a grid of 2^3-cell blocks. */
static bool leaf_table(haze_surface_index *ix)
{
    int64_t total = 1;
    for (int a = 0; a < 3; ++a) {
        ix->leaf_lo[a] = ix->grid_lo[a] >> 2; /* floor */
        ix->leaf_n[a] = (ix->grid_hi[a] >> 2) - ix->leaf_lo[a] + 1;
        total *= ix->leaf_n[a];
    }
    ix->leaf_of = malloc((size_t)total * sizeof *ix->leaf_of);
    if (ix->leaf_of == NULL)
        return false;
    haze_accessor acc;
    haze_accessor_init(&acc, ix->tree);
    for (int64_t x = 0; x < ix->leaf_n[0]; ++x)
        for (int64_t y = 0; y < ix->leaf_n[1]; ++y)
            for (int64_t z = 0; z < ix->leaf_n[2]; ++z) {
                const int64_t o[3] = {(ix->leaf_lo[0] + x) * 8, (ix->leaf_lo[1] + y) * 8,
                                      (ix->leaf_lo[2] + z) * 8};
                const haze_leaf *leaf = NULL;
                if (o[0] >= INT32_MIN && o[0] <= INT32_MAX && o[1] >= INT32_MIN &&
                    o[1] <= INT32_MAX && o[2] >= INT32_MIN && o[2] <= INT32_MAX)
                    leaf = haze_accessor_leaf(&acc, (int32_t)o[0], (int32_t)o[1], (int32_t)o[2]);
                ix->leaf_of[(x * ix->leaf_n[1] + y) * ix->leaf_n[2] + z] =
                    leaf != NULL ? (uint32_t)(leaf - ix->tree->leaves) : HAZE_SURFACE_NO_LEAF;
            }
    return true;
}

void haze_surface_grid_build(haze_surface_index *ix, const haze_executor *ex)
{
    ix->grid = NULL;
    const int64_t *lo = ix->slot_box_min, *hi = ix->slot_box_max;
    if (lo[0] > hi[0] || ix->outside_side == 0)
        return;
    if (!grid_extent(ix, lo, hi, 1, HAZE_SURFACE_GRID_MAX_PAIRS) &&
        !grid_extent(ix, lo, hi, HAZE_LEAF_LOG2, HAZE_SURFACE_GRID_MAX_BLOCKS))
        return;
    ix->grid = malloc((size_t)(ix->grid_n[0] * ix->grid_n[1] * ix->grid_n[2]));
    if (ix->grid == NULL)
        return;
    if (ix->grid_lg == 1 && !leaf_table(ix)) {
        free(ix->grid);
        ix->grid = NULL;
        return;
    }
    grid_ctx gc = {ix};
    haze_executor_run(ex, ix->grid_n[0], 1, classify_slabs, &gc);
    if (!chamfer(ix)) {
        free(ix->grid);
        free(ix->leaf_of);
        ix->grid = NULL;
        ix->leaf_of = NULL;
    }
}
