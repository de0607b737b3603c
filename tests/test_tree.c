/* The haze tree on its own: builder, random access, accessor, bounds and statistics. The trees
 * here are synthetic, and each check compares against an independent brute-force model. */
#include "support/unit.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "haze/tree.h"
#include "support/trees.h"

/* ---- Tests -------------------------------------------------------------------------------- */

static void empty_tree_is_background_everywhere(void **state)
{
    (void)state;
    haze_tree_builder *b = NULL;
    haze_tree *t = NULL;
    assert_int_equal(haze_tree_builder_create(0.5f, &b, NULL), HAZE_OK);
    assert_int_equal(haze_tree_builder_finish(b, NULL, &t, NULL), HAZE_OK);
    const int32_t pts[][3] = {{0, 0, 0}, {-1, -1, -1}, {INT32_MAX, INT32_MIN, 7}, {4096, 0, -4097}};
    haze_accessor acc;
    haze_accessor_init(&acc, t);
    for (size_t n = 0; n < sizeof pts / sizeof pts[0]; ++n) {
        assert_float_equal(haze_tree_value(t, pts[n][0], pts[n][1], pts[n][2]), 0.5f, 0.0f);
        assert_false(haze_tree_is_active(t, pts[n][0], pts[n][1], pts[n][2]));
        assert_float_equal(haze_accessor_value(&acc, pts[n][0], pts[n][1], pts[n][2]), 0.5f, 0.0f);
    }
    assert_int_equal(t->active_voxel_count, 0);
    assert_int_equal(t->active_tile_count, 0);
    assert_true(t->active_bbox.min[0] > t->active_bbox.max[0]);
    assert_float_equal(t->min, 0.5f, 0.0f);
    assert_float_equal(t->max, 0.5f, 0.0f);
    haze_tree_destroy(t);
}

static void random_trees_match_the_model(void **state)
{
    (void)state;
    for (int trial = 0; trial < 3; ++trial) {
        ref_model m;
        haze_tree *t = random_tree(&m, NULL, 300, 200);
        haze_accessor acc;
        haze_accessor_init(&acc, t);
        /* Every voxel of every stored item, then its 26 neighbors' corners, then random points. */
        for (int n = 0; n < m.count; ++n) {
            const ref_item *it = &m.items[n];
            const int32_t d = ref_dim_of(it->level), step = it->level >= 2 ? d / 8 : 1;
            for (int32_t x = -1; x <= d; x += (x == -1 || x >= d - 1) ? 1 : step)
                for (int32_t y = -1; y <= d; y += (y == -1 || y >= d - 1) ? 1 : step)
                    for (int32_t z = -1; z <= d; z += (z == -1 || z >= d - 1) ? 1 : step) {
                        const int32_t i = it->origin[0] + x, j = it->origin[1] + y,
                                      k = it->origin[2] + z;
                        float rv;
                        bool ron;
                        ref_lookup(&m, i, j, k, &rv, &ron);
                        assert_memory_equal(&rv, &(float){haze_tree_value(t, i, j, k)}, 4);
                        assert_int_equal(ron, haze_tree_is_active(t, i, j, k));
                        assert_memory_equal(&rv, &(float){haze_accessor_value(&acc, i, j, k)}, 4);
                        const haze_probe p = haze_accessor_probe(&acc, i, j, k);
                        assert_int_equal(p.active, ron);
                    }
        }
        for (int n = 0; n < 20000; ++n) {
            const int32_t i = rnd_range(-20000, 20000), j = rnd_range(-400, 400),
                          k = rnd_range(-400, 400);
            float rv;
            bool ron;
            ref_lookup(&m, i, j, k, &rv, &ron);
            assert_memory_equal(&rv, &(float){haze_tree_value(t, i, j, k)}, 4);
            assert_memory_equal(&rv, &(float){haze_accessor_value(&acc, i, j, k)}, 4);
            assert_int_equal(ron, haze_tree_is_active(t, i, j, k));
        }
        haze_tree_destroy(t);
        free(m.items);
    }
}

