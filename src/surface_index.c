/* The blocks an isosurface can cross, classified once per (tree, isovalue). surface_index.h. */
#include "haze/surface_index.h"

#include "surface_grid.h"
#include "surface_range.h"

#include <stdlib.h>
#include <string.h>

typedef struct build_ctx {
    const haze_tree *tree;
    haze_surface_index *index;
} build_ctx;

static void set_bit(uint64_t *mask, uint32_t n)
{
    mask[n >> 6] |= (uint64_t)1 << (n & 63);
}

/* The range of what a leaf's cells read: its values and the face voxels of its neighbor blocks
 * (through the precomputed neighbors, no descent). */
static void leaf_footprint(const haze_tree *t, const haze_leaf *leaf, float *lo, float *hi)
{
    float l = leaf->min, h = leaf->max;
    for (int c = 1; c < 8; ++c) {
        const haze_leaf *nb = &t->leaves[leaf->neighbors[c - 1]];
        if (nb->min == nb->max && nb->min == nb->min) { /* a constant block */
            l = haze_surface_lesser(l, nb->min);
            h = haze_surface_greater(h, nb->max);
            continue;
        }
        const int nx = c & 1 ? 1 : 8, ny = c & 2 ? 1 : 8, nz = c & 4 ? 1 : 8;
        for (int x = 0; x < nx; ++x)
            for (int y = 0; y < ny; ++y)
                for (int z = 0; z < nz; ++z) {
                    const float v = nb->values[x << 6 | y << 3 | z];
                    l = haze_surface_lesser(l, v);
                    h = haze_surface_greater(h, v);
                }
    }
    *lo = l;
    *hi = h;
}

/* The leaf's value at local (x, y, z) in 0..8 (8: in the neighbor block across that face). */
static float leaf_voxel(const haze_tree *t, const haze_leaf *leaf, int x, int y, int z)
{
    const int b = (x >> 3) | (y >> 3) << 1 | (z >> 3) << 2;
    const haze_leaf *blk = b == 0 ? leaf : &t->leaves[leaf->neighbors[b - 1]];
    return blk->values[(x & 7) << 6 | (y & 7) << 3 | (z & 7)];
}

/* The leaf's 2^3 blocks of cells: each reads the 3^3 voxels from its corner. */
static void leaf_pairs(const haze_tree *t, const haze_leaf *leaf, double iso,
                       haze_surface_leaf_bits *bits)
{
    bits->straddle = bits->above = 0;
    for (uint32_t s = 0; s < 64; ++s) {
        const int x0 = (int)(s >> 4) * 2, y0 = (int)((s >> 2) & 3) * 2, z0 = (int)(s & 3) * 2;
        float lo = INFINITY, hi = -INFINITY;
        for (int x = x0; x <= x0 + 2; ++x)
            for (int y = y0; y <= y0 + 2; ++y)
                for (int z = z0; z <= z0 + 2; ++z) {
                    const float v = leaf_voxel(t, leaf, x, y, z);
                    lo = haze_surface_lesser(lo, v);
                    hi = haze_surface_greater(hi, v);
                }
        const int side = haze_surface_side(lo, hi, iso);
        if (side == 0)
            bits->straddle |= (uint64_t)1 << s;
        else if (side > 0)
            bits->above |= (uint64_t)1 << s;
    }
}

