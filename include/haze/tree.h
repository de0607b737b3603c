/* haze/tree.h: haze's sparse volume tree, plain C data a C program walks without C++.
 *
 * The hierarchy is OpenVDB's default float tree, 5-4-3:
 *
 *   haze_tree
 *   +-- roots[root_count]      sorted table of 4096^3 regions, each a child upper node or a tile
 *   |      |
 *   |      +-- uppers[]        32^3 slots, each a 128^3 child lower node or a constant tile
 *   |             |
 *   |             +-- lowers[] 16^3 slots, each an 8^3 child leaf or a constant tile
 *   |                    |
 *   |                    +-- leaves[]  8^3 float voxels plus an active mask
 *   +-- background             the value everywhere nothing is stored
 *
 * Every level lives in one flat array; children are 32-bit indices into the next array, never
 * pointers, so the whole tree can be written out or shipped as buffers. A slot of an internal node
 * holds either a child index (its bit in child_mask is set) or a tile value (the float in the same
 * 4 bytes); value_mask marks active tiles. Tiles are never voxelized.
 *
 * Slot and voxel order follow OpenVDB: for a node of log2 child count L and child size log2 C,
 * slot n = (((x & M) >> C) << 2L) | (((y & M) >> C) << L) | ((z & M) >> C), M = node size - 1.
 * Voxel values sit at integer index coordinates (cell corners), as in OpenVDB.
 *
 * min/max of every node bound all values stored beneath it: active and inactive voxels, active and
 * inactive tiles. A node whose bounds are both zero holds only zeros.
 *
 * A finished tree is immutable; any number of threads may read it at once. */
#ifndef HAZE_TREE_H
#define HAZE_TREE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "haze/parallel.h"
#include "haze/status.h"

