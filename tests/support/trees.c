/* Test support: synthetic haze trees with a brute-force reference model, and sphere level sets. */
#include "support/unit.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "support/trees.h"

int32_t ref_dim_of(int level)
{
    static const int32_t dims[4] = {8, 8, 128, 4096};
    return dims[level];
}

static bool inside(const ref_item *it, int32_t i, int32_t j, int32_t k)
{
    const int32_t d = ref_dim_of(it->level);
    const int32_t p[3] = {i, j, k};
    for (int a = 0; a < 3; ++a)
        if (p[a] < it->origin[a] || (int64_t)p[a] >= (int64_t)it->origin[a] + d)
            return false;
    return true;
}

void ref_lookup(const ref_model *m, int32_t i, int32_t j, int32_t k, float *v, bool *on)
{
    for (int n = 0; n < m->count; ++n) {
        const ref_item *it = &m->items[n];
        if (!inside(it, i, j, k))
            continue;
        if (it->level == 0) {
            const uint32_t o = haze_leaf_offset(i, j, k);
            *v = it->values[o];
            *on = haze_mask_on(it->mask, o);
        } else {
            *v = it->value;
            *on = it->active;
        }
        return;
    }
    *v = m->background;
    *on = false;
}

/* Deterministic generator for tests. */
static uint64_t rng_state = 12345;

void trees_seed(uint64_t seed)
{
    rng_state = seed;
}

uint32_t rnd(void)
{
    rng_state = rng_state * 6364136223846793005ull + 1442695040888963407ull;
    return (uint32_t)(rng_state >> 33);
}
int32_t rnd_range(int32_t lo, int32_t hi) /* inclusive */
{
    return lo + (int32_t)(rnd() % (uint32_t)(hi - lo + 1));
}

static bool overlaps_any(const ref_model *m, int level, const int32_t o[3])
{
    const int32_t d = ref_dim_of(level);
    for (int n = 0; n < m->count; ++n) {
        const ref_item *it = &m->items[n];
        const int32_t e = ref_dim_of(it->level);
        bool sep = false;
        for (int a = 0; a < 3; ++a)
            if ((int64_t)o[a] + d <= it->origin[a] || (int64_t)it->origin[a] + e <= o[a])
                sep = true;
        if (!sep)
            return true;
    }
    return false;
}

/* A random tree of leaves and tiles at all levels, over negative and positive coordinates. */
haze_tree *random_tree(ref_model *m, const haze_executor *ex, int leaves, int tiles)
{
    haze_tree_builder *b = NULL;
    m->background = 0.0f;
    m->items = calloc((size_t)(leaves + tiles), sizeof(ref_item));
    m->count = 0;
    assert_int_equal(haze_tree_builder_create(m->background, &b, NULL), HAZE_OK);
    uint32_t *idx = calloc((size_t)leaves, sizeof(uint32_t));
    int n_leaves = 0;
    for (int t = 0; t < leaves + tiles; ++t) {
        const bool leaf = t < leaves;
        const int level = leaf ? 0 : (int)(1 + rnd() % 3);
        const int32_t d = ref_dim_of(level);
        /* Cluster around the origin so levels share nodes; the root tile level spans far. */
        const int32_t span = level == 3 ? 3 : 40;
        int32_t o[3];
        for (int a = 0; a < 3; ++a)
            o[a] = rnd_range(-span, span) * (level == 3 ? 4096 : (level == 2 ? 128 : 8));
        if (level == 3 && o[0] == 0 && o[1] == 0 && o[2] == 0)
            o[0] = 4096 * 5;
        if (overlaps_any(m, level, o))
            continue;
        /* An internal tile may not sit in the path of an existing deeper node and vice versa:
         * the builder would refuse it (tested separately), so keep the model consistent. */
        ref_item *it = &m->items[m->count];
        it->level = level;
        memcpy(it->origin, o, sizeof o);
        haze_status s;
        if (leaf) {
            uint32_t li;
            s = haze_tree_builder_add_leaf(b, o, &li, NULL);
            if (s != HAZE_OK)
                continue;
            for (int v = 0; v < HAZE_LEAF_SIZE; ++v)
                it->values[v] = (float)(rnd() % 1000) / 250.0f - 1.0f;
            for (int w = 0; w < 8; ++w)
                it->mask[w] = ((uint64_t)rnd() << 32) | rnd();
            idx[n_leaves++] = li;
        } else {
            it->value = (float)(rnd() % 100) / 10.0f - 2.0f;
            it->active = rnd() % 4 != 0;
            s = haze_tree_builder_add_tile(b, (haze_level)level, o, it->value, it->active, NULL);
            if (s != HAZE_OK)
                continue;
            (void)d;
        }
        m->count++;
    }
    /* Fill leaves after topology, as the bridge does. */
    int li = 0;
    for (int n = 0; n < m->count; ++n) {
        if (m->items[n].level != 0)
            continue;
        haze_leaf *leaf = haze_tree_builder_leaf(b, idx[li++]);
        memcpy(leaf->values, m->items[n].values, sizeof leaf->values);
        memcpy(haze_tree_builder_leaf_mask(b, leaf), m->items[n].mask, HAZE_LEAF_MASK_WORDS * 8);
    }
    free(idx);
    haze_tree *tree = NULL;
    assert_int_equal(haze_tree_builder_finish(b, ex, &tree, NULL), HAZE_OK);
    return tree;
}

