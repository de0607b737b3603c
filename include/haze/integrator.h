/* haze/integrator.h: integrating one ray through a volume.
 *
 * A volume (a density grid, its material and what the model reads besides) and integration options
 * are prepared once per render into a haze_integrator; each ray then gets a haze_ray_result: its
 * premultiplied radiance, alpha, transmittance, optical depth and the t of its Z. The estimators
 * (march, exact, reference, ratio), the traversals and the shadow rays are described, with their
 * mathematics, in docs/estimators.md.
 *
 * Thread-safe: a prepared integrator is read-only, and each ray's state is on the caller's stack.
 */
#ifndef HAZE_INTEGRATOR_H
#define HAZE_INTEGRATOR_H

#include <stdbool.h>
#include <stdint.h>

#include "haze/deep.h"

#include "haze/camera.h"
#include "haze/light.h"
#include "haze/material.h"
#include "haze/sampler.h"
#include "haze/surface.h"
#include "haze/tree.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum haze_traversal { HAZE_TRAVERSAL_SPARSE = 0, HAZE_TRAVERSAL_DENSE } haze_traversal;

typedef enum haze_estimator {
    HAZE_ESTIMATOR_MARCH = 0,
    HAZE_ESTIMATOR_EXACT,
    HAZE_ESTIMATOR_RATIO,
    HAZE_ESTIMATOR_REFERENCE,
} haze_estimator;

typedef enum haze_compositing {
    HAZE_COMPOSITE_FRONT_TO_BACK = 0,
    HAZE_COMPOSITE_BACK_TO_FRONT, /* march only: intervals are recorded, then blended backwards */
} haze_compositing;

typedef struct haze_integrate_options {
    haze_traversal traversal;
    double step_voxels; /* march step, > 0 */
    haze_filter filter; /* reconstruction */
    double t_min;       /* early termination: stop once all channels' transmittance < t_min */
    double z_alpha;     /* Z is where accumulated alpha first reaches this (0, 1] */
    haze_estimator estimator;
    int reference_subdivisions; /* reference: quadrature pieces per cell (0: 8) */
    haze_compositing compositing;
    int shadow_estimator; /* 0: shadow rays use the primary's estimator; else 1 + a haze_estimator
                           * (e.g. march primaries with exact shadow transmittance) */
    double scatter_step_voxels; /* exact: the lights' spacing along the ray (0: every node) */
} haze_integrate_options;

#define HAZE_INTEGRATE_OPTIONS_DEFAULT                                                             \
    {                                                                                              \
        HAZE_TRAVERSAL_SPARSE, 0.5, HAZE_FILTER_TRILINEAR, 1e-4, 0.5, HAZE_ESTIMATOR_MARCH, 0,     \
            HAZE_COMPOSITE_FRONT_TO_BACK, 0, 0.0                                                   \
    }

/* Fills o's zero-means-default fields with what they mean: reference_subdivisions 0 -> 8,
 * shadow_estimator 0 -> 1 + o->estimator. The one place those defaults are decided. */
void haze_integrate_options_resolve(haze_integrate_options *o);

/* Name <-> value: parse returns the enum value, or -1 when name is unknown (or NULL); name returns
 * a static string ("unknown" for a value out of range). */
int haze_traversal_parse(const char *name); /* "sparse", "dense" */
const char *haze_traversal_name(haze_traversal t);
int haze_estimator_parse(const char *name); /* "march", "exact", "ratio", "reference" */
const char *haze_estimator_name(haze_estimator e);
int haze_compositing_parse(const char *name); /* "front_to_back", "back_to_front" */
const char *haze_compositing_name(haze_compositing c);

struct haze_transfer;
struct haze_blackbody_table;
struct haze_motion;

/* ---- Surfaces: an isosurface drawn opaque, alone or inside the fog (docs/surfaces.md) -------- */

