/* haze/render.h: rendering an image of a volume through a camera.
 *
 * The image is cut into tiles that the caller's executor renders in parallel; each tile writes
 * only its own pixels and its own counters, and every random number comes from a hash of (seed,
 * pixel, sample), so the image is bit-identical for any number of threads. With spp 1 each pixel
 * gets one ray through its center; with more, rays are spread over the pixel (jittered). The
 * march step offset is jittered per ray. Channels written: R, G, B (premultiplied), A, Z. */
#ifndef HAZE_RENDER_H
#define HAZE_RENDER_H

#include <stdbool.h>
#include <stdint.h>

#include "haze/aov.h"
#include "haze/camera.h"
#include "haze/deep.h"
#include "haze/image.h"
#include "haze/integrator.h"
#include "haze/parallel.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Z where alpha never reaches the threshold: the largest float (never infinity). */
#define HAZE_Z_FAR 3.40282347e38f

typedef enum haze_shadows {
    HAZE_SHADOWS_MARCHED = 0, /* a shadow ray per light per shading point */
    HAZE_SHADOWS_CACHED,      /* a light_cache.h volume per light, built before the image */
} haze_shadows;

/* "marched", "cached": the value, or -1 when unknown (or NULL); the name, or "unknown". */
int haze_shadows_parse(const char *name);
const char *haze_shadows_name(haze_shadows s);

/* The camera at shutter time time_s (seconds from the frame's time) into out; false leaves the
 * render's camera in place. Called from worker threads: it must be pure. */
typedef bool (*haze_camera_at_fn)(const void *ctx, double time_s, haze_camera *out);

/* A rectangle of pixels: corners x0, y0 (inclusive) to x1, y1 (exclusive), row 0 at the top.
 * All zero: the whole image. */
typedef struct haze_pixel_region {
    int x0, y0, x1, y1;
} haze_pixel_region;

/* Whether r is all zero (the whole image). */
bool haze_pixel_region_is_whole(const haze_pixel_region *r);

typedef struct haze_render_options {
    int spp;       /* rays per pixel, >= 1 */
    uint64_t seed; /* jitter seed */
    haze_integrate_options integrate;
    int tile_size; /* pixels per tile side */
    haze_shadows shadows;
    int light_cache_factor;   /* cached: density voxels per cache voxel (a power of two, >= 1), or
                               * 0: automatic, the finest with about one cache voxel per primary ray
                               */
    bool pixel_center;        /* spp > 1: every ray through the pixel center (no antialiasing), so
                               * only the estimator's own randomness differs between rays */
    haze_aovs aovs;           /* AOV layers (aov.h); their channels must be in the image */
    haze_deep_image *deep;    /* not NULL: each pixel's deep samples go here (spp 1; not ratio) */
    double deep_alpha_step;   /* deep: at most this opacity added per sample (0: the default) */
    haze_pixel_region region; /* the pixels rendered (all zero: every pixel) */
    /* Motion blur: each ray's time is drawn in [shutter_open_s, shutter_close_s] (seconds from
     * the frame's time; stratified over a pixel's rays, from their own hash), and the volume's
     * motion and the camera are taken at it. Equal (the default): every ray at time 0. */
    double shutter_open_s, shutter_close_s;
    haze_camera_at_fn camera_at; /* the moving camera, or NULL: cam at every time */
    const void *camera_ctx;
} haze_render_options;

#define HAZE_RENDER_OPTIONS_DEFAULT                                                                \
    {                                                                                              \
        1, 0, HAZE_INTEGRATE_OPTIONS_DEFAULT, 16, HAZE_SHADOWS_MARCHED, 0, false, {0}, NULL, 0.0,  \
            {0, 0, 0, 0}, 0.0, 0.0, NULL, NULL                                                     \
    }

/* Called from worker threads after each tile with the work done so far out of the total
 * (atomic): the traced pixels (those coverage culling leaves) plus one per tile, so that culled
 * tiles, which cost next to nothing, do not make the rate look higher than it is. May be NULL. */
typedef void (*haze_progress_fn)(void *ctx, int64_t pixels_done, int64_t pixels_total);

/* Renders vol through cam into img (which must have channels R, G, B, A, Z and be cam's size,
 * or with a region that region's size: then img holds only the region's pixels, each exactly as
 * a whole-image render makes it, since everything random and every budget (light caches) hangs
 * on the full image's pixel indices and size).
 * ex NULL renders serially. counters (may be NULL) receive the totals. With cached shadows and a
 * single_scatter volume with lights, each shadow-casting light's cache is built first (through
 * ex) and freed after: with light_cache_factor 0 at the finest factor (from 2) that keeps it
 * within max(2^18, width * height * spp) voxels, else at the given factor (doubled only past 2^26
 * voxels); vol->light_cache, when the caller set it, is used as given. */
haze_status haze_render(const haze_volume *vol, const haze_camera *cam,
                        const haze_render_options *opts, const haze_executor *ex, haze_image *img,
                        haze_counters *counters, haze_progress_fn progress, void *progress_ctx,
                        haze_error *err);

/* A uniform double in [0, 1) from a hash of (seed, a, b, c). Pure; thread-safe. */
double haze_hash_uniform(uint64_t seed, uint64_t a, uint64_t b, uint64_t c);

#ifdef __cplusplus
}
#endif
#endif
