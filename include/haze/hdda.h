/* haze/hdda.h: the hierarchical DDA, cutting a ray into spans of what the field does there.
 *
 * The ray lives in index space with a parameter t that the caller chooses (haze uses world
 * distance): p(t) = origin + t * dir, dir need not be unit length. The walk first clips the ray
 * to the tree's data box (data_bbox grown by the one voxel a trilinear footprint reaches), so it
 * never DDAs through empty root space, then runs an Amanatides-Woo DDA over 4096^3, 128^3, 32^3
 * and 8^3 blocks, descending where a block holds finer nodes. An upper node, lower node or 32^3
 * superblock is walked only where the ray is inside its field box (tree.h: where its trilinear
 * field can be non-zero); the rest of it is one EMPTY stretch. Root space no root entry is near
 * (inside a data box spanning distant clusters) is not stepped block by block: the walk jumps to
 * where the ray enters the next entry's reach, so its cost does not grow with the gap.
 *
 * Each span is one of
 *   EMPTY  the reconstructed (trilinear) field is exactly 0 on the span: skip it;
 *   TILE   the field is exactly `value` on the span: integrate it analytically;
 *   DATA   anything else (a leaf, or a constant block beside different data): sample it.
 * The field outside the data box counts as 0 whatever the tree's background (fog volumes have
 * background 0; inside the box, unstored regions read the background as usual).
 * A block counts as constant only when it and the seven blocks its trilinear footprint reaches
 * across its upper faces are all one value, so no density is lost at block borders. Spans are
 * contiguous, ordered, non-empty, and cover the clipped ray exactly; consecutive spans of the same
 * kind (and value) are merged.
 *
 * Cells are decided from integer DDA state, never by re-flooring p(t + eps); next-boundary times
 * are recomputed from the cell index, so t never drifts; t is monotone; the number of steps is
 * bounded by the blocks a segment can cross. Zero direction components are handled by branches,
 * not by IEEE infinities. Thread-safe with one iterator per thread. */
#ifndef HAZE_HDDA_H
#define HAZE_HDDA_H

#include <stdbool.h>
#include <stdint.h>

#include "haze/tree.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum haze_span_kind {
    HAZE_SPAN_EMPTY = 0,
    HAZE_SPAN_TILE,
    HAZE_SPAN_DATA,
} haze_span_kind;

typedef struct haze_span {
    double t0, t1; /* t0 < t1 */
    haze_span_kind kind;
    float value;           /* TILE: the constant value (0 for EMPTY) */
    float max;             /* an upper bound of the field on the span (a majorant) */
    const haze_leaf *leaf; /* DATA starting in a leaf: that leaf (a hint for samplers), else NULL */
    const haze_lower *lower; /* and its lower node when known */
} haze_span;

/* An index-space ray. */
typedef struct haze_iray {
    double origin[3];
    double dir[3];
} haze_iray;

enum { HAZE_HDDA_LEVELS = 4 };

typedef struct haze_hdda_frame {
    int level;               /* block level: 3 = 4096^3, 2 = 128^3, 1 = 32^3, 0 = 8^3 */
    int32_t cell[3];         /* current block index (block origin = cell * size) */
    int32_t lo[3], hi[3];    /* inclusive block index range of the region being walked */
    double t_next[3];        /* t where the ray leaves the current block along each axis */
    double t;                /* t where the ray entered the current block */
    double t_exit;           /* t where the ray leaves the region */
    double pad_to;           /* the parent block ends here: [t_exit, pad_to] is EMPTY (a node
                              * walked only inside its field box) */
    bool constant;           /* the region is one constant value (subdividing a tile) */
    const haze_lower *lower; /* levels 0-1 inside a lower node: the node, so blocks need no probe */
    const haze_upper *upper; /* level 2 inside an upper node: likewise */
    float value;             /* that value */
} haze_hdda_frame;

/* Iterator state. Caller owns it, usually on the stack; one per thread. */
typedef struct haze_hdda {
    const haze_tree *tree;
    haze_accessor acc;
    haze_iray ray;
    double inv_dir[3];
    int step[3]; /* -1, 0 or +1 per axis */
    int depth;   /* frames in use */
    haze_hdda_frame frames[HAZE_HDDA_LEVELS];
    bool has_pending;           /* a span waiting to be merged with its successor */
    const haze_lower *nb_lower; /* the last lower node a neighbor probe landed in */
    const haze_leaf *hint_leaf; /* the leaf (and lower) of the DATA block being emitted */
    const haze_lower *hint_lower;
    haze_span pending;
    /* Spans a step decided but could not hand out yet (a leaf's DATA inside its field box and the
     * EMPTY after it), emitted first on the next steps. */
    haze_span queue[2];
    int queued;
    double t_end;     /* end of the clipped ray */
    uint64_t visited; /* blocks classified (the nodes_visited counter) */
    uint64_t steps;   /* DDA steps taken, for the step bound */
    uint64_t max_steps;
} haze_hdda;

/* Clips [t0, t1] of ray to the tree's data box (grown by one voxel) and prepares the walk.
 * Returns false, with *t_in and *t_out untouched, when the ray misses or the tree holds no data;
 * else sets the clipped range. t0 may be 0 for a ray that starts inside the volume; t1 may be
 * infinite. */
bool haze_hdda_init(haze_hdda *it, const haze_tree *tree, const haze_iray *ray, double t0,
                    double t1, double *t_in, double *t_out);

/* Starts the iterator's node cache from acc's (an accessor of the same tree; otherwise nothing
 * happens): a ray that begins where acc last looked finds its first nodes without a descent from
 * the root. Call after haze_hdda_init, before the first step; the spans are the same. */
void haze_hdda_seed(haze_hdda *it, const haze_accessor *acc);

/* The next span, in order of increasing t; false when the clipped ray is done. */
bool haze_hdda_step(haze_hdda *it, haze_span *span);

/* The clip haze_hdda_init applies: [t0, t1] of ray against the tree's data box grown by the
 * voxel a trilinear footprint reaches. Dense traversal uses it too, so both walk the same range.
 * False when the ray misses, the tree holds no data, or the range would not be finite. */
bool haze_hdda_clip(const haze_tree *tree, const haze_iray *ray, double t0, double t1, double *t_in,
                    double *t_out);

/* Slab test of ray against the box [lo, hi] for t in [t0, t1]. Robust to zero direction
 * components (a ray on a slab plane is inside) and never produces NaN; a non-finite origin or
 * direction misses. */
bool haze_ray_box(const haze_iray *ray, const double lo[3], const double hi[3], double t0,
                  double t1, double *t_in, double *t_out);

#ifdef __cplusplus
}
#endif
#endif
