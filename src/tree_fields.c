/* Field boxes: where the trilinear field of a leaf, a lower node's superblocks, a lower node and
 * an upper node can be non-zero, so that the HDDA skips the rest. */
#include "tree_build.h"

#include <stdlib.h>

/* ---- Leaves ---------------------------------------------------------------------------------- */

/* Each block's non-zero voxels as 512 bits (word x holds bit y << 3 | z), for leaf_fields. */
typedef struct field_bits_ctx {
    haze_tree *tree;
    uint64_t (*bits)[8];
} field_bits_ctx;

static void nonzero_bits(void *ctx, int64_t begin, int64_t end)
{
    field_bits_ctx *f = ctx;
    for (int64_t li = begin; li < end; ++li) {
        const float *v = f->tree->leaves[li].values;
        for (int w = 0; w < 8; ++w) {
            uint64_t m = 0;
            for (int i = 0; i < 64; ++i)
                m |= (uint64_t)(v[w * 64 + i] != 0.0f) << i;
            f->bits[li][w] = m;
        }
    }
}

/* Of a word of 8 rows of 8 bits (row y, bit z): the rows whose z = 0 bit is set. */
static uint32_t column_y(uint64_t m)
{
    uint32_t o = 0;
    for (int y = 0; y < 8; ++y)
        o |= (uint32_t)((m >> (8 * y)) & 1u) << y;
    return o;
}

/* The z positions set in any row. */
static uint32_t bytes_or(uint64_t m)
{
    uint64_t r = m | (m >> 32);
    r |= r >> 16;
    r |= r >> 8;
    return (uint32_t)(r & 0xffu);
}

/* The rows with any bit set. */
static uint32_t bytes_set(uint64_t m)
{
    uint32_t o = 0;
    for (int y = 0; y < 8; ++y)
        o |= (uint32_t)(((m >> (8 * y)) & 0xffu) != 0) << y;
    return o;
}

/* Each leaf's field box (haze_leaf.field_lo/hi): the positions 0..8 per axis of the non-zero
 * voxels among its own and its neighbor blocks' first layers (NaN and negative values count:
 * the box only has to be large enough), grown by one and clipped to the leaf's cells. From the
 * blocks' non-zero bits: per axis, the positions any of those voxels occupy (the box of a union is
 * the union of the per-axis extents). */
static void leaf_fields(void *ctx, int64_t begin, int64_t end)
{
    field_bits_ctx *f = ctx;
    const haze_tree *t = f->tree;
    const uint64_t col = UINT64_C(0x0101010101010101); /* z = 0 of every y */
    for (int64_t li = begin; li < end; ++li) {
        haze_leaf *leaf = &t->leaves[li];
        const uint64_t *own = f->bits[li];
        const uint64_t *n[8];
        for (int c = 1; c < 8; ++c)
            n[c] = f->bits[leaf->neighbors[c - 1]];
        uint32_t o[3] = {0, 0, 0}; /* occupied positions per axis, bits 0..8 */
        uint64_t plane = 0;
        for (int x = 0; x < 8; ++x) {
            if (own[x] != 0)
                o[0] |= 1u << x;
            plane |= own[x];
        }
        o[1] |= bytes_set(plane);
        o[2] |= bytes_or(plane);
        if (n[1][0] != 0) { /* +x: its x = 0 plane */
            o[0] |= 1u << 8;
            o[1] |= bytes_set(n[1][0]);
            o[2] |= bytes_or(n[1][0]);
        }
        for (int x = 0; x < 8; ++x) {
            const uint64_t ry = n[2][x] & 0xffu; /* +y: its y = 0 rows */
            if (ry != 0) {
                o[0] |= 1u << x;
                o[1] |= 1u << 8;
                o[2] |= (uint32_t)ry;
            }
            const uint64_t rz = n[4][x] & col; /* +z: its z = 0 columns */
            if (rz != 0) {
                o[0] |= 1u << x;
                o[1] |= column_y(rz);
                o[2] |= 1u << 8;
            }
            if (n[6][x] & 1u) { /* +y+z: its (x, 0, 0) line */
                o[0] |= 1u << x;
                o[1] |= 1u << 8;
                o[2] |= 1u << 8;
            }
        }
        if (n[3][0] & 0xffu) { /* +x+y: its (0, 0, z) line */
            o[0] |= 1u << 8;
            o[1] |= 1u << 8;
            o[2] |= (uint32_t)(n[3][0] & 0xffu);
        }
        if (n[5][0] & col) { /* +x+z: its (0, y, 0) line */
            o[0] |= 1u << 8;
            o[1] |= column_y(n[5][0] & col);
            o[2] |= 1u << 8;
        }
        if (n[7][0] & 1u) /* +x+y+z: its first voxel */
            for (int a = 0; a < 3; ++a)
                o[a] |= 1u << 8;
        for (int a = 0; a < 3; ++a) {
            const bool none = o[0] == 0;
            const int lo = none ? 0 : __builtin_ctz(o[a]), hi = none ? 0 : 31 - __builtin_clz(o[a]);
            leaf->field_lo[a] = (int8_t)(none ? 1 : (lo > 0 ? lo - 1 : 0));
            leaf->field_hi[a] = (int8_t)(none ? 0 : (hi < 8 ? hi + 1 : 8));
        }
    }
}

