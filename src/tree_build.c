/* Building the haze tree: the only code that lays nodes out. Leaves and tiles are added here, and
 * the arrays handed over to the tree; tree_finish.c runs the passes that finish it. */
#include "tree_build.h"

#include <stdio.h>
#include <stdlib.h>

/* Room kept after the leaves for the constant blocks tree_neighbors.c appends (one per distinct
 * tile value next to a leaf: usually one or two), so that appending them does not move the array:
 * a moved array holds every leaf twice for a moment. */
enum { CONSTANT_BLOCK_ROOM = 8 };

static void identity(double m[4][4])
{
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c)
            m[r][c] = r == c ? 1.0 : 0.0;
}

haze_status haze_tree_builder_create(float background, haze_tree_builder **out, haze_error *err)
{
    *out = NULL;
    haze_tree_builder *b = calloc(1, sizeof *b);
    if (b == NULL)
        return haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "tree builder: out of memory");
    b->background = background;
    b->last_lower_key[0] = b->last_lower_key[1] = b->last_lower_key[2] = 1;
    identity(b->index_to_world);
    identity(b->world_to_index);
    strcpy(b->value_type, "float");
    *out = b;
    return HAZE_OK;
}

void haze_tree_builder_destroy(haze_tree_builder *b)
{
    if (b == NULL)
        return;
    free(b->roots);
    free(b->uppers);
    free(b->lowers);
    free(b->leaves);
    free(b->leaf_ready);
    free(b->leaf_origin);
    free(b->leaf_masks);
    free(b);
}

/* Grows *array (of elem bytes each) so it holds at least need elements. */
static bool grow(void **array, uint32_t *cap, uint32_t need, size_t elem)
{
    if (need <= *cap)
        return true;
    size_t n = *cap ? *cap : 16;
    while (n < need)
        n *= 2;
    if (n > UINT32_MAX - 1)
        n = UINT32_MAX - 1;
    if (n < need || n > SIZE_MAX / elem)
        return false;
    void *p = realloc(*array, n * elem);
    if (p == NULL)
        return false;
    *array = p;
    *cap = (uint32_t)n;
    return true;
}

haze_status haze_tree_builder_reserve(haze_tree_builder *b, uint32_t uppers, uint32_t lowers,
                                      uint32_t leaves, haze_error *err)
{
    if (!grow((void **)&b->uppers, &b->upper_cap, uppers, sizeof(haze_upper)) ||
        !grow((void **)&b->lowers, &b->lower_cap, lowers, sizeof(haze_lower)) ||
        !grow((void **)&b->leaves, &b->leaf_cap,
              leaves > UINT32_MAX - CONSTANT_BLOCK_ROOM ? leaves : leaves + CONSTANT_BLOCK_ROOM,
              sizeof(haze_leaf)) ||
        !grow((void **)&b->leaf_ready, &b->ready_cap, leaves, 1) ||
        !grow((void **)&b->leaf_origin, &b->origin_cap, leaves, sizeof *b->leaf_origin) ||
        !grow((void **)&b->leaf_masks, &b->masks_cap, leaves, sizeof *b->leaf_masks))
        return haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "tree builder: out of memory");
    return HAZE_OK;
}

static void fill_slots(haze_slot *slots, size_t n, float value)
{
    for (size_t s = 0; s < n; ++s)
        slots[s].value = value;
}

/* Whether an internal slot holds a tile someone added (not the default inactive background). */
static bool slot_is_tile(const uint64_t *value_mask, const haze_slot *slots, uint32_t n,
                         float background)
{
    return haze_mask_on(value_mask, n) || memcmp(&slots[n].value, &background, sizeof(float)) != 0;
}

static void set_bit(uint64_t *mask, uint32_t n, bool on)
{
    if (on)
        mask[n >> 6] |= (uint64_t)1 << (n & 63);
    else
        mask[n >> 6] &= ~((uint64_t)1 << (n & 63));
}

static haze_status lower_node_lookup(haze_tree_builder *b, const int32_t origin[3], uint32_t *lower,
                                     haze_error *err);