/* Brute force over 128^3 voxels through the plain lookup, independent of the bounds code. */
static void lower_bounds_brute(const haze_tree *t, const haze_lower *l, float *lo, float *hi)
{
    *lo = INFINITY;
    *hi = -INFINITY;
    for (int32_t x = 0; x < 128; ++x)
        for (int32_t y = 0; y < 128; ++y)
            for (int32_t z = 0; z < 128; ++z) {
                const float v =
                    haze_tree_value(t, l->origin[0] + x, l->origin[1] + y, l->origin[2] + z);
                *lo = fminf(*lo, v);
                *hi = fmaxf(*hi, v);
            }
}

/* Each leaf's field box is the smallest box holding every cell of the leaf with a non-zero corner
 * (cells [c, c + 1], corners from the tree itself, across its faces too): sparse leaves beside
 * each other, beside tiles and beside a 128^3 tile. */
static void leaf_field_boxes_are_tight(void **state)
{
    (void)state;
    int total_empty = 0, total_partial = 0;
    for (int round = 0; round < 3; ++round) {
        /* Leaves on a 4^3 lattice with a few non-zero voxels each (some none), beside 8^3 tiles
         * of 1 and 0 and a 128^3 tile of 0.5. */
        trees_seed(950 + (uint64_t)round);
        haze_tree_builder *b = NULL;
        assert_int_equal(haze_tree_builder_create(0.0f, &b, NULL), HAZE_OK);
        for (int32_t x = 0; x < 32; x += 8)
            for (int32_t y = 0; y < 32; y += 8)
                for (int32_t z = 0; z < 32; z += 8) {
                    const int32_t o[3] = {x + 96, y + 96, z + 96};
                    const uint32_t pick = rnd() % 10;
                    if (pick < 6) {
                        uint32_t li;
                        assert_int_equal(haze_tree_builder_add_leaf(b, o, &li, NULL), HAZE_OK);
                        haze_leaf *leaf = haze_tree_builder_leaf(b, li);
                        const uint32_t k = rnd() % 5;
                        for (uint32_t i = 0; i < k; ++i)
                            leaf->values[rnd() % HAZE_LEAF_SIZE] = 0.25f + (float)(rnd() % 4);
                    } else if (pick < 8) {
                        assert_int_equal(haze_tree_builder_add_tile(b, HAZE_LEVEL_LOWER, o,
                                                                    pick == 6 ? 1.0f : 0.0f, true,
                                                                    NULL),
                                         HAZE_OK);
                    }
                }
        const int32_t up[3] = {128, 0, 0};
        assert_int_equal(haze_tree_builder_add_tile(b, HAZE_LEVEL_UPPER, up, 0.5f, true, NULL),
                         HAZE_OK);
        haze_tree *t = NULL;
        assert_int_equal(haze_tree_builder_finish(b, NULL, &t, NULL), HAZE_OK);
        int empty = 0, partial = 0;
        for (uint32_t li = 0; li < t->leaf_count; ++li) {
            const haze_leaf *leaf = &t->leaves[li];
            int lo[3] = {9, 9, 9}, hi[3] = {-1, -1, -1};
            for (int x = 0; x < 8; ++x)
                for (int y = 0; y < 8; ++y)
                    for (int z = 0; z < 8; ++z) {
                        bool any = false;
                        for (int e = 0; e < 8 && !any; ++e)
                            any = haze_tree_value(t, leaf->origin[0] + x + (e & 1),
                                                  leaf->origin[1] + y + ((e >> 1) & 1),
                                                  leaf->origin[2] + z + (e >> 2)) != 0.0f;
                        if (!any)
                            continue;
                        const int c[3] = {x, y, z};
                        for (int a = 0; a < 3; ++a) {
                            lo[a] = c[a] < lo[a] ? c[a] : lo[a];
                            hi[a] = c[a] + 1 > hi[a] ? c[a] + 1 : hi[a];
                        }
                    }
            if (hi[0] < 0) {
                assert_true(leaf->field_lo[0] > leaf->field_hi[0]);
                empty++;
                continue;
            }
            for (int a = 0; a < 3; ++a) {
                assert_int_equal(leaf->field_lo[a], lo[a]);
                assert_int_equal(leaf->field_hi[a], hi[a]);
            }
            partial += lo[0] > 0 || lo[1] > 0 || lo[2] > 0 || hi[0] < 8 || hi[1] < 8 || hi[2] < 8;
        }
        print_message("leaf field boxes, round %d: %u leaves, %d empty, %d smaller than the leaf\n",
                      round, t->leaf_count, empty, partial);
        total_empty += empty;
        total_partial += partial;
        haze_tree_destroy(t);
    }
    assert_true(total_empty > 0 && total_partial > 0);
    /* One empty leaf at the origin and, in each of its 7 upper neighbor blocks in turn, a leaf
     * whose only non-zero voxel is its first: the field reaches the origin leaf's last cell only
     * on the axes that neighbor lies beyond, [7, 8] there and [0, 1] on the others. */
    for (int c = 1; c < 8; ++c) {
        haze_tree_builder *b = NULL;
        assert_int_equal(haze_tree_builder_create(0.0f, &b, NULL), HAZE_OK);
        const int32_t o0[3] = {0, 0, 0}, o1[3] = {8 * (c & 1), 8 * ((c >> 1) & 1), 8 * (c >> 2)};
        uint32_t l0, l1;
        assert_int_equal(haze_tree_builder_add_leaf(b, o0, &l0, NULL), HAZE_OK);
        assert_int_equal(haze_tree_builder_add_leaf(b, o1, &l1, NULL), HAZE_OK);
        haze_tree_builder_leaf(b, l1)->values[0] = 2.0f;
        haze_tree *t = NULL;
        assert_int_equal(haze_tree_builder_finish(b, NULL, &t, NULL), HAZE_OK);
        const haze_leaf *leaf = NULL;
        for (uint32_t li = 0; li < t->leaf_count; ++li)
            if (t->leaves[li].origin[0] == 0 && t->leaves[li].origin[1] == 0 &&
                t->leaves[li].origin[2] == 0)
                leaf = &t->leaves[li];
        assert_non_null(leaf);
        for (int a = 0; a < 3; ++a) {
            const bool beyond = (c >> a) & 1;
            assert_int_equal(leaf->field_lo[a], beyond ? 7 : 0);
            assert_int_equal(leaf->field_hi[a], beyond ? 8 : 1);
        }
        haze_tree_destroy(t);
    }
}