static void build_lowers(void *ctx, int64_t begin, int64_t end)
{
    const build_ctx *bc = ctx;
    const haze_tree *t = bc->tree;
    const double iso = bc->index->isovalue;
    haze_accessor acc;
    haze_accessor_init(&acc, t);
    for (int64_t li = begin; li < end; ++li) {
        const haze_lower *l = &t->lowers[li];
        haze_surface_lower_bits *bits = &bc->index->lowers[li];
        memset(bits, 0, sizeof *bits);
        for (uint32_t n = 0; n < HAZE_LOWER_SIZE; ++n) {
            float lo, hi;
            if (haze_mask_on(l->child_mask, n)) {
                leaf_footprint(t, &t->leaves[l->slots[n].child], &lo, &hi);
            } else {
                lo = haze_surface_lesser(INFINITY, l->slots[n].value);
                hi = haze_surface_greater(-INFINITY, l->slots[n].value);
                if (!haze_mask_on(l->uniform_mask, n)) {
                    const int64_t o[3] = {l->origin[0] + (int64_t)(n >> 8) * 8,
                                          l->origin[1] + (int64_t)((n >> 4) & 15) * 8,
                                          l->origin[2] + (int64_t)(n & 15) * 8};
                    haze_surface_face_footprint(t, &acc, HAZE_LEAF_LOG2, o, &lo, &hi);
                }
            }
            const int side = haze_surface_side(lo, hi, iso);
            if (side == 0)
                set_bit(bits->straddle, n);
            else if (side > 0)
                set_bit(bits->above, n);
            if (haze_mask_on(l->child_mask, n)) {
                const uint32_t c = l->slots[n].child;
                haze_surface_leaf_bits *lb = &bc->index->leaves[c];
                if (side == 0)
                    leaf_pairs(t, &t->leaves[c], iso, lb);
                else
                    lb->straddle = lb->above = 0;
            }
        }
        /* A superblock: 4^3 slots. */
        for (uint32_t s = 0; s < 64; ++s) {
            const uint32_t bx = s >> 4, by = (s >> 2) & 3, bz = s & 3;
            bool straddle = false, any_above = false, any_below = false;
            for (uint32_t x = 4 * bx; x < 4 * bx + 4; ++x)
                for (uint32_t y = 4 * by; y < 4 * by + 4; ++y)
                    for (uint32_t z = 4 * bz; z < 4 * bz + 4; ++z) {
                        const uint32_t n = x << 8 | y << 4 | z;
                        if (haze_mask_on(bits->straddle, n))
                            straddle = true;
                        else if (haze_mask_on(bits->above, n))
                            any_above = true;
                        else
                            any_below = true;
                    }
            if (straddle || (any_above && any_below))
                bits->super_straddle |= (uint64_t)1 << s;
            else if (any_above)
                bits->super_above |= (uint64_t)1 << s;
        }
    }
}

static void build_uppers(void *ctx, int64_t begin, int64_t end)
{
    const build_ctx *bc = ctx;
    const haze_tree *t = bc->tree;
    const double iso = bc->index->isovalue;
    haze_accessor acc;
    haze_accessor_init(&acc, t);
    for (int64_t ui = begin; ui < end; ++ui) {
        const haze_upper *u = &t->uppers[ui];
        haze_surface_upper_bits *bits = &bc->index->uppers[ui];
        memset(bits, 0, sizeof *bits);
        for (uint32_t n = 0; n < HAZE_UPPER_SIZE; ++n) {
            float lo, hi;
            const bool child = haze_mask_on(u->child_mask, n);
            if (child) {
                lo = t->lowers[u->slots[n].child].min;
                hi = t->lowers[u->slots[n].child].max;
            } else {
                lo = haze_surface_lesser(INFINITY, u->slots[n].value);
                hi = haze_surface_greater(-INFINITY, u->slots[n].value);
            }
            if (child || !haze_mask_on(u->uniform_mask, n)) {
                const int64_t o[3] = {u->origin[0] + (int64_t)(n >> 10) * 128,
                                      u->origin[1] + (int64_t)((n >> 5) & 31) * 128,
                                      u->origin[2] + (int64_t)(n & 31) * 128};
                haze_surface_face_footprint(t, &acc, HAZE_LOWER_TOTAL, o, &lo, &hi);
            }
            const int side = haze_surface_side(lo, hi, iso);
            if (side == 0)
                set_bit(bits->straddle, n);
            else if (side > 0)
                set_bit(bits->above, n);
        }
    }
}

static int compare_origin(const void *pa, const void *pb)
{
    const int32_t *a = ((const haze_surface_root_block *)pa)->origin;
    const int32_t *b = ((const haze_surface_root_block *)pb)->origin;
    for (int c = 0; c < 3; ++c)
        if (a[c] != b[c])
            return a[c] < b[c] ? -1 : 1;
    return 0;
}

