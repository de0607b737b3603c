/* The integrator's private state, shared by the estimators (integrator.c: set-up, optical
 * properties, compositing, spans, lights and `march`; estimator_exact.c: `exact` and `reference`;
 * estimator_ratio.c: `ratio`). Not installed: nothing outside src/ sees it. */
#ifndef HAZE_INTEGRATOR_IMPL_H
#define HAZE_INTEGRATOR_IMPL_H

#include <float.h>
#include <stdbool.h>
#include <stdint.h>

#include "haze/hdda.h"
#include "haze/integrator.h"

/* What the medium does over a short stretch where it is taken as constant: extinction k per world
 * unit, a source q per unit extinction (emission over absorption, albedo times in-scattered light,
 * a transfer function's shaded color) and a source j0 per world unit that needs no extinction
 * (fire's emission from temperature, emission in a channel that does not absorb). Over a length
 * len from transmittance T the stretch adds T (q (1 - e^{-k len}) + j0 (1 - e^{-k len}) / k). */
typedef struct haze_props {
    double k[3];
    double q[3];
    double j0[3];
} haze_props;

/* Spans of the volume along the ray: the density tree's, merged with the temperature and emission
 * trees' when the scene has them (emission is where any of them has data). */
typedef struct haze_span_stream {
    haze_hdda it[3];
    int n;
    int density; /* index of the density tree's iterator, -1 when the ray misses it */
    haze_span cur[3];
    bool live[3]; /* cur[i] is a span not yet used up */
    double t, t_end;
} haze_span_stream;

/* A primary ray's shadow-ray set-up (haze_shadow_setup), made on its first shadow ray. */
typedef struct haze_shadow_ctx {
    bool ready;
    haze_volume vol;
    haze_integrate_options opts;
} haze_shadow_ctx;

/* A scatter-step lattice point (exact with scatter_step_voxels): per light, the radiance times
 * the phase before the shadow, and the shadow's optical depth. */
#define HAZE_LATTICE_LIGHTS 8
typedef struct haze_lattice_point {
    double L0[HAZE_LATTICE_LIGHTS][3];
    double tau[HAZE_LATTICE_LIGHTS][3];
} haze_lattice_point;

typedef struct haze_rs {
    const haze_volume *vol;
    const haze_integrate_options *opts;
    haze_accessor acc;      /* density */
    haze_accessor temp_acc; /* temperature */
    haze_iray ray;          /* density index space, t in world units */
    haze_iray temp_ray;     /* temperature index space */
    haze_accessor emit_acc; /* emission grid */
    haze_iray emit_ray;
    haze_accessor color_acc[3]; /* color grid, per channel */
    haze_iray color_ray[3];
    haze_ray ray_ws;     /* the world ray */
    double t_in, t_out;  /* clipped range (union of the volume's trees) */
    double dt, u;        /* march step (world units) and lattice jitter */
    double voxels_per_t; /* voxels crossed per world unit along the ray */
    double k_sigma[3];   /* sigma * absorption[c]: extinction per unit density */
    double k_max;        /* max over channels of k_sigma */
    double emit_over_absorb[3];
    double emit_sigma[3]; /* sigma * E where A == 0 */
    bool emits;           /* emission proportional to density */
    bool density_emits;   /* emits, and some channel's emission is > 0 */
    bool scatters;        /* single_scatter with lights */
    bool fire;            /* emission from the temperature grid */
    bool emission_grid;   /* emission from an emission grid */
    bool grid_emits;      /* fire or emission_grid: emission where density may be 0 */
    bool tint;            /* a color grid multiplies the density's emission and albedo */
    bool classify;        /* transfer function model */
    bool shade;           /* classify with Blinn-Phong shading */
    bool varying;         /* properties vary inside a constant-density tile (scatter, tint) */
    bool tau_only;        /* a shadow ray: sum tau alone; T = exp(-tau) once at the end */
    double tau[3];        /* optical depth so far */
    double T[3];          /* exp(-tau) */
    double rgb[3];
    double tau_stop; /* -ln(t_min) */
    bool in_range;   /* sample points within +-2^30: skip the sampler's range check */
    bool done;
    bool z_found;
    double t_z;
    /* exact with a scatter step: the lights' base lattice spacing (world units, 0: none) and the
     * two lattice points around the last node, at lattice_t (when lattice_ok), their values in
     * lattice (last, so that set-up need not clear it). */
    double ds;
    bool lattice_ok;
    double lattice_t[2];
    uint64_t rng;            /* ratio: the ray's random stream */
    haze_shadow_ctx *shadow; /* traced shadows' set-up, or NULL (a shadow ray itself) */
    haze_counters *c;
    haze_lattice_point lattice[2];
} haze_rs;

/* ---- integrator.c, for the estimators ---------------------------------------------------- */

/* NaN, infinite and negative voxel values count as 0 (material.h). */
static inline double haze_clean(float v)
{
    return v > 0.0f && v <= FLT_MAX ? (double)v : 0.0;
}