typedef enum haze_shader {
    HAZE_SHADER_DIFFUSE = 0, /* Lambert: color / pi times the scene's lights, shadowed */
    HAZE_SHADER_MATTE,       /* color, unlit (a mask) */
    HAZE_SHADER_NORMAL,      /* color times (n + 1) / 2, the world normal */
    HAZE_SHADER_POSITION,    /* color times the world position in the grid's box, 0 to 1 */
} haze_shader;

/* "diffuse", "matte", "normal", "position": the value, or -1; the name, or "unknown". */
int haze_shader_parse(const char *name);
const char *haze_shader_name(haze_shader s);

/* An isosurface of a grid with its shading. The grid is borrowed. */
typedef struct haze_surface {
    const haze_tree *grid;
    double isovalue;
    haze_shader shader;
    double color[3];  /* reflectance (diffuse) or the color itself */
    double box_lo[3]; /* position: the world box mapped to 0..1 */
    double box_hi[3];
    /* grid's blocks classified against isovalue (surface_index.h): required, else no surface. */
    const struct haze_surface_index *index;
} haze_surface;

/* The shadow rays' march step when none is given: vdb_render's default. */
#define HAZE_SHADOW_STEP_VOXELS 3.0

/* Russian roulette of a render's marched shadow rays: once the estimate of a ray's transmittance
 * (the most transparent channel's, times the ray's weight) is below HAZE_SHADOW_ROULETTE_T, the
 * ray goes on with probability HAZE_SHADOW_ROULETTE_P, its weight divided by it, else it ends
 * with transmittance 0; again each time the estimate falls below the threshold. Unbiased (the
 * expected transmittance is exp(-tau) exactly), where a cutoff such as vdb_render's drops the
 * rest (docs/estimators.md). */
#define HAZE_SHADOW_ROULETTE_T 1e-3
#define HAZE_SHADOW_ROULETTE_P 0.5

/* A density grid with its material and what the model uses besides. All borrowed. */
typedef struct haze_volume {
    const haze_tree *density;
    const haze_tree *temperature; /* fire: NULL without (then no temperature is ever looked up) */
    const struct haze_blackbody_table *blackbody; /* fire: required with a temperature grid */
    const haze_tree *emission; /* emission grid: radiance per world unit = material.emission_scale
                                * * value * material.emission[c]; NULL without */
    const struct haze_transfer *transfer; /* HAZE_MODEL_TRANSFER_FUNCTION: required */
    haze_material material;
    const haze_light *lights; /* single_scatter; transfer_function shading directions */
    int light_count;
    double shadow_step_voxels; /* march step of shadow rays (0: HAZE_SHADOW_STEP_VOXELS) */
    /* Per light, a cached optical depth volume (light_cache.h) or NULL to trace shadow rays. The
     * array has light_count entries, or is NULL. */
    const struct haze_light_cache *const *light_cache;
    /* Per-voxel color: a vec3 grid as one tree per channel (all three or none). With an emitting
     * model it multiplies, per channel, what the medium sends out in proportion to its density:
     * the emission (material.emission) and the single-scattering albedo, at each sample (values
     * cleaned like density: NaN, infinite and negative count as 0). Extinction, shadows, fire and
     * the emission grid are unchanged. Looked up only where the density is non-zero. */
    const haze_tree *color[3];
    /* Per light, the extent map of a directional light (shadow_extent.h) or NULL: shadow rays end
     * where their column's data ends. The array has light_count entries, or is NULL. */
    const struct haze_shadow_extent *const *shadow_extent;
    /* An opaque isosurface, or NULL. With it, density may be NULL (a surface alone). Primary rays
     * end at it (the fog in front is composited over its shading) and shadow rays stop at it. */
    const haze_surface *surface;
    /* Motion blur (motion.h): each grid the material reads is sampled at x - v(x) t, t the ray's
     * time in the shutter; NULL (or a motion that does not move): no blur. */
    const struct haze_motion *motion;
    /* vdb_render's light gain (render.light_gain, --gain), non-physical, 0 for none: a shadow ray
     * weighs the density at s voxels from its start by 1 / (1 + light_gain s), so shadows thin
     * out with their length (docs/estimators.md). Ratio-tracked shadows do not take it. */
    double light_gain;
} haze_volume;