/* Every root entry's block and the 7 whose upper faces touch it: the blocks whose footprint can
 * hold a stored value. */
static void build_roots(const haze_tree *t, haze_surface_index *idx)
{
    haze_accessor acc;
    haze_accessor_init(&acc, t);
    uint32_t n = 0;
    for (uint32_t r = 0; r < t->root_count; ++r)
        for (int c = 0; c < 8; ++c) {
            int64_t o[3];
            for (int a = 0; a < 3; ++a)
                o[a] = (int64_t)t->roots[r].origin[a] - (((int64_t)c >> a & 1) << 12);
            if (o[0] < INT32_MIN || o[1] < INT32_MIN || o[2] < INT32_MIN)
                continue;
            haze_surface_root_block *b = &idx->roots[n++];
            for (int a = 0; a < 3; ++a)
                b->origin[a] = (int32_t)o[a];
        }
    qsort(idx->roots, n, sizeof *idx->roots, compare_origin);
    uint32_t kept = 0;
    for (uint32_t i = 0; i < n; ++i)
        if (kept == 0 || compare_origin(&idx->roots[kept - 1], &idx->roots[i]) != 0)
            idx->roots[kept++] = idx->roots[i];
    for (uint32_t i = 0; i < kept; ++i) {
        haze_surface_root_block *b = &idx->roots[i];
        b->entry = haze_tree_find_root(t, b->origin[0], b->origin[1], b->origin[2]);
        const int64_t o[3] = {b->origin[0], b->origin[1], b->origin[2]};
        float lo, hi;
        haze_surface_block_range(t, &acc, HAZE_UPPER_TOTAL, o, &lo, &hi);
        haze_surface_face_footprint(t, &acc, HAZE_UPPER_TOTAL, o, &lo, &hi);
        const int side = haze_surface_side(lo, hi, idx->isovalue);
        b->straddle = side == 0;
        b->above = side > 0;
    }
    idx->root_count = kept;
}

static void grow_box(haze_surface_index *idx, const int64_t o[3], int64_t size)
{
    for (int a = 0; a < 3; ++a) {
        if (o[a] < idx->box_min[a])
            idx->box_min[a] = o[a];
        if (o[a] + size > idx->box_max[a])
            idx->box_max[a] = o[a] + size;
    }
}

/* The box of the straddling blocks: 8^3 slots of lower nodes, tile slots of upper nodes, root
 * blocks without an upper node (a block's cells span [origin, origin + size]). */
static void surface_box(const haze_tree *t, haze_surface_index *idx)
{
    for (int a = 0; a < 3; ++a) {
        idx->box_min[a] = INT64_MAX;
        idx->box_max[a] = INT64_MIN;
    }
    for (uint32_t li = 0; li < t->lower_count; ++li) {
        const haze_lower *l = &t->lowers[li];
        for (uint32_t w = 0; w < HAZE_LOWER_SIZE / 64; ++w)
            for (uint64_t m = idx->lowers[li].straddle[w]; m != 0; m &= m - 1) {
                const uint32_t n = w * 64 + (uint32_t)__builtin_ctzll(m);
                const int64_t o[3] = {l->origin[0] + (int64_t)(n >> 8) * 8,
                                      l->origin[1] + (int64_t)((n >> 4) & 15) * 8,
                                      l->origin[2] + (int64_t)(n & 15) * 8};
                grow_box(idx, o, 8);
            }
    }
    memcpy(idx->slot_box_min, idx->box_min, sizeof idx->slot_box_min);
    memcpy(idx->slot_box_max, idx->box_max, sizeof idx->slot_box_max);
    for (uint32_t ui = 0; ui < t->upper_count; ++ui) {
        const haze_upper *u = &t->uppers[ui];
        for (uint32_t w = 0; w < HAZE_UPPER_SIZE / 64; ++w)
            for (uint64_t m = idx->uppers[ui].straddle[w] & ~u->child_mask[w]; m != 0; m &= m - 1) {
                const uint32_t n = w * 64 + (uint32_t)__builtin_ctzll(m);
                const int64_t o[3] = {u->origin[0] + (int64_t)(n >> 10) * 128,
                                      u->origin[1] + (int64_t)((n >> 5) & 31) * 128,
                                      u->origin[2] + (int64_t)(n & 31) * 128};
                grow_box(idx, o, 128);
            }
    }
    for (uint32_t i = 0; i < idx->root_count; ++i) {
        const haze_surface_root_block *b = &idx->roots[i];
        if (b->straddle && (b->entry < 0 || t->roots[b->entry].child == HAZE_NO_CHILD)) {
            const int64_t o[3] = {b->origin[0], b->origin[1], b->origin[2]};
            grow_box(idx, o, 4096);
        }
    }
    idx->outside_side = haze_surface_side(t->background, t->background, idx->isovalue);
    if (idx->outside_side == 0 && t->data_bbox.min[0] <= t->data_bbox.max[0])
        for (int a = 0; a < 3; ++a) { /* the background is on the surface: the data box */
            idx->box_min[a] = (int64_t)t->data_bbox.min[a] - 1;
            idx->box_max[a] = (int64_t)t->data_bbox.max[a] + 1;
        }
}

