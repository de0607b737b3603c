/* The state of one ray being integrated, and the small types every part of the integrator shares.
 * The bottom of src/integrator/: it includes only public headers. Not installed. */
#ifndef HAZE_INTEGRATOR_RAY_STATE_H
#define HAZE_INTEGRATOR_RAY_STATE_H

#include <float.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "haze/deep.h"
#include "haze/hdda.h"
#include "haze/integrator.h"
#include "splitmix64.h"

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

/* A blurred ray's motion (blur.h): its time and the velocity along it, cached at the last t read,
 * since every grid sampled at one t moves by the same world displacement. */
typedef struct haze_ray_blur {
    const struct haze_motion *motion;
    double time_s;             /* seconds from the frame's time */
    haze_accessor vel[3];      /* the velocity's components */
    haze_iray vel_ray;         /* the ray in the velocity's index space */
    double t_last;             /* where displacement_ws was taken (NaN: nowhere yet) */
    double displacement_ws[3]; /* -v(x(t_last)) time_s, world units */
} haze_ray_blur;

/* A grid read along the ray: its accessor and the ray in the grid's index space (t stays in world
 * units); blur, when not NULL, moves every read back along the velocity. */
typedef struct haze_grid_ray {
    haze_accessor acc;
    haze_iray ray;
    haze_ray_blur *blur;
} haze_grid_ray;

/* The grids a ray reads; each but density is set up only when the medium reads it. */
typedef struct haze_ray_grids {
    haze_grid_ray density;
    haze_grid_ray temperature;
    haze_grid_ray emission;
    haze_grid_ray color[3]; /* one tree per channel */
} haze_ray_grids;

/* What the ray has gathered so far. */
typedef struct haze_ray_sums {
    double tau[3]; /* optical depth (ratio: -ln of its weights) */
    double T[3];   /* transmittance: exp(-tau) (ratio: the ratio-tracking weights) */
    double rgb[3]; /* premultiplied radiance */
    bool done;     /* every channel is opaque (or roulette ended the ray) */
    bool z_found;  /* alpha reached z_alpha, at t_z */
    double t_z;
    uint64_t rng; /* ratio and its shadow rays: the ray's splitmix64 stream; shadow roulette's */
    double log_weight; /* shadow roulette: ln of the survivor's weight (T = weight e^-tau) */
    bool killed;       /* shadow roulette ended the ray: its transmittance is 0 */
} haze_ray_sums;

/* The light lattice of exact with a scatter step: points spaced about ds apart along the ray
 * where the lights are evaluated (through their shadow rays), interpolated between. */
#define HAZE_LIGHT_LATTICE_LIGHTS 8
typedef struct haze_light_point {
    double L0[HAZE_LIGHT_LATTICE_LIGHTS][3];  /* per light: radiance times phase, unshadowed */
    double tau[HAZE_LIGHT_LATTICE_LIGHTS][3]; /* per light: the shadow's optical depth */
} haze_light_point;

typedef struct haze_light_lattice {
    double ds; /* base spacing in world units; 0: no lattice */
    bool ok;   /* t and point hold the two points around the last node */
    double t[2];
    haze_light_point point[2]; /* last, so that set-up need not clear it */
} haze_light_lattice;

/* Back-to-front compositing: each composited stretch recorded front to back, blended backwards
 * once the ray is done. */
typedef struct haze_stretch {
    double src[3]; /* what it emits toward the eye */
    double att[3]; /* what it lets through */
} haze_stretch;

typedef struct haze_recorder {
    haze_stretch *items;
    size_t count, cap;
    bool failed; /* out of memory: fall back to front-to-back for the rest */
    haze_stretch local[64];
} haze_recorder;

/* A ray's deep record (deep_record.h): its log of stretches, what has been added since the last
 * mark, and the mean transmittance there. */
typedef struct haze_deep_record {
    haze_deep_log *log;
    double pending[3]; /* radiance added since the last mark */
    double Tm_mark;    /* mean transmittance at the last mark */
} haze_deep_record;

/* Integrates a shadow ray through a shadow medium (haze_medium_shadow_ray, handed to the ray by
 * integrate.c, so that the lights below it do not call back up into it; see lights.c). */
typedef void (*haze_shadow_ray_fn)(const haze_medium *shadow, const haze_ray *ray, double t0,
                                   double t1, double t_field_end, double u, haze_ray_result *out,
                                   haze_counters *counters);

/* The same from a tree position (haze_medium_shadow_ray_from): the primary ray's density
 * accessor, whose cached nodes are where the shadow ray starts. */
typedef void (*haze_shadow_ray_from_fn)(const haze_medium *shadow, const haze_ray *ray, double t0,
                                        double t1, double t_field_end, double u,
                                        const haze_accessor *start, haze_ray_result *out,
                                        haze_counters *counters);

enum { HAZE_RAY_CACHE_ACCESSORS = 8 };

/* One ray being integrated: made on integrate.c's stack for each ray (a shadow ray gets its own)
 * and gone when the ray's result is written. The medium is the render's, shared read-only by
 * every ray; the rest is the ray's own. */
typedef struct haze_ray_state {
    const haze_medium *medium; /* per render: volume, options and their constants */
    const haze_medium *shadow; /* per render: the medium of shadow rays; NULL in a shadow ray */
    haze_shadow_ray_from_fn trace_shadow; /* how to integrate one of them; NULL in a shadow ray */
    haze_counters *c;
    /* The ray's geometry. */
    haze_ray ray_ws;     /* the world ray */
    double t_in, t_out;  /* clipped range (union of the volume's trees) */
    double dt, u;        /* march step (world units) and its jitter */
    double voxels_per_t; /* voxels crossed per world unit along the ray */
    double z_alpha;      /* the alpha at which Z is taken */
    haze_ray_grids grid;
    haze_ray_sums sum;
    haze_recorder *recorder;          /* back-to-front: the ray's record; NULL front to back */
    haze_deep_record *deep;           /* deep output: the ray's samples; NULL without */
    haze_ray_blur blur;               /* motion blur: the grids' blur points here */
    uint32_t cache_ready;             /* bit l: cache_acc[l] is initialized */
    haze_light_lattice light_lattice; /* not cleared: its points */
    /* Light cache lookups of the first lights: one accessor each, made on the ray's first lookup,
     * so that later lookups start where the last one looked (not cleared). */
    haze_accessor cache_acc[HAZE_RAY_CACHE_ACCESSORS];
} haze_ray_state;

/* NaN, infinite and negative voxel values count as 0 (material.h). */
static inline double haze_clean(float v)
{
    return v > 0.0f && v <= FLT_MAX ? (double)v : 0.0;
}

/* The ray's next uniform double in [0, 1). */
static inline double haze_ray_uniform(haze_ray_state *rs)
{
    return haze_unit_double(haze_splitmix64_next(&rs->sum.rng));
}

#endif
