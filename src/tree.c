/* Reading the haze tree: random access, the caching accessor, sizes. */
#include "haze/tree.h"

#include <math.h>
#include <stdlib.h>

static int compare_key(const int32_t a[3], int32_t x, int32_t y, int32_t z)
{
    if (a[0] != x)
        return a[0] < x ? -1 : 1;
    if (a[1] != y)
        return a[1] < y ? -1 : 1;
    if (a[2] != z)
        return a[2] < z ? -1 : 1;
    return 0;
}

int32_t haze_tree_find_root(const haze_tree *tree, int32_t i, int32_t j, int32_t k)
{
    const int32_t x = i & ~4095, y = j & ~4095, z = k & ~4095;
    int32_t lo = 0, hi = (int32_t)tree->root_count - 1;
    while (lo <= hi) {
        const int32_t mid = lo + (hi - lo) / 2;
        const int c = compare_key(tree->roots[mid].origin, x, y, z);
        if (c == 0)
            return mid;
        if (c < 0)
            lo = mid + 1;
        else
            hi = mid - 1;
    }
    return -1;
}

/* Descends from a lower node (under upper u); fills what it passes through. */
static haze_probe probe_lower(const haze_tree *tree, const haze_upper *u, const haze_lower *l,
                              int32_t i, int32_t j, int32_t k)
{
    haze_probe p = {0};
    p.upper = u;
    p.lower = l;
    const uint32_t m = haze_lower_offset(i, j, k);
    if (!haze_mask_on(l->child_mask, m)) {
        p.value = l->slots[m].value;
        p.active = haze_mask_on(l->value_mask, m);
        p.level = HAZE_LEVEL_LOWER;
        return p;
    }
    const haze_leaf *leaf = &tree->leaves[l->slots[m].child];
    const uint32_t v = haze_leaf_offset(i, j, k);
    p.leaf = leaf;
    p.value = leaf->values[v];
    p.active = haze_mask_on(haze_leaf_value_mask(tree, leaf), v);
    p.level = HAZE_LEVEL_LEAF;
    return p;
}

/* Descends from an upper node; fills what it passes through. */
static haze_probe probe_upper(const haze_tree *tree, const haze_upper *u, int32_t i, int32_t j,
                              int32_t k)
{
    haze_probe p = {0};
    p.upper = u;
    const uint32_t n = haze_upper_offset(i, j, k);
    if (!haze_mask_on(u->child_mask, n)) {
        p.value = u->slots[n].value;
        p.active = haze_mask_on(u->value_mask, n);
        p.level = HAZE_LEVEL_UPPER;
        return p;
    }
    return probe_lower(tree, u, &tree->lowers[u->slots[n].child], i, j, k);
}

static haze_probe probe_root(const haze_tree *tree, int32_t i, int32_t j, int32_t k)
{
    const int32_t r = haze_tree_find_root(tree, i, j, k);
    if (r < 0) {
        haze_probe p = {0};
        p.value = tree->background;
        p.level = HAZE_LEVEL_ROOT;
        return p;
    }
    const haze_root_entry *e = &tree->roots[r];
    if (e->child == HAZE_NO_CHILD) {
        haze_probe p = {0};
        p.value = e->value;
        p.active = e->active != 0;
        p.level = HAZE_LEVEL_ROOT;
        return p;
    }
    return probe_upper(tree, &tree->uppers[e->child], i, j, k);
}

float haze_tree_value(const haze_tree *tree, int32_t i, int32_t j, int32_t k)
{
    return probe_root(tree, i, j, k).value;
}

bool haze_tree_is_active(const haze_tree *tree, int32_t i, int32_t j, int32_t k)
{
    return probe_root(tree, i, j, k).active;
}

void haze_affine_point(const double m[4][4], const double p[3], double out[3])
{
    for (int r = 0; r < 3; ++r)
        out[r] = m[r][0] * p[0] + m[r][1] * p[1] + m[r][2] * p[2] + m[r][3];
}

