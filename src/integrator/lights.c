/* Shadow rays, the lights' contributions, the light lattice and the in-scattered radiance. See
 * lights.h. */
#include "lights.h"

#include <math.h>
#include <string.h>

#include "haze/light_cache.h"
#include "haze/shadow_extent.h"

/* The integrator's one recursion: a shadow ray is integrated by the integrator itself
 * (rs->trace_shadow is haze_medium_shadow_ray), from inside the primary ray that needs it. It is
 * bounded: the shadow medium (haze_shadow_setup) has no lights, so a shadow ray never scatters and
 * never traces another shadow ray (its trace_shadow is NULL); the depth is at most one, and the
 * shadow ray's state is its own, on this stack. */
static void trace_shadow_ray(haze_ray_state *rs, const double p[3], const double dir[3],
                             double dist, double reach, double u, haze_ray_result *r)
{
    const haze_ray ray = {{p[0], p[1], p[2]}, {dir[0], dir[1], dir[2]}};
    haze_counters sc;
    memset(&sc, 0, sizeof sc);
    /* From the primary ray's tree position: its density accessor last looked near p. */
    rs->trace_shadow(rs->shadow, &ray, 0.0, dist, reach, u, &rs->grid.density.acc, r, &sc);
    rs->c->shadow_samples += sc.samples;
    rs->c->shadow_rays += sc.rays;
    rs->c->nodes_visited += sc.nodes_visited;
    rs->c->tentative += sc.tentative;
}

/* Shadow transmittance T from world point p toward the light along unit dir over [0, dist], and
 * its optical depth tau when tau is not NULL. */
static void shadow_transmittance(haze_ray_state *rs, int light, const double p[3],
                                 const double dir[3], double dist, double T[3], double tau[3])
{
    const haze_volume *vol = &rs->medium->vol;
    if (vol->light_cache != NULL && vol->light_cache[light] != NULL) {
        /* The cached optical depth per unit absorption at p. */
        const haze_light_cache *cache = vol->light_cache[light];
        haze_accessor own, *acc = &own;
        if (light < HAZE_RAY_CACHE_ACCESSORS) {
            acc = &rs->cache_acc[light];
            if (!((rs->cache_ready >> light) & 1u)) {
                haze_accessor_init(acc, cache->tree);
                rs->cache_ready |= 1u << light;
            }
        } else {
            haze_accessor_init(acc, cache->tree);
        }
        const double depth =
            haze_light_cache_depth(cache, acc, &rs->grid.density.acc, p, &rs->c->samples);
        rs->c->light_cache_lookups++;
        for (int c = 0; c < 3; ++c) {
            const double a =
                vol->material.absorption[c] > 0.0f ? (double)vol->material.absorption[c] : 0.0;
            T[c] = exp(-depth * a);
            if (tau != NULL)
                tau[c] = depth * a;
        }
        return;
    }
    /* A directional light's extent map: nothing toward the light, or where the data ends. */
    double reach = HUGE_VAL;
    if (vol->shadow_extent != NULL && vol->shadow_extent[light] != NULL) {
        reach = haze_shadow_extent_reach(vol->shadow_extent[light], p);
        if (!(reach > 0.0)) {
            for (int c = 0; c < 3; ++c) {
                T[c] = 1.0;
                if (tau != NULL)
                    tau[c] = 0.0;
            }
            return;
        }
    }
    const haze_medium *sm = rs->shadow;
    HAZE_ASSERT(sm != NULL);
    const bool ratio = sm->opts.estimator == HAZE_ESTIMATOR_RATIO;
    haze_ray_result r;
    trace_shadow_ray(rs, p, dir, dist, reach, ratio ? haze_ray_uniform(rs) : rs->u, &r);
    for (int c = 0; c < 3; ++c) {
        T[c] = ratio ? (double)r.transmittance[c] : exp(-r.optical_depth[c]);
        if (tau != NULL) /* ratio: the depth of its estimate, 1000 (T = 0 in double) for none */
            tau[c] = !ratio ? r.optical_depth[c] : (T[c] > 0.0 ? -log(T[c]) : 1000.0);
    }
}