haze_status haze_surface_index_build(const haze_tree *tree, double isovalue,
                                     const haze_executor *ex, haze_surface_index **out,
                                     haze_error *err)
{
    *out = NULL;
    if (tree == NULL || !isfinite(isovalue))
        return haze_fail(err, HAZE_ERR_INVALID_ARG,
                         "surface index: no tree or a non-finite "
                         "isovalue");
    haze_surface_index *idx = calloc(1, sizeof *idx);
    if (idx == NULL)
        return haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "surface index: out of memory");
    idx->tree = tree;
    idx->isovalue = isovalue;
    idx->leaves = malloc((size_t)tree->leaf_count * sizeof *idx->leaves + 1);
    idx->lowers = malloc((size_t)tree->lower_count * sizeof *idx->lowers + 1);
    idx->uppers = malloc((size_t)tree->upper_count * sizeof *idx->uppers + 1);
    idx->roots = malloc((size_t)tree->root_count * 8 * sizeof *idx->roots + 1);
    if (idx->leaves == NULL || idx->lowers == NULL || idx->uppers == NULL || idx->roots == NULL) {
        haze_surface_index_destroy(idx);
        return haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "surface index: out of memory");
    }
    build_ctx bc = {tree, idx};
    haze_executor_run(ex, tree->lower_count, 4, build_lowers, &bc);
    haze_executor_run(ex, tree->upper_count, 1, build_uppers, &bc);
    build_roots(tree, idx);
    surface_box(tree, idx);
    haze_surface_grid_build(idx, ex);
    *out = idx;
    return HAZE_OK;
}

void haze_surface_index_destroy(haze_surface_index *index)
{
    if (index == NULL)
        return;
    free(index->leaves);
    free(index->lowers);
    free(index->uppers);
    free(index->roots);
    free(index->grid);
    free(index->leaf_of);
    free(index);
}

size_t haze_surface_index_memory_bytes(const haze_surface_index *index)
{
    if (index == NULL)
        return 0;
    return sizeof *index + (size_t)index->tree->leaf_count * sizeof *index->leaves +
           (size_t)index->tree->lower_count * sizeof *index->lowers +
           (size_t)index->tree->upper_count * sizeof *index->uppers +
           (size_t)index->root_count * sizeof *index->roots +
           (index->grid != NULL ? (size_t)(index->grid_n[0] * index->grid_n[1] * index->grid_n[2])
                                : 0);
}

const haze_surface_root_block *haze_surface_index_root(const haze_surface_index *index,
                                                       const int32_t origin[3])
{
    const haze_surface_root_block key = {{origin[0], origin[1], origin[2]}, 0, 0, 0};
    return bsearch(&key, index->roots, index->root_count, sizeof *index->roots, compare_origin);
}