/* Cleans a cell's 8 corners in place (the policy of haze_clean); true when any needed it. One
 * test covers the common case. */
static inline bool haze_clean_corners(float c[8])
{
    bool ok = true;
    for (int n = 0; n < 8; ++n)
        ok &= c[n] >= 0.0f && c[n] <= FLT_MAX;
    if (ok)
        return false;
    for (int n = 0; n < 8; ++n)
        if (!(c[n] >= 0.0f && c[n] <= FLT_MAX))
            c[n] = 0.0f;
    return true;
}

/* Trilinear interpolation in double of 8 corners ordered c[dx*4 + dy*2 + dz] (sampler.h). */
static inline double haze_trilerp_d(const float c[8], double u, double v, double w)
{
    const double d0 = c[0], d1 = c[1], d2 = c[2], d3 = c[3], d4 = c[4], d5 = c[5], d6 = c[6],
                 d7 = c[7];
    const double c00 = d0 + (d1 - d0) * w, c01 = d2 + (d3 - d2) * w;
    const double c10 = d4 + (d5 - d4) * w, c11 = d6 + (d7 - d6) * w;
    const double c0 = c00 + (c01 - c00) * v, c1 = c10 + (c11 - c10) * v;
    return c0 + (c1 - c0) * u;
}

/* Cleaned density at t with the configured filter; counted. */
double haze_rs_density(haze_rs *m, double t);

/* Optical properties at t for density d (cleaned): haze_rs_constant plus haze_rs_scatter (into q)
 * plus haze_rs_grid_emission (into j0), or the transfer function and shading when it classifies. */
void haze_rs_props(haze_rs *m, double t, double d, haze_props *p);

/* The parts of the physical models' properties that depend on density alone: extinction and
 * emission proportional to density. */
void haze_rs_constant(const haze_rs *m, double d, haze_props *p);

/* In-scattered radiance per unit extinction at t (albedo times the lights through shadow rays);
 * 0 unless the model scatters and d > 0. */
void haze_rs_scatter(haze_rs *m, double t, double d, double qs[3]);

/* In-scattered radiance per unit extinction at t whatever the density there (single_scatter with
 * lights; else 0): through the scatter lattice when the ray has one. */
void haze_rs_scatter_field(haze_rs *m, double t, double qs[3]);

/* Under the scatter lattice, its first point after t (HUGE_VAL when t is out of its range): the
 * light is smooth between lattice points, so quadrature pieces end there. */
double haze_rs_lattice_next(haze_rs *m, double t);

/* The color grid's three channels at t (cleaned); counted. */
void haze_rs_color(haze_rs *m, double t, double col[3]);

/* Multiplies the density's own sources in p (q and j0, before the grids' emission is added) by
 * the color at t, when the volume has a color grid and d > 0. */
void haze_rs_tint(haze_rs *m, double t, double d, haze_props *p);

/* Radiance per unit length from the emission and temperature grids at t; 0 without them. */
void haze_rs_grid_emission(haze_rs *m, double t, double jf[3]);

/* Composites constant properties over [ta, tb] and updates Z and early termination. */
void haze_rs_composite(haze_rs *m, const haze_props *p, double ta, double tb);

/* Adds radiance that the caller integrated itself (already weighted by transmittance). */
static inline void haze_rs_add(haze_rs *m, const double rgb[3])
{
    for (int c = 0; c < 3; ++c)
        m->rgb[c] += rgb[c];
}

/* Attenuates by optical depth dtau[c] over [ta, tb] (Z assumes tau grows linearly inside). */
void haze_rs_attenuate(haze_rs *m, const double dtau[3], double ta, double tb);

bool haze_span_next(haze_span_stream *s, haze_span *out);

/* Points the density accessor at the leaf a DATA span starts in (the DDA found it already). */
void haze_rs_hint(haze_rs *m, const haze_span *s);

/* Shadow transmittance T from world point p toward the light along unit dir over [0, dist], and
 * its optical depth tau when tau is not NULL. */
void haze_rs_shadow(haze_rs *m, int light, const double p[3], const double dir[3], double dist,
                    double T[3], double tau[3]);

/* splitmix64 step: a uniform double in [0, 1). */
static inline double haze_rs_uniform(haze_rs *m)
{
    uint64_t x = (m->rng += 0x9e3779b97f4a7c15ull);
    x ^= x >> 30;
    x *= 0xbf58476d1ce4e5b9ull;
    x ^= x >> 27;
    x *= 0x94d049bb133111ebull;
    x ^= x >> 31;
    return (double)(x >> 11) * (1.0 / 9007199254740992.0);
}

/* ---- the estimators ------------------------------------------------------------------------ */

void haze_estimate_exact(haze_rs *m, haze_span_stream *s, int subdivisions);
void haze_estimate_ratio(haze_rs *m, haze_span_stream *s);

/* The exact estimator over one DATA span (the ratio estimator's fallback). */
void haze_exact_span(haze_rs *m, double ta, double tb);

#endif