/* Finds or inserts the root entry for the 4096^3 region holding origin; *index gets its position.
 */
static haze_status root_entry(haze_tree_builder *b, const int32_t origin[3], uint32_t *index,
                              haze_error *err)
{
    const int32_t key[3] = {origin[0] & ~4095, origin[1] & ~4095, origin[2] & ~4095};
    uint32_t lo = 0, hi = b->root_count;
    while (lo < hi) {
        const uint32_t mid = lo + (hi - lo) / 2;
        const haze_root_entry *e = &b->roots[mid];
        int c = 0;
        for (int a = 0; a < 3 && c == 0; ++a)
            c = e->origin[a] < key[a] ? -1 : e->origin[a] > key[a] ? 1 : 0;
        if (c == 0) {
            *index = mid;
            return HAZE_OK;
        }
        if (c < 0)
            lo = mid + 1;
        else
            hi = mid;
    }
    if (!grow((void **)&b->roots, &b->root_cap, b->root_count + 1, sizeof(haze_root_entry)))
        return haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "tree builder: out of memory");
    memmove(&b->roots[lo + 1], &b->roots[lo], (b->root_count - lo) * sizeof(haze_root_entry));
    haze_root_entry *e = &b->roots[lo];
    memcpy(e->origin, key, sizeof key);
    e->child = HAZE_NO_CHILD;
    e->value = b->background;
    e->active = 0;
    b->root_count++;
    *index = lo;
    return HAZE_OK;
}

/* The upper node under the root entry at origin, created if needed. */
static haze_status upper_node(haze_tree_builder *b, const int32_t origin[3], uint32_t *upper,
                              haze_error *err)
{
    uint32_t r;
    haze_status s = root_entry(b, origin, &r, err);
    if (s != HAZE_OK)
        return s;
    haze_root_entry *e = &b->roots[r];
    if (e->child != HAZE_NO_CHILD) {
        *upper = e->child;
        return HAZE_OK;
    }
    if (e->active || memcmp(&e->value, &b->background, sizeof(float)) != 0)
        return haze_fail(err, HAZE_ERR_INVALID_ARG,
                         "tree builder: (%d,%d,%d) is already covered by a root tile", origin[0],
                         origin[1], origin[2]);
    if (!grow((void **)&b->uppers, &b->upper_cap, b->upper_count + 1, sizeof(haze_upper)))
        return haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "tree builder: out of memory");
    haze_upper *u = &b->uppers[b->upper_count];
    memset(u, 0, offsetof(haze_upper, slots));
    memcpy(u->origin, e->origin, sizeof u->origin);
    fill_slots(u->slots, HAZE_UPPER_SIZE, b->background);
    e->child = b->upper_count++;
    *upper = e->child;
    return HAZE_OK;
}

static haze_status lower_node(haze_tree_builder *b, const int32_t origin[3], uint32_t *lower,
                              haze_error *err)
{
    /* Leaves arrive in tree order from the bridge: most share the last lower node. */
    if ((origin[0] & ~127) == b->last_lower_key[0] && (origin[1] & ~127) == b->last_lower_key[1] &&
        (origin[2] & ~127) == b->last_lower_key[2]) {
        *lower = b->last_lower;
        return HAZE_OK;
    }
    haze_status found = lower_node_lookup(b, origin, lower, err);
    if (found == HAZE_OK) {
        for (int a = 0; a < 3; ++a)
            b->last_lower_key[a] = origin[a] & ~127;
        b->last_lower = *lower;
    }
    return found;
}

