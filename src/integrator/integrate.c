/* Integrating a ray: preparing the render's media, setting up each ray's state, dispatching to the
 * estimator and writing the result. See integrator.h. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "blur.h"
#include "estimators.h"
#include "surface_shade.h"

#include "haze/motion.h"

void haze_integrator_init(haze_integrator *in, const haze_volume *vol,
                          const haze_integrate_options *opts)
{
    haze_medium_init(&in->primary, vol, opts, false);
    haze_volume sv;
    haze_integrate_options so;
    haze_shadow_setup(vol, opts, &sv, &so);
    haze_medium_init(&in->shadow, &sv, &so, true);
    in->shadow.roulette = in->shadow.tau_only && in->shadow.opts.estimator == HAZE_ESTIMATOR_MARCH;
    in->shadow.roulette_tau = -log(HAZE_SHADOW_ROULETTE_T);
}

void haze_integrator_at(const haze_integrator *in, double time_s, haze_integrator *out)
{
    *out = *in;
    out->primary.time_s = time_s;
    out->shadow.time_s = time_s;
}

void haze_integrator_init_layer(haze_integrator *in, const haze_volume *vol,
                                const haze_integrate_options *opts, bool emission, uint32_t lights)
{
    haze_integrator_init(in, vol, opts);
    haze_medium *md = &in->primary;
    md->emission_off = !emission;
    md->lights_off = ~lights;
    if (md->emission_off)
        for (int c = 0; c < 3; ++c) {
            md->emit_over_absorb[c] = 0.0; /* the flags stay: the same code runs, adding 0 */
            md->emit_sigma[c] = 0.0;
        }
}

static void to_index(const haze_tree *tree, const haze_ray *ray, haze_iray *out)
{
    for (int r = 0; r < 3; ++r) {
        const double *w = tree->world_to_index[r];
        out->origin[r] =
            w[0] * ray->origin[0] + w[1] * ray->origin[1] + w[2] * ray->origin[2] + w[3];
        out->dir[r] = w[0] * ray->dir[0] + w[1] * ray->dir[1] + w[2] * ray->dir[2];
    }
}

static void grid_ray_init(haze_grid_ray *g, const haze_tree *tree, const haze_ray *ray)
{
    haze_accessor_init(&g->acc, tree);
    to_index(tree, ray, &g->ray);
}

/* The ray's range and march step over [t0, t1], and its span stream (the density tree, and the
 * temperature and emission trees when the medium reads them). False when the ray misses them. */
