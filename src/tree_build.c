/* Building the haze tree: the only code that lays nodes out. */
#include "haze/tree.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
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
    int32_t last_lower_key[3]; /* origin of the lower node add_leaf found last (odd: none) */
    uint32_t last_lower;
    double index_to_world[4][4], world_to_index[4][4];
    char name[128];
    char value_type[16];
    haze_grid_class grid_class;
};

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
        !grow((void **)&b->leaves, &b->leaf_cap, leaves, sizeof(haze_leaf)) ||
        !grow((void **)&b->leaf_ready, &b->ready_cap, leaves, 1) ||
        !grow((void **)&b->leaf_origin, &b->origin_cap, leaves, sizeof *b->leaf_origin))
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
        !grow((void **)&b->leaf_origin, &b->origin_cap, b->leaf_count + 1, sizeof *b->leaf_origin))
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

static void make_ready(haze_tree_builder *b, uint32_t leaf_index)
{
    if (b->leaf_ready[leaf_index])
        return;
    haze_leaf *leaf = &b->leaves[leaf_index];
    memset(leaf, 0, offsetof(haze_leaf, values));
    memcpy(leaf->origin, b->leaf_origin[leaf_index], sizeof leaf->origin);
    for (int i = 0; i < HAZE_LEAF_SIZE; ++i)
        leaf->values[i] = b->background;
    b->leaf_ready[leaf_index] = 1;
}

haze_leaf *haze_tree_builder_leaf(haze_tree_builder *b, uint32_t leaf_index)
{
    HAZE_ASSERT(leaf_index < b->leaf_count);
    make_ready(b, leaf_index);
    return &b->leaves[leaf_index];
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

/* Inverse of an affine map (row-major, column vectors); fails when it is not affine or singular. */
static haze_status invert_affine(const double m[4][4], double inv[4][4], haze_error *err)
{
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c)
            if (!isfinite(m[r][c]))
                return haze_fail(err, HAZE_ERR_INVALID_ARG, "transform has a non-finite entry");
    if (m[3][0] != 0.0 || m[3][1] != 0.0 || m[3][2] != 0.0 || m[3][3] != 1.0)
        return haze_fail(err, HAZE_ERR_UNSUPPORTED, "transform is not affine");
    /* Inverse of the 3x3 part by cofactors; the translation follows. */
    const double a = m[0][0], bb = m[0][1], c = m[0][2];
    const double d = m[1][0], e = m[1][1], f = m[1][2];
    const double g = m[2][0], h = m[2][1], k = m[2][2];
    const double co[3][3] = {{e * k - f * h, c * h - bb * k, bb * f - c * e},
                             {f * g - d * k, a * k - c * g, c * d - a * f},
                             {d * h - e * g, bb * g - a * h, a * e - bb * d}};
    const double det = a * co[0][0] + bb * co[1][0] + c * co[2][0];
    double scale = 0.0;
    for (int r = 0; r < 3; ++r)
        for (int col = 0; col < 3; ++col)
            scale = fmax(scale, fabs(m[r][col]));
    if (!(fabs(det) > 1e-300) || fabs(det) < 1e-12 * scale * scale * scale)
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "transform is singular (determinant %g)", det);
    for (int r = 0; r < 3; ++r) {
        for (int col = 0; col < 3; ++col)
            inv[r][col] = co[r][col] / det;
        inv[r][3] = -(inv[r][0] * m[0][3] + inv[r][1] * m[1][3] + inv[r][2] * m[2][3]);
    }
    inv[3][0] = inv[3][1] = inv[3][2] = 0.0;
    inv[3][3] = 1.0;
    return HAZE_OK;
}

haze_status haze_tree_builder_set_transform(haze_tree_builder *b, const double m[4][4],
                                            haze_error *err)
{
    double inv[4][4];
    const haze_status s = invert_affine(m, inv, err);
    if (s != HAZE_OK)
        return s;
    memcpy(b->index_to_world, m, sizeof b->index_to_world);
    memcpy(b->world_to_index, inv, sizeof b->world_to_index);
    return HAZE_OK;
}

haze_status haze_tree_place(haze_tree *tree, const double placement[4][4], haze_error *err)
{
    double m[4][4], inv[4][4];
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c)
            m[r][c] = placement[r][0] * tree->index_to_world[0][c] +
                      placement[r][1] * tree->index_to_world[1][c] +
                      placement[r][2] * tree->index_to_world[2][c] +
                      placement[r][3] * tree->index_to_world[3][c];
    const haze_status s = invert_affine((const double(*)[4])m, inv, err);
    if (s != HAZE_OK)
        return s;
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) {
            tree->index_to_world[r][c] = m[r][c];
            tree->world_to_index[r][c] = inv[r][c];
        }
    return HAZE_OK;
}