#ifdef __cplusplus
extern "C" {
#endif

enum {
    HAZE_LEAF_LOG2 = 3,                                    /* 8 voxels per axis */
    HAZE_LEAF_DIM = 1 << HAZE_LEAF_LOG2,                   /* 8 */
    HAZE_LEAF_SIZE = 1 << (3 * HAZE_LEAF_LOG2),            /* 512 voxels */
    HAZE_LOWER_LOG2 = 4,                                   /* 16 children per axis */
    HAZE_LOWER_TOTAL = HAZE_LOWER_LOG2 + HAZE_LEAF_LOG2,   /* covers 2^7 = 128 voxels */
    HAZE_LOWER_SIZE = 1 << (3 * HAZE_LOWER_LOG2),          /* 4096 slots */
    HAZE_UPPER_LOG2 = 5,                                   /* 32 children per axis */
    HAZE_UPPER_TOTAL = HAZE_UPPER_LOG2 + HAZE_LOWER_TOTAL, /* covers 2^12 = 4096 voxels */
    HAZE_UPPER_SIZE = 1 << (3 * HAZE_UPPER_LOG2),          /* 32768 slots */
};

#define HAZE_NO_CHILD UINT32_MAX

/* Levels, counted like OpenVDB: 0 leaf, 1 lower, 2 upper, 3 root. */
typedef enum haze_level {
    HAZE_LEVEL_LEAF = 0,
    HAZE_LEVEL_LOWER = 1,
    HAZE_LEVEL_UPPER = 2,
    HAZE_LEVEL_ROOT = 3,
} haze_level;

typedef enum haze_grid_class {
    HAZE_GRID_UNKNOWN = 0,
    HAZE_GRID_FOG_VOLUME,
    HAZE_GRID_LEVEL_SET,
    HAZE_GRID_STAGGERED,
} haze_grid_class;

typedef union haze_slot {
    uint32_t child; /* index into the next level's array when the child bit is set */
    float value;    /* tile value otherwise */
} haze_slot;

typedef struct haze_leaf {
    int32_t origin[3]; /* index coordinate of voxel (0,0,0), a multiple of 8 */
    float min, max;    /* over all 512 values */
    /* The 8^3 blocks at +x, +y, +x+y, +z, +x+z, +y+z, +x+y+z (entry c-1 for c = dx | dy<<1 |
     * dz<<2), as indices into leaves[]: a real leaf (index < leaf_count) or one of the constant
     * blocks after them (a block with no leaf is a tile or background, so it is constant). Filled
     * at build time, so a trilinear footprint that crosses the leaf's upper faces needs neither a
     * descent nor a branch. */
    uint32_t neighbors[7];
    float bound; /* max over this leaf and its 7 neighbor blocks: bounds the trilinear field
                  * on the leaf's cells (a majorant) */
    /* Its active voxels: entry `mask` of the tree's leaf_masks (0: none, 1: all; others each
     * stored once), read through haze_leaf_value_mask. Dense data has whole leaves on, so the
     * 64-byte masks are mostly shared. */
    uint32_t mask;
    /* Where the trilinear field can be non-zero on the leaf's cells: the box [origin + field_lo,
     * origin + field_hi] (in 0..8), the non-zero voxels of the leaf and of its neighbors' first
     * layers, each grown by the voxel its footprint reaches. field_lo > field_hi: 0 everywhere.
     * The HDDA's DATA spans of a leaf cover only this box. */
    int8_t field_lo[3], field_hi[3];
    uint8_t pad[2];               /* the header is 64 bytes: values start a cache line */
    float values[HAZE_LEAF_SIZE]; /* offset (x&7)<<6 | (y&7)<<3 | (z&7) */
} haze_leaf;

enum {
    HAZE_LEAF_MASK_WORDS = HAZE_LEAF_SIZE / 64, /* 64-bit words of a leaf's active mask */
    HAZE_LEAF_MASK_NONE = 0,                    /* leaf_masks entries every tree has */
    HAZE_LEAF_MASK_ALL = 1,
};

typedef struct haze_lower {
    int32_t origin[3]; /* a multiple of 128 */
    float min, max;
    float bound; /* when every slot is a leaf (no tiles): the max of their leaves' bounds, a
                  * majorant of the trilinear field on the node's cells; else +infinity */
    /* The trilinear field on the node's region is 0 at every point outside the inclusive box
     * [origin + field_lo, origin + field_hi] (continuous coordinates, offsets in [0, 128]; empty
     * when field_lo > field_hi on an axis): the 8^3 blocks that are not all 0 (a leaf, a non-zero
     * tile) in the node and across its upper faces, each grown by the voxel a footprint reaches,
     * clipped to the region. The DDA walks a node only inside it. */
    int16_t field_lo[3], field_hi[3];
    /* Bit s (s = bx << 4 | by << 2 | bz, b = 32-voxel superblock coordinates in the node): the
     * trilinear field is exactly 0 over that 32^3 superblock (its 4^3 blocks and the blocks across
     * its upper faces are all 0 tiles), so the DDA skips it in one step. */
    uint64_t super_empty;
    /* Superblock s's field box, as field_lo/hi but relative to the superblock's origin, in
     * [0, 32]; the node's field box is their union. */
    int8_t super_lo[64][3], super_hi[64][3];
    /* Bit n: slot n is a tile and the 7 blocks across its upper faces are tiles of the same value
     * (the trilinear field is that constant over the block's cells): the DDA needs no probe. */
    uint64_t uniform_mask[HAZE_LOWER_SIZE / 64];
    uint64_t child_mask[HAZE_LOWER_SIZE / 64];
    uint64_t value_mask[HAZE_LOWER_SIZE / 64]; /* active tiles */
    haze_slot slots[HAZE_LOWER_SIZE];
} haze_lower;

typedef struct haze_upper {
    int32_t origin[3]; /* a multiple of 4096 */
    float min, max;
    int16_t field_lo[3], field_hi[3]; /* as in haze_lower, offsets in [0, 4096] */
    uint32_t pad;
    /* Bit n: slot n is a tile and the 7 128^3 blocks across its upper faces are tiles of the same
     * value at 128^3 or coarser (the lower node's uniform_mask, one level up). */
    uint64_t uniform_mask[HAZE_UPPER_SIZE / 64];
    uint64_t child_mask[HAZE_UPPER_SIZE / 64];
    uint64_t value_mask[HAZE_UPPER_SIZE / 64];
    haze_slot slots[HAZE_UPPER_SIZE];
} haze_upper;

typedef struct haze_root_entry {
    int32_t origin[3]; /* a multiple of 4096; the table is sorted by (x, y, z) */
    uint32_t child;    /* index into uppers, or HAZE_NO_CHILD for a tile */
    float value;       /* tile value when child == HAZE_NO_CHILD */
    uint32_t active;   /* tile is active (tiles only) */
} haze_root_entry;

/* Inclusive integer box; empty when min > max on any axis. */
typedef struct haze_ibox {
    int32_t min[3], max[3];
} haze_ibox;

typedef struct haze_tree {
    /* Data. Arrays are owned by the tree; read-only after build. */
    float background;
    uint32_t root_count, upper_count, lower_count, leaf_count;
    uint32_t block_count; /* leaf_count real leaves, then constant blocks (one per distinct value a
                           * leaf's neighbor block holds); they are in no internal node */
    haze_root_entry *roots;
    haze_upper *uppers;
    haze_lower *lowers;
    haze_leaf *leaves; /* block_count entries */
    /* The leaves' distinct active masks (haze_leaf.mask): none, all, then the others. */
    uint64_t (*leaf_masks)[HAZE_LEAF_MASK_WORDS];
    uint32_t leaf_mask_count;

    /* Bounds over every stored value (background included when any region is unstored). */
    float min, max;

    /* Statistics over active values, computed at build time. */
    uint64_t active_voxel_count;  /* like OpenVDB activeVoxelCount(): tiles count their voxels */
    uint64_t active_tile_count;   /* active tiles at all internal levels and the root */
    float active_min, active_max; /* over active voxels and tiles; 0 when none */
    haze_ibox active_bbox;        /* inclusive index box of active voxels and tiles */
    haze_ibox data_bbox; /* inclusive index box of every leaf and every non-zero tile (active or
                          * not): outside it, every stored value is 0 or the background */

    /* Grid metadata. */
    double index_to_world[4][4]; /* affine, row-major, acting on column vectors (x y z 1) */
    double world_to_index[4][4];
    char name[128];
    char value_type[16]; /* type in the file: "float", "double", "half" */
    haze_grid_class grid_class;
} haze_tree;

/* ---- Reading ---------------------------------------------------------------------------- */

/* The active mask of a leaf of tree (bit v of word v >> 6: voxel offset v is active). */
static inline const uint64_t *haze_leaf_value_mask(const struct haze_tree *tree,
                                                   const haze_leaf *leaf)
{
    return tree->leaf_masks[leaf->mask];
}

/* Value at integer index coordinate (i,j,k), like OpenVDB getValue. Thread-safe. */
float haze_tree_value(const haze_tree *tree, int32_t i, int32_t j, int32_t k);

/* Whether (i,j,k) is an active voxel or lies in an active tile, like OpenVDB isValueOn. */
bool haze_tree_is_active(const haze_tree *tree, int32_t i, int32_t j, int32_t k);

/* Index of the root entry whose region holds (i,j,k), or -1. Thread-safe. */
int32_t haze_tree_find_root(const haze_tree *tree, int32_t i, int32_t j, int32_t k);

/* out = M p for the affine map M (row-major, column vectors, the last row 0 0 0 1), e.g. a tree's
 * index_to_world or world_to_index. out may not alias p. */
void haze_affine_point(const double m[4][4], const double p[3], double out[3]);

/* Axis-aligned world bounds of the corners of the index box b (voxel centers) under an affine
 * index-to-world map (e.g. tree->index_to_world). False (outputs untouched) when b is empty. */
bool haze_ibox_world_bounds(const double index_to_world[4][4], const haze_ibox *b, double lo[3],
                            double hi[3]);

/* Calls fn for every block whose field may be non-zero: each leaf whose max is > 0 and each tile
 * (8^3, 128^3, 4096^3) whose value is > 0, with the closed index box [origin - 1, origin + size]
 * its trilinear field can reach (NaN and negative values count as 0, as the samplers clean them;
 * the background is not visited). fn returns false to stop the walk; then so does this. */
typedef bool (*haze_region_fn)(void *ctx, const int64_t lo[3], const int64_t hi[3]);
bool haze_tree_field_regions(const haze_tree *tree, haze_region_fn fn, void *ctx);

/* Bytes the tree's arrays and struct occupy. */
size_t haze_tree_memory_bytes(const haze_tree *tree);

/* Frees the tree and its arrays. NULL is a no-op. */
void haze_tree_destroy(haze_tree *tree);

/* Grid class name as OpenVDB writes it ("fog volume", "level set", "staggered", "unknown"). */
const char *haze_grid_class_name(haze_grid_class c);

static inline uint32_t haze_leaf_offset(int32_t i, int32_t j, int32_t k)
{
    return ((uint32_t)(i & 7) << 6) | ((uint32_t)(j & 7) << 3) | (uint32_t)(k & 7);
}

static inline uint32_t haze_lower_offset(int32_t i, int32_t j, int32_t k)
{
    return ((uint32_t)((i & 127) >> 3) << 8) | ((uint32_t)((j & 127) >> 3) << 4) |
           (uint32_t)((k & 127) >> 3);
}

static inline uint32_t haze_upper_offset(int32_t i, int32_t j, int32_t k)
{
    return ((uint32_t)((i & 4095) >> 7) << 10) | ((uint32_t)((j & 4095) >> 7) << 5) |
           (uint32_t)((k & 4095) >> 7);
}

/* The bit of a lower node's super_empty mask for the 32^3 superblock holding (i,j,k). */
static inline uint32_t haze_super_offset(int64_t i, int64_t j, int64_t k)
{
    return ((((uint32_t)i & 127u) >> 5) << 4) | ((((uint32_t)j & 127u) >> 5) << 2) |
           (((uint32_t)k & 127u) >> 5);
}

static inline bool haze_mask_on(const uint64_t *mask, uint32_t n)
{
    return (mask[n >> 6] >> (n & 63)) & 1u;
}

/* ---- Accessor ---------------------------------------------------------------------------- */

/* Caches the last leaf, lower and upper node visited, so coherent lookups skip the descent.
 * Caller owns it, usually on the stack; one per thread. Valid while the tree lives. */
typedef struct haze_accessor {
    const haze_tree *tree;
    int32_t leaf_key[3], lower_key[3], upper_key[3]; /* origins of the cached nodes */
    const haze_leaf *leaf;
    const haze_lower *lower;
    const haze_upper *upper;
} haze_accessor;

/* What a probe found at a coordinate: the node level that holds the value (0 = a leaf voxel, 1 =
 * a lower tile of 8^3, 2 = an upper tile of 128^3, 3 = a root tile or unstored root region of
 * 4096^3), the value and its active state. */
typedef struct haze_probe {
    float value;
    bool active;
    haze_level level;
    const haze_leaf *leaf;   /* the leaf when level == 0, else NULL */
    const haze_lower *lower; /* deepest internal nodes on the path, or NULL */
    const haze_upper *upper;
} haze_probe;

void haze_accessor_init(haze_accessor *acc, const haze_tree *tree);

/* Full lookup result at (i,j,k); refreshes the cache. */
haze_probe haze_accessor_probe(haze_accessor *acc, int32_t i, int32_t j, int32_t k);

static inline bool haze_accessor_leaf_hit(const haze_accessor *acc, int32_t i, int32_t j, int32_t k)
{
    return ((i & ~7) == acc->leaf_key[0]) & ((j & ~7) == acc->leaf_key[1]) &
           ((k & ~7) == acc->leaf_key[2]);
}

/* Value at (i,j,k); same result as haze_tree_value. */
static inline float haze_accessor_value(haze_accessor *acc, int32_t i, int32_t j, int32_t k)
{
    if (haze_accessor_leaf_hit(acc, i, j, k))
        return acc->leaf->values[haze_leaf_offset(i, j, k)];
    return haze_accessor_probe(acc, i, j, k).value;
}

/* The leaf containing (i,j,k), or NULL when a tile or nothing is there. */
static inline const haze_leaf *haze_accessor_leaf(haze_accessor *acc, int32_t i, int32_t j,
                                                  int32_t k)
{
    if (haze_accessor_leaf_hit(acc, i, j, k))
        return acc->leaf;
    return haze_accessor_probe(acc, i, j, k).leaf;
}

/* ---- Building ---------------------------------------------------------------------------- */

/* The one way to make a tree (the OpenVDB bridge uses it too, so the layout is defined here).
 *
 *   1. haze_tree_builder_create
 *   2. add leaves and tiles, serially, in any order
 *   3. fill each leaf's values and mask through haze_tree_builder_leaf(_mask): distinct leaves may
 * be filled from different threads at once; the pointers stay valid until the next add_* call
 *   4. haze_tree_builder_finish computes min/max and statistics, and returns the tree */
typedef struct haze_tree_builder haze_tree_builder;

haze_status haze_tree_builder_create(float background, haze_tree_builder **out, haze_error *err);

/* Frees a builder that was not finished. NULL is a no-op. */
void haze_tree_builder_destroy(haze_tree_builder *b);

/* Hint for how many nodes will be added; avoids regrowth. Optional. */
haze_status haze_tree_builder_reserve(haze_tree_builder *b, uint32_t uppers, uint32_t lowers,
                                      uint32_t leaves, haze_error *err);

/* Adds the leaf whose voxel (0,0,0) is at origin (any coordinate in the leaf is accepted), with
 * all values background and inactive, and returns its index (the existing one if present).
 * Fails if a tile of an internal node already covers the leaf. */
haze_status haze_tree_builder_add_leaf(haze_tree_builder *b, const int32_t origin[3],
                                       uint32_t *leaf_index, haze_error *err);

/* The leaf to fill. Distinct indices may be filled concurrently. */
haze_leaf *haze_tree_builder_leaf(haze_tree_builder *b, uint32_t leaf_index);

/* The active mask of a leaf from haze_tree_builder_leaf (HAZE_LEAF_MASK_WORDS words, all 0 at
 * first), to fill with its values; valid as long as the leaf pointer. */
uint64_t *haze_tree_builder_leaf_mask(haze_tree_builder *b, const haze_leaf *leaf);

/* Adds a constant tile at level 1 (8^3, a lower-node slot), 2 (128^3, an upper slot) or 3 (4096^3,
 * a root entry) covering origin. Fails if a child node is already there. */
haze_status haze_tree_builder_add_tile(haze_tree_builder *b, haze_level level,
                                       const int32_t origin[3], float value, bool active,
                                       haze_error *err);

/* Sets the index-to-world affine map (row-major 4x4, last row 0 0 0 1) and its inverse. Fails if
 * the map is singular or not affine. */
haze_status haze_tree_builder_set_transform(haze_tree_builder *b, const double index_to_world[4][4],
                                            haze_error *err);

/* Places a finished tree in the world: index_to_world becomes placement * index_to_world (an
 * extra world transform on top of the grid's own) and world_to_index its inverse. The only change
 * a finished tree allows; not while other threads read the tree. */
haze_status haze_tree_place(haze_tree *tree, const double placement[4][4], haze_error *err);

/* Sets the grid name, source value type and class (copied). */
void haze_tree_builder_set_meta(haze_tree_builder *b, const char *name, const char *value_type,
                                haze_grid_class grid_class);

/* Computes per-node min/max and statistics (leaves in parallel through ex; NULL runs serially),
 * hands back the tree, and frees the builder whether it succeeds or not. */
haze_status haze_tree_builder_finish(haze_tree_builder *b, const haze_executor *ex, haze_tree **out,
                                     haze_error *err);

#ifdef __cplusplus
}
#endif
#endif