static bool ray_setup(haze_ray_state *rs, const haze_ray *ray, double t0, double t1,
                      double t_field_end, double u, const haze_accessor *start,
                      haze_span_stream *st)
{
    const haze_medium *md = rs->medium;
    const haze_volume *vol = &md->vol;
    const haze_tree *tree = vol->density;
    /* Blurred: the spans are those of the grids' reach (where the field can be non-zero at some
     * time of the shutter), and every read is displaced along the velocity. */
    const haze_tree *const *reach =
        md->motion != NULL ? (const haze_tree *const *)md->motion->reach : NULL;
    grid_ray_init(&rs->grid.density, tree, ray);
    if (start != NULL && start->tree == tree)
        rs->grid.density.acc = *start; /* a shadow ray: from the primary's tree position */
    const double *d = rs->grid.density.ray.dir;
    rs->voxels_per_t = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    if (!(rs->voxels_per_t > 0.0) || !isfinite(rs->voxels_per_t) || !(md->opts.step_voxels > 0.0))
        return false;
    rs->dt = md->opts.step_voxels / rs->voxels_per_t;
    if (t_field_end < t1) {
        /* The field is 0 beyond t_field_end: end on the first step boundary past it (the steps
         * start where the data box clip does), so every step and sample stays as it was. */
        double a, b;
        if (!haze_hdda_clip(reach != NULL ? reach[0] : tree, &rs->grid.density.ray, t0, t1, &a,
                            &b) ||
            !(t_field_end > a))
            return false;
        const double end = a + ceil((t_field_end - a) / rs->dt) * rs->dt;
        if (end < t1)
            t1 = end;
    }
    rs->u = u >= 0.0 && u < 1.0 ? u : 0.5;
    {
        uint64_t bits;
        memcpy(&bits, &rs->u, sizeof bits);
        rs->sum.rng = bits ^ 0x5851f42d4c957f2dull;
    }
    if (md->roulette) {
        /* Every shadow ray of a primary sample has its jitter: its origin tells them apart, so
         * their roulettes are independent (and the same for any thread count). */
        for (int a = 0; a < 3; ++a) {
            uint64_t bits;
            memcpy(&bits, &ray->origin[a], sizeof bits);
            rs->sum.rng = haze_splitmix64_mix(rs->sum.rng ^ bits);
        }
    }
    rs->ray_ws = *ray;
    for (int c = 0; c < 3; ++c)
        rs->sum.T[c] = 1.0;

    st->n = 0;
    st->density = -1;
    st->live[0] = st->live[1] = st->live[2] = false;
    st->blurred = reach != NULL;
    const haze_tree *trees[3] = {tree, md->fire ? vol->temperature : NULL,
                                 md->emission_grid ? vol->emission : NULL};
    const haze_iray *rays[3] = {&rs->grid.density.ray, &rs->grid.temperature.ray,
                                &rs->grid.emission.ray};
    if (md->fire)
        grid_ray_init(&rs->grid.temperature, vol->temperature, ray);
    if (md->emission_grid)
        grid_ray_init(&rs->grid.emission, vol->emission, ray);
    if (md->tint)
        for (int c = 0; c < 3; ++c)
            grid_ray_init(&rs->grid.color[c], vol->color[c], ray);
    if (reach != NULL) {
        haze_ray_blur_init(&rs->blur, md->motion, md->time_s, ray);
        haze_grid_ray *gs[6] = {&rs->grid.density,  &rs->grid.temperature, &rs->grid.emission,
                                &rs->grid.color[0], &rs->grid.color[1],    &rs->grid.color[2]};
        for (int i = 0; i < 6; ++i)
            gs[i]->blur = &rs->blur;
        for (int i = 0; i < 3; ++i)
            if (trees[i] != NULL)
                trees[i] = reach[i] != NULL ? reach[i] : trees[i];
    }
    bool hit = false;
    rs->t_in = HUGE_VAL;
    rs->t_out = -HUGE_VAL;
    for (int i = 0; i < 3; ++i) {
        if (trees[i] == NULL)
            continue;
        double a, b;
        const bool h = md->opts.traversal == HAZE_TRAVERSAL_DENSE
                           ? haze_hdda_clip(trees[i], rays[i], t0, t1, &a, &b)
                           : haze_hdda_init(&st->it[st->n], trees[i], rays[i], t0, t1, &a, &b);
        if (!h)
            continue;
        if (i == 0 && md->opts.traversal != HAZE_TRAVERSAL_DENSE)
            haze_hdda_seed(&st->it[st->n], start); /* only when it walks the density tree */
        hit = true;
        if (i == 0)
            st->density = st->n;
        st->n++;
        if (a < rs->t_in)
            rs->t_in = a;
        if (b > rs->t_out)
            rs->t_out = b;
    }
    if (!hit)
        return false;
    st->t = rs->t_in;
    st->t_end = rs->t_out;
    if (md->scatter_step_voxels > 0.0)
        rs->light_lattice.ds = md->scatter_step_voxels / rs->voxels_per_t;
    return true;
}

/* Dense traversal hands the estimators no spans: exact walks every cell, ratio one span with the
 * global majorant. Classification has no majorant, so ratio falls back to exact. */
static void estimate(haze_ray_state *rs, haze_span_stream *st)
{
    const haze_medium *md = rs->medium;
    haze_span_stream *spans = md->opts.traversal == HAZE_TRAVERSAL_DENSE ? NULL : st;
    switch (md->opts.estimator) {
    case HAZE_ESTIMATOR_MARCH:
        haze_estimate_march(rs, spans);
        break;
    case HAZE_ESTIMATOR_RATIO:
        if (!md->classify)
            haze_estimate_ratio(rs, spans);
        else
            haze_estimate_exact(rs, spans);
        break;
    case HAZE_ESTIMATOR_REFERENCE:
        haze_estimate_reference(rs, spans);
        break;
    case HAZE_ESTIMATOR_EXACT:
    default:
        haze_estimate_exact(rs, spans);
        break;
    }
    if (spans != NULL)
        rs->c->nodes_visited += haze_span_stream_visited(st);
}

static void write_result(const haze_ray_state *rs, haze_ray_result *out)
{
    for (int c = 0; c < 3; ++c) {
        const double rgb = rs->sum.rgb[c];
        /* Radiance beyond float stays infinite (and NaN stays NaN), never a silent 0: the caller
         * refuses such an image (haze render names the pixel). */
        out->rgb[c] = rgb < 3.4e38 || isnan(rgb) ? (float)rgb : INFINITY;
        out->transmittance[c] = (float)rs->sum.T[c];
        out->optical_depth[c] = rs->sum.tau[c];
    }
    const double alpha = 1.0 - (rs->sum.T[0] + rs->sum.T[1] + rs->sum.T[2]) / 3.0;
    out->alpha = isfinite(alpha) ? (float)alpha : 0.0f;
    out->t_z = rs->sum.z_found ? rs->sum.t_z : -1.0;
}

