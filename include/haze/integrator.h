/* haze/integrator.h: integrating one ray through a volume.
 *
 * The ray is world space (unit direction, t in world units); it is moved into the grid's index
 * space through the full affine map, so t stays a world distance and a step of s voxels is
 * s / |M^-1 d| in t: the same number of voxels in every direction. Every estimator walks the same
 * hierarchical DDA spans (sparse traversal): EMPTY spans are skipped, TILE spans (one constant
 * value) are integrated analytically, DATA spans are where the estimators differ.
 *
 * `march` cuts the clipped ray [t_in, t_out] into a lattice of intervals of one step,
 * [t_in + k dt, t_in + (k+1) dt) (the last one clipped to t_out), and gives each interval a
 * constant density: the sample at t_in + (k + u) dt, u the per-ray jitter in [0, 1) (inside the
 * clipped last interval, at the same fraction of it). Each interval is composited exactly for
 * its constant properties: T *= exp(-tau), emission E/A * T (1 - exp(-tau)) with expm1. An
 * interval inside TILE spans of one value uses that value without sampling; dense traversal
 * samples every interval. The two see the same densities, so their images agree to float
 * rounding. Midpoint-like quadrature: the error of the optical depth falls as step^2 (README).
 *
 * `exact` walks the voxel cells the ray crosses inside DATA spans: the trilinear field along the
 * ray is a cubic in t there, so Simpson's rule on the cell segment gives its optical depth
 * exactly; emission proportional to density then has the closed form E/A T (1 - e^-tau), and
 * in-scattering and fire are integrated per cell by 2-point Gauss-Legendre with the exact in-cell
 * transmittance at the nodes (cells thicker than 1/2 in optical depth are split first). No step
 * size, unless scatter_step_voxels > 0: then the in-scattered light (the lights through their
 * shadow rays) is evaluated only on a lattice of that spacing along the ray, t_in + (k + u) ds,
 * and interpolated linearly to the nodes, while the optical depth, the transmittance and the
 * density weighting the source stay exact per cell: alpha is unchanged, and the error is that of
 * interpolating a shadowed light field that is much smoother than the density (O(ds^2)), for
 * one set of shadow rays per ds instead of per node. `reference` is `exact` with every cell split
 * into `reference_subdivisions` pieces for a 3-point rule, and exact shadow rays: the ground truth
 * the benchmarks compare against.
 *
 * `ratio` is unbiased: tentative collisions are drawn per span with the span's majorant (the
 * haze tree's max over the block, times the largest channel's extinction); transmittance is
 * estimated by ratio tracking, emission by the ratio-weighted sum at every tentative point,
 * in-scattering by delta tracking (one real collision per ray, spectral weights for colored
 * media) with a ratio-tracked shadow ray; constant tiles are exact. Unbiased for any jitter;
 * samples per pixel are the cost knob. u seeds its random stream.
 *
 * Optical depth is summed per channel in double; the ray stops once every channel's transmittance
 * is below t_min (ratio: Russian roulette instead, so it stays unbiased).
 *
 * single_scatter adds albedo * L_in per unit extinction, with L_in the lights' radiance at the
 * point through a shadow ray (the same traversal, absorption only, the same estimator (march at
 * its own step, ending where a directional light's extent map says the data ends,
 * shadow_extent.h), or a lookup in a cached per-light optical depth volume, light_cache.h) times
 * the Henyey-Greenstein phase.
 *
 * Thread-safe: all state is on the caller's stack. */
#ifndef HAZE_INTEGRATOR_H
#define HAZE_INTEGRATOR_H

#include <stdbool.h>
#include <stdint.h>

#include "haze/camera.h"
#include "haze/light.h"
#include "haze/material.h"
#include "haze/sampler.h"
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
    double shadow_step_voxels; /* march step of shadow rays (0: 3 voxels, vdb_render's default) */
    /* Per light, a cached optical depth volume (light_cache.h) or NULL to trace shadow rays. The
     * array has light_count entries, or is NULL. */
    const haze_tree *const *light_cache;
    /* Per-voxel color: a vec3 grid as one tree per channel (all three or none). With an emitting
     * model it multiplies, per channel, what the medium sends out in proportion to its density:
     * the emission (material.emission) and the single-scattering albedo, at each sample (values
     * cleaned like density: NaN, infinite and negative count as 0). Extinction, shadows, fire and
     * the emission grid are unchanged. Looked up only where the density is non-zero. */
    const haze_tree *color[3];
    /* Per light, the extent map of a directional light (shadow_extent.h) or NULL: shadow rays end
     * where their column's data ends. The array has light_count entries, or is NULL. */
    const struct haze_shadow_extent *const *shadow_extent;
} haze_volume;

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
} haze_counters;

void haze_counters_add(haze_counters *sum, const haze_counters *c);

typedef struct haze_ray_result {
    float rgb[3];            /* premultiplied radiance */
    float alpha;             /* 1 - mean transmittance */
    float transmittance[3];  /* per channel */
    double optical_depth[3]; /* per channel, -ln of the transmittance, in double */
    double t_z;              /* t where alpha first reached z_alpha; < 0 when it never did */
} haze_ray_result;

/* Integrates the world-space ray (origin, unit dir) over t in [t0, t1] with lattice jitter u in
 * [0, 1) (which also seeds the ratio estimator's random numbers). Never produces NaN or infinity.
 * counters may be NULL. */
void haze_integrate_ray(const haze_volume *vol, const haze_integrate_options *opts,
                        const haze_ray *ray, double t0, double t1, double u, haze_ray_result *out,
                        haze_counters *counters);

/* A shadow ray through a volume and options from haze_shadow_setup: the same transmittance and
 * optical depth as haze_integrate_ray gives (rgb 0), but with the march and exact estimators
 * only the optical depth is summed along the way (no per-step exponentials, no Z: t_z < 0).
 * t_field_end (HUGE_VAL: unknown) is where the caller knows the field is 0 from on; the ray ends
 * there, moved out to the next lattice point of the march so its lattice and samples are those
 * of the whole ray: the result is the same, without the walk through the empty tail. */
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
