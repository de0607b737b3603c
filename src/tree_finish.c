/* Finishing a tree: the list of passes that turn the builder's arrays into a tree, run in order,
 * and the first of them, each node's min/max, the active statistics and the data boxes. */
#include "tree_build.h"

#include <stdlib.h>

/* Active statistics of one node or tile, merged upwards. */
typedef struct active_stats {
    uint64_t voxels;
    uint64_t tiles;
    float min, max;
    haze_ibox bbox;
} active_stats;

static void stats_init(active_stats *s)
{
    s->voxels = s->tiles = 0;
    s->min = INFINITY;
    s->max = -INFINITY;
    for (int a = 0; a < 3; ++a) {
        s->bbox.min[a] = INT32_MAX;
        s->bbox.max[a] = INT32_MIN;
    }
}

static void stats_add_box(active_stats *s, int32_t x, int32_t y, int32_t z, int32_t dim, float v)
{
    const int32_t p[3] = {x, y, z};
    for (int a = 0; a < 3; ++a) {
        if (p[a] < s->bbox.min[a])
            s->bbox.min[a] = p[a];
        const int32_t hi = (int32_t)((int64_t)p[a] + dim - 1);
        if (hi > s->bbox.max[a])
            s->bbox.max[a] = hi;
    }
    s->min = min_of(s->min, v);
    s->max = max_of(s->max, v);
}

static void stats_merge(active_stats *s, const active_stats *o)
{
    s->voxels += o->voxels;
    s->tiles += o->tiles;
    s->min = min_of(s->min, o->min);
    s->max = max_of(s->max, o->max);
    for (int a = 0; a < 3; ++a) {
        if (o->bbox.min[a] < s->bbox.min[a])
            s->bbox.min[a] = o->bbox.min[a];
        if (o->bbox.max[a] > s->bbox.max[a])
            s->bbox.max[a] = o->bbox.max[a];
    }
}

typedef struct finish_ctx {
    haze_tree_builder *b;
    haze_ibox *lower_data; /* per lower node: box of its leaves and non-zero tiles */
    active_stats *leaf_stats;
    active_stats *lower_stats;
} finish_ctx;

static bool leaf_all_on(const uint64_t *mask)
{
    uint64_t all = ~(uint64_t)0;
    for (int w = 0; w < HAZE_LEAF_SIZE / 64; ++w)
        all &= mask[w];
    return all == ~(uint64_t)0;
}

static void finish_leaves(void *ctx, int64_t begin, int64_t end)
{
    finish_ctx *f = ctx;
    for (int64_t li = begin; li < end; ++li) {
        tree_builder_make_ready(f->b, (uint32_t)li);
        haze_leaf *leaf = &f->b->leaves[li];
        float lo = INFINITY, hi = -INFINITY;
        for (int v = 0; v < HAZE_LEAF_SIZE; ++v) {
            lo = min_of(lo, leaf->values[v]);
            hi = max_of(hi, leaf->values[v]);
        }
        /* All-NaN leaves have no bounds; call them zero-width at the background. */
        leaf->min = lo <= hi ? lo : f->b->background;
        leaf->max = lo <= hi ? hi : f->b->background;
        active_stats *s = &f->leaf_stats[li];
        stats_init(s);
        if (leaf_all_on(f->b->leaf_masks[li])) {
            /* Dense data: the voxel loop below in one step (the same comparisons, in order). */
            s->min = lo;
            s->max = hi;
            for (int a = 0; a < 3; ++a) {
                s->bbox.min[a] = leaf->origin[a];
                s->bbox.max[a] = leaf->origin[a] + HAZE_LEAF_DIM - 1;
            }
            s->voxels = HAZE_LEAF_SIZE;
            continue;
        }
        for (int w = 0; w < HAZE_LEAF_SIZE / 64; ++w) {
            uint64_t bits = f->b->leaf_masks[li][w];
            while (bits) {
                const int v = w * 64 + __builtin_ctzll(bits);
                bits &= bits - 1;
                stats_add_box(s, leaf->origin[0] + (v >> 6), leaf->origin[1] + ((v >> 3) & 7),
                              leaf->origin[2] + (v & 7), 1, leaf->values[v]);
                s->voxels++;
            }
        }
    }
}

static void box_init(haze_ibox *b)
{
    for (int a = 0; a < 3; ++a) {
        b->min[a] = INT32_MAX;
        b->max[a] = INT32_MIN;
    }
}