/* Whether the block of `size` voxels at (x, y, z) is one tile (no leaf in it, and for 128^3 blocks
 * no 8^3 tile either: nothing that needs a finer node), with its value; by search of the model. */
static bool block_constant(const ref_model *m, int64_t x, int64_t y, int64_t z, int size, float *v)
{
    if (x > INT32_MAX || y > INT32_MAX || z > INT32_MAX) {
        *v = m->background;
        return true;
    }
    for (int n = 0; n < m->count; ++n) {
        const ref_item *it = &m->items[n];
        if (it->level > (size == 8 ? 0 : 1))
            continue;
        if (it->origin[0] >= x && it->origin[0] < x + size && it->origin[1] >= y &&
            it->origin[1] < y + size && it->origin[2] >= z && it->origin[2] < z + size)
            return false;
    }
    bool on;
    ref_lookup(m, (int32_t)x, (int32_t)y, (int32_t)z, v, &on);
    return true;
}

/* The uniform masks of lower and upper nodes (a tile whose 7 upper-face neighbor blocks are tiles
 * of its value, what lets the HDDA skip a block without probes) against the model, slot by slot,
 * on random trees and on one built to have equal tiles across node faces. */
static void uniform_masks_match_the_model(void **state)
{
    (void)state;
    for (int round = 0; round < 3; ++round) {
        ref_model m;
        haze_tree *t = NULL;
        if (round < 2) {
            trees_seed(900 + (uint64_t)round);
            t = random_tree(&m, NULL, 40, 30);
        } else {
            /* Upper tiles of 2 around a lower node whose +x, +y, +z faces hold 8^3 tiles of 2 (and
             * one of 3), and an upper tile of 2 beside an upper node of 2s. */
            haze_tree_builder *b = NULL;
            assert_int_equal(haze_tree_builder_create(0.0f, &b, NULL), HAZE_OK);
            m.background = 0.0f;
            m.count = 0;
            m.items = calloc(4096, sizeof(ref_item));
            const int32_t up_tiles[][3] = {{128, 0, 0},    {0, 128, 0},   {0, 0, 128},
                                           {128, 128, 0},  {128, 0, 128}, {0, 128, 128},
                                           {128, 128, 128}};
            for (int i = 0; i < 7; ++i) {
                assert_int_equal(
                    haze_tree_builder_add_tile(b, HAZE_LEVEL_UPPER, up_tiles[i], 2.0f, true, NULL),
                    HAZE_OK);
                m.items[m.count++] =
                    (ref_item){.level = 2,
                               .origin = {up_tiles[i][0], up_tiles[i][1], up_tiles[i][2]},
                               .value = 2.0f,
                               .active = true};
            }
            for (int32_t x = 0; x < 128; x += 8)
                for (int32_t y = 0; y < 128; y += 8) {
                    const int32_t o[3] = {x, y, 120};
                    const float v = x == 64 && y == 64 ? 3.0f : 2.0f;
                    assert_int_equal(
                        haze_tree_builder_add_tile(b, HAZE_LEVEL_LOWER, o, v, true, NULL), HAZE_OK);
                    m.items[m.count++] = (ref_item){
                        .level = 1, .origin = {o[0], o[1], o[2]}, .value = v, .active = true};
                }
            const int32_t far_tile[3] = {4096, 0, 0};
            assert_int_equal(
                haze_tree_builder_add_tile(b, HAZE_LEVEL_ROOT, far_tile, 2.0f, true, NULL),
                HAZE_OK);
            m.items[m.count++] =
                (ref_item){.level = 3, .origin = {4096, 0, 0}, .value = 2.0f, .active = true};
            assert_int_equal(haze_tree_builder_finish(b, NULL, &t, NULL), HAZE_OK);
        }
        long checked = 0, uniform = 0;
        for (int kind = 0; kind < 2; ++kind) {
            const uint32_t nodes = kind == 0 ? t->lower_count : t->upper_count;
            const int log2 = kind == 0 ? HAZE_LOWER_LOG2 : HAZE_UPPER_LOG2,
                      size = kind == 0 ? 8 : 128;
            for (uint32_t i = 0; i < nodes; ++i) {
                const int32_t *o = kind == 0 ? t->lowers[i].origin : t->uppers[i].origin;
                const uint64_t *cm = kind == 0 ? t->lowers[i].child_mask : t->uppers[i].child_mask;
                const uint64_t *um =
                    kind == 0 ? t->lowers[i].uniform_mask : t->uppers[i].uniform_mask;
                const haze_slot *sl = kind == 0 ? t->lowers[i].slots : t->uppers[i].slots;
                const uint32_t dim = 1u << log2;
                for (uint32_t n = 0; n < dim * dim * dim; n += kind == 0 ? 1 : 7) {
                    if (haze_mask_on(cm, n))
                        continue;
                    const int64_t bx = n >> (2 * log2), by = (n >> log2) & (dim - 1),
                                  bz = n & (dim - 1);
                    const float v = sl[n].value;
                    bool want = v == v;
                    for (int e = 1; e < 8 && want; ++e) {
                        float w;
                        want = block_constant(&m, o[0] + size * (bx + (e & 1)),
                                              o[1] + size * (by + ((e >> 1) & 1)),
                                              o[2] + size * (bz + (e >> 2)), size, &w) &&
                               w == v;
                    }
                    if (want != haze_mask_on(um, n))
                        fail_msg("round %d %s node at %d %d %d slot %u: uniform %d, want %d", round,
                                 kind ? "upper" : "lower", o[0], o[1], o[2], n, haze_mask_on(um, n),
                                 want);
                    checked++;
                    uniform += want;
                }
            }
        }
        print_message("uniform masks, round %d: %ld slots checked, %ld uniform\n", round, checked,
                      uniform);
        assert_true(uniform > 0 && uniform < checked);
        haze_tree_destroy(t);
        free(m.items);
    }
}