/* spheres_level_set, sphere_level_set: trees.h. */
haze_tree *spheres_level_set(const sphere *s, int count, const int32_t (*lo)[3],
                             const int32_t (*hi)[3], double band, const double index_to_world[4][4])
{
    haze_tree_builder *b = NULL;
    assert_int_equal(haze_tree_builder_create((float)band, &b, NULL), HAZE_OK);
    if (index_to_world != NULL)
        assert_int_equal(haze_tree_builder_set_transform(b, index_to_world, NULL), HAZE_OK);
    haze_tree_builder_set_meta(b, "surface", "float", HAZE_GRID_LEVEL_SET);
    double m[4][4];
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c)
            m[r][c] = index_to_world ? index_to_world[r][c] : (r == c);
    for (int box = 0; box < count; ++box)
        for (int32_t x = lo[box][0] & ~7; x <= hi[box][0]; x += 8)
            for (int32_t y = lo[box][1] & ~7; y <= hi[box][1]; y += 8)
                for (int32_t z = lo[box][2] & ~7; z <= hi[box][2]; z += 8) {
                    float v[512];
                    int inside = 0, outside = 0;
                    for (int n = 0; n < 512; ++n) {
                        const double p[3] = {x + (n >> 6), y + ((n >> 3) & 7), z + (n & 7)};
                        double w[3];
                        haze_affine_point((const double(*)[4])m, p, w);
                        double d = INFINITY;
                        for (int i = 0; i < count; ++i) {
                            const double dx = w[0] - s[i].center[0], dy = w[1] - s[i].center[1],
                                         dz = w[2] - s[i].center[2];
                            const double di = sqrt(dx * dx + dy * dy + dz * dz) - s[i].radius;
                            d = di < d ? di : d;
                        }
                        d = d > band ? band : (d < -band ? -band : d);
                        v[n] = (float)d;
                        inside += v[n] == (float)-band;
                        outside += v[n] == (float)band;
                    }
                    const int32_t o[3] = {x, y, z};
                    if (outside == 512)
                        continue;
                    if (inside == 512) {
                        assert_int_equal(haze_tree_builder_add_tile(b, HAZE_LEVEL_LOWER, o,
                                                                    (float)-band, false, NULL),
                                         HAZE_OK);
                        continue;
                    }
                    uint32_t li;
                    assert_int_equal(haze_tree_builder_add_leaf(b, o, &li, NULL), HAZE_OK);
                    haze_leaf *leaf = haze_tree_builder_leaf(b, li);
                    for (int n = 0; n < 512; ++n) {
                        leaf->values[n] = v[n];
                        if (fabsf(v[n]) < (float)band)
                            haze_tree_builder_leaf_mask(b, leaf)[n >> 6] |= 1ull << (n & 63);
                    }
                }
    haze_tree *t = NULL;
    assert_int_equal(haze_tree_builder_finish(b, NULL, &t, NULL), HAZE_OK);
    return t;
}

haze_tree *sphere_at_node_corner(sphere *s)
{
    *s = (sphere){{128.3, -0.6, 0.35}, 20.0};
    const int32_t lo[3] = {100, -30, -30}, hi[3] = {160, 30, 30};
    return sphere_level_set(s, lo, hi, 3.0, NULL);
}

void affine_placed(const double R[3][3], const double scale[3], const int32_t index_at[3],
                   const double world_at[3], double m[4][4])
{
    memset(m, 0, 16 * sizeof m[0][0]);
    for (int i = 0; i < 3; ++i) {
        double off = 0.0;
        for (int j = 0; j < 3; ++j) {
            m[i][j] = R[i][j] * scale[j];
            off += m[i][j] * index_at[j];
        }
        m[i][3] = world_at[i] - off;
    }
    m[3][3] = 1.0;
}

haze_tree *sphere_level_set(const sphere *s, const int32_t lo[3], const int32_t hi[3], double band,
                            const double index_to_world[4][4])
{
    return spheres_level_set(s, 1, (const int32_t(*)[3])lo, (const int32_t(*)[3])hi, band,
                             index_to_world);
}
