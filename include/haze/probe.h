/* haze/probe.h: a render configuration's error and cost, measured on a small image.
 *
 * A probe is the render's view at a small size (the same camera, fewer pixels, one ray through
 * each pixel center) together with its `reference` image. Each configuration rendered on it gets
 * its RGB and alpha RMSE against that reference (R, G and B pooled, as `haze compare` computes
 * it; the budget bounds the larger, so absorption-only renders, all alpha, are bounded too) and its
 * work: the render's counters weighted by what each costs (haze_work_units), scaled from the
 * probe's pixels to the full image's. Work is a deterministic count, so what is chosen from it
 * does not depend on the machine, its load or the number of threads. docs/budget.md has the model.
 *
 * Not thread-safe to measure on one probe from several threads at once (each measure renders
 * through the probe's executor). */
#ifndef HAZE_PROBE_H
#define HAZE_PROBE_H

#include <stdint.h>

#include "haze/image.h"
#include "haze/render.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Everything the budget chooses: the render options and the shadow rays' march step (which lives
 * in the volume). */
typedef struct haze_config {
    haze_render_options render;
    double shadow_step_voxels; /* 0: HAZE_SHADOW_STEP_VOXELS */
} haze_config;

typedef struct haze_probe_image {
    haze_volume vol;  /* the render's (grids borrowed) */
    haze_camera full; /* the render's camera */
    haze_camera cam;  /* the probe's: the same view, fewer pixels */
    int full_spp;     /* rays per pixel of the full render (light caches are sized by it) */
    const haze_executor *ex;
    haze_image *reference; /* owned: the reference render of the probe */
    double reference_s;    /* its wall time */
    double reference_work; /* its work units (haze_work_units), at the probe's size */
    /* What the image's R, G and B are multiplied by after the render (an exposure; 1 in init):
     * the RGB error is measured as it will be seen, after it. */
    double rgb_gain;
    /* The light caches of the last cached configuration measured (owned), kept for the next one
     * with the same shadow settings, and the work of building them. */
    struct haze_light_cache **caches;
    haze_config cache_config;
    haze_counters cache_counters;
} haze_probe_image;

typedef struct haze_probe_result {
    double rgb_rmse;        /* against the probe's reference, R, G and B pooled, times rgb_gain */
    double alpha_rmse;      /* of A */
    double error;           /* the larger of the two: what a budget bounds */
    double work;            /* predicted work units of the full image at c's spp */
    double probe_s;         /* wall time of the probe's render */
    haze_counters counters; /* the probe's render, light caches included */
} haze_probe_result;

/* The probe's pixel count for a render of width x height: a 64th of the image, within
 * HAZE_PROBE_MIN_PIXELS and 16384 pixels, never more than the image. Fewer than 4096 pixels (an
 * eighth of a 64x40 frame, 22x14) missed the thin features of a scene and chose march at 4 voxels
 * at 8 times the budget. */
#define HAZE_PROBE_MIN_PIXELS 4096
int64_t haze_probe_pixels(int width, int height);

/* Makes the probe of vol seen through cam with at most max_pixels pixels (same aspect), and
 * renders its reference with base's filter, traversal, t_min and z_alpha (reference estimator,
 * 8 quadrature pieces per cell, 1 when lit). vol's grids are borrowed and must outlive the probe;
 * ex may be NULL (serial). Destroy with haze_probe_image_destroy. */
haze_status haze_probe_image_init(haze_probe_image *p, const haze_volume *vol,
                                  const haze_camera *cam, int64_t max_pixels,
                                  const haze_config *base, const haze_executor *ex,
                                  haze_error *err);

/* Renders c on the probe (with c's spp) and measures it. With cached shadows the light caches
 * are built at the size the full render would build them (or reused from the last measure with
 * the same shadow settings), and their work is added unscaled. */
haze_status haze_probe_image_measure(haze_probe_image *p, const haze_config *c,
                                     haze_probe_result *out, haze_error *err);

/* The light caches kept for c (one per light, NULL for ambient ones) if they are the ones c would
 * build, else NULL; the caller owns them from then on (haze_tree_destroy each, free the array). */
struct haze_light_cache **haze_probe_image_take_caches(haze_probe_image *p, const haze_config *c);

/* Frees the reference and the caches; p may be zeroed or NULL. */
void haze_probe_image_destroy(haze_probe_image *p);

/* Work units of counters: density samples (primary and shadow), tentative collisions and light
 * cache lookups count 1, a classified node 1/4, a ray 8, a shadow ray 4. */
double haze_work_units(const haze_counters *c);

#ifdef __cplusplus
}
#endif
#endif
