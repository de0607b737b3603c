/* Finishing a tree: the leaves' active masks into one shared table. A leaf names its mask by
 * index (haze_leaf.mask); a leaf with no active voxel or with all of them, as most leaves of dense
 * data are, shares entry 0 or 1 of it, and only the others store their 64 bytes. */
#include "tree_build.h"

#include <stdlib.h>

enum { KIND_NONE, KIND_ALL, KIND_SOME };

typedef struct masks_job {
    haze_tree_builder *b;
    uint8_t *kind; /* per leaf */
    uint64_t (*table)[HAZE_LEAF_MASK_WORDS];
} masks_job;

static void classify(void *ctx, int64_t begin, int64_t end)
{
    masks_job *j = ctx;
    for (int64_t li = begin; li < end; ++li) {
        const uint64_t *m = j->b->leaf_masks[li];
        uint64_t any = 0, all = ~UINT64_C(0);
        for (int w = 0; w < HAZE_LEAF_MASK_WORDS; ++w) {
            any |= m[w];
            all &= m[w];
        }
        j->kind[li] = any == 0 ? KIND_NONE : all == ~UINT64_C(0) ? KIND_ALL : KIND_SOME;
    }
}

static void copy_masks(void *ctx, int64_t begin, int64_t end)
{
    masks_job *j = ctx;
    for (int64_t li = begin; li < end; ++li)
        if (j->kind[li] == KIND_SOME)
            memcpy(j->table[j->b->leaves[li].mask], j->b->leaf_masks[li], sizeof *j->table);
}

bool tree_pass_leaf_masks(tree_finish *f)
{
    haze_tree_builder *b = f->b;
    masks_job j = {b, malloc((size_t)b->leaf_count + 1), NULL};
    if (j.kind == NULL)
        return false;
    haze_executor_run(f->ex, b->leaf_count, 256, classify, &j);
    /* Each partial mask its own entry, in leaf order (one add per leaf: no serial cost). */
    uint32_t count = 2;
    for (uint32_t li = 0; li < b->leaf_count; ++li)
        b->leaves[li].mask = j.kind[li] == KIND_SOME ? count++ : (uint32_t)j.kind[li];
    j.table = malloc((size_t)count * sizeof *j.table);
    if (j.table == NULL) {
        free(j.kind);
        return false;
    }
    memset(j.table[HAZE_LEAF_MASK_NONE], 0, sizeof *j.table);
    memset(j.table[HAZE_LEAF_MASK_ALL], 0xff, sizeof *j.table);
    haze_executor_run(f->ex, b->leaf_count, 256, copy_masks, &j);
    free(j.kind);
    f->tree->leaf_masks = j.table;
    f->tree->leaf_mask_count = count;
    return true;
}
