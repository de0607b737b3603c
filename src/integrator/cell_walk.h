/* The voxel cells a ray crosses: a 3D DDA on the integer grid (Amanatides-Woo), the cell kept as
 * integer state and each crossing time recomputed from it, never accumulated. Shared by the
 * exact estimator's cell walks (exact.c, exact_tau.c), so both cut a ray at the same times. */
#ifndef HAZE_INTEGRATOR_CELL_WALK_H
#define HAZE_INTEGRATOR_CELL_WALK_H

#include <math.h>
#include <stdbool.h>
#include <stdint.h>

#include "haze/sampler.h"

typedef struct haze_cell_walk {
    int32_t ijk[3];   /* the current cell's lower corner */
    int step[3];      /* -1, 0 or +1 per axis */
    double t_next[3]; /* where the ray leaves the cell along each axis */
    /* Where it leaves the next cell along each axis: computed a step ahead, so that the division
     * is off the chain from one cell to the next (the same value it would be on arrival). */
    double t_after[3];
} haze_cell_walk;

/* Where the ray leaves cell `cell` along axis a (its face at cell + 1 going up, cell going down).
 */
static inline double haze_cell_walk_exit(const haze_cell_walk *w, const double o[3],
                                         const double d[3], int a, int32_t cell)
{
    return ((double)cell + (w->step[a] > 0) - o[a]) / d[a];
}

/* The walk from t on index ray (o, d); false when the cell lies beyond int32's index space (less
 * a margin), where the field is 0. */
static inline bool haze_cell_walk_init(haze_cell_walk *w, const double o[3], const double d[3],
                                       double t)
{
    for (int a = 0; a < 3; ++a) {
        const double p = o[a] + t * d[a];
        double f = floor(p);
        if (d[a] < 0.0 && f == p)
            f -= 1.0; /* on a plane, moving down: the cell below */
        if (!(fabs(f) < HAZE_SAMPLE_INDEX_LIMIT))
            return false;
        w->ijk[a] = (int32_t)f;
        w->step[a] = d[a] > 0.0 ? 1 : (d[a] < 0.0 ? -1 : 0);
        w->t_next[a] = w->step[a] == 0 ? HUGE_VAL : haze_cell_walk_exit(w, o, d, a, w->ijk[a]);
        w->t_after[a] =
            w->step[a] == 0 ? HUGE_VAL : haze_cell_walk_exit(w, o, d, a, w->ijk[a] + w->step[a]);
    }
    return true;
}

/* The axis whose face the ray leaves the current cell through first. */
static inline int haze_cell_walk_axis(const haze_cell_walk *w)
{
    /* Selects, not branches: which face comes next changes from cell to cell unpredictably. */
    const int a01 = w->t_next[1] < w->t_next[0];
    const double t01 = a01 ? w->t_next[1] : w->t_next[0];
    const int a2 = w->t_next[2] < t01;
    return (a2 << 1) | (a01 & ~a2);
}

/* Steps into the next cell across `axis`. */
static inline void haze_cell_walk_step(haze_cell_walk *w, const double o[3], const double d[3],
                                       int axis)
{
    w->ijk[axis] += w->step[axis];
    w->t_next[axis] = w->t_after[axis];
    w->t_after[axis] = haze_cell_walk_exit(w, o, d, axis, w->ijk[axis] + w->step[axis]);
}

#endif
