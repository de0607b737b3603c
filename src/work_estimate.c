/* What a render will cost, before it starts. See work_estimate.h; the formulas are in
 * docs/ranges.md. */
#define _POSIX_C_SOURCE 200809L
#include "haze/work_estimate.h"

#include <math.h>
#include <unistd.h>

#include "haze/hdda.h"
#include "haze/light.h"
#include "haze/light_cache.h"
#include "haze/material.h"

void haze_light_cache_budget(const haze_camera *cam, const haze_render_options *opts, int *factor,
                             uint64_t *max_voxels)
{
    uint64_t budget = (uint64_t)cam->width * (uint64_t)cam->height * (uint64_t)opts->spp;
    if (budget < (1u << 18))
        budget = 1u << 18;
    const bool automatic = opts->light_cache_factor <= 0;
    *factor = automatic ? 2 : opts->light_cache_factor;
    *max_voxels = automatic ? budget : (uint64_t)1 << 26;
}

/* Voxel extents of the tree's data box, grown by the voxel a footprint reaches (0 when empty). */
static void data_extent(const haze_tree *t, double n[3])
{
    const haze_ibox *b = &t->data_bbox;
    for (int a = 0; a < 3; ++a)
        n[a] = b->min[0] > b->max[0] || b->min[1] > b->max[1] || b->min[2] > b->max[2]
                   ? 0.0
                   : (double)b->max[a] - (double)b->min[a] + 3.0;
}

/* What the HDDA finds along one ray: the voxel lengths it must sample (DATA; everything within
 * the clip for dense traversal) and the count of such spans, and up to PROBE_POINTS points (t)
 * in the middle of DATA spans, where shadow rays would start. */
enum { PROBE_POINTS = 4 };
typedef struct walk {
    double sampled_voxels, spans;
    double t[PROBE_POINTS];
    int points;
} walk;

static walk walk_ray(const haze_tree *tree, const double o[3], const double d[3], double t1,
                     bool dense)
{
    walk w = {0.0, 0.0, {0.0}, 0};
    haze_iray r;
    haze_affine_point((const double(*)[4])tree->world_to_index, o, r.origin);
    for (int a = 0; a < 3; ++a)
        r.dir[a] = tree->world_to_index[a][0] * d[0] + tree->world_to_index[a][1] * d[1] +
                   tree->world_to_index[a][2] * d[2];
    const double vpt = sqrt(r.dir[0] * r.dir[0] + r.dir[1] * r.dir[1] + r.dir[2] * r.dir[2]);
    haze_hdda it;
    double t_in, t_out;
    if (!(vpt > 0.0) || !haze_hdda_init(&it, tree, &r, 0.0, t1, &t_in, &t_out))
        return w;
    if (dense) {
        w.sampled_voxels = (t_out - t_in) * vpt;
        w.spans = 1.0;
        w.t[w.points++] = 0.5 * (t_in + t_out);
        return w;
    }
    haze_span s;
    while (haze_hdda_step(&it, &s)) {
        if (s.kind != HAZE_SPAN_DATA)
            continue;
        w.sampled_voxels += (s.t1 - s.t0) * vpt;
        w.spans += 1.0;
        if (w.points < PROBE_POINTS)
            w.t[w.points++] = 0.5 * (s.t0 + s.t1);
    }
    return w;
}

/* Reconstructions for sampled_voxels of DATA in `spans` pieces: one per step for the marching
 * estimators (and one more per piece), one per cell crossed (at most sqrt(3) per voxel of
 * length, and 3 more per piece) times the quadrature points for the cell-exact ones. */
static double samples_for(const walk *w, haze_estimator e, const haze_integrate_options *o,
                          double step_voxels)
{
    const double cells = 1.75 * w->sampled_voxels + 3.0 * w->spans;
    switch (e) {
    case HAZE_ESTIMATOR_EXACT:
        return cells;
    case HAZE_ESTIMATOR_REFERENCE:
        return cells * (o->reference_subdivisions > 0 ? o->reference_subdivisions : 8);
    case HAZE_ESTIMATOR_MARCH:
    case HAZE_ESTIMATOR_RATIO:
    default:
        return w->sampled_voxels / step_voxels + w->spans;
    }
}

/* Bytes of a light cache of v voxels: each 8^3 leaf is its values, masks and header. */
static double cache_leaf_bytes(double v)
{
    return ceil(v / HAZE_LEAF_SIZE) * (double)sizeof(haze_leaf) * 1.25; /* + nodes above */
}