static void node_bounds_match_brute_force(void **state)
{
    (void)state;
    ref_model m;
    haze_tree *t = random_tree(&m, NULL, 120, 60);
    for (uint32_t n = 0; n < t->leaf_count; ++n) {
        const haze_leaf *leaf = &t->leaves[n];
        float lo = INFINITY, hi = -INFINITY;
        for (int v = 0; v < HAZE_LEAF_SIZE; ++v) {
            lo = fminf(lo, leaf->values[v]);
            hi = fmaxf(hi, leaf->values[v]);
        }
        assert_float_equal(leaf->min, lo, 0.0f);
        assert_float_equal(leaf->max, hi, 0.0f);
    }
    float *lmin = calloc(t->lower_count, sizeof(float));
    float *lmax = calloc(t->lower_count, sizeof(float));
    /* 2M lookups per lower node: scan a sample of them, and use stored bounds for the rest. */
    for (uint32_t n = 0; n < t->lower_count; ++n) {
        lmin[n] = t->lowers[n].min;
        lmax[n] = t->lowers[n].max;
        if (n % (t->lower_count / 12 + 1) != 0)
            continue;
        lower_bounds_brute(t, &t->lowers[n], &lmin[n], &lmax[n]);
        assert_float_equal(t->lowers[n].min, lmin[n], 0.0f);
        assert_float_equal(t->lowers[n].max, lmax[n], 0.0f);
    }
    /* Uppers: 4096^3 voxels is too many to scan; combine brute-force lowers with the slots. */
    for (uint32_t u = 0; u < t->upper_count; ++u) {
        const haze_upper *up = &t->uppers[u];
        float lo = INFINITY, hi = -INFINITY;
        for (int32_t x = 0; x < 32; ++x)
            for (int32_t y = 0; y < 32; ++y)
                for (int32_t z = 0; z < 32; ++z) {
                    const int32_t i = up->origin[0] + x * 128, j = up->origin[1] + y * 128,
                                  k = up->origin[2] + z * 128;
                    haze_accessor fresh;
                    haze_accessor_init(&fresh, t);
                    const haze_probe p = haze_accessor_probe(&fresh, i, j, k);
                    if (p.level == HAZE_LEVEL_UPPER) {
                        lo = fminf(lo, p.value);
                        hi = fmaxf(hi, p.value);
                    } else {
                        const uint32_t c = (uint32_t)(p.lower - t->lowers);
                        lo = fminf(lo, lmin[c]);
                        hi = fmaxf(hi, lmax[c]);
                    }
                }
        assert_float_equal(up->min, lo, 0.0f);
        assert_float_equal(up->max, hi, 0.0f);
    }
    free(lmin);
    free(lmax);
    haze_tree_destroy(t);
    free(m.items);
}

