/* The exact estimator's shadow rays: the optical depth of the trilinear field cell by cell, by
 * Simpson's rule (exact for the cubic it is along a ray), in one loop that keeps the ray's sums
 * in registers. The same operations in the same order as exact.c's general cell (its corners, its
 * three field values, haze_ray_attenuate's per-unit-length extinction), so both give the same
 * bits; this one only leaves out what a shadow ray never needs (sources, deep records, blur).
 * See docs/estimators.md. */
#include "cell_walk.h"
#include "estimators.h"

#include <string.h>

/* haze_trilerp_d on corners already in double: the same lerps. */
static inline double trilerp(const double c[8], double u, double v, double w)
{
    const double c00 = c[0] + (c[1] - c[0]) * w, c01 = c[2] + (c[3] - c[2]) * w;
    const double c10 = c[4] + (c[5] - c[4]) * w, c11 = c[6] + (c[7] - c[6]) * w;
    const double c0 = c00 + (c01 - c00) * v, c1 = c10 + (c11 - c10) * v;
    return c0 + (c1 - c0) * u;
}

/* The field at two points of the cell, lane by lane the very operations of trilerp (two lanes of
 * one vector where the compiler has them: half the instructions, the same bits). */
#if defined(__GNUC__)
typedef double pair __attribute__((vector_size(16)));
static inline void trilerp2(const double c[8], const double b[3], const double d[3], double t0,
                            double t1, double *f0, double *f1)
{
    const pair t = {t0, t1};
    const pair u = b[0] + t * d[0], v = b[1] + t * d[1], w = b[2] + t * d[2];
    const pair c00 = c[0] + (c[1] - c[0]) * w, c01 = c[2] + (c[3] - c[2]) * w;
    const pair c10 = c[4] + (c[5] - c[4]) * w, c11 = c[6] + (c[7] - c[6]) * w;
    const pair c0 = c00 + (c01 - c00) * v, c1 = c10 + (c11 - c10) * v;
    const pair r = c0 + (c1 - c0) * u;
    *f0 = r[0];
    *f1 = r[1];
}
#else
static inline void trilerp2(const double c[8], const double b[3], const double d[3], double t0,
                            double t1, double *f0, double *f1)
{
    *f0 = trilerp(c, b[0] + t0 * d[0], b[1] + t0 * d[1], b[2] + t0 * d[2]);
    *f1 = trilerp(c, b[0] + t1 * d[0], b[1] + t1 * d[1], b[2] + t1 * d[2]);
}
#endif

/* Whether the 8 corners are all finite and >= 0, read from their bits (then *any says whether one
 * is > 0): the sign bit is set for negative values and -0, and adding one to the exponent carries
 * into it for infinities and NaN. False sends the cell to haze_clean_corners' own test (which
 * also lets -0 through). One branch-free pass instead of 16 compares. */
static inline bool corners_plain(const float c[8], bool *any)
{
    uint32_t flag = 0, nonzero = 0;
    for (int n = 0; n < 8; ++n) {
        uint32_t u;
        memcpy(&u, &c[n], sizeof u);
        flag |= u | (u + 0x00800000u);
        nonzero |= u;
    }
    *any = nonzero != 0;
    return (flag & 0x80000000u) == 0;
}

void haze_exact_tau_cells(haze_ray_state *rs, double ta, double tb)
{
    const haze_medium *md = rs->medium;
    const double *o = rs->grid.density.ray.origin, *d = rs->grid.density.ray.dir;
    haze_cell_walk w;
    if (!haze_cell_walk_init(&w, o, d, ta))
        return; /* beyond int32's index space: the field is 0 there */
    const double bound = 3.0 * ((tb - ta) * rs->voxels_per_t + 4.0);
    const double *ks = md->k_sigma;
    /* Grey extinction on a grey ray (the common case): one channel computed, copied to all. */
    const bool grey = ks[0] == ks[1] && ks[1] == ks[2] && rs->sum.tau[0] == rs->sum.tau[1] &&
                      rs->sum.tau[1] == rs->sum.tau[2];
    double tau[3] = {rs->sum.tau[0], rs->sum.tau[1], rs->sum.tau[2]};
    const double tau_stop = md->tau_stop;
    bool done = false;
    double t_f = (double)NAN, f = 0.0; /* the field where the last cell ended, carried */
    uint64_t samples = 0, bad = 0;
    haze_accessor *acc = &rs->grid.density.acc;
    double t = ta;
    for (double n = 0.0; t < tb && !done && n < bound; n += 1.0) {
        const int axis = haze_cell_walk_axis(&w);
        const double te = w.t_next[axis] < tb ? w.t_next[axis] : tb;
        if (te > t) {
            float c[8];
            haze_sample_cell(acc, w.ijk[0], w.ijk[1], w.ijk[2], c);
            samples++;
            bool any;
            if (!corners_plain(c, &any)) {
                if (haze_clean_corners(c))
                    bad++;
                any = false;
                for (int q = 0; q < 8; ++q)
                    any |= c[q] > 0.0f;
            }
            if (!any) {
                t_f = te; /* every corner 0: so is the field on the far face */
                f = 0.0;
            } else {
                double cd[8];
                for (int q = 0; q < 8; ++q)
                    cd[q] = (double)c[q];
                const double b[3] = {o[0] - (double)w.ijk[0], o[1] - (double)w.ijk[1],
                                     o[2] - (double)w.ijk[2]};
                const double tm = 0.5 * (t + te);
                const double fa =
                    t_f == t ? f : trilerp(cd, b[0] + t * d[0], b[1] + t * d[1], b[2] + t * d[2]);
                double fb, fm;
                trilerp2(cd, b, d, te, tm, &fb, &fm);
                t_f = te;
                f = fb;
                const double D = (te - t) / 6.0 * (fa + 4.0 * fm + fb);
                /* haze_ray_attenuate's arithmetic: extinction per unit length, times the length. */
                const double len = te - t;
                double least;
                if (grey) {
                    tau[0] += ks[0] * D / len * len;
                    least = tau[0];
                } else {
                    least = HUGE_VAL;
                    for (int ch = 0; ch < 3; ++ch) {
                        tau[ch] += ks[ch] * D / len * len;
                        least = tau[ch] < least ? tau[ch] : least;
                    }
                }
                done = least >= tau_stop;
            }
            t = te;
        }
        if (w.t_next[axis] >= tb)
            break;
        haze_cell_walk_step(&w, o, d, axis);
    }
    if (grey)
        tau[1] = tau[2] = tau[0];
    for (int ch = 0; ch < 3; ++ch)
        rs->sum.tau[ch] = tau[ch];
    rs->sum.done = rs->sum.done || done;
    rs->c->samples += samples;
    rs->c->bad_samples += bad;
}