static double grid_bytes(const haze_volume *vol)
{
    const haze_tree *grids[] = {vol->density,  vol->temperature, vol->emission,
                                vol->color[0], vol->color[1],    vol->color[2]};
    double b = 0.0;
    for (size_t i = 0; i < sizeof grids / sizeof grids[0]; ++i)
        if (grids[i] != NULL)
            b += (double)haze_tree_memory_bytes(grids[i]);
    return b;
}

/* Probe rays per image axis: the HDDA walks of up to PROBES^2 pixels stand for all of them. */
enum { PROBES = 32 };

/* Per primary ray, the mean reconstructions (*primary) and lit points (*lit); per shadow ray from
 * those points, the mean reconstructions (*shadow). Only the HDDA runs: no sample is taken. */
static void probe(const haze_volume *vol, const haze_camera *cam, const haze_integrate_options *io,
                  double shadow_step, double *primary, double *lit, double *shadow)
{
    const haze_tree *tree = vol->density;
    const int gx = cam->width < PROBES ? cam->width : PROBES;
    const int gy = cam->height < PROBES ? cam->height : PROBES;
    const bool dense = io->traversal == HAZE_TRAVERSAL_DENSE;
    const bool lights = haze_volume_scatters(vol);
    haze_estimator shadow_est = (haze_estimator)(io->shadow_estimator - 1);
    if (shadow_est == HAZE_ESTIMATOR_RATIO)
        shadow_est = HAZE_ESTIMATOR_EXACT;
    double sum_primary = 0.0, sum_lit = 0.0, sum_shadow = 0.0, shadow_rays = 0.0;
    for (int y = 0; y < gy; ++y)
        for (int x = 0; x < gx; ++x) {
            haze_ray ray;
            haze_camera_ray(cam, (x + 0.5) * cam->width / gx, (y + 0.5) * cam->height / gy, &ray);
            const walk w = walk_ray(tree, ray.origin, ray.dir, HUGE_VAL, dense);
            const double n = samples_for(&w, io->estimator, io, io->step_voxels);
            sum_primary += n;
            sum_lit += n;
            for (int k = 0; lights && k < w.points; ++k) {
                double p[3], dir[3], dist;
                for (int a = 0; a < 3; ++a)
                    p[a] = ray.origin[a] + w.t[k] * ray.dir[a];
                for (int l = 0; l < vol->light_count; ++l) {
                    if (vol->lights[l].type == HAZE_LIGHT_AMBIENT ||
                        !haze_light_toward(&vol->lights[l], p, dir, &dist))
                        continue;
                    const walk sw = walk_ray(tree, p, dir, dist, dense);
                    sum_shadow += samples_for(&sw, shadow_est, io, shadow_step);
                    shadow_rays += 1.0;
                }
            }
        }
    const double rays = (double)gx * (double)gy;
    *primary = sum_primary / rays;
    *lit = sum_lit / rays;
    *shadow = shadow_rays > 0.0 ? sum_shadow / shadow_rays : 0.0;
}

