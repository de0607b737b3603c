/* A configuration's error and cost on a small image of the render's view (probe.h). */
#define _POSIX_C_SOURCE 200809L
#include "haze/probe.h"

#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "haze/light_cache.h"
#include "haze/work_estimate.h"

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

int64_t haze_probe_pixels(int width, int height)
{
    const int64_t full = (int64_t)width * height;
    int64_t n = full / 64;
    n = n < HAZE_PROBE_MIN_PIXELS ? HAZE_PROBE_MIN_PIXELS : n > 16384 ? 16384 : n;
    return n < full ? n : full;
}

double haze_work_units(const haze_counters *c)
{
    return (double)c->samples + (double)c->shadow_samples + (double)c->tentative +
           (double)c->light_cache_lookups + 0.25 * (double)c->nodes_visited +
           8.0 * (double)(c->rays - c->culled_rays) + 4.0 * (double)c->shadow_rays;
}

/* Renders c's options into a fresh R, G, B, A, Z image of the probe's size: the whole probe
 * view (a region of the full render picks nothing here, so every region of a frame gets the same
 * choice), without AOV layers or deep samples. */
static haze_status render_probe(const haze_probe_image *p, const haze_volume *vol,
                                const haze_render_options *o, haze_image **out,
                                haze_counters *counters, haze_error *err)
{
    const char *names[] = {"R", "G", "B", "A", "Z"};
    haze_render_options ro = *o;
    memset(&ro.aovs, 0, sizeof ro.aovs);
    memset(&ro.region, 0, sizeof ro.region);
    ro.deep = NULL;
    haze_status s = haze_image_create(p->cam.width, p->cam.height, 5, names, out, err);
    if (s == HAZE_OK)
        s = haze_render(vol, &p->cam, &ro, p->ex, *out, counters, NULL, NULL, err);
    if (s != HAZE_OK) {
        haze_image_destroy(*out);
        *out = NULL;
    }
    return s;
}

haze_status haze_probe_image_init(haze_probe_image *p, const haze_volume *vol,
                                  const haze_camera *cam, int64_t max_pixels,
                                  const haze_config *base, const haze_executor *ex, haze_error *err)
{
    memset(p, 0, sizeof *p);
    p->vol = *vol;
    p->full = *cam;
    p->cam = *cam;
    p->full_spp = base->render.spp;
    p->ex = ex;
    p->rgb_gain = 1.0;
    /* The same view at fewer pixels: the camera maps pixels through width and height, so only
     * they change (within max_pixels, the aspect kept to within a pixel). */
    const double full = (double)cam->width * (double)cam->height;
    if (full > (double)max_pixels) {
        const double k = sqrt((double)max_pixels / full);
        p->cam.width = (int)fmax(1.0, floor(cam->width * k));
        p->cam.height = (int)fmax(1.0, floor(cam->height * k));
    }
    haze_render_options ro = base->render;
    ro.spp = 1;
    ro.pixel_center = false;
    ro.shadows = HAZE_SHADOWS_MARCHED;
    ro.integrate.estimator = HAZE_ESTIMATOR_REFERENCE;
    ro.integrate.shadow_estimator = 0;
    ro.integrate.scatter_step_voxels = 0.0;
    /* Lit, every quadrature node traces an exact shadow ray: one piece per cell keeps the probe
     * cheap, and is within about 1e-5 of finer quadrature, far below any budget. */
    ro.integrate.reference_subdivisions = haze_volume_scatters(vol) ? 1 : 8;
    p->vol.shadow_step_voxels = base->shadow_step_voxels;
    p->vol.light_cache = NULL;
    const double t0 = now_s();
    haze_counters counters;
    memset(&counters, 0, sizeof counters);
    const haze_status s = render_probe(p, &p->vol, &ro, &p->reference, &counters, err);
    p->reference_s = now_s() - t0;
    p->reference_work = haze_work_units(&counters);
    return s;
}

/* RMSE of img against the reference over the channels named, pooled. */
static double rmse(const haze_image *ref, const haze_image *img, const char *const *names,
                   int count)
{
    const size_t n = (size_t)ref->width * (size_t)ref->height;
    double sum = 0.0;
    for (int c = 0; c < count; ++c) {
        const float *a = haze_image_channel(ref, names[c]);
        const float *b = haze_image_channel(img, names[c]);
        for (size_t i = 0; i < n; ++i) {
            const double d = (double)a[i] - (double)b[i];
            sum += d * d;
        }
    }
    return sqrt(sum / ((double)count * (double)n));
}

