/* Uniform masks of internal nodes: the tiles whose trilinear field is their constant value
 * everywhere, because the 7 blocks across their upper faces hold the same value. */
#include "tree_build.h"

/* A node's neighbor across its upper faces, edges or corner, for uniform_mask: the slots of the
 * node of the same kind there, or (no such node) the one value its whole region holds, which
 * covers every block of the node's slot size. */
typedef struct neighbor_node {
    const uint64_t *child_mask; /* NULL: constant */
    const haze_slot *slots;
    float value;
} neighbor_node;

/* The neighbor `code` (bit a set: one node further along axis a) of the node at origin whose
 * slots are blocks of `size` voxels, 2^log2 per axis: one probe at its origin. */
static neighbor_node find_neighbor(haze_accessor *acc, const int32_t origin[3], int log2, int size,
                                   int code)
{
    neighbor_node nb = {NULL, NULL, acc->tree->background};
    const int64_t span = (int64_t)size << log2;
    int64_t q[3];
    for (int a = 0; a < 3; ++a) {
        q[a] = (int64_t)origin[a] + (((code >> a) & 1) ? span : 0);
        if (q[a] > INT32_MAX)
            return nb; /* beyond int32: background */
    }
    const haze_probe p = haze_accessor_probe(acc, (int32_t)q[0], (int32_t)q[1], (int32_t)q[2]);
    if (size == 8 && p.lower != NULL && p.lower->origin[0] == q[0] && p.lower->origin[1] == q[1] &&
        p.lower->origin[2] == q[2]) {
        nb.child_mask = p.lower->child_mask;
        nb.slots = p.lower->slots;
    } else if (size == 128 && p.upper != NULL && p.upper->origin[0] == q[0] &&
               p.upper->origin[1] == q[1] && p.upper->origin[2] == q[2]) {
        nb.child_mask = p.upper->child_mask;
        nb.slots = p.upper->slots;
    } else {
        nb.value = p.value; /* a tile of the level above (or the root) covers the region */
    }
    return nb;
}

/* The uniform mask of one internal node with 2^log2 slots per axis, each a block of `size`
 * voxels: a tile whose 7 upper-face neighbor blocks are tiles of its value at that size or
 * coarser. Siblings are read from the node's slots, blocks across its faces from the slots of
 * the 7 neighbor nodes (one probe each), or their constant value. */
static void uniform_mask(haze_accessor *acc, const int32_t origin[3], const uint64_t *child_mask,
                         const haze_slot *slots, int log2, int size, uint64_t *mask)
{
    const int32_t dim = 1 << log2;
    const uint32_t count = 1u << (3 * log2);
    neighbor_node nbs[8];
    bool found[8] = {false};
    nbs[0] = (neighbor_node){child_mask, slots, 0.0f};
    /* Background tiles as bits (most slots of a sparse volume; 0 for fog, the outside distance
     * for a level set): inside the node, such a tile is uniform when the 7 slots above it are
     * background tiles too, seven bit tests. */
    const float bg = acc->tree->background;
    uint64_t zero[HAZE_UPPER_SIZE / 64];
    memset(zero, 0, (count + 63) / 64 * sizeof zero[0]);
    for (uint32_t n = 0; n < count; ++n)
        if (!haze_mask_on(child_mask, n) && slots[n].value == bg)
            zero[n >> 6] |= UINT64_C(1) << (n & 63);
    const uint32_t dy = (uint32_t)dim, dx = (uint32_t)dim * (uint32_t)dim;
    const uint32_t above[7] = {1, dy, dy + 1, dx, dx + 1, dx + dy, dx + dy + 1};
    for (uint32_t n = 0; n < count; ++n) {
        if (haze_mask_on(child_mask, n))
            continue;
        const float v = slots[n].value;
        const int32_t b[3] = {(int32_t)(n >> (2 * log2)),
                              (int32_t)((n >> log2) & (uint32_t)(dim - 1)),
                              (int32_t)(n & (uint32_t)(dim - 1))};
        if (haze_mask_on(zero, n) && b[0] < dim - 1 && b[1] < dim - 1 && b[2] < dim - 1) {
            bool all = true;
            for (int e = 0; e < 7 && all; ++e)
                all = haze_mask_on(zero, n + above[e]);
            if (all)
                mask[n >> 6] |= UINT64_C(1) << (n & 63);
            continue;
        }
        bool uniform = v == v;
        for (int e = 1; e < 8 && uniform; ++e) {
            int32_t c[3] = {b[0] + (e & 1), b[1] + ((e >> 1) & 1), b[2] + (e >> 2)};
            int code = 0;
            for (int a = 0; a < 3; ++a)
                if (c[a] >= dim) {
                    code |= 1 << a;
                    c[a] -= dim;
                }
            if (code != 0 && !found[code]) {
                nbs[code] = find_neighbor(acc, origin, log2, size, code);
                found[code] = true;
            }
            const neighbor_node *nb = &nbs[code];
            if (nb->child_mask == NULL) {
                uniform = nb->value == v;
            } else {
                const uint32_t m = (uint32_t)((c[0] << (2 * log2)) | (c[1] << log2) | c[2]);
                uniform = !haze_mask_on(nb->child_mask, m) && nb->slots[m].value == v;
            }
        }
        if (uniform)
            mask[n >> 6] |= UINT64_C(1) << (n & 63);
    }
}

static void lower_uniform(void *ctx, int64_t begin, int64_t end)
{
    haze_tree *t = ctx;
    haze_accessor acc;
    haze_accessor_init(&acc, t);
    for (int64_t i = begin; i < end; ++i) {
        haze_lower *l = &t->lowers[i];
        uniform_mask(&acc, l->origin, l->child_mask, l->slots, HAZE_LOWER_LOG2, 8, l->uniform_mask);
    }
}

static void upper_uniform(void *ctx, int64_t begin, int64_t end)
{
    haze_tree *t = ctx;
    haze_accessor acc;
    haze_accessor_init(&acc, t);
    for (int64_t i = begin; i < end; ++i) {
        haze_upper *u = &t->uppers[i];
        uniform_mask(&acc, u->origin, u->child_mask, u->slots, HAZE_UPPER_LOG2, 128,
                     u->uniform_mask);
    }
}

bool tree_pass_uniform_masks(tree_finish *f)
{
    haze_executor_run(f->ex, f->tree->lower_count, 4, lower_uniform, f->tree);
    haze_executor_run(f->ex, f->tree->upper_count, 1, upper_uniform, f->tree);
    return true;
}
