/* Test support: trees from analytic voxel functions, an independent reference integral of the
 * trilinear field along a ray, half rounding and sample statistics. Not thread-safe. */
#ifndef HAZE_TEST_FIELDS_H
#define HAZE_TEST_FIELDS_H

#include <stdbool.h>
#include <stdint.h>

#include "haze/integrator.h"
#include "haze/tree.h"

/* A voxel value at integer index coordinates. */
typedef double (*field_fn)(const void *ctx, int32_t i, int32_t j, int32_t k);

/* A tree of leaves over voxels [lo, hi] (inclusive, rounded out to whole leaves) holding
 * (float) fn(i, j, k), all active, background 0. Leaves that hold only zeros are left out when
 * skip_zero. index_to_world NULL is the identity. The caller destroys the tree. */
haze_tree *fields_leaf_tree(const int32_t lo[3], const int32_t hi[3], field_fn fn, const void *ctx,
                            const double index_to_world[4][4], bool skip_zero);

/* Adds to b the all-active leaves of constant value v that cover [lo, hi) (multiples of 8). */
void fields_add_box_leaves(haze_tree_builder *b, const int32_t lo[3], const int32_t hi[3], float v);

/* A box [lo, hi) of constant value v (multiples of the block size): as leaves (level 0) or tiles
 * of level 1 (8^3) or 2 (128^3). */
haze_tree *fields_box_tree(const int32_t lo[3], const int32_t hi[3], float v, int level,
                           const double index_to_world[4][4]);

/* The voxel value of a finished tree (ctx is the haze_tree), for fields_ray_integral. */
double fields_tree_voxel(const void *ctx, int32_t i, int32_t j, int32_t k);

/* The integral over t in [t0, t1] of the trilinear reconstruction of fn's voxels (NaN, infinite
 * and negative values count as 0) along the index-space ray o + t d. Independent of the
 * integrator: the ray is cut at every integer crossing on every axis (times recomputed from the
 * integer, never accumulated), the field on each piece is a cubic in t, integrated by 3-point
 * Gauss-Legendre (exact to degree 5) in long double. */
long double fields_ray_integral(field_fn fn, const void *ctx, const double o[3], const double d[3],
                                double t0, double t1);

/* The world ray (o, d) in the tree's index space. */
void fields_to_index(const haze_tree *t, const double o[3], const double d[3], double io[3],
                     double id[3]);

/* v rounded to the nearest half-precision value (ties to even; overflow to infinity). */
float fields_round_half(float v);

/* Running mean and variance (Welford). */
typedef struct stats {
    double n, mean, m2;
} stats;
void stats_add(stats *s, double x);
double stats_stderr(const stats *s); /* standard error of the mean */

/* The default material with the given model and sigma, over tree t (no lights). */
haze_volume fields_volume(const haze_tree *t, haze_model model, double sigma);

/* Default integration options with estimator e and no early termination (t_min 0). */
haze_integrate_options fields_options(haze_estimator e);

/* Normalizes d in place. */
void fields_unit(double d[3]);

/* sigma times the exact integral of fn's trilinear field along the world ray over [t0, t1]. */
double fields_sigma_tau(const haze_tree *t, field_fn fn, const void *ctx, const haze_ray *ray,
                        double sigma, double t0, double t1);

/* A box of value v over voxels [lo, hi), 0 elsewhere (a field_fn context). */
typedef struct box_ctx {
    int32_t lo[3], hi[3];
    double v;
} box_ctx;

double box_fn(const void *ctx, int32_t i, int32_t j, int32_t k);

#endif
