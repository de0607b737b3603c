/* Private to the tree builder: its state, and the finishing passes that turn its arrays into a
 * tree (tree_finish.c runs them in order). */
#ifndef HAZE_TREE_BUILD_H
#define HAZE_TREE_BUILD_H

#include "haze/parallel.h"
#include "haze/tree.h"

#include <math.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

struct haze_tree_builder {
    float background;
    haze_root_entry *roots; /* kept sorted by origin */
    uint32_t root_count, root_cap;
    haze_upper *uppers;
    uint32_t upper_count, upper_cap;
    haze_lower *lowers;
    uint32_t lower_count, lower_cap;
    haze_leaf *leaves;
    uint32_t leaf_count, leaf_cap;
    /* A leaf's memory is first written on first use, from the thread that fills it: its origin
     * waits here, and leaf_ready says whether the leaf was laid out yet. First-touch page faults
     * dominate conversion time, and this way they are taken in parallel. */
    uint8_t *leaf_ready;
    uint32_t ready_cap;
    int32_t (*leaf_origin)[3];
    uint32_t origin_cap;
    /* Each leaf's active mask while it is filled; tree_masks.c shares them out at the end. */
    uint64_t (*leaf_masks)[HAZE_LEAF_MASK_WORDS];
    uint32_t masks_cap;
    int32_t last_lower_key[3]; /* origin of the lower node add_leaf found last (odd: none) */
    uint32_t last_lower;
    double index_to_world[4][4], world_to_index[4][4];
    char name[128];
    char value_type[16];
    haze_grid_class grid_class;
};

/* Lays out leaf leaf_index on first use, from the thread that fills it or finishes it. */
static inline void tree_builder_make_ready(haze_tree_builder *b, uint32_t leaf_index)
{
    if (b->leaf_ready[leaf_index])
        return;
    haze_leaf *leaf = &b->leaves[leaf_index];
    memset(leaf, 0, offsetof(haze_leaf, values));
    memcpy(leaf->origin, b->leaf_origin[leaf_index], sizeof leaf->origin);
    memset(b->leaf_masks[leaf_index], 0, sizeof b->leaf_masks[leaf_index]);
    for (int i = 0; i < HAZE_LEAF_SIZE; ++i)
        leaf->values[i] = b->background;
    b->leaf_ready[leaf_index] = 1;
}

/* min/max that ignore NaN in v (like fminf/fmaxf) and inline, unlike the libm calls. */
static inline float min_of(float lo, float v)
{
    return v < lo ? v : lo;
}

static inline float max_of(float hi, float v)
{
    return v > hi ? v : hi;
}

/* What the finishing passes share. The builder's arrays move into tree at the hand-over; the
 * passes before it read them in the builder, the passes after it in the tree. */
typedef struct tree_finish {
    haze_tree_builder *b;
    haze_tree *tree;
    const haze_executor *ex;
    haze_ibox *upper_data; /* per upper node: box of its leaves and non-zero tiles */
} tree_finish;

/* A finishing pass; false when it ran out of memory. */
typedef bool (*tree_pass_fn)(tree_finish *f);

/* The passes, in the order they run (tree_finish.c lists them). Each file holds one concept. */
bool tree_pass_bounds(tree_finish *f);          /* tree_finish.c: min/max, statistics, boxes */
bool tree_pass_leaf_masks(tree_finish *f);      /* tree_masks.c: the shared active masks */
bool tree_builder_hand_over(tree_finish *f);    /* tree_build.c: the arrays into the tree */
bool tree_pass_neighbor_blocks(tree_finish *f); /* tree_neighbors.c */
bool tree_pass_majorants(tree_finish *f);       /* tree_neighbors.c */
bool tree_pass_leaf_fields(tree_finish *f);     /* tree_fields.c */
bool tree_pass_uniform_masks(tree_finish *f);   /* tree_uniform.c */
bool tree_pass_node_fields(tree_finish *f);     /* tree_fields.c */

#endif