static void statistics_count_tiles_like_openvdb(void **state)
{
    (void)state;
    haze_tree_builder *b = NULL;
    assert_int_equal(haze_tree_builder_create(0.0f, &b, NULL), HAZE_OK);
    const int32_t leaf_o[3] = {-8, -16, 24};
    uint32_t li;
    assert_int_equal(haze_tree_builder_add_leaf(b, leaf_o, &li, NULL), HAZE_OK);
    haze_leaf *leaf = haze_tree_builder_leaf(b, li);
    leaf->values[haze_leaf_offset(-8, -16, 24)] = 2.0f; /* active voxel at the leaf origin */
    haze_tree_builder_leaf_mask(b, leaf)[0] = 1;
    leaf->values[511] = -3.0f; /* inactive: not in active stats, but in the bounds */
    const int32_t t1[3] = {128, 0, 0}, t2[3] = {0, 0, 8}, t3[3] = {4096, 4096, 0};
    assert_int_equal(haze_tree_builder_add_tile(b, HAZE_LEVEL_UPPER, t1, 0.5f, true, NULL),
                     HAZE_OK);
    assert_int_equal(haze_tree_builder_add_tile(b, HAZE_LEVEL_LOWER, t2, 0.25f, true, NULL),
                     HAZE_OK);
    assert_int_equal(haze_tree_builder_add_tile(b, HAZE_LEVEL_ROOT, t3, 7.0f, false, NULL),
                     HAZE_OK);
    haze_tree *t = NULL;
    assert_int_equal(haze_tree_builder_finish(b, NULL, &t, NULL), HAZE_OK);
    /* 1 voxel + 128^3 + 8^3; the root tile is inactive. */
    assert_int_equal(t->active_voxel_count, 1 + 128 * 128 * 128 + 512);
    assert_int_equal(t->active_tile_count, 2);
    assert_int_equal(t->active_bbox.min[0], -8);
    assert_int_equal(t->active_bbox.min[1], -16);
    assert_int_equal(t->active_bbox.min[2], 0);
    assert_int_equal(t->active_bbox.max[0], 255);
    assert_int_equal(t->active_bbox.max[1], 127);
    assert_int_equal(t->active_bbox.max[2], 127);
    assert_float_equal(t->active_min, 0.25f, 0.0f);
    assert_float_equal(t->active_max, 2.0f, 0.0f);
    assert_float_equal(t->min, -3.0f, 0.0f);
    assert_float_equal(t->max, 7.0f, 0.0f);
    assert_float_equal(haze_tree_value(t, 4096 + 5, 4096 + 4095, 17), 7.0f, 0.0f);
    assert_false(haze_tree_is_active(t, 4096 + 5, 4096 + 4095, 17));
    assert_true(haze_tree_is_active(t, 255, 127, 127));
    assert_false(haze_tree_is_active(t, 256, 127, 127));
    assert_int_equal(t->root_count,
                     3); /* the leaf's, the tile's (same region), the far root tile */
    haze_tree_destroy(t);
}