bool tree_pass_leaf_fields(tree_finish *f)
{
    haze_tree *tree = f->tree;
    field_bits_ctx fb = {tree, malloc(((size_t)tree->block_count + 1) * sizeof *fb.bits)};
    if (fb.bits == NULL)
        return false;
    haze_executor_run(f->ex, tree->block_count, 64, nonzero_bits, &fb);
    haze_executor_run(f->ex, tree->leaf_count, 64, leaf_fields, &fb);
    free(fb.bits);
    /* Constant blocks: their whole cell range. */
    for (uint32_t li = tree->leaf_count; li < tree->block_count; ++li)
        for (int a = 0; a < 3; ++a) {
            tree->leaves[li].field_lo[a] = 0;
            tree->leaves[li].field_hi[a] = 8;
        }
    return true;
}

/* ---- Internal nodes --------------------------------------------------------------------------
 * Where a node's trilinear field can be non-zero. A value at voxel v reaches the points within
 * one voxel of it, and a point reads the voxels at floor(p) and floor(p) + 1, so the field on a
 * node's region comes from the node's own values and from the first layer of the 7 blocks across
 * its upper faces. Each source is counted by its block's box of non-zero values (a leaf counts
 * whole), grown by one voxel and clipped to the region. */
typedef struct box64 {
    int64_t lo[3], hi[3]; /* inclusive; empty when lo > hi */
} box64;

typedef struct field_ctx {
    haze_tree *tree;
    const haze_ibox *upper_data; /* per upper node: box of its leaves and non-zero tiles */
} field_ctx;

static box64 box64_empty(void)
{
    box64 b;
    for (int a = 0; a < 3; ++a) {
        b.lo[a] = INT64_MAX;
        b.hi[a] = INT64_MIN;
    }
    return b;
}

/* The box b grown by one voxel (a voxel's reach), or the empty box. */
static box64 reach_of(const haze_ibox *b)
{
    box64 r = box64_empty();
    if (b->min[0] > b->max[0] || b->min[1] > b->max[1] || b->min[2] > b->max[2])
        return r;
    for (int a = 0; a < 3; ++a) {
        r.lo[a] = (int64_t)b->min[a] - 1;
        r.hi[a] = (int64_t)b->max[a] + 1;
    }
    return r;
}

/* The reach of every voxel of the block of `size` at q: its extent grown by one voxel. */
static box64 block_reach(const int64_t q[3], int64_t size)
{
    box64 r;
    for (int a = 0; a < 3; ++a) {
        r.lo[a] = q[a] - 1;
        r.hi[a] = q[a] + size;
    }
    return r;
}

/* The reach of a constant block of `size` at q: the block's, unless it is 0. */
static box64 constant_reach(const int64_t q[3], int64_t size, float v)
{
    return v == 0.0f ? box64_empty() : block_reach(q, size);
}

/* Whether the block of size `size` at (x, y, z) is a tile of value v at that size or coarser
 * (NaN never is). */
static bool same_tile(haze_accessor *acc, int64_t x, int64_t y, int64_t z, int size, float v)
{
    if (x < INT32_MIN || y < INT32_MIN || z < INT32_MIN || x > INT32_MAX || y > INT32_MAX ||
        z > INT32_MAX)
        return acc->tree->background == v;
    const haze_probe p = haze_accessor_probe(acc, (int32_t)x, (int32_t)y, (int32_t)z);
    const int covers = p.level == HAZE_LEVEL_LEAF    ? 1
                       : p.level == HAZE_LEVEL_LOWER ? 8
                       : p.level == HAZE_LEVEL_UPPER ? 128
                                                     : 4096;
    return covers >= size && p.value == v;
}

/* Whether the 8^3 block at origin (x, y, z) is a 0 tile: from l's slots inside it, else a probe. */
static bool zero_block(haze_accessor *acc, const haze_lower *l, int64_t x, int64_t y, int64_t z)
{
    if ((x & ~127) == l->origin[0] && (y & ~127) == l->origin[1] && (z & ~127) == l->origin[2]) {
        const uint32_t n = haze_lower_offset((int32_t)x, (int32_t)y, (int32_t)z);
        return !haze_mask_on(l->child_mask, n) && l->slots[n].value == 0.0f;
    }
    return same_tile(acc, x, y, z, 8, 0.0f);
}