/* Light i arriving at world point p, scattered toward the eye: its radiance times the phase
 * function before the shadow (L0), and the shadow's transmittance (T) and optical depth (tau,
 * when not NULL): L = L0 T. False when nothing arrives; then no shadow ray is traced. */
static bool light_parts(haze_ray_state *rs, int i, const double p[3], const double to_eye[3],
                        double L0[3], double T[3], double tau[3])
{
    const haze_medium *md = rs->medium;
    const haze_light *l = &md->vol.lights[i];
    double dir[3], dist;
    if (!haze_light_toward(l, p, dir, &dist))
        return false;
    double scale = l->type == HAZE_LIGHT_DIRECTIONAL ? 1.0 : 1.0 / (dist * dist);
    if (l->type == HAZE_LIGHT_SPOT) {
        const double c =
            -(dir[0] * l->direction[0] + dir[1] * l->direction[1] + dir[2] * l->direction[2]);
        double f = (c - l->cos_outer) / (l->cos_inner - l->cos_outer);
        f = f < 0.0 ? 0.0 : (f > 1.0 ? 1.0 : f);
        scale *= f * f * (3.0 - 2.0 * f);
    }
    if (scale == 0.0)
        return false;
    /* The phase angle: light travels along -dir, the scattered light toward the eye. */
    const double cos_theta = -(dir[0] * to_eye[0] + dir[1] * to_eye[1] + dir[2] * to_eye[2]);
    const double phase = haze_phase_hg(cos_theta, (double)md->vol.material.phase_g);
    for (int c = 0; c < 3; ++c)
        L0[c] = l->color[c] * scale * phase;
    shadow_transmittance(rs, i, p, dir, dist, T, tau);
    return true;
}

/* The world point at t on the ray, and the direction toward the eye. */
static void ray_point(const haze_ray_state *rs, double t, double p[3], double to_eye[3])
{
    for (int a = 0; a < 3; ++a) {
        p[a] = rs->ray_ws.origin[a] + t * rs->ray_ws.dir[a];
        to_eye[a] = -rs->ray_ws.dir[a];
    }
}

/* Light i at p toward the eye, shadowed, added to L. */
static void add_light(haze_ray_state *rs, int i, const double p[3], const double to_eye[3],
                      double L[3])
{
    const haze_light *l = &rs->medium->vol.lights[i];
    const bool off = (rs->medium->lights_off >> i) & 1u; /* traced all the same: see lights_off */
    if (l->type == HAZE_LIGHT_AMBIENT) {
        for (int c = 0; c < 3 && !off; ++c)
            L[c] += l->color[c];
        return;
    }
    double L0[3], T[3];
    if (light_parts(rs, i, p, to_eye, L0, T, NULL) && !off)
        for (int c = 0; c < 3; ++c)
            L[c] += L0[c] * T[c];
}

static void in_scatter(haze_ray_state *rs, double t, double L[3])
{
    double p[3], to_eye[3];
    ray_point(rs, t, p, to_eye);
    L[0] = L[1] = L[2] = 0.0;
    for (int i = 0; i < rs->medium->vol.light_count; ++i)
        add_light(rs, i, p, to_eye, L);
}

/* A lattice point of the scatter step: per light (the first HAZE_LIGHT_LATTICE_LIGHTS but ambient
 * ones), the unshadowed radiance and the shadow's optical depth. */
static void light_point(haze_ray_state *rs, double t, haze_light_point *q)
{
    const haze_medium *md = rs->medium;
    double p[3], to_eye[3];
    ray_point(rs, t, p, to_eye);
    const int n = md->vol.light_count < HAZE_LIGHT_LATTICE_LIGHTS ? md->vol.light_count
                                                                  : HAZE_LIGHT_LATTICE_LIGHTS;
    for (int i = 0; i < n; ++i) {
        double T[3];
        if (md->vol.lights[i].type == HAZE_LIGHT_AMBIENT ||
            !light_parts(rs, i, p, to_eye, q->L0[i], T, q->tau[i]))
            for (int c = 0; c < 3; ++c)
                q->L0[i][c] = q->tau[i][c] = 0.0;
    }
}