static void free_caches(haze_probe_image *p)
{
    for (int i = 0; p->caches != NULL && i < p->vol.light_count; ++i)
        haze_light_cache_destroy(p->caches[i]);
    free(p->caches);
    p->caches = NULL;
}

/* Whether caches built for a and for b are the same. */
static bool same_caches(const haze_config *a, const haze_config *b)
{
    const haze_integrate_options *x = &a->render.integrate, *y = &b->render.integrate;
    return a->shadow_step_voxels == b->shadow_step_voxels &&
           a->render.light_cache_factor == b->render.light_cache_factor &&
           x->shadow_estimator == y->shadow_estimator && x->estimator == y->estimator &&
           x->filter == y->filter && x->traversal == y->traversal &&
           x->reference_subdivisions == y->reference_subdivisions;
}

/* The light caches of a cached configuration at the full render's size, one tree per light (NULL
 * for ambient ones), kept in p. */
static haze_status build_caches(haze_probe_image *p, const haze_volume *vol, const haze_config *c,
                                haze_error *err)
{
    if (p->caches != NULL && same_caches(&p->cache_config, c))
        return HAZE_OK;
    free_caches(p);
    memset(&p->cache_counters, 0, sizeof p->cache_counters);
    p->caches = calloc((size_t)vol->light_count, sizeof *p->caches);
    if (p->caches == NULL)
        return haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "probe: out of memory");
    p->cache_config = *c;
    haze_render_options full = c->render;
    full.spp = p->full_spp;
    int factor = 0;
    uint64_t max_voxels = 0;
    haze_light_cache_budget(&p->full, &full, &factor, &max_voxels);
    for (int i = 0; i < vol->light_count; ++i) {
        if (vol->lights[i].type == HAZE_LIGHT_AMBIENT)
            continue;
        const haze_status s =
            haze_light_cache_build(vol, i, &c->render.integrate, factor, max_voxels, p->ex,
                                   &p->caches[i], &p->cache_counters, NULL, err);
        if (s != HAZE_OK) {
            free_caches(p);
            return s;
        }
    }
    return HAZE_OK;
}

haze_status haze_probe_image_measure(haze_probe_image *p, const haze_config *c,
                                     haze_probe_result *out, haze_error *err)
{
    memset(out, 0, sizeof *out);
    haze_volume vol = p->vol;
    vol.shadow_step_voxels = c->shadow_step_voxels;
    const bool cached = c->render.shadows == HAZE_SHADOWS_CACHED && haze_volume_scatters(&vol);
    const double t0 = now_s();
    haze_status s = HAZE_OK;
    if (cached) {
        s = build_caches(p, &vol, c, err);
        vol.light_cache = (const haze_light_cache *const *)p->caches;
    }
    haze_image *img = NULL;
    if (s == HAZE_OK)
        s = render_probe(p, &vol, &c->render, &img, &out->counters, err);
    out->probe_s = now_s() - t0;
    if (s == HAZE_OK) {
        static const char *const rgb[3] = {"R", "G", "B"}, *const alpha[1] = {"A"};
        out->rgb_rmse = p->rgb_gain * rmse(p->reference, img, rgb, 3);
        out->alpha_rmse = rmse(p->reference, img, alpha, 1);
        out->error = fmax(out->rgb_rmse, out->alpha_rmse);
        const double scale = (double)p->full.width * (double)p->full.height /
                             ((double)p->cam.width * (double)p->cam.height);
        out->work = haze_work_units(&out->counters) * scale;
        if (cached) {
            out->work += haze_work_units(&p->cache_counters);
            haze_counters_add(&out->counters, &p->cache_counters);
        }
    }
    haze_image_destroy(img);
    return s;
}

haze_light_cache **haze_probe_image_take_caches(haze_probe_image *p, const haze_config *c)
{
    if (p->caches == NULL || c->render.shadows != HAZE_SHADOWS_CACHED ||
        !same_caches(&p->cache_config, c))
        return NULL;
    haze_light_cache **caches = p->caches;
    p->caches = NULL;
    return caches;
}

void haze_probe_image_destroy(haze_probe_image *p)
{
    if (p == NULL)
        return;
    haze_image_destroy(p->reference);
    p->reference = NULL;
    free_caches(p);
}