/* One ray through medium md's fog; shadow is the medium of its shadow rays (NULL for a shadow
 * ray), traced by haze_medium_shadow_ray: the integrator's one recursion, bounded as lights.c
 * says. */
static void integrate_fog(const haze_medium *md, const haze_medium *shadow, const haze_ray *ray,
                          double t0, double t1, double t_field_end, double u, double z_alpha,
                          const haze_accessor *start, haze_deep_record *deep, haze_ray_result *out,
                          haze_counters *counters)
{
    memset(out, 0, sizeof *out);
    out->t_z = -1.0;
    out->transmittance[0] = out->transmittance[1] = out->transmittance[2] = 1.0f;
    if (md->vol.density == NULL) { /* a surface alone: no fog, nothing to set up */
        if (counters != NULL)
            counters->rays++;
        return;
    }
    haze_counters scratch;
    memset(&scratch, 0, sizeof scratch);
    haze_ray_state rs;
    /* All but the light lattice, whose points light_lattice.ok (false here) guards. */
    memset(&rs, 0, offsetof(haze_ray_state, light_lattice));
    rs.light_lattice.ds = 0.0;
    rs.light_lattice.ok = false;
    rs.medium = md;
    rs.z_alpha = z_alpha;
    rs.deep = deep;
    rs.shadow = shadow;
    rs.trace_shadow = shadow != NULL ? haze_medium_shadow_ray_from : NULL;
    rs.c = counters ? counters : &scratch;
    rs.c->rays++;
    haze_span_stream st; /* each iterator is set up by haze_hdda_init; the rest by ray_setup */
    if (!ray_setup(&rs, ray, t0, t1, t_field_end, u, start, &st))
        return;
    haze_recorder rec; /* 3 KB: only initialized for back-to-front */
    if (md->back_to_front) {
        haze_recorder_init(&rec);
        rs.recorder = &rec;
    }
    estimate(&rs, &st);
    if (deep != NULL)
        haze_deep_record_finish(deep);
    if (md->back_to_front)
        haze_recorder_finish(&rec, &rs);
    if (md->tau_only)
        for (int c = 0; c < 3; ++c) {
            /* Roulette's survivors carry their weight; the killed see nothing (1000: T = 0). */
            rs.sum.tau[c] = rs.sum.killed ? 1000.0 : rs.sum.tau[c] - rs.sum.log_weight;
            rs.sum.T[c] = exp(-rs.sum.tau[c]);
        }
    write_result(&rs, out);
}

/* One ray through md: its fog alone, or with a surface the fog up to the surface's first hit and
 * the surface's shading seen through it (a shadow ray that meets the surface is opaque). */
static void integrate(const haze_medium *md, const haze_medium *shadow, const haze_ray *ray,
                      double t0, double t1, double t_skip, double t_field_end, double u,
                      double z_alpha, const haze_accessor *start, haze_deep_record *deep,
                      haze_ray_result *out, haze_counters *counters)
{
    if (md->vol.surface == NULL) {
        integrate_fog(md, shadow, ray, t0, t1, t_field_end, u, z_alpha, start, deep, out, counters);
        return;
    }
    haze_counters scratch;
    memset(&scratch, 0, sizeof scratch);
    haze_counters *c = counters ? counters : &scratch;
    /* A shadow ray asks only whether the surface is in the way (no root refined, no normal). */
    haze_surface_hit hit;
    const bool found = shadow == NULL ? haze_ray_surface_occluded(md, ray, t0, t1, c)
                                      : haze_ray_surface_hit(md, ray, t0, t1, t_skip, &hit, c);
    if (shadow == NULL && found) {
        memset(out, 0, sizeof *out);
        out->t_z = -1.0;
        out->alpha = 1.0f;
        for (int ch = 0; ch < 3; ++ch)
            out->optical_depth[ch] = 1000.0; /* T = 0 in double, as ratio's opaque shadows */
        c->rays++;
        return;
    }
    integrate_fog(md, shadow, ray, t0, found ? hit.t : t1, t_field_end, u, z_alpha, start, deep,
                  out, c);
    if (!found)
        return;
    double rgb[3];
    haze_ray_surface_shade(md, shadow, haze_medium_shadow_ray, ray, &hit, u, rgb, c);
    for (int ch = 0; ch < 3; ++ch) {
        const double v = (double)out->rgb[ch] + (double)out->transmittance[ch] * rgb[ch];
        out->rgb[ch] = isfinite(v) && v < 3.4e38 ? (float)v : 0.0f;
        out->transmittance[ch] = 0.0f;
        out->optical_depth[ch] = 1000.0;
        out->surface.rgb[ch] = (float)rgb[ch];
    }
    out->alpha = 1.0f;
    if (out->t_z < 0.0)
        out->t_z = hit.t;
    out->surface.found = true; /* a deep ray's opaque sample: haze_deep_surface_of */
    out->surface.hit = hit;
}