void haze_tree_builder_set_meta(haze_tree_builder *b, const char *name, const char *value_type,
                                haze_grid_class grid_class)
{
    snprintf(b->name, sizeof b->name, "%s", name ? name : "");
    snprintf(b->value_type, sizeof b->value_type, "%s", value_type ? value_type : "float");
    b->grid_class = grid_class;
}

/* ---- Finishing: bounds and statistics ------------------------------------------------------ */

/* min/max that ignore NaN in v (like fminf/fmaxf) and inline, unlike the libm calls. */
static inline float min_of(float lo, float v)
{
    return v < lo ? v : lo;
}

static inline float max_of(float hi, float v)
{
    return v > hi ? v : hi;
}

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

static void finish_leaves(void *ctx, int64_t begin, int64_t end)
{
    finish_ctx *f = ctx;
    for (int64_t li = begin; li < end; ++li) {
        make_ready(f->b, (uint32_t)li);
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
        for (int w = 0; w < HAZE_LEAF_SIZE / 64; ++w) {
            uint64_t bits = leaf->value_mask[w];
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

/* Appends one constant block per distinct neighbour value and points the neighbours at them. */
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
 * voxels among its own and its neighbour blocks' first layers (NaN and negative values count:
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

/* Each leaf's majorant over its footprint (its max and its neighbour blocks'), and the same for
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

/* A node's neighbour across its upper faces, edges or corner, for uniform_mask: the slots of the
 * node of the same kind there, or (no such node) the one value its whole region holds, which
 * covers every block of the node's slot size. */
typedef struct neighbour_node {
    const uint64_t *child_mask; /* NULL: constant */
    const haze_slot *slots;
    float value;
} neighbour_node;

/* The neighbour `code` (bit a set: one node further along axis a) of the node at origin whose
 * slots are blocks of `size` voxels, 2^log2 per axis: one probe at its origin. */
static neighbour_node find_neighbour(haze_accessor *acc, const int32_t origin[3], int log2,
                                     int size, int code)
{
    neighbour_node nb = {NULL, NULL, acc->tree->background};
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
 * voxels: a tile whose 7 upper-face neighbour blocks are tiles of its value at that size or
 * coarser. Siblings are read from the node's slots, blocks across its faces from the slots of
 * the 7 neighbour nodes (one probe each), or their constant value. */
static void uniform_mask(haze_accessor *acc, const int32_t origin[3], const uint64_t *child_mask,
                         const haze_slot *slots, int log2, int size, uint64_t *mask)
{
    const int32_t dim = 1 << log2;
    const uint32_t count = 1u << (3 * log2);
    neighbour_node nbs[8];
    bool found[8] = {false};
    nbs[0] = (neighbour_node){child_mask, slots, 0.0f};
    /* Zero tiles as bits (most slots of a sparse volume): inside the node, a zero tile is uniform
     * when the 7 slots above it are zero tiles too, seven bit tests. */
    uint64_t zero[HAZE_UPPER_SIZE / 64];
    memset(zero, 0, (count + 63) / 64 * sizeof zero[0]);
    for (uint32_t n = 0; n < count; ++n)
        if (!haze_mask_on(child_mask, n) && slots[n].value == 0.0f)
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
                nbs[code] = find_neighbour(acc, origin, log2, size, code);
                found[code] = true;
            }
            const neighbour_node *nb = &nbs[code];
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

/* ---- Field boxes ---------------------------------------------------------------------------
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

haze_status haze_tree_builder_finish(haze_tree_builder *b, const haze_executor *ex, haze_tree **out,
                                     haze_error *err)
{
    *out = NULL;
    haze_status status = HAZE_OK;
    finish_ctx f = {b, NULL, NULL, NULL};
    haze_tree *tree = calloc(1, sizeof *tree);
    f.leaf_stats = malloc(((size_t)b->leaf_count + 1) * sizeof(active_stats));
    f.lower_stats = malloc(((size_t)b->lower_count + 1) * sizeof(active_stats));
    f.lower_data = malloc(((size_t)b->lower_count + 1) * sizeof(haze_ibox));
    haze_ibox *upper_data = malloc(((size_t)b->upper_count + 1) * sizeof(haze_ibox));
    if (tree == NULL || f.leaf_stats == NULL || f.lower_stats == NULL || f.lower_data == NULL ||
        upper_data == NULL) {
        status = haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "tree builder: out of memory");
        goto fail;
    }

    /* Leaves, then lower nodes, in parallel: each writes only its own node. */
    haze_executor_run(ex, b->leaf_count, 64, finish_leaves, &f);
    haze_executor_run(ex, b->lower_count, 4, finish_lowers, &f);

    /* Upper nodes and root entries are few; do them here. */
    active_stats all;
    stats_init(&all);
    haze_ibox data;
    box_init(&data);
    float tmin = b->background, tmax = b->background;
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
                stats_merge(&all, &f.lower_stats[c]);
                box_merge(ud, &f.lower_data[c]);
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
                stats_add_box(&all, u->origin[0] + (int32_t)((n >> 10) << 7),
                              u->origin[1] + (int32_t)(((n >> 5) & 31) << 7),
                              u->origin[2] + (int32_t)((n & 31) << 7), 128, v);
                all.voxels += (uint64_t)128 * 128 * 128;
                all.tiles++;
            }
        }
        u->min = lo <= hi ? lo : b->background;
        u->max = lo <= hi ? hi : b->background;
        box_merge(&data, ud);
    }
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
            box_add(&data, e->origin[0], e->origin[1], e->origin[2], 4096);
        if (e->active) {
            stats_add_box(&all, e->origin[0], e->origin[1], e->origin[2], 4096, e->value);
            all.voxels += (uint64_t)4096 * 4096 * 4096;
            all.tiles++;
        }
    }

    /* Hand the arrays over. */
    tree->background = b->background;
    tree->root_count = b->root_count;
    tree->upper_count = b->upper_count;
    tree->lower_count = b->lower_count;
    tree->leaf_count = b->leaf_count;
    tree->roots = shrink(b->roots, b->root_count, sizeof(haze_root_entry));
    tree->uppers = shrink(b->uppers, b->upper_count, sizeof(haze_upper));
    tree->lowers = shrink(b->lowers, b->lower_count, sizeof(haze_lower));
    tree->leaves = shrink(b->leaves, b->leaf_count, sizeof(haze_leaf));
    b->roots = NULL;
    b->uppers = NULL;
    b->lowers = NULL;
    b->leaves = NULL;
    tree->min = tmin;
    tree->max = tmax;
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
    memcpy(tree->index_to_world, b->index_to_world, sizeof tree->index_to_world);
    memcpy(tree->world_to_index, b->world_to_index, sizeof tree->world_to_index);
    memcpy(tree->name, b->name, sizeof tree->name);
    memcpy(tree->value_type, b->value_type, sizeof tree->value_type);
    tree->grid_class = b->grid_class;
    tree->block_count = tree->leaf_count;
    neighbor_ctx nc = {tree, malloc((size_t)tree->leaf_count + 1)};
    if (nc.is_value == NULL)
        goto out_of_memory;
    haze_executor_run(ex, tree->leaf_count, 256, finish_neighbors, &nc);
    const bool linked = link_constant_blocks(tree, nc.is_value);
    free(nc.is_value);
    if (linked) {
        leaf_bounds(tree);
        field_bits_ctx fb = {tree, malloc(((size_t)tree->block_count + 1) * sizeof *fb.bits)};
        if (fb.bits == NULL)
            goto out_of_memory;
        haze_executor_run(ex, tree->block_count, 64, nonzero_bits, &fb);
        haze_executor_run(ex, tree->leaf_count, 64, leaf_fields, &fb);
        free(fb.bits);
        for (uint32_t li = tree->leaf_count; li < tree->block_count; ++li)
            for (int a = 0; a < 3; ++a) {
                tree->leaves[li].field_lo[a] = 0;
                tree->leaves[li].field_hi[a] = 8;
            }
        haze_executor_run(ex, tree->lower_count, 4, lower_uniform, tree);
        haze_executor_run(ex, tree->upper_count, 1, upper_uniform, tree);
        field_ctx fc = {tree, upper_data};
        haze_executor_run(ex, tree->lower_count, 4, lower_fields, &fc);
        upper_fields(&fc);
    }
    if (!linked)
        goto out_of_memory;
    *out = tree;
    tree = NULL;
    goto fail; /* the shared clean-up */

out_of_memory: /* after the arrays moved into the tree */
    haze_tree_destroy(tree);
    tree = NULL;
    status = haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "tree builder: out of memory");
fail:
    free(f.leaf_stats);
    free(f.lower_stats);
    free(f.lower_data);
    free(upper_data);
    free(tree);
    haze_tree_builder_destroy(b);
    return status;
}