void haze_work_estimate_compute(const haze_volume *vol, const haze_camera *cam,
                                const haze_render_options *opts, haze_work_estimate *out)
{
    haze_integrate_options io = opts->integrate;
    haze_integrate_options_resolve(&io);
    const double pixels = (double)cam->width * (double)cam->height;
    out->primary_rays = pixels * (double)(opts->spp > 0 ? opts->spp : 1);
    int casting = 0, directional = 0;
    if (haze_volume_scatters(vol))
        for (int i = 0; i < vol->light_count; ++i) {
            casting += vol->lights[i].type != HAZE_LIGHT_AMBIENT;
            directional += vol->lights[i].type == HAZE_LIGHT_DIRECTIONAL;
        }
    const double shadow_step =
        vol->shadow_step_voxels > 0.0 ? vol->shadow_step_voxels : HAZE_SHADOW_STEP_VOXELS;
    double primary = 0.0, lit = 0.0, per_shadow_ray = 0.0;
    if (vol->density != NULL)
        probe(vol, cam, &io, shadow_step, &primary, &lit, &per_shadow_ray);
    out->primary_samples = out->primary_rays * primary;
    out->cache_voxels = 0.0;
    out->shadow_rays = 0.0;
    out->shadow_samples = 0.0;
    out->cache_bytes = (double)directional * (double)(1 << 18) * sizeof(double);
    if (casting > 0 && opts->shadows == HAZE_SHADOWS_CACHED && vol->light_cache == NULL) {
        int factor;
        uint64_t max_voxels;
        haze_light_cache_budget(cam, opts, &factor, &max_voxels);
        /* The cache covers the data box at the factor (whole 8^3 cache leaves over each axis'
         * coarse footprint), or the budget when that is smaller. */
        double n[3];
        data_extent(vol->density, n);
        double box = 1.0;
        for (int a = 0; a < 3; ++a)
            box *= (floor((n[a] / factor + 2.0) / 8.0) + 2.0) * 8.0;
        /* A directional light's cache is aligned with the light: the box of a rotated box is up
         * to 3 sqrt(3) times as large. The sweep reads a bounded number of samples per cache
         * voxel; point and spot lights trace a ray from the voxels within 3 of the cache's face
         * toward the light (about the box's largest face). */
        double least = HUGE_VAL;
        for (int a = 0; a < 3; ++a)
            least = fmin(least, (floor((n[a] / factor + 2.0) / 8.0) + 2.0) * 8.0);
        out->shadow_samples = 0.0;
        for (int i = 0; i < vol->light_count; ++i) {
            const haze_light_type t = vol->lights[i].type;
            if (t == HAZE_LIGHT_AMBIENT)
                continue;
            const double voxels =
                fmin(t == HAZE_LIGHT_DIRECTIONAL ? 5.2 * box : box, (double)max_voxels);
            const double rays = t == HAZE_LIGHT_DIRECTIONAL ? 0.0 : fmin(3.0 * box / least, voxels);
            out->cache_voxels += voxels;
            out->shadow_rays += rays;
            out->shadow_samples += voxels * haze_light_cache_sweep_samples(t, factor);
            out->cache_bytes += cache_leaf_bytes(voxels);
        }
    } else if (casting > 0 && vol->light_cache == NULL) {
        /* A shadow ray per light at each lit reconstruction (the exact estimator's light lattice
         * lights fewer points). */
        out->shadow_rays = out->primary_rays * lit * casting;
    }
    out->shadow_samples += out->shadow_rays * per_shadow_ray;
    out->work = out->primary_samples + out->shadow_samples;
    /* The image (5 float channels), the EXR encoding of it (at most as large again), an 8-bit
     * preview and the coverage mask. */
    out->image_bytes = pixels * (5.0 * 4.0 * 2.0 + 4.0 + 1.0);
    out->grid_bytes = grid_bytes(vol);
    out->memory_bytes = out->image_bytes + out->cache_bytes + out->grid_bytes;
}

double haze_work_default_max_memory(void)
{
    const long pages = sysconf(_SC_PHYS_PAGES), size = sysconf(_SC_PAGESIZE);
    if (pages <= 0 || size <= 0)
        return 16.0 * 1024 * 1024 * 1024; /* unknown: 16 GiB */
    return 0.75 * (double)pages * (double)size;
}

double haze_work_default_max_work(void)
{
    const long cpus = sysconf(_SC_NPROCESSORS_ONLN);
    return 1e11 * (double)(cpus > 0 ? cpus : 1);
}

haze_status haze_work_estimate_check(const haze_work_estimate *e, double max_work,
                                     double max_memory, haze_error *err)
{
    if (max_memory > 0.0 && e->memory_bytes > max_memory)
        return haze_fail(err, HAZE_ERR_LIMIT,
                         "render: would hold about %.3g GB (image %.3g GB, light caches %.3g GB, "
                         "grids %.3g GB), more than --max-memory %.3g GB: make the image smaller, "
                         "or raise --max-memory",
                         e->memory_bytes * 1e-9, e->image_bytes * 1e-9, e->cache_bytes * 1e-9,
                         e->grid_bytes * 1e-9, max_memory * 1e-9);
    if (max_work > 0.0 && e->work > max_work)
        return haze_fail(err, HAZE_ERR_LIMIT,
                         "render: would take up to %.3g samples (%.3g primary over %.3g rays, "
                         "%.3g shadow over %.3g shadow rays), more than --max-work %.6g: use a "
                         "larger step, fewer pixels or rays, or raise --max-work",
                         e->work, e->primary_samples, e->primary_rays, e->shadow_samples,
                         e->shadow_rays, max_work);
    return HAZE_OK;
}