static haze_status lower_node_lookup(haze_tree_builder *b, const int32_t origin[3], uint32_t *lower,
                                     haze_error *err)
{
    uint32_t ui = 0;
    haze_status s = upper_node(b, origin, &ui, err);
    if (s != HAZE_OK)
        return s;
    haze_upper *u = &b->uppers[ui];
    const uint32_t n = haze_upper_offset(origin[0], origin[1], origin[2]);
    if (haze_mask_on(u->child_mask, n)) {
        *lower = u->slots[n].child;
        return HAZE_OK;
    }
    if (slot_is_tile(u->value_mask, u->slots, n, b->background))
        return haze_fail(err, HAZE_ERR_INVALID_ARG,
                         "tree builder: (%d,%d,%d) is already covered by a 128^3 tile", origin[0],
                         origin[1], origin[2]);
    if (!grow((void **)&b->lowers, &b->lower_cap, b->lower_count + 1, sizeof(haze_lower)))
        return haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "tree builder: out of memory");
    u = &b->uppers[ui];
    haze_lower *l = &b->lowers[b->lower_count];
    memset(l, 0, offsetof(haze_lower, slots));
    l->origin[0] = origin[0] & ~127;
    l->origin[1] = origin[1] & ~127;
    l->origin[2] = origin[2] & ~127;
    fill_slots(l->slots, HAZE_LOWER_SIZE, b->background);
    set_bit(u->child_mask, n, true);
    u->slots[n].child = b->lower_count++;
    *lower = u->slots[n].child;
    return HAZE_OK;
}

haze_status haze_tree_builder_add_leaf(haze_tree_builder *b, const int32_t origin[3],
                                       uint32_t *leaf_index, haze_error *err)
{
    uint32_t li = 0;
    haze_status s = lower_node(b, origin, &li, err);
    if (s != HAZE_OK)
        return s;
    haze_lower *l = &b->lowers[li];
    const uint32_t n = haze_lower_offset(origin[0], origin[1], origin[2]);
    if (haze_mask_on(l->child_mask, n)) {
        *leaf_index = l->slots[n].child;
        return HAZE_OK;
    }
    if (slot_is_tile(l->value_mask, l->slots, n, b->background))
        return haze_fail(err, HAZE_ERR_INVALID_ARG,
                         "tree builder: (%d,%d,%d) is already covered by an 8^3 tile", origin[0],
                         origin[1], origin[2]);
    if (b->leaf_count == HAZE_NO_CHILD - 1 ||
        !grow((void **)&b->leaves, &b->leaf_cap, b->leaf_count + 1, sizeof(haze_leaf)) ||
        !grow((void **)&b->leaf_ready, &b->ready_cap, b->leaf_count + 1, 1) ||
        !grow((void **)&b->leaf_origin, &b->origin_cap, b->leaf_count + 1,
              sizeof *b->leaf_origin) ||
        !grow((void **)&b->leaf_masks, &b->masks_cap, b->leaf_count + 1, sizeof *b->leaf_masks))
        return haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "tree builder: out of memory");
    l = &b->lowers[li];
    b->leaf_origin[b->leaf_count][0] = origin[0] & ~7;
    b->leaf_origin[b->leaf_count][1] = origin[1] & ~7;
    b->leaf_origin[b->leaf_count][2] = origin[2] & ~7;
    b->leaf_ready[b->leaf_count] = 0;
    set_bit(l->child_mask, n, true);
    l->slots[n].child = b->leaf_count++;
    *leaf_index = l->slots[n].child;
    return HAZE_OK;
}

haze_leaf *haze_tree_builder_leaf(haze_tree_builder *b, uint32_t leaf_index)
{
    HAZE_ASSERT(leaf_index < b->leaf_count);
    tree_builder_make_ready(b, leaf_index);
    return &b->leaves[leaf_index];
}

/* The header of a leaf is one cache line, so its values start the next one. */
_Static_assert(offsetof(haze_leaf, values) == 64, "haze_leaf's header is 64 bytes");

uint64_t *haze_tree_builder_leaf_mask(haze_tree_builder *b, const haze_leaf *leaf)
{
    const ptrdiff_t i = leaf - b->leaves;
    HAZE_ASSERT(i >= 0 && i < (ptrdiff_t)b->leaf_count);
    return b->leaf_masks[i];
}