/* Whether the volume is lit: single_scatter with at least one light (then shadows are traced or
 * cached). */
bool haze_volume_scatters(const haze_volume *vol);

/* Work counters; plain sums, so per-thread copies add up to the same totals in any order. */
typedef struct haze_counters {
    uint64_t rays;
    uint64_t samples;             /* density reconstructions */
    uint64_t shadow_samples;      /* density reconstructions along shadow rays (0 without lights) */
    uint64_t nodes_visited;       /* blocks the DDA classified */
    uint64_t tile_intervals;      /* intervals integrated from tiles without sampling */
    uint64_t bad_samples;         /* samples that read a NaN, infinite or negative voxel (as 0) */
    uint64_t temperature_lookups; /* temperature reconstructions (0 without a temperature grid) */
    uint64_t light_cache_lookups; /* shadows read from a cached light volume */
    uint64_t tentative;           /* ratio: tentative collisions drawn */
    uint64_t emission_lookups;    /* emission grid reconstructions (0 without one) */
    uint64_t culled_rays;   /* of rays: primary rays render's screen coverage showed to miss every
                             * field box, so they were not traced (they see nothing) */
    uint64_t color_lookups; /* color grid reconstructions, all three channels (0 without one) */
    uint64_t shadow_rays;   /* shadow rays traced (also those that build a light cache) */
    uint64_t illustrated_samples; /* samples the illustration effects changed (0 without them) */
    uint64_t surface_cells; /* cells where a ray's cubic was solved for the surface (0 without) */
    /* The light caches haze_render built: their voxels and build time in nanoseconds. */
    uint64_t light_cache_voxels;
    uint64_t light_cache_build_ns;
} haze_counters;

void haze_counters_add(haze_counters *sum, const haze_counters *c);

/* What a primary ray found on the surface: where (hit, when found) and the shader's radiance
 * there, before the fog in front of it (rgb of the result has that fog composited over it). */
typedef struct haze_ray_surface {
    bool found;
    haze_surface_hit hit;
    float rgb[3];
} haze_ray_surface;

typedef struct haze_ray_result {
    float rgb[3];             /* premultiplied radiance */
    float alpha;              /* 1 - mean transmittance */
    float transmittance[3];   /* per channel */
    double optical_depth[3];  /* per channel, -ln of the transmittance, in double */
    double t_z;               /* t where alpha first reached z_alpha; < 0 when it never did */
    haze_ray_surface surface; /* found false without a surface, or when the ray missed it */
} haze_ray_result;

/* A volume as one kind of ray integrates it: the volume (copied; the grids it points to stay
 * borrowed), the options with their defaults resolved, and the constants derived from both, so that
 * no ray re-derives them. Made by haze_medium_init or haze_integrator_init; read-only after. */
