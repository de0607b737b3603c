/* haze/surface.h: the first crossing of a ray with an isosurface of a grid (a level set's zero
 * surface, or any isovalue of a scalar grid).
 *
 * The surface is that of the trilinear field, the same reconstruction the volume samplers use, so
 * it is exact for the field haze renders: along a ray, the field inside one cell is a cubic in t.
 * The walk visits, coarse to fine (4096^3, 128^3 and 8^3 blocks, then cells), only blocks whose
 * values, with those of the seven blocks across their upper faces (which a cell's footprint
 * reaches), straddle the isovalue; in each cell it brackets the cubic's roots between its extrema
 * and refines the first. The sign of the field is carried from cell to cell, so a crossing on a
 * cell or block face is never lost. docs/surfaces.md has the mathematics.
 *
 * Thread-safe: the tree is read-only, the walk's state is on the caller's stack. */
#ifndef HAZE_SURFACE_H
#define HAZE_SURFACE_H

#include <stdbool.h>
#include <stdint.h>

#include "haze/camera.h"
#include "haze/surface_index.h"
#include "haze/tree.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Where a ray meets the surface. */
typedef struct haze_surface_hit {
    double t;            /* world distance along the ray (dir unit) */
    double position[3];  /* world */
    double normal[3];    /* world, unit: the trilinear field's gradient (toward larger values,
                          * out of a level set's interior) */
    double index_pos[3]; /* the hit in the grid's index space */
    bool entering;       /* the field falls through the isovalue (the ray goes inside) */
} haze_surface_hit;

/* Work counters of one or more walks. */
typedef struct haze_surface_stats {
    uint64_t blocks; /* 4096^3, 128^3 and 8^3 blocks classified */
    uint64_t cells;  /* cells whose cubic was set up */
} haze_surface_stats;

/* The first t in [t0, t1] where the trilinear field of the index's tree along the world ray
 * (origin, unit dir) equals the index's isovalue: true with *hit filled, false when there is none.
 * stats may be NULL. */
bool haze_surface_index_intersect(const haze_surface_index *index, const haze_ray *ray, double t0,
                                  double t1, haze_surface_hit *hit, haze_surface_stats *stats);

/* haze_surface_index_intersect for a ray that meets no straddling block of the index's block grid
 * before t_skip (haze_surface_depth_bound's bound for its pixel): the walk over the grid starts
 * there, and the hit is the one the whole walk finds, bit for bit. */
bool haze_surface_index_intersect_from(const haze_surface_index *index, const haze_ray *ray,
                                       double t0, double t1, double t_skip, haze_surface_hit *hit,
                                       haze_surface_stats *stats);

/* Whether the ray meets the surface anywhere in [t0, t1]: the same walk, stopped at the first
 * cell the surface crosses without refining the root (a shadow ray's question). */
bool haze_surface_occluded(const haze_surface_index *index, const haze_ray *ray, double t0,
                           double t1, haze_surface_stats *stats);

/* haze_surface_index_intersect for one query: builds the index of (tree, isovalue) and frees it.
 * A renderer builds the index once instead. */
bool haze_surface_intersect(const haze_tree *tree, double isovalue, const haze_ray *ray, double t0,
                            double t1, haze_surface_hit *hit, haze_surface_stats *stats);

/* The roots solver on its own: the first s in [0, len] with c[0] + c[1] s + c[2] s^2 + c[3] s^3
 * = 0, or a negative number when there is none. Exposed for tests. */
double haze_cubic_first_root(const double c[4], double len);

#ifdef __cplusplus
}
#endif
#endif