static void builder_refuses_overlaps(void **state)
{
    (void)state;
    haze_tree_builder *b = NULL;
    haze_error err = {0};
    assert_int_equal(haze_tree_builder_create(0.0f, &b, NULL), HAZE_OK);
    const int32_t o[3] = {0, 0, 0};
    uint32_t li;
    assert_int_equal(haze_tree_builder_add_leaf(b, o, &li, NULL), HAZE_OK);
    /* A lower tile where the leaf is, an upper tile over its lower node, a root tile over all. */
    assert_int_equal(haze_tree_builder_add_tile(b, HAZE_LEVEL_LOWER, o, 1.0f, true, &err),
                     HAZE_ERR_INVALID_ARG);
    assert_non_null(strstr(err.message, "overlaps a child node"));
    assert_int_equal(haze_tree_builder_add_tile(b, HAZE_LEVEL_UPPER, o, 1.0f, true, &err),
                     HAZE_ERR_INVALID_ARG);
    assert_int_equal(haze_tree_builder_add_tile(b, HAZE_LEVEL_ROOT, o, 1.0f, true, &err),
                     HAZE_ERR_INVALID_ARG);
    /* A leaf under an existing tile. */
    const int32_t far[3] = {1000, 1000, 1000};
    assert_int_equal(haze_tree_builder_add_tile(b, HAZE_LEVEL_UPPER, far, 1.0f, true, &err),
                     HAZE_OK);
    assert_int_equal(haze_tree_builder_add_leaf(b, far, &li, &err), HAZE_ERR_INVALID_ARG);
    assert_non_null(strstr(err.message, "128^3 tile"));
    assert_int_equal(haze_tree_builder_add_tile(b, HAZE_LEVEL_LEAF, far, 1.0f, true, &err),
                     HAZE_ERR_INVALID_ARG);
    /* The same leaf twice is the same leaf. */
    uint32_t again;
    assert_int_equal(haze_tree_builder_add_leaf(b, (int32_t[3]){3, 4, 5}, &again, NULL), HAZE_OK);
    assert_int_equal(again, 0);
    haze_tree_builder_destroy(b);
}