/* acc |= src clipped to [o, o + size]. */
static void clip_into(box64 *acc, const box64 *src, const int64_t o[3], int64_t size)
{
    int64_t lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
        lo[a] = src->lo[a] > o[a] ? src->lo[a] : o[a];
        hi[a] = src->hi[a] < o[a] + size ? src->hi[a] : o[a] + size;
        if (lo[a] > hi[a])
            return;
    }
    for (int a = 0; a < 3; ++a) {
        if (lo[a] < acc->lo[a])
            acc->lo[a] = lo[a];
        if (hi[a] > acc->hi[a])
            acc->hi[a] = hi[a];
    }
}

static void store_field_box(const box64 *b, const int32_t origin[3], int16_t lo[3], int16_t hi[3])
{
    const bool none = b->lo[0] > b->hi[0] || b->lo[1] > b->hi[1] || b->lo[2] > b->hi[2];
    for (int a = 0; a < 3; ++a) {
        lo[a] = (int16_t)(none ? 1 : b->lo[a] - origin[a]);
        hi[a] = (int16_t)(none ? 0 : b->hi[a] - origin[a]);
    }
}

/* The reach of the 4096^3 block at q (an upper node, a root tile or unstored background). */
static box64 block4096_reach(const field_ctx *c, const int64_t q[3])
{
    const haze_tree *t = c->tree;
    if (q[0] > INT32_MAX || q[1] > INT32_MAX || q[2] > INT32_MAX)
        return constant_reach(q, 4096, t->background);
    const int32_t r = haze_tree_find_root(t, (int32_t)q[0], (int32_t)q[1], (int32_t)q[2]);
    if (r < 0)
        return constant_reach(q, 4096, t->background);
    const haze_root_entry *e = &t->roots[r];
    if (e->child != HAZE_NO_CHILD)
        return reach_of(&c->upper_data[e->child]);
    return constant_reach(q, 4096, e->value);
}

/* Each lower node's superblock field boxes (from the 5^3 8^3 blocks from a superblock's corner
 * block to one past its upper faces), its super_empty mask (the superblocks whose box is empty)
 * and its own field box, their union. */
static void lower_fields(void *ctx, int64_t begin, int64_t end)
{
    const field_ctx *c = ctx;
    haze_accessor acc;
    haze_accessor_init(&acc, c->tree);
    for (int64_t i = begin; i < end; ++i) {
        haze_lower *l = &c->tree->lowers[i];
        box64 node = box64_empty();
        uint64_t empty = 0;
        for (uint32_t sb = 0; sb < 64; ++sb) {
            const int64_t o[3] = {l->origin[0] + (int64_t)((sb >> 4) & 3u) * 32,
                                  l->origin[1] + (int64_t)((sb >> 2) & 3u) * 32,
                                  l->origin[2] + (int64_t)(sb & 3u) * 32};
            box64 field = box64_empty();
            for (int bx = 0; bx < 5; ++bx)
                for (int by = 0; by < 5; ++by)
                    for (int bz = 0; bz < 5; ++bz) {
                        const int64_t q[3] = {o[0] + 8 * bx, o[1] + 8 * by, o[2] + 8 * bz};
                        if (zero_block(&acc, l, q[0], q[1], q[2]))
                            continue;
                        const box64 r = block_reach(q, 8);
                        clip_into(&field, &r, o, 32);
                    }
            const bool none = field.lo[0] > field.hi[0];
            if (none)
                empty |= UINT64_C(1) << sb;
            for (int a = 0; a < 3; ++a) {
                l->super_lo[sb][a] = (int8_t)(none ? 1 : field.lo[a] - o[a]);
                l->super_hi[sb][a] = (int8_t)(none ? 0 : field.hi[a] - o[a]);
            }
            const int64_t lo[3] = {l->origin[0], l->origin[1], l->origin[2]};
            clip_into(&node, &field, lo, 128);
        }
        l->super_empty = empty;
        store_field_box(&node, l->origin, l->field_lo, l->field_hi);
    }
}

static void upper_fields(const field_ctx *c)
{
    for (uint32_t i = 0; i < c->tree->upper_count; ++i) {
        haze_upper *u = &c->tree->uppers[i];
        const int64_t o[3] = {u->origin[0], u->origin[1], u->origin[2]};
        box64 field = box64_empty();
        const box64 own = reach_of(&c->upper_data[i]);
        clip_into(&field, &own, o, 4096);
        for (int e = 1; e < 8; ++e) {
            const int64_t q[3] = {o[0] + 4096 * (e & 1), o[1] + 4096 * ((e >> 1) & 1),
                                  o[2] + 4096 * (e >> 2)};
            const box64 r = block4096_reach(c, q);
            clip_into(&field, &r, o, 4096);
        }
        store_field_box(&field, u->origin, u->field_lo, u->field_hi);
    }
}

bool tree_pass_node_fields(tree_finish *f)
{
    field_ctx fc = {f->tree, f->upper_data};
    haze_executor_run(f->ex, f->tree->lower_count, 4, lower_fields, &fc);
    upper_fields(&fc);
    return true;
}