void haze_integrator_ray(const haze_integrator *in, const haze_ray *ray, double t0, double t1,
                         double u, haze_ray_result *out, haze_counters *counters)
{
    integrate(&in->primary, &in->shadow, ray, t0, t1, -HUGE_VAL, HUGE_VAL, u,
              in->primary.opts.z_alpha, NULL, NULL, out, counters);
}

void haze_integrator_ray_from(const haze_integrator *in, const haze_ray *ray, double t0, double t1,
                              double t_skip, double u, haze_ray_result *out,
                              haze_counters *counters)
{
    integrate(&in->primary, &in->shadow, ray, t0, t1, t_skip, HUGE_VAL, u, in->primary.opts.z_alpha,
              NULL, NULL, out, counters);
}

void haze_integrator_ray_z(const haze_integrator *in, const haze_ray *ray, double t0, double t1,
                           double u, double z_alpha, haze_ray_result *out, haze_counters *counters)
{
    integrate(&in->primary, &in->shadow, ray, t0, t1, -HUGE_VAL, HUGE_VAL, u, z_alpha, NULL, NULL,
              out, counters);
}

void haze_integrator_ray_log(const haze_integrator *in, const haze_ray *ray, double t0, double t1,
                             double u, haze_deep_log *log, haze_ray_result *out,
                             haze_counters *counters)
{
    haze_deep_record rec;
    haze_deep_record_init(&rec, log);
    integrate(&in->primary, &in->shadow, ray, t0, t1, -HUGE_VAL, HUGE_VAL, u,
              in->primary.opts.z_alpha, NULL, &rec, out, counters);
}

haze_deep_surface haze_deep_surface_of(const haze_ray_result *r)
{
    haze_deep_surface s = {r->surface.found, r->surface.hit.t, {0, 0, 0}};
    for (int c = 0; c < 3; ++c)
        s.rgb[c] = (double)r->surface.rgb[c];
    return s;
}

void haze_integrator_ray_deep(const haze_integrator *in, const haze_ray *ray, double t0, double t1,
                              double u, double alpha_step, haze_deep_samples *samples,
                              haze_ray_result *out, haze_counters *counters)
{
    haze_deep_log log = {NULL, 0, 0, 0};
    haze_integrator_ray_log(in, ray, t0, t1, u, &log, out, counters);
    const haze_deep_surface sf = haze_deep_surface_of(out);
    haze_deep_build(&log, &sf, alpha_step, NULL, samples, NULL);
    if (log.failed)
        samples->failed = 1;
    free(log.items);
}

void haze_medium_shadow_ray_from(const haze_medium *shadow, const haze_ray *ray, double t0,
                                 double t1, double t_field_end, double u,
                                 const haze_accessor *start, haze_ray_result *out,
                                 haze_counters *counters)
{
    integrate(shadow, NULL, ray, t0, t1, -HUGE_VAL, t_field_end, u, shadow->opts.z_alpha, start,
              NULL, out, counters);
}

void haze_medium_shadow_ray(const haze_medium *shadow, const haze_ray *ray, double t0, double t1,
                            double t_field_end, double u, haze_ray_result *out,
                            haze_counters *counters)
{
    haze_medium_shadow_ray_from(shadow, ray, t0, t1, t_field_end, u, NULL, out, counters);
}

void haze_integrate_ray(const haze_volume *vol, const haze_integrate_options *opts,
                        const haze_ray *ray, double t0, double t1, double u, haze_ray_result *out,
                        haze_counters *counters)
{
    haze_integrator in;
    haze_integrator_init(&in, vol, opts);
    haze_integrator_ray(&in, ray, t0, t1, u, out, counters);
}

void haze_integrate_shadow_ray(const haze_volume *shadow, const haze_integrate_options *so,
                               const haze_ray *ray, double t0, double t1, double t_field_end,
                               double u, haze_ray_result *out, haze_counters *counters)
{
    haze_medium m;
    haze_medium_init(&m, shadow, so, true);
    haze_medium_shadow_ray(&m, ray, t0, t1, t_field_end, u, out, counters);
}