static void transforms_invert_and_reject_bad_maps(void **state)
{
    (void)state;
    haze_tree_builder *b = NULL;
    haze_error err = {0};
    assert_int_equal(haze_tree_builder_create(0.0f, &b, NULL), HAZE_OK);
    /* Rotation about z by 0.3, scale (0.5, 2, 3), translation far away. */
    const double c = cos(0.3), s = sin(0.3);
    const double m[4][4] = {
        {0.5 * c, -2 * s, 0, 1e5}, {0.5 * s, 2 * c, 0, -2e5}, {0, 0, 3, 7}, {0, 0, 0, 1}};
    assert_int_equal(haze_tree_builder_set_transform(b, m, &err), HAZE_OK);
    const double sing[4][4] = {{1, 0, 0, 0}, {2, 0, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}};
    assert_int_equal(haze_tree_builder_set_transform(b, sing, &err), HAZE_ERR_INVALID_ARG);
    assert_non_null(strstr(err.message, "singular"));
    const double proj[4][4] = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 1, 0}};
    assert_int_equal(haze_tree_builder_set_transform(b, proj, &err), HAZE_ERR_UNSUPPORTED);
    haze_tree *t = NULL;
    assert_int_equal(haze_tree_builder_finish(b, NULL, &t, NULL), HAZE_OK);
    for (int r = 0; r < 4; ++r)
        for (int col = 0; col < 4; ++col) {
            double acc = 0.0;
            for (int n = 0; n < 4; ++n)
                acc += t->index_to_world[r][n] * t->world_to_index[n][col];
            /* The translation of 2e5 makes absolute error scale with it. */
            assert_true(fabs(acc - (r == col ? 1.0 : 0.0)) < 1e-9);
        }
    haze_tree_destroy(t);
}

/* An executor that runs ranges of 7 in reverse order: any cross-range dependency shows. */
static void reverse_parallel_for(void *self, int64_t count, int64_t grain, haze_range_fn fn,
                                 void *ctx)
{
    (void)self;
    (void)grain;
    for (int64_t end = count; end > 0; end -= 7)
        fn(ctx, end - 7 > 0 ? end - 7 : 0, end);
}

static void parallel_finish_equals_serial(void **state)
{
    (void)state;
    const haze_executor ex = {reverse_parallel_for, NULL};
    trees_seed(99);
    ref_model m1, m2;
    haze_tree *a = random_tree(&m1, NULL, 200, 50);
    trees_seed(99);
    haze_tree *b = random_tree(&m2, &ex, 200, 50);
    assert_int_equal(a->leaf_count, b->leaf_count);
    assert_int_equal(a->lower_count, b->lower_count);
    assert_memory_equal(a->leaves, b->leaves, a->leaf_count * sizeof(haze_leaf));
    assert_memory_equal(a->lowers, b->lowers, a->lower_count * sizeof(haze_lower));
    assert_int_equal(a->active_voxel_count, b->active_voxel_count);
    assert_memory_equal(&a->active_bbox, &b->active_bbox, sizeof a->active_bbox);
    haze_tree_destroy(a);
    haze_tree_destroy(b);
    free(m1.items);
    free(m2.items);
}

