/* The surface inside a ray: its hit and its shading (surface_shade.h, docs/surfaces.md). */
#include "surface_shade.h"

#include <math.h>
#include <string.h>

bool haze_ray_surface_hit(const haze_medium *md, const haze_ray *ray, double t0, double t1,
                          double t_skip, haze_surface_hit *hit, haze_counters *c)
{
    const haze_surface *sf = md->vol.surface;
    if (sf == NULL || sf->index == NULL)
        return false;
    haze_surface_stats st = {0, 0};
    const bool found = haze_surface_index_intersect_from(sf->index, ray, t0, t1, t_skip, hit, &st);
    c->nodes_visited += st.blocks;
    c->surface_cells += st.cells;
    return found;
}

bool haze_ray_surface_occluded(const haze_medium *md, const haze_ray *ray, double t0, double t1,
                               haze_counters *c)
{
    const haze_surface *sf = md->vol.surface;
    if (sf == NULL || sf->index == NULL)
        return false;
    haze_surface_stats st = {0, 0};
    const bool found = haze_surface_occluded(sf->index, ray, t0, t1, &st);
    c->nodes_visited += st.blocks;
    c->surface_cells += st.cells;
    return found;
}

/* The world length of a voxel of the grid (the mean of its axes' lengths). */
static double voxel_length(const haze_tree *t)
{
    double sum = 0.0;
    for (int c = 0; c < 3; ++c)
        sum += sqrt(t->index_to_world[0][c] * t->index_to_world[0][c] +
                    t->index_to_world[1][c] * t->index_to_world[1][c] +
                    t->index_to_world[2][c] * t->index_to_world[2][c]);
    return sum / 3.0;
}

/* Light l's irradiance on a surface facing it squarely at p, and the unit direction toward it
 * with its distance: false when nothing arrives (outside a spot's cone, at a point light). */
static bool light_irradiance(const haze_light *l, const double p[3], double E[3], double dir[3],
                             double *dist)
{
    if (!haze_light_toward(l, p, dir, dist))
        return false;
    double scale = l->type == HAZE_LIGHT_DIRECTIONAL ? 1.0 : 1.0 / (*dist * *dist);
    if (l->type == HAZE_LIGHT_SPOT) {
        const double c =
            -(dir[0] * l->direction[0] + dir[1] * l->direction[1] + dir[2] * l->direction[2]);
        double f = (c - l->cos_outer) / (l->cos_inner - l->cos_outer);
        f = f < 0.0 ? 0.0 : (f > 1.0 ? 1.0 : f);
        scale *= f * f * (3.0 - 2.0 * f);
    }
    for (int c = 0; c < 3; ++c)
        E[c] = l->color[c] * scale;
    return scale > 0.0;
}

/* Lambert: color / pi times each light's irradiance, cosine and shadow; ambient radiance times
 * color. n faces the eye. */
static void shade_diffuse(const haze_medium *md, const haze_medium *shadow,
                          haze_shadow_ray_fn trace_shadow, const haze_surface_hit *hit,
                          const double n[3], double u, double rgb[3], haze_counters *cnt)
{
    const haze_volume *vol = &md->vol;
    const haze_surface *sf = vol->surface;
    const double eps = 1e-3 * voxel_length(sf->grid);
    for (int i = 0; i < vol->light_count; ++i) {
        const haze_light *l = &vol->lights[i];
        if (i < 32 && (md->lights_off >> i & 1u)) /* a layer without this light (docs/aovs.md) */
            continue;
        if (l->type == HAZE_LIGHT_AMBIENT) {
            for (int c = 0; c < 3; ++c)
                rgb[c] += sf->color[c] * l->color[c];
            continue;
        }
        double E[3], dir[3], dist;
        if (!light_irradiance(l, hit->position, E, dir, &dist))
            continue;
        const double cosine = n[0] * dir[0] + n[1] * dir[1] + n[2] * dir[2];
        if (!(cosine > 0.0))
            continue;
        double T[3] = {1.0, 1.0, 1.0};
        if (shadow != NULL && trace_shadow != NULL) {
            /* From just off the surface on the lit side, so the ray does not find its own start. */
            const haze_ray sr = {{hit->position[0] + eps * n[0], hit->position[1] + eps * n[1],
                                  hit->position[2] + eps * n[2]},
                                 {dir[0], dir[1], dir[2]}};
            haze_ray_result r;
            haze_counters sc;
            memset(&sc, 0, sizeof sc);
            trace_shadow(shadow, &sr, 0.0, dist, HUGE_VAL, u, &r, &sc);
            cnt->shadow_samples += sc.samples;
            cnt->shadow_rays += sc.rays;
            cnt->nodes_visited += sc.nodes_visited;
            cnt->surface_cells += sc.surface_cells;
            const bool ratio = shadow->opts.estimator == HAZE_ESTIMATOR_RATIO;
            for (int c = 0; c < 3; ++c)
                T[c] = ratio ? (double)r.transmittance[c] : exp(-r.optical_depth[c]);
        }
        for (int c = 0; c < 3; ++c)
            rgb[c] += sf->color[c] / 3.14159265358979323846 * E[c] * cosine * T[c];
    }
}

void haze_ray_surface_shade(const haze_medium *md, const haze_medium *shadow,
                            haze_shadow_ray_fn trace_shadow, const haze_ray *ray,
                            const haze_surface_hit *hit, double u, double rgb[3], haze_counters *c)
{
    const haze_surface *sf = md->vol.surface;
    rgb[0] = rgb[1] = rgb[2] = 0.0;
    /* The normal facing the eye (a ray from inside sees the inside of the surface). */
    const double s = hit->entering ? 1.0 : -1.0;
    const double n[3] = {s * hit->normal[0], s * hit->normal[1], s * hit->normal[2]};
    (void)ray;
    /* Unlit shaders are the surface's own light: the emission layer's, off where it is off. */
    if (md->emission_off && sf->shader != HAZE_SHADER_DIFFUSE)
        return;
    switch (sf->shader) {
    case HAZE_SHADER_MATTE:
        for (int k = 0; k < 3; ++k)
            rgb[k] = sf->color[k];
        break;
    case HAZE_SHADER_NORMAL:
        for (int k = 0; k < 3; ++k)
            rgb[k] = sf->color[k] * 0.5 * (hit->normal[k] + 1.0);
        break;
    case HAZE_SHADER_POSITION:
        for (int k = 0; k < 3; ++k) {
            const double w = sf->box_hi[k] - sf->box_lo[k];
            double x = w > 0.0 ? (hit->position[k] - sf->box_lo[k]) / w : 0.5;
            x = x < 0.0 ? 0.0 : (x > 1.0 ? 1.0 : x);
            rgb[k] = sf->color[k] * x;
        }
        break;
    case HAZE_SHADER_DIFFUSE:
    default:
        shade_diffuse(md, shadow, trace_shadow, hit, n, u, rgb, c);
        break;
    }
    for (int k = 0; k < 3; ++k)
        if (!isfinite(rgb[k]) || rgb[k] < 0.0)
            rgb[k] = 0.0;
}