bool haze_ibox_world_bounds(const double index_to_world[4][4], const haze_ibox *b, double lo[3],
                            double hi[3])
{
    if (b->min[0] > b->max[0] || b->min[1] > b->max[1] || b->min[2] > b->max[2])
        return false;
    for (int a = 0; a < 3; ++a) {
        lo[a] = HUGE_VAL;
        hi[a] = -HUGE_VAL;
    }
    for (int c = 0; c < 8; ++c) {
        const double p[3] = {c & 4 ? b->max[0] : b->min[0], c & 2 ? b->max[1] : b->min[1],
                             c & 1 ? b->max[2] : b->min[2]};
        double w[3];
        haze_affine_point(index_to_world, p, w);
        for (int a = 0; a < 3; ++a) {
            lo[a] = w[a] < lo[a] ? w[a] : lo[a];
            hi[a] = w[a] > hi[a] ? w[a] : hi[a];
        }
    }
    return true;
}

static bool field_nonzero(float v)
{
    return v > 0.0f; /* NaN and negative count as 0 */
}

static bool visit_block(haze_region_fn fn, void *ctx, const int32_t origin[3], int64_t size)
{
    int64_t lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
        lo[a] = (int64_t)origin[a] - 1; /* a cell reaching the block from below */
        hi[a] = (int64_t)origin[a] + size;
    }
    return fn(ctx, lo, hi);
}

/* The non-zero tiles of an internal node of 2^log2 children per axis, each child_size wide. */
static bool visit_tiles(haze_region_fn fn, void *ctx, const int32_t origin[3],
                        const uint64_t *child_mask, const haze_slot *slots, int log2,
                        int32_t child_size)
{
    const uint32_t n = 1u << log2, count = n * n * n;
    for (uint32_t s = 0; s < count; ++s) {
        if (haze_mask_on(child_mask, s) || !field_nonzero(slots[s].value))
            continue;
        const int32_t o[3] = {origin[0] + (int32_t)((s >> (2 * log2)) & (n - 1)) * child_size,
                              origin[1] + (int32_t)((s >> log2) & (n - 1)) * child_size,
                              origin[2] + (int32_t)(s & (n - 1)) * child_size};
        if (!visit_block(fn, ctx, o, child_size))
            return false;
    }
    return true;
}

bool haze_tree_field_regions(const haze_tree *t, haze_region_fn fn, void *ctx)
{
    for (uint32_t i = 0; i < t->leaf_count; ++i)
        if (field_nonzero(t->leaves[i].max) &&
            !visit_block(fn, ctx, t->leaves[i].origin, HAZE_LEAF_DIM))
            return false;
    for (uint32_t i = 0; i < t->lower_count; ++i) {
        const haze_lower *n = &t->lowers[i];
        if (!visit_tiles(fn, ctx, n->origin, n->child_mask, n->slots, HAZE_LOWER_LOG2, 8))
            return false;
    }
    for (uint32_t i = 0; i < t->upper_count; ++i) {
        const haze_upper *n = &t->uppers[i];
        if (!visit_tiles(fn, ctx, n->origin, n->child_mask, n->slots, HAZE_UPPER_LOG2, 128))
            return false;
    }
    for (uint32_t i = 0; i < t->root_count; ++i)
        if (t->roots[i].child == HAZE_NO_CHILD && field_nonzero(t->roots[i].value) &&
            !visit_block(fn, ctx, t->roots[i].origin, 4096))
            return false;
    return true;
}

size_t haze_tree_memory_bytes(const haze_tree *tree)
{
    if (tree == NULL)
        return 0;
    return sizeof *tree + (size_t)tree->root_count * sizeof(haze_root_entry) +
           (size_t)tree->upper_count * sizeof(haze_upper) +
           (size_t)tree->lower_count * sizeof(haze_lower) +
           (size_t)tree->block_count * sizeof(haze_leaf) +
           (size_t)tree->leaf_mask_count * sizeof *tree->leaf_masks;
}