/* The spacing of the next light lattice point: ds / sqrt(T sqrt(W)), at most 16 ds, with T the
 * ray's transmittance and W the shadow transmittance of the brightest lattice light at the last
 * point (1 with an ambient light or lights past the lattice). docs/estimators.md says why. */
static double light_lattice_spacing(const haze_ray_state *rs)
{
    const haze_medium *md = rs->medium;
    double T = rs->sum.T[0] > rs->sum.T[1] ? rs->sum.T[0] : rs->sum.T[1];
    T = T > rs->sum.T[2] ? T : rs->sum.T[2];
    if (rs->light_lattice.ok) {
        const haze_light_point *q = &rs->light_lattice.point[1];
        double W = md->vol.light_count > HAZE_LIGHT_LATTICE_LIGHTS ? 1.0 : 0.0;
        for (int i = 0; i < md->vol.light_count && i < HAZE_LIGHT_LATTICE_LIGHTS && W < 1.0; ++i) {
            if (md->vol.lights[i].type == HAZE_LIGHT_AMBIENT) {
                W = 1.0;
                break;
            }
            double least = q->tau[i][0];
            for (int c = 1; c < 3; ++c)
                least = q->tau[i][c] < least ? q->tau[i][c] : least;
            const double w = exp(-least);
            W = w > W ? w : W;
        }
        T *= sqrt(W);
    }
    return T > 1.0 / 256.0 ? rs->light_lattice.ds / sqrt(T) : 16.0 * rs->light_lattice.ds;
}

/* Moves the light lattice's window so that it covers t: t[0] <= t <= t[1], or with `ahead`,
 * t[0] <= t < t[1] (the interval that starts at t). The lattice starts on the base lattice
 * t_in + (k + u) ds and spaces its points by light_lattice_spacing; points come in
 * increasing t, so the window mostly moves by one point. False when t is outside the lattice's
 * range (not a finite time past t_in). */
static bool light_lattice_cover(haze_ray_state *rs, double t, bool ahead)
{
#define COVERED                                                                                    \
    (rs->light_lattice.ok && t >= rs->light_lattice.t[0] &&                                        \
     (ahead ? t < rs->light_lattice.t[1] : t <= rs->light_lattice.t[1]))
    if (COVERED)
        return true;
    for (int shifts = 0; rs->light_lattice.ok && t >= rs->light_lattice.t[1] && shifts < 4;
         ++shifts) {
        rs->light_lattice.point[0] = rs->light_lattice.point[1];
        rs->light_lattice.t[0] = rs->light_lattice.t[1];
        rs->light_lattice.t[1] += light_lattice_spacing(rs);
        light_point(rs, rs->light_lattice.t[1], &rs->light_lattice.point[1]);
        if (COVERED)
            return true;
    }
    /* A fresh start (the first node, or past a gap): the base lattice's point at or before t. */
    const double f = floor((t - rs->t_in) / rs->light_lattice.ds - rs->u);
    if (!(f >= -1.0 && f < 1e15))
        return false;
    rs->light_lattice.t[0] = rs->t_in + (f + rs->u) * rs->light_lattice.ds;
    rs->light_lattice.t[1] = rs->light_lattice.t[0] + light_lattice_spacing(rs);
    if (rs->light_lattice.t[0] > t)
        rs->light_lattice.t[0] = t; /* rounding */
    if (!(rs->light_lattice.t[1] > t))
        rs->light_lattice.t[1] = nextafter(t, HUGE_VAL);
    light_point(rs, rs->light_lattice.t[0], &rs->light_lattice.point[0]);
    light_point(rs, rs->light_lattice.t[1], &rs->light_lattice.point[1]);
    rs->light_lattice.ok = true;
    return true;
#undef COVERED
}

double haze_light_lattice_next(haze_ray_state *rs, double t)
{
    return light_lattice_cover(rs, t, true) ? rs->light_lattice.t[1] : HUGE_VAL;
}

