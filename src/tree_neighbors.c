/* The neighbor blocks of each leaf: the 7 blocks its trilinear footprint reaches, as indices of
 * leaves or of constant blocks appended after them, and the majorants read through them. */
#include "tree_build.h"

#include <stdlib.h>

/* Each leaf's view of the 7 blocks its trilinear footprint can reach, from the finished tree. A
 * block with no leaf gets its constant value's bits and a flag; link_constant_blocks turns those
 * into indices of constant blocks. */
typedef struct neighbor_ctx {
    haze_tree *tree;
    uint8_t *is_value; /* per leaf, bit c-1: neighbors[c-1] holds float bits, not an index */
} neighbor_ctx;

static void finish_neighbors(void *ctx, int64_t begin, int64_t end)
{
    neighbor_ctx *n = ctx;
    haze_tree *t = n->tree;
    haze_accessor acc;
    haze_accessor_init(&acc, t);
    for (int64_t li = begin; li < end; ++li) {
        haze_leaf *leaf = &t->leaves[li];
        n->is_value[li] = 0;
        for (int c = 1; c < 8; ++c) {
            const int64_t x = (int64_t)leaf->origin[0] + 8 * (c & 1);
            const int64_t y = (int64_t)leaf->origin[1] + 8 * ((c >> 1) & 1);
            const int64_t z = (int64_t)leaf->origin[2] + 8 * (c >> 2);
            float value = t->background;
            if (x <= INT32_MAX && y <= INT32_MAX && z <= INT32_MAX) {
                const haze_probe p = haze_accessor_probe(&acc, (int32_t)x, (int32_t)y, (int32_t)z);
                if (p.level == HAZE_LEVEL_LEAF) {
                    leaf->neighbors[c - 1] = (uint32_t)(p.leaf - t->leaves);
                    continue;
                }
                value = p.value;
            }
            memcpy(&leaf->neighbors[c - 1], &value, sizeof value);
            n->is_value[li] |= (uint8_t)(1u << (c - 1));
        }
    }
}

static int compare_u32(const void *a, const void *b)
{
    const uint32_t x = *(const uint32_t *)a, y = *(const uint32_t *)b;
    return x < y ? -1 : x > y;
}

/* Appends one constant block per distinct neighbor value and points the neighbors at them. */
static bool link_constant_blocks(haze_tree *t, const uint8_t *is_value)
{
    size_t count = 0;
    for (uint32_t li = 0; li < t->leaf_count; ++li)
        count += (size_t)__builtin_popcount(is_value[li]);
    t->block_count = t->leaf_count;
    if (count == 0)
        return true;
    uint32_t *bits = malloc(count * sizeof *bits);
    if (bits == NULL)
        return false;
    size_t n = 0;
    for (uint32_t li = 0; li < t->leaf_count; ++li)
        for (int c = 0; c < 7; ++c)
            if ((is_value[li] >> c) & 1u)
                bits[n++] = t->leaves[li].neighbors[c];
    qsort(bits, count, sizeof *bits, compare_u32);
    size_t distinct = 0;
    for (size_t i = 0; i < count; ++i)
        if (distinct == 0 || bits[distinct - 1] != bits[i])
            bits[distinct++] = bits[i];
    if (distinct > UINT32_MAX - 1 - t->leaf_count) {
        free(bits);
        return false;
    }
    haze_leaf *grown = realloc(t->leaves, ((size_t)t->leaf_count + distinct) * sizeof(haze_leaf));
    if (grown == NULL) {
        free(bits);
        return false;
    }
    t->leaves = grown;
    for (size_t d = 0; d < distinct; ++d) {
        haze_leaf *blk = &t->leaves[t->leaf_count + d];
        float v;
        memcpy(&v, &bits[d], sizeof v);
        memset(blk, 0, offsetof(haze_leaf, values));
        for (int a = 0; a < 3; ++a)
            blk->origin[a] = 1; /* odd: no accessor key ever matches it */
        blk->min = blk->max = v;
        for (int c = 0; c < 7; ++c)
            blk->neighbors[c] = t->leaf_count + (uint32_t)d;
        for (int i = 0; i < HAZE_LEAF_SIZE; ++i)
            blk->values[i] = v;
    }
    for (uint32_t li = 0; li < t->leaf_count; ++li)
        for (int c = 0; c < 7; ++c)
            if ((is_value[li] >> c) & 1u) {
                const uint32_t *hit =
                    bsearch(&t->leaves[li].neighbors[c], bits, distinct, sizeof *bits, compare_u32);
                t->leaves[li].neighbors[c] = t->leaf_count + (uint32_t)(hit - bits);
            }
    t->block_count = t->leaf_count + (uint32_t)distinct;
    free(bits);
    return true;
}

/* Each leaf's majorant over its footprint (its max and its neighbor blocks'), and the same for
 * lower nodes made only of leaves. */
static void leaf_bounds(haze_tree *t)
{
    for (uint32_t li = 0; li < t->block_count; ++li) {
        haze_leaf *leaf = &t->leaves[li];
        float b = leaf->max;
        for (int c = 0; c < 7; ++c)
            b = max_of(b, t->leaves[leaf->neighbors[c]].max);
        leaf->bound = b;
    }
    for (uint32_t i = 0; i < t->lower_count; ++i) {
        haze_lower *l = &t->lowers[i];
        bool full = true;
        for (int w = 0; w < HAZE_LOWER_SIZE / 64 && full; ++w)
            full = l->child_mask[w] == UINT64_MAX;
        float b = -INFINITY;
        for (uint32_t n = 0; n < HAZE_LOWER_SIZE && full; ++n)
            b = max_of(b, t->leaves[l->slots[n].child].bound);
        l->bound = full ? b : INFINITY;
    }
}

bool tree_pass_neighbor_blocks(tree_finish *f)
{
    haze_tree *tree = f->tree;
    neighbor_ctx nc = {tree, malloc((size_t)tree->leaf_count + 1)};
    if (nc.is_value == NULL)
        return false;
    haze_executor_run(f->ex, tree->leaf_count, 256, finish_neighbors, &nc);
    const bool linked = link_constant_blocks(tree, nc.is_value);
    free(nc.is_value);
    return linked;
}

bool tree_pass_majorants(tree_finish *f)
{
    leaf_bounds(f->tree);
    return true;
}