void haze_tree_destroy(haze_tree *tree)
{
    if (tree == NULL)
        return;
    free(tree->roots);
    free(tree->uppers);
    free(tree->lowers);
    free(tree->leaves);
    free(tree->leaf_masks);
    free(tree);
}

const char *haze_grid_class_name(haze_grid_class c)
{
    switch (c) {
    case HAZE_GRID_FOG_VOLUME:
        return "fog volume";
    case HAZE_GRID_LEVEL_SET:
        return "level set";
    case HAZE_GRID_STAGGERED:
        return "staggered";
    case HAZE_GRID_UNKNOWN:
        break;
    }
    return "unknown";
}

/* ---- Accessor ---------------------------------------------------------------------------- */

/* Keys start odd so they never equal a masked (even) coordinate. */
void haze_accessor_init(haze_accessor *acc, const haze_tree *tree)
{
    acc->tree = tree;
    for (int a = 0; a < 3; ++a)
        acc->leaf_key[a] = acc->lower_key[a] = acc->upper_key[a] = 1;
    acc->leaf = NULL;
    acc->lower = NULL;
    acc->upper = NULL;
}

/* Caches what a probe passed through. The cached nodes always form one path (the lower inside
 * the upper, the leaf inside the lower), so a probe answered from the cache reports its real
 * parents: a new upper without a lower drops the cached lower and leaf, a new lower without a
 * leaf drops the leaf (key 1 never matches: node origins are multiples of 8). */
static void cache(haze_accessor *acc, const haze_probe *p)
{
    if (p->upper) {
        if (p->upper != acc->upper && p->lower == NULL)
            for (int a = 0; a < 3; ++a)
                acc->lower_key[a] = acc->leaf_key[a] = 1;
        acc->upper = p->upper;
        for (int a = 0; a < 3; ++a)
            acc->upper_key[a] = p->upper->origin[a];
    }
    if (p->lower) {
        if (p->lower != acc->lower && p->leaf == NULL)
            for (int a = 0; a < 3; ++a)
                acc->leaf_key[a] = 1;
        acc->lower = p->lower;
        for (int a = 0; a < 3; ++a)
            acc->lower_key[a] = p->lower->origin[a];
    }
    if (p->leaf) {
        acc->leaf = p->leaf;
        for (int a = 0; a < 3; ++a)
            acc->leaf_key[a] = p->leaf->origin[a];
    }
}

static inline bool key_hit(const int32_t key[3], int32_t i, int32_t j, int32_t k, int32_t mask)
{
    return ((i & mask) == key[0]) & ((j & mask) == key[1]) & ((k & mask) == key[2]);
}

haze_probe haze_accessor_probe(haze_accessor *acc, int32_t i, int32_t j, int32_t k)
{
    const haze_tree *tree = acc->tree;
    haze_probe p;
    if (haze_accessor_leaf_hit(acc, i, j, k)) {
        const uint32_t v = haze_leaf_offset(i, j, k);
        p.leaf = acc->leaf;
        p.lower = acc->lower;
        p.upper = acc->upper;
        p.value = acc->leaf->values[v];
        p.active = haze_mask_on(haze_leaf_value_mask(tree, acc->leaf), v);
        p.level = HAZE_LEVEL_LEAF;
        return p;
    }
    if (key_hit(acc->lower_key, i, j, k, ~127)) {
        p = probe_lower(tree, acc->upper, acc->lower, i, j, k);
        if (p.leaf != NULL)
            cache(acc, &p);
        return p;
    }
    if (key_hit(acc->upper_key, i, j, k, ~4095))
        p = probe_upper(tree, acc->upper, i, j, k);
    else
        p = probe_root(tree, i, j, k);
    cache(acc, &p);
    return p;
}
