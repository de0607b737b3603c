/* Test support: synthetic haze trees with a brute-force reference model. Not thread-safe (one
 * deterministic generator per test process). */
#ifndef HAZE_TEST_TREES_H
#define HAZE_TEST_TREES_H

#include <stdbool.h>
#include <stdint.h>

#include "haze/tree.h"

/* The list of everything added to a tree, searched linearly. */
typedef struct ref_item {
    int level; /* 0 leaf, 1..3 tile */
    int32_t origin[3];
    float value; /* tiles */
    bool active; /* tiles */
    float values[HAZE_LEAF_SIZE];
    uint64_t mask[8];
} ref_item;

typedef struct ref_model {
    float background;
    ref_item *items;
    int count;
} ref_model;

/* Edge of an item: 8 for leaves and lower tiles, 128 for upper tiles, 4096 for root tiles. */
int32_t ref_dim_of(int level);

/* Value and active state at (i,j,k) by linear search of the model. */
void ref_lookup(const ref_model *m, int32_t i, int32_t j, int32_t k, float *v, bool *on);

/* The deterministic generator behind random_tree. */
void trees_seed(uint64_t seed);
uint32_t rnd(void);
int32_t rnd_range(int32_t lo, int32_t hi); /* inclusive */

/* A random tree of up to `leaves` leaves and `tiles` tiles at all levels, around the origin in
 * negative and positive coordinates; m gets the model (free m->items). */
haze_tree *random_tree(ref_model *m, const haze_executor *ex, int leaves, int tiles);

/* A world-space sphere, for level sets. */
typedef struct sphere {
    double center[3]; /* world */
    double radius;    /* world */
} sphere;

/* A narrow-band level set of the world-space sphere over index voxels [lo, hi]: the voxel value
 * is the world distance to the sphere clamped to +-band; leaves wholly outside are left to the
 * background (+band), wholly inside become inactive 8^3 tiles of -band. index_to_world may be
 * NULL (the identity). */
haze_tree *sphere_level_set(const sphere *s, const int32_t lo[3], const int32_t hi[3], double band,
                            const double index_to_world[4][4]);

/* A sphere of radius 20 voxels centered on a lower-node corner (x = 128) in a band of 3 voxels over
 * [100, 160] x [-30, 30]^2, so that rays cross leaf and node borders and negative indices; its
 * sphere in *s. */
haze_tree *sphere_at_node_corner(sphere *s);

/* The index-to-world matrix m = R * diag(scale) that puts index voxel index_at at world point
 * world_at: a rotated, non-uniformly scaled grid far from the origin. */
void affine_placed(const double R[3][3], const double scale[3], const int32_t index_at[3],
                   const double world_at[3], double m[4][4]);

/* The union of count spheres, sphere i's voxels over [lo[i], hi[i]] (boxes apart by a leaf). */
haze_tree *spheres_level_set(const sphere *s, int count, const int32_t (*lo)[3],
                             const int32_t (*hi)[3], double band,
                             const double index_to_world[4][4]);

#endif