haze_status haze_tree_builder_add_tile(haze_tree_builder *b, haze_level level,
                                       const int32_t origin[3], float value, bool active,
                                       haze_error *err)
{
    uint32_t idx = 0;
    haze_status s;
    switch (level) {
    case HAZE_LEVEL_ROOT: {
        if ((s = root_entry(b, origin, &idx, err)) != HAZE_OK)
            return s;
        haze_root_entry *e = &b->roots[idx];
        if (e->child != HAZE_NO_CHILD)
            return haze_fail(err, HAZE_ERR_INVALID_ARG,
                             "tree builder: root tile at (%d,%d,%d) overlaps a child node",
                             origin[0], origin[1], origin[2]);
        e->value = value;
        e->active = active;
        return HAZE_OK;
    }
    case HAZE_LEVEL_UPPER: {
        if ((s = upper_node(b, origin, &idx, err)) != HAZE_OK)
            return s;
        haze_upper *u = &b->uppers[idx];
        const uint32_t n = haze_upper_offset(origin[0], origin[1], origin[2]);
        if (haze_mask_on(u->child_mask, n))
            return haze_fail(err, HAZE_ERR_INVALID_ARG,
                             "tree builder: 128^3 tile at (%d,%d,%d) overlaps a child node",
                             origin[0], origin[1], origin[2]);
        u->slots[n].value = value;
        set_bit(u->value_mask, n, active);
        return HAZE_OK;
    }
    case HAZE_LEVEL_LOWER: {
        if ((s = lower_node(b, origin, &idx, err)) != HAZE_OK)
            return s;
        haze_lower *l = &b->lowers[idx];
        const uint32_t n = haze_lower_offset(origin[0], origin[1], origin[2]);
        if (haze_mask_on(l->child_mask, n))
            return haze_fail(err, HAZE_ERR_INVALID_ARG,
                             "tree builder: 8^3 tile at (%d,%d,%d) overlaps a child node",
                             origin[0], origin[1], origin[2]);
        l->slots[n].value = value;
        set_bit(l->value_mask, n, active);
        return HAZE_OK;
    }
    case HAZE_LEVEL_LEAF:
        break;
    }
    return haze_fail(err, HAZE_ERR_INVALID_ARG, "tree builder: tiles live at levels 1 to 3, not %d",
                     (int)level);
}

void haze_tree_builder_set_meta(haze_tree_builder *b, const char *name, const char *value_type,
                                haze_grid_class grid_class)
{
    snprintf(b->name, sizeof b->name, "%s", name ? name : "");
    snprintf(b->value_type, sizeof b->value_type, "%s", value_type ? value_type : "float");
    b->grid_class = grid_class;
}

/* Moves an array into the tree, shrunk to its length. */
static void *shrink(void *p, size_t n, size_t elem)
{
    if (n == 0) {
        free(p);
        return NULL;
    }
    void *q = realloc(p, n * elem);
    return q ? q : p;
}

bool tree_builder_hand_over(tree_finish *f)
{
    haze_tree_builder *b = f->b;
    haze_tree *tree = f->tree;
    tree->background = b->background;
    tree->root_count = b->root_count;
    tree->upper_count = b->upper_count;
    tree->lower_count = b->lower_count;
    tree->leaf_count = b->leaf_count;
    tree->roots = shrink(b->roots, b->root_count, sizeof(haze_root_entry));
    tree->uppers = shrink(b->uppers, b->upper_count, sizeof(haze_upper));
    tree->lowers = shrink(b->lowers, b->lower_count, sizeof(haze_lower));
    const uint32_t room = b->leaf_cap - b->leaf_count;
    tree->leaves =
        shrink(b->leaves, b->leaf_count + (room < CONSTANT_BLOCK_ROOM ? room : CONSTANT_BLOCK_ROOM),
               sizeof(haze_leaf));
    b->roots = NULL;
    b->uppers = NULL;
    b->lowers = NULL;
    b->leaves = NULL;
    memcpy(tree->index_to_world, b->index_to_world, sizeof tree->index_to_world);
    memcpy(tree->world_to_index, b->world_to_index, sizeof tree->world_to_index);
    memcpy(tree->name, b->name, sizeof tree->name);
    memcpy(tree->value_type, b->value_type, sizeof tree->value_type);
    tree->grid_class = b->grid_class;
    tree->block_count = tree->leaf_count;
    return true;
}