static void memory_counts_every_array(void **state)
{
    (void)state;
    ref_model m;
    haze_tree *t = random_tree(&m, NULL, 50, 10);
    const size_t expect = sizeof *t + t->root_count * sizeof(haze_root_entry) +
                          t->upper_count * sizeof(haze_upper) +
                          t->lower_count * sizeof(haze_lower) + t->block_count * sizeof(haze_leaf) +
                          t->leaf_mask_count * HAZE_LEAF_MASK_WORDS * sizeof(uint64_t);
    assert_int_equal(haze_tree_memory_bytes(t), expect);
    haze_tree_destroy(t);
    free(m.items);
}

/* Leaves with every voxel active or none share the tree's first two masks; a partial mask is
 * stored once per leaf; each voxel reads back as it was set. A leaf costs 64 bytes of header and
 * its 512 values, which is what keeps a dense tree below OpenVDB's memUsage(). */
static void leaf_masks_are_shared(void **state)
{
    (void)state;
    assert_int_equal(sizeof(haze_leaf), 64 + HAZE_LEAF_SIZE * sizeof(float));
    haze_tree_builder *b = NULL;
    assert_int_equal(haze_tree_builder_create(0.0f, &b, NULL), HAZE_OK);
    for (int n = 0; n < 5; ++n) { /* all on, all on, none, partial, partial */
        const int32_t o[3] = {8 * n, 0, 0};
        uint32_t li;
        assert_int_equal(haze_tree_builder_add_leaf(b, o, &li, NULL), HAZE_OK);
        haze_leaf *leaf = haze_tree_builder_leaf(b, li);
        uint64_t *mask = haze_tree_builder_leaf_mask(b, leaf);
        for (int v = 0; v < HAZE_LEAF_SIZE; ++v) {
            leaf->values[v] = 1.0f;
            const bool on = n < 2 || (n >= 3 && (v % (n + 2)) == 0);
            mask[v >> 6] |= (uint64_t)on << (v & 63);
        }
    }
    haze_tree *t = NULL;
    assert_int_equal(haze_tree_builder_finish(b, NULL, &t, NULL), HAZE_OK);
    assert_int_equal(t->leaf_mask_count, 4);
    uint32_t kinds[5];
    for (int n = 0; n < 5; ++n) {
        const haze_leaf *leaf =
            &t->leaves[t->lowers[0].slots[haze_lower_offset(8 * n, 0, 0)].child];
        kinds[n] = leaf->mask;
        for (int v = 0; v < HAZE_LEAF_SIZE; ++v) {
            const bool on = n < 2 || (n >= 3 && (v % (n + 2)) == 0);
            assert_int_equal(haze_tree_is_active(t, 8 * n + (v >> 6), (v >> 3) & 7, v & 7), on);
        }
    }
    assert_int_equal(kinds[0], HAZE_LEAF_MASK_ALL);
    assert_int_equal(kinds[1], HAZE_LEAF_MASK_ALL);
    assert_int_equal(kinds[2], HAZE_LEAF_MASK_NONE);
    assert_true(kinds[3] >= 2 && kinds[4] >= 2 && kinds[3] != kinds[4]);
    assert_int_equal(t->active_voxel_count, 2 * 512 + 512 / 5 + 1 + 512 / 6 + 1);
    haze_tree_destroy(t);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(empty_tree_is_background_everywhere),
        cmocka_unit_test(random_trees_match_the_model),
        cmocka_unit_test(node_bounds_match_brute_force),
        cmocka_unit_test(uniform_masks_match_the_model),
        cmocka_unit_test(leaf_field_boxes_are_tight),
        cmocka_unit_test(statistics_count_tiles_like_openvdb),
        cmocka_unit_test(builder_refuses_overlaps),
        cmocka_unit_test(transforms_invert_and_reject_bad_maps),
        cmocka_unit_test(parallel_finish_equals_serial),
        cmocka_unit_test(memory_counts_every_array),
        cmocka_unit_test(leaf_masks_are_shared),
    };
    return cmocka_run_group_tests_name("tree", tests, NULL, NULL);
}