/* The lights at t from the lattice: each light's unshadowed radiance and shadow optical depth
 * linear between the two points around t, so the shadow falls off exponentially between them as
 * it does through a uniform medium. Lights past the lattice's HAZE_LIGHT_LATTICE_LIGHTS, and
 * ambient ones, are evaluated at t itself. */
static void in_scatter_lattice(haze_ray_state *rs, double t, double L[3])
{
    const haze_medium *md = rs->medium;
    if (!light_lattice_cover(rs, t, false)) {
        in_scatter(rs, t, L); /* outside the lattice's range: at t itself */
        return;
    }
    const double span = rs->light_lattice.t[1] - rs->light_lattice.t[0];
    const double w = span > 0.0 ? (t - rs->light_lattice.t[0]) / span : 0.0;
    const haze_light_point *a = &rs->light_lattice.point[0], *b = &rs->light_lattice.point[1];
    double p[3], to_eye[3];
    ray_point(rs, t, p, to_eye);
    L[0] = L[1] = L[2] = 0.0;
    for (int i = 0; i < md->vol.light_count; ++i) {
        if (i >= HAZE_LIGHT_LATTICE_LIGHTS || md->vol.lights[i].type == HAZE_LIGHT_AMBIENT) {
            add_light(rs, i, p, to_eye, L);
            continue;
        }
        if ((md->lights_off >> i) & 1u)
            continue; /* its lattice points are still evaluated, as in the beauty */
        double T = 1.0, tau_prev = 0.0;
        for (int c = 0; c < 3; ++c) {
            const double L0 = a->L0[i][c] + (b->L0[i][c] - a->L0[i][c]) * w;
            const double tau = a->tau[i][c] + (b->tau[i][c] - a->tau[i][c]) * w;
            if (c == 0 || tau != tau_prev) /* grey media: one exponential */
                T = exp(-tau);
            tau_prev = tau;
            L[c] += L0 * T;
        }
    }
}

void haze_ray_scatter_field(haze_ray_state *rs, double t, double qs[3])
{
    const haze_medium *md = rs->medium;
    qs[0] = qs[1] = qs[2] = 0.0;
    if (!md->scatters)
        return;
    double L[3];
    if (rs->light_lattice.ds > 0.0)
        in_scatter_lattice(rs, t, L);
    else
        in_scatter(rs, t, L);
    for (int c = 0; c < 3; ++c)
        qs[c] = (double)md->vol.material.albedo[c] * L[c];
}

void haze_ray_scatter(haze_ray_state *rs, double t, double d, double qs[3])
{
    if (d > 0.0) {
        haze_ray_scatter_field(rs, t, qs);
        return;
    }
    qs[0] = qs[1] = qs[2] = 0.0;
}

void haze_shadow_setup(const haze_volume *vol, const haze_integrate_options *opts,
                       haze_volume *shadow, haze_integrate_options *so)
{
    *shadow = *vol;
    shadow->material.model = HAZE_MODEL_ABSORPTION;
    shadow->temperature = NULL;
    shadow->emission = NULL;
    shadow->color[0] = shadow->color[1] = shadow->color[2] = NULL;
    shadow->lights = NULL;
    shadow->light_count = 0;
    shadow->light_cache = NULL;
    shadow->shadow_extent = NULL;
    *so = *opts;
    so->step_voxels =
        vol->shadow_step_voxels > 0.0 ? vol->shadow_step_voxels : HAZE_SHADOW_STEP_VOXELS;
    so->t_min = 1e-9; /* the shadow is multiplied in: stop only once it is negligible */
    so->compositing = HAZE_COMPOSITE_FRONT_TO_BACK;
    if (so->shadow_estimator > 0)
        so->estimator = (haze_estimator)(so->shadow_estimator - 1);
    if (so->estimator == HAZE_ESTIMATOR_REFERENCE)
        so->estimator = HAZE_ESTIMATOR_EXACT; /* transmittance is exact already */
}