static void box_add(haze_ibox *b, int32_t x, int32_t y, int32_t z, int32_t dim)
{
    const int32_t p[3] = {x, y, z};
    for (int a = 0; a < 3; ++a) {
        if (p[a] < b->min[a])
            b->min[a] = p[a];
        const int32_t hi = (int32_t)((int64_t)p[a] + dim - 1);
        if (hi > b->max[a])
            b->max[a] = hi;
    }
}

static void box_merge(haze_ibox *b, const haze_ibox *o)
{
    for (int a = 0; a < 3; ++a) {
        if (o->min[a] < b->min[a])
            b->min[a] = o->min[a];
        if (o->max[a] > b->max[a])
            b->max[a] = o->max[a];
    }
}

static void finish_lowers(void *ctx, int64_t begin, int64_t end)
{
    finish_ctx *f = ctx;
    for (int64_t i = begin; i < end; ++i) {
        haze_lower *l = &f->b->lowers[i];
        active_stats *s = &f->lower_stats[i];
        haze_ibox *db = &f->lower_data[i];
        box_init(db);
        stats_init(s);
        float lo = INFINITY, hi = -INFINITY;
        for (uint32_t n = 0; n < HAZE_LOWER_SIZE; ++n) {
            if (haze_mask_on(l->child_mask, n)) {
                const haze_leaf *leaf = &f->b->leaves[l->slots[n].child];
                lo = min_of(lo, leaf->min);
                hi = max_of(hi, leaf->max);
                stats_merge(s, &f->leaf_stats[l->slots[n].child]);
                box_add(db, leaf->origin[0], leaf->origin[1], leaf->origin[2], 8);
                continue;
            }
            const float v = l->slots[n].value;
            lo = min_of(lo, v);
            hi = max_of(hi, v);
            if (v != 0.0f)
                box_add(db, l->origin[0] + (int32_t)((n >> 8) << 3),
                        l->origin[1] + (int32_t)(((n >> 4) & 15) << 3),
                        l->origin[2] + (int32_t)((n & 15) << 3), 8);
            if (haze_mask_on(l->value_mask, n)) {
                stats_add_box(s, l->origin[0] + (int32_t)((n >> 8) << 3),
                              l->origin[1] + (int32_t)(((n >> 4) & 15) << 3),
                              l->origin[2] + (int32_t)((n & 15) << 3), 8, v);
                s->voxels += 512;
                s->tiles++;
            }
        }
        l->min = lo <= hi ? lo : f->b->background;
        l->max = lo <= hi ? hi : f->b->background;
    }
}

/* Upper nodes are few: their min/max, their data boxes and the statistics, here. */
static void finish_uppers(const finish_ctx *f, haze_ibox *upper_data, active_stats *all,
                          haze_ibox *data)
{
    haze_tree_builder *b = f->b;
    for (uint32_t ui = 0; ui < b->upper_count; ++ui) {
        haze_upper *u = &b->uppers[ui];
        haze_ibox *ud = &upper_data[ui];
        box_init(ud);
        float lo = INFINITY, hi = -INFINITY;
        for (uint32_t n = 0; n < HAZE_UPPER_SIZE; ++n) {
            if (haze_mask_on(u->child_mask, n)) {
                const uint32_t c = u->slots[n].child;
                lo = min_of(lo, b->lowers[c].min);
                hi = max_of(hi, b->lowers[c].max);
                stats_merge(all, &f->lower_stats[c]);
                box_merge(ud, &f->lower_data[c]);
                continue;
            }
            const float v = u->slots[n].value;
            lo = min_of(lo, v);
            hi = max_of(hi, v);
            if (v != 0.0f)
                box_add(ud, u->origin[0] + (int32_t)((n >> 10) << 7),
                        u->origin[1] + (int32_t)(((n >> 5) & 31) << 7),
                        u->origin[2] + (int32_t)((n & 31) << 7), 128);
            if (haze_mask_on(u->value_mask, n)) {
                stats_add_box(all, u->origin[0] + (int32_t)((n >> 10) << 7),
                              u->origin[1] + (int32_t)(((n >> 5) & 31) << 7),
                              u->origin[2] + (int32_t)((n & 31) << 7), 128, v);
                all->voxels += (uint64_t)128 * 128 * 128;
                all->tiles++;
            }
        }
        u->min = lo <= hi ? lo : b->background;
        u->max = lo <= hi ? hi : b->background;
        box_merge(data, ud);
    }
}

