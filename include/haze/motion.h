/* haze/motion.h: motion blur from a velocity grid (Eulerian: each grid read at x - v(x) t).
 *
 * A render's rays each see the medium at one time t of the shutter [open_s, close_s] (seconds
 * from the frame's time); a grid the material reads is then sampled at x - v(x) t, v the velocity
 * grid's trilinear value at x in world units per second. A haze_motion holds the velocity (three
 * trees, one per component, as the bridge loads a vec3 grid) and, per grid the traversal walks
 * (density, temperature, emission), its reach: a tree of constant tiles covering every point the
 * blurred field can be non-zero at, each tile's value a bound of the field there, so the
 * hierarchical DDA skips only what is empty at every time of the shutter. Mathematics:
 * docs/motion_blur.md. Read-only after haze_motion_create; any number of threads may read it. */
#ifndef HAZE_MOTION_H
#define HAZE_MOTION_H

#include <stdbool.h>

#include "haze/parallel.h"
#include "haze/status.h"
#include "haze/tree.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct haze_motion {
    const haze_tree *velocity[3]; /* x, y, z in world units per second; borrowed */
    double to_world[3][3];        /* the velocity's vectors into the render's world (a placement's
                                   * linear part; the identity when the file's world is the render's) */
    double open_s, close_s;       /* the shutter, seconds from the frame's time, open <= close */
    double max_speed;             /* largest |v| over every stored velocity value (world/s) */
    double max_displacement;      /* max_speed * max(|open_s|, |close_s|), world units */
    /* Per grid (density, temperature, emission, as given to haze_motion_create): where its
     * blurred field can be non-zero, or NULL (no grid, or nothing moves). Owned. */
    haze_tree *reach[3];
    int reach_log2; /* the reach's tiles: 3 (8^3), 7 (128^3) or 12 (4096^3) voxels a side */
} haze_motion;

/* Checks the velocity (three trees with one transform, every stored value finite) and the
 * shutter (finite, open <= close), and builds the reach of each non-NULL grid in grids[0..2]
 * (density, temperature, emission); to_world NULL is the identity. Each block of the grid that
 * holds a value > 0 (leaves, tiles) grown by the largest displacement the velocity near it allows
 * (its speed bound over the block grown by max_displacement, times max(|open_s|, |close_s|)), plus
 * the voxel trilinear reconstruction reaches and one more for the tricubic filter. ex runs nothing
 * yet (NULL is fine). The velocity trees and grids are borrowed and must outlive the motion; free
 * it with haze_motion_destroy. */
haze_status haze_motion_create(const haze_tree *const velocity[3], const double to_world[3][3],
                               double open_s, double close_s, const haze_tree *const grids[3],
                               haze_motion **out, haze_error *err);

/* Frees the reach trees and the motion. NULL is a no-op. */
void haze_motion_destroy(haze_motion *m);

/* Whether anything moves: a displacement > 0 (a non-zero velocity and an open shutter). A render
 * of a motion that does not move is the unblurred render, bit for bit. NULL: false. */
bool haze_motion_moves(const haze_motion *m);

#ifdef __cplusplus
}
#endif
#endif
