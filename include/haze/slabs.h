/* haze/slabs.h: the slab test of a ray against an axis-aligned box, shared by the volume walk
 * (hdda.c) and the surface walk (surface.c), so that a face is crossed at the same time
 * (face - o) * inv wherever it is computed. */
#ifndef HAZE_SLABS_H
#define HAZE_SLABS_H

#include <stdbool.h>

/* Narrows [*t_in, *t_out] to where the ray o + t d is inside the box [lo, hi], given inv = 1 / d
 * per axis, or 0 where the ray is parallel to that slab and `at` says where it is on that axis:
 * false when it is outside such a slab (boundary included inside). The caller decides whether
 * what is left is empty (the interval may come out reversed). */
static inline bool haze_slabs(const double o[3], const double inv[3], const double at[3],
                              const double lo[3], const double hi[3], double *t_in, double *t_out)
{
    double tin = *t_in, tout = *t_out;
    for (int a = 0; a < 3; ++a) {
        if (inv[a] == 0.0) {
            if (!(at[a] >= lo[a] && at[a] <= hi[a]))
                return false;
            continue;
        }
        double ta = (lo[a] - o[a]) * inv[a], tb = (hi[a] - o[a]) * inv[a];
        if (ta > tb) {
            const double s = ta;
            ta = tb;
            tb = s;
        }
        if (ta > tin)
            tin = ta;
        if (tb < tout)
            tout = tb;
    }
    *t_in = tin;
    *t_out = tout;
    return true;
}

#endif