/* The root entries: the tree's min/max, and root tiles into the data box and statistics. */
static void finish_roots(const haze_tree_builder *b, haze_tree *tree, active_stats *all,
                         haze_ibox *data)
{
    float tmin = b->background, tmax = b->background;
    for (uint32_t r = 0; r < b->root_count; ++r) {
        const haze_root_entry *e = &b->roots[r];
        if (e->child != HAZE_NO_CHILD) {
            tmin = min_of(tmin, b->uppers[e->child].min);
            tmax = max_of(tmax, b->uppers[e->child].max);
            continue;
        }
        tmin = min_of(tmin, e->value);
        tmax = max_of(tmax, e->value);
        if (e->value != 0.0f)
            box_add(data, e->origin[0], e->origin[1], e->origin[2], 4096);
        if (e->active) {
            stats_add_box(all, e->origin[0], e->origin[1], e->origin[2], 4096, e->value);
            all->voxels += (uint64_t)4096 * 4096 * 4096;
            all->tiles++;
        }
    }
    tree->min = tmin;
    tree->max = tmax;
}

bool tree_pass_bounds(tree_finish *fin)
{
    haze_tree_builder *b = fin->b;
    finish_ctx f = {b, NULL, NULL, NULL};
    f.leaf_stats = malloc(((size_t)b->leaf_count + 1) * sizeof(active_stats));
    f.lower_stats = malloc(((size_t)b->lower_count + 1) * sizeof(active_stats));
    f.lower_data = malloc(((size_t)b->lower_count + 1) * sizeof(haze_ibox));
    fin->upper_data = malloc(((size_t)b->upper_count + 1) * sizeof(haze_ibox));
    const bool ok = f.leaf_stats != NULL && f.lower_stats != NULL && f.lower_data != NULL &&
                    fin->upper_data != NULL;
    if (ok) {
        /* Leaves, then lower nodes, in parallel: each writes only its own node. */
        haze_executor_run(fin->ex, b->leaf_count, 64, finish_leaves, &f);
        haze_executor_run(fin->ex, b->lower_count, 4, finish_lowers, &f);
        active_stats all;
        stats_init(&all);
        haze_ibox data;
        box_init(&data);
        finish_uppers(&f, fin->upper_data, &all, &data);
        finish_roots(b, fin->tree, &all, &data);
        haze_tree *tree = fin->tree;
        tree->data_bbox = data;
        tree->active_voxel_count = all.voxels;
        tree->active_tile_count = all.tiles;
        if (all.voxels > 0) {
            tree->active_min = all.min;
            tree->active_max = all.max;
            tree->active_bbox = all.bbox;
        } else {
            tree->active_min = tree->active_max = 0.0f;
            for (int a = 0; a < 3; ++a) {
                tree->active_bbox.min[a] = 0;
                tree->active_bbox.max[a] = -1;
            }
        }
    }
    free(f.leaf_stats);
    free(f.lower_stats);
    free(f.lower_data);
    return ok;
}

/* ---- The passes ---------------------------------------------------------------------------- */

/* In order: each reads what the ones before it wrote. */
static const struct {
    const char *name;
    tree_pass_fn run;
} passes[] = {
    {"min/max, statistics and data boxes", tree_pass_bounds},
    {"active masks of leaves", tree_pass_leaf_masks},
    {"hand-over of the arrays to the tree", tree_builder_hand_over},
    {"neighbor blocks of each leaf", tree_pass_neighbor_blocks},
    {"majorants of leaves and lower nodes", tree_pass_majorants},
    {"field boxes of leaves", tree_pass_leaf_fields},
    {"uniform masks of internal nodes", tree_pass_uniform_masks},
    {"field boxes of internal nodes", tree_pass_node_fields},
};

haze_status haze_tree_builder_finish(haze_tree_builder *b, const haze_executor *ex, haze_tree **out,
                                     haze_error *err)
{
    *out = NULL;
    tree_finish f = {b, calloc(1, sizeof(haze_tree)), ex, NULL};
    const char *failed = f.tree == NULL ? "the tree" : NULL;
    for (size_t p = 0; failed == NULL && p < sizeof passes / sizeof passes[0]; ++p)
        if (!passes[p].run(&f))
            failed = passes[p].name;
    free(f.upper_data);
    haze_tree_builder_destroy(b);
    if (failed != NULL) {
        /* Before the hand-over the tree holds no arrays; after it, the builder none. */
        haze_tree_destroy(f.tree);
        return haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "tree builder: out of memory (%s)", failed);
    }
    *out = f.tree;
    return HAZE_OK;
}
