/* haze/surface_index.h: which blocks of a tree an isosurface can cross, classified once per
 * (tree, isovalue) so a ray's walk reads one bit per block instead of a block's footprint.
 *
 * A block's cells read its own values and those of the 7 blocks across its upper faces (a cell's
 * footprint reaches one voxel past the block), so a block "straddles" the isovalue when the
 * min/max of those 8 blocks do (lo <= iso <= hi); otherwise the field on all of its cells is on
 * one side, recorded as "above" (lo > iso) or below. NaN values are dropped from the min/max.
 * Per leaf its 2^3 blocks of cells, per lower node the 8^3 slots and the 32^3 superblocks (a
 * superblock straddles when any of its slots does or its slots disagree on the side), per upper
 * node the 128^3 slots, and the 4096^3 root blocks that can be non-background. docs/surfaces.md has
 * the walk that reads it.
 *
 * Read-only once built; any number of threads may walk it at once. */
#ifndef HAZE_SURFACE_INDEX_H
#define HAZE_SURFACE_INDEX_H

#include <stdint.h>

#include "haze/parallel.h"
#include "haze/status.h"
#include "haze/tree.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Bit n of straddle / above per slot n (tree.h's slot order). */
typedef struct haze_surface_lower_bits {
    uint64_t straddle[HAZE_LOWER_SIZE / 64], above[HAZE_LOWER_SIZE / 64];
    uint64_t super_straddle, super_above; /* bit haze_super_offset of the 32^3 superblock */
} haze_surface_lower_bits;

/* A leaf's 64 blocks of 2^3 cells (bit haze_surface_pair_offset), classified when the leaf
 * straddles (else 0). */
typedef struct haze_surface_leaf_bits {
    uint64_t straddle, above;
} haze_surface_leaf_bits;

/* The bit of a leaf's 2^3 block holding (i,j,k). */
static inline uint32_t haze_surface_pair_offset(int64_t i, int64_t j, int64_t k)
{
    return ((((uint32_t)i & 7u) >> 1) << 4) | ((((uint32_t)j & 7u) >> 1) << 2) |
           (((uint32_t)k & 7u) >> 1);
}

typedef struct haze_surface_upper_bits {
    uint64_t straddle[HAZE_UPPER_SIZE / 64], above[HAZE_UPPER_SIZE / 64];
} haze_surface_upper_bits;

/* A 4096^3 root block that holds data or has data across its upper faces; any other root block
 * sees only the background. Sorted by origin (x, y, z). */
typedef struct haze_surface_root_block {
    int32_t origin[3];
    int32_t entry;    /* index into tree->roots, or -1 (an unstored region) */
    uint8_t straddle; /* as the bits above */
    uint8_t above;
} haze_surface_root_block;

typedef struct haze_surface_index {
    const haze_tree *tree; /* borrowed: must outlive the index */
    double isovalue;
    haze_surface_leaf_bits *leaves;  /* tree->leaf_count entries */
    haze_surface_lower_bits *lowers; /* tree->lower_count entries */
    haze_surface_upper_bits *uppers; /* tree->upper_count entries */
    haze_surface_root_block *roots;
    uint32_t root_count;
    /* The closed index box of every straddling block (empty when min > max): the surface is
     * inside it, and outside it the field is on one side, outside_side (the background's: the
     * outside is connected and the field crosses the isovalue nowhere in it). */
    int64_t box_min[3], box_max[3];
    int outside_side;
    /* The closed box of the straddling 8^3 slots of lower nodes alone, where the cells the
     * surface crosses are (straddling tiles of 128^3 or 4096^3 can widen the box far past it). */
    int64_t slot_box_min[3], slot_box_max[3];
    /* The blocks of edge 2^grid_lg over the box of the straddling 8^3 slots of lower nodes (2^3
     * cells when there are at most HAZE_SURFACE_GRID_MAX_PAIRS of them, else 8^3 ones when at most
     * HAZE_SURFACE_GRID_MAX_BLOCKS), [grid_lo, grid_hi] in block coordinates, grid_n per axis,
     * x-major, a byte each: the chessboard distance in blocks to the nearest straddling block (0:
     * it straddles; HAZE_SURFACE_GRID_FAR: that far or farther), with HAZE_SURFACE_GRID_ABOVE set
     * when its cells are above the isovalue. NULL when the box is larger or the background is on
     * the surface: the walk then goes down the levels above. */
    uint8_t *grid;
    int grid_lg;
    int64_t grid_lo[3], grid_hi[3], grid_n[3];
    int64_t grid_box_min[3], grid_box_max[3]; /* the grid's closed voxel box */
    /* With 2^3-cell blocks: the leaf of each 8^3 block over the grid (leaf_lo = grid_lo / 4,
     * leaf_n per axis, x-major; HAZE_SURFACE_NO_LEAF where it is a tile), so a straddling block
     * finds its leaf without a descent. NULL otherwise. */
    uint32_t *leaf_of;
    int64_t leaf_lo[3], leaf_n[3];
} haze_surface_index;

#define HAZE_SURFACE_GRID_DIST 0x7f
#define HAZE_SURFACE_GRID_FAR 0x7f
#define HAZE_SURFACE_GRID_ABOVE 0x80
#define HAZE_SURFACE_NO_LEAF UINT32_MAX
#define HAZE_SURFACE_GRID_MAX_PAIRS ((int64_t)1 << 22)
#define HAZE_SURFACE_GRID_MAX_BLOCKS ((int64_t)1 << 24)

/* Classifies tree's blocks against a finite isovalue, in parallel through ex (NULL: serially).
 * *out is the caller's to haze_surface_index_destroy. */
haze_status haze_surface_index_build(const haze_tree *tree, double isovalue,
                                     const haze_executor *ex, haze_surface_index **out,
                                     haze_error *err);

/* NULL is a no-op. */
void haze_surface_index_destroy(haze_surface_index *index);

/* Bytes the index occupies. */
size_t haze_surface_index_memory_bytes(const haze_surface_index *index);

/* The root block at origin (a multiple of 4096), or NULL when it sees only the background. */
const haze_surface_root_block *haze_surface_index_root(const haze_surface_index *index,
                                                       const int32_t origin[3]);

#ifdef __cplusplus
}
#endif
#endif