typedef struct haze_medium {
    haze_volume vol;
    haze_integrate_options opts; /* resolved (haze_integrate_options_resolve) */
    int subdivisions;            /* quadrature pieces per cell: reference's, else 1 */
    double k_sigma[3];           /* sigma * absorption[c]: extinction per unit density */
    double k_max;                /* max over channels of k_sigma */
    double emit_over_absorb[3];  /* emission[c] / absorption[c] (0 where absorption is 0) */
    double emit_sigma[3];        /* sigma * emission[c]: emission per unit density, A == 0 */
    double tau_stop;             /* -ln(t_min): optical depth at which a ray stops */
    double scatter_step_voxels;  /* exact with lights: the light lattice's spacing (0: none) */
    bool emits;                  /* emission proportional to density */
    bool density_emits;          /* emits, and some channel's emission is > 0 */
    bool scatters;               /* single_scatter with lights */
    bool fire;                   /* emission from the temperature grid */
    bool emission_grid;          /* emission from an emission grid */
    bool grid_emits;             /* fire or emission_grid: emission where density may be 0 */
    bool tint;                   /* a color grid multiplies the density's emission and albedo */
    bool classify;               /* transfer function model */
    bool shade;                  /* classify with Blinn-Phong shading */
    bool varying;                /* properties vary inside a constant-density tile */
    bool tau_only;               /* a shadow ray that sums tau alone (T = exp(-tau) at the end) */
    bool in_range;               /* samples within HAZE_SAMPLE_INDEX_LIMIT: no range check */
    bool back_to_front;          /* march composited back to front */
    /* Illustration (classify with an effect on): whether it reads the gradient, and the voxel
     * length in world units (cube root of the voxel's volume) that puts gradients per voxel. */
    bool illustrate;
    bool illustrate_gradient;
    bool illustrate_empty; /* halos: samples of zero opacity may get some */
    double voxel_length;
    /* A layer's render (haze_integrator_init_layer): sources left out of the radiance, with
     * every other step of the ray as in the beauty (docs/aovs.md). Both 0 for the beauty. */
    bool emission_off;   /* the medium's own light: emission, fire, emission grid, transfer color */
    uint32_t lights_off; /* bit i: light i's in-scattered light */
    /* Motion blur: the volume's motion when it moves (else NULL: every read unblurred), and the
     * time its rays see, in seconds from the frame's (set per ray by haze_integrator_at). */
    const struct haze_motion *motion;
    double time_s;
    /* Shadow rays of a render traced by march: Russian roulette (HAZE_SHADOW_ROULETTE_T) from the
     * optical depth roulette_tau = -ln(HAZE_SHADOW_ROULETTE_T) of the weighted estimate on.
     * Set by haze_integrator_init, so a light cache's shadow rays stay deterministic. */
    bool roulette;
    double roulette_tau;
    /* The density sample kernels (sample_kernels.h), chosen for the CPU once per render, and
     * whether the march may use them (trilinear samples known to be in range). */
    const struct haze_sample_kernels *kernels;
    bool batch_density;
} haze_medium;

/* Prepares the medium of primary rays (shadow false) or of shadow rays (shadow true: vol and opts
 * as haze_shadow_setup makes them). vol is copied; its grids stay the caller's. */
void haze_medium_init(haze_medium *m, const haze_volume *vol, const haze_integrate_options *opts,
                      bool shadow);

/* What a render integrates with: the primary rays' medium and that of their shadow rays. */
typedef struct haze_integrator {
    haze_medium primary;
    haze_medium shadow;
} haze_integrator;

/* Prepares the integrator of vol with opts, once per render. vol's grids are borrowed. */
void haze_integrator_init(haze_integrator *in, const haze_volume *vol,
                          const haze_integrate_options *opts);

/* haze_integrator_init for one AOV layer: the radiance holds only the emission (when emission)
 * and the in-scattered light of the lights whose bit is set in lights; extinction, shadow rays,
 * samples and random numbers stay those of the beauty, so that the layers of a partition of the
 * sources add up to the beauty. */
void haze_integrator_init_layer(haze_integrator *in, const haze_volume *vol,
                                const haze_integrate_options *opts, bool emission, uint32_t lights);

/* out = in with its rays at shutter time time_s (seconds from the frame's time): a blurred render
 * integrates each ray through such a copy, made on the caller's stack. */
void haze_integrator_at(const haze_integrator *in, double time_s, haze_integrator *out);

/* Integrates the world-space ray (origin, unit dir) over t in [t0, t1] with march step jitter u
 * in [0, 1) (which also seeds the ratio estimator's random numbers). Never produces NaN or
 * infinity. counters may be NULL. */
void haze_integrator_ray(const haze_integrator *in, const haze_ray *ray, double t0, double t1,
                         double u, haze_ray_result *out, haze_counters *counters);

/* haze_integrator_ray for a primary ray that meets no straddling block of the surface's block grid
 * before t_skip (haze_surface_depth_bound): its walk over the grid starts there. The same result,
 * bit for bit. */
void haze_integrator_ray_from(const haze_integrator *in, const haze_ray *ray, double t0, double t1,
                              double t_skip, double u, haze_ray_result *out,
                              haze_counters *counters);

/* haze_integrator_ray with its own Z threshold: t_z is where alpha first reaches z_alpha
 * instead of the options' z_alpha (the AOV depths). */
void haze_integrator_ray_z(const haze_integrator *in, const haze_ray *ray, double t0, double t1,
                           double u, double z_alpha, haze_ray_result *out, haze_counters *counters);

/* haze_integrator_ray that also appends the ray's deep samples to samples: z and z_back in t,
 * premultiplied color, each sample's own alpha; each adds at most alpha_step to the pixel's
 * opacity (its alpha times the transmittance in front of it; docs/deep.md). For the
 * march, exact and reference estimators (ratio's roulette raises transmittance). */
void haze_integrator_ray_deep(const haze_integrator *in, const haze_ray *ray, double t0, double t1,
                              double u, double alpha_step, haze_deep_samples *samples,
                              haze_ray_result *out, haze_counters *counters);

/* haze_integrator_ray that also appends the stretches it composites to log (haze_deep_build
 * merges them into samples, with haze_deep_surface_of(out) for a surface the ray ends on). */
void haze_integrator_ray_log(const haze_integrator *in, const haze_ray *ray, double t0, double t1,
                             double u, haze_deep_log *log, haze_ray_result *out,
                             haze_counters *counters);

/* The opaque surface a ray's result ended on, as haze_deep_build takes it. */
haze_deep_surface haze_deep_surface_of(const haze_ray_result *r);

/* haze_integrator_ray for a single ray: prepares vol and opts, then integrates. */
void haze_integrate_ray(const haze_volume *vol, const haze_integrate_options *opts,
                        const haze_ray *ray, double t0, double t1, double u, haze_ray_result *out,
                        haze_counters *counters);

/* A shadow ray through a shadow medium (haze_medium_init with shadow true): the same transmittance
 * and optical depth as a primary ray gives (rgb 0), but with the march and exact estimators only
 * the optical depth is summed along the way (no per-step exponentials, no Z: t_z < 0).
 * t_field_end (HUGE_VAL: unknown) is where the caller knows the field is 0 from on; the ray ends
 * there, moved out to the march's next step boundary so that its steps and samples are those of
 * the whole ray: the result is the same, without the walk through the empty tail. */
void haze_medium_shadow_ray(const haze_medium *shadow, const haze_ray *ray, double t0, double t1,
                            double t_field_end, double u, haze_ray_result *out,
                            haze_counters *counters);

/* haze_medium_shadow_ray starting from a tree position: start (NULL: none) is an accessor of the
 * shadow medium's density tree that last looked near the ray's origin (the primary ray's, at the
 * sample the light is evaluated for); the shadow ray's lookups begin from its cached leaf, lower
 * and upper nodes instead of descending from the root. The same result, bit for bit. */
void haze_medium_shadow_ray_from(const haze_medium *shadow, const haze_ray *ray, double t0,
                                 double t1, double t_field_end, double u,
                                 const haze_accessor *start, haze_ray_result *out,
                                 haze_counters *counters);

/* haze_medium_shadow_ray for a single ray, from a volume and options from haze_shadow_setup. */
void haze_integrate_shadow_ray(const haze_volume *shadow, const haze_integrate_options *so,
                               const haze_ray *ray, double t0, double t1, double t_field_end,
                               double u, haze_ray_result *out, haze_counters *counters);

/* The volume and options a shadow ray integrates with, for traced and cached shadows alike: vol's
 * density under the absorption model (no lights, color, emission grids or light cache), the shadow
 * step (3 voxels when 0), t_min 1e-9, front to back, opts' shadow estimator (reference as exact).
 */
void haze_shadow_setup(const haze_volume *vol, const haze_integrate_options *opts,
                       haze_volume *shadow, haze_integrate_options *so);

#ifdef __cplusplus
}
#endif
#endif
