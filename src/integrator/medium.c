/* The medium's optical properties and shading. See medium.h. */
#include "medium.h"

#include <math.h>
#include <string.h>

#include "haze/blackbody.h"
#include "haze/motion.h"
#include "haze/sample_kernels.h"
#include "haze/transfer.h"
#include "illustrate.h"

/* Blinn-Phong factor (per channel) for the classification color, from the world gradient g. */
static void shade(const haze_ray_state *rs, const double g[3], double f[3])
{
    const haze_medium *md = rs->medium;
    const haze_shading *sh = &md->vol.material.shading;
    double n[3], len2 = 0.0;
    for (int a = 0; a < 3; ++a) {
        n[a] = -g[a];
        len2 += n[a] * n[a];
    }
    const double *v = rs->ray_ws.dir; /* toward the eye is -v */
    for (int c = 0; c < 3; ++c)
        f[c] = (double)sh->ambient;
    if (!(len2 > 1e-24) || !isfinite(len2)) {
        /* No gradient (a flat region): lit as if facing the light. */
        for (int c = 0; c < 3; ++c)
            f[c] += (double)sh->diffuse;
        return;
    }
    const double inv = 1.0 / sqrt(len2);
    for (int a = 0; a < 3; ++a)
        n[a] *= inv;
    int lit = 0;
    for (int i = 0; i <= md->vol.light_count; ++i) {
        double l[3], col[3] = {1.0, 1.0, 1.0};
        if (i < md->vol.light_count) {
            const haze_light *li = &md->vol.lights[i];
            if (li->type != HAZE_LIGHT_DIRECTIONAL)
                continue;
            for (int a = 0; a < 3; ++a) {
                l[a] = -li->direction[a];
                col[a] = li->color[a];
            }
        } else {
            if (lit > 0)
                break;
            for (int a = 0; a < 3; ++a)
                l[a] = -v[a]; /* headlight */
        }
        ++lit;
        double h[3], hl = 0.0;
        for (int a = 0; a < 3; ++a) {
            h[a] = l[a] - v[a];
            hl += h[a] * h[a];
        }
        const double nl = fabs(n[0] * l[0] + n[1] * l[1] + n[2] * l[2]);
        double nh = hl > 0.0 ? fabs(n[0] * h[0] + n[1] * h[1] + n[2] * h[2]) / sqrt(hl) : 0.0;
        const double spec = pow(nh, (double)sh->shininess);
        for (int c = 0; c < 3; ++c)
            f[c] += col[c] * ((double)sh->diffuse * nl + (double)sh->specular * spec);
    }
}

void haze_medium_constant(const haze_medium *md, double d, haze_props *p)
{
    memset(p, 0, sizeof *p);
    for (int c = 0; c < 3; ++c)
        p->k[c] = md->k_sigma[c] * d;
    if (md->emits && d > 0.0)
        for (int c = 0; c < 3; ++c) {
            if (md->k_sigma[c] > 0.0)
                p->q[c] = md->emit_over_absorb[c];
            else
                p->j0[c] = md->emit_sigma[c] * d;
        }
}

/* Multiplies the density's own sources in p (q and j0, before the grids' emission is added) by
 * the color at t, when the medium has a color grid and d > 0. */
static void tint(haze_ray_state *rs, double t, double d, haze_props *p)
{
    if (!rs->medium->tint || !(d > 0.0))
        return;
    double col[3];
    haze_ray_color(rs, t, col);
    for (int c = 0; c < 3; ++c) {
        p->q[c] *= col[c];
        p->j0[c] *= col[c];
    }
}

void haze_ray_grid_emission(haze_ray_state *rs, double t, double jf[3])
{
    const haze_medium *md = rs->medium;
    jf[0] = jf[1] = jf[2] = 0.0;
    const haze_material *mat = &md->vol.material;
    bool bad = false;
    if (md->emission_grid) {
        const double e = haze_grid_sample(&rs->grid.emission, t, md->opts.filter, false, &bad);
        rs->c->emission_lookups++;
        for (int c = 0; c < 3; ++c)
            jf[c] += mat->emission_scale * e * (double)mat->emission[c];
    }
    if (md->fire) {
        const double raw = haze_grid_sample(&rs->grid.temperature, t, md->opts.filter, false, &bad);
        rs->c->temperature_lookups++;
        const double kelvin = raw * mat->fire.temperature_scale + mat->fire.temperature_offset;
        if (raw > 0.0 && kelvin > 0.0) {
            float bb[3];
            haze_blackbody_lookup(md->vol.blackbody, kelvin, bb);
            const double r = kelvin / mat->fire.reference_kelvin, power = r * r * r * r;
            for (int c = 0; c < 3; ++c)
                jf[c] += mat->fire.intensity * power * (double)bb[c];
        }
    }
    if (md->emission_off)
        jf[0] = jf[1] = jf[2] = 0.0;
}

/* A classified sample with illustration: the gradient once for shading and the effects, then
 * the effects on the (shaded) color and the opacity, then the extinction of that opacity. */
static void classify_illustrated(haze_ray_state *rs, double t, const float col[3], float opacity,
                                 double ref, haze_props *p)
{
    const haze_medium *md = rs->medium;
    double g[3] = {0.0, 0.0, 0.0}, c[3], f[3] = {1.0, 1.0, 1.0};
    if (md->shade || md->illustrate_gradient)
        haze_ray_gradient(rs, t, g);
    if (md->shade)
        shade(rs, g, f);
    for (int k = 0; k < 3; ++k)
        c[k] = (double)col[k] * f[k];
    double o = (double)opacity;
    haze_ray_illustrate(rs, t, g, &o, c);
    const double k = haze_opacity_to_extinction(o, ref);
    for (int ch = 0; ch < 3; ++ch) {
        p->k[ch] = k;
        p->q[ch] = c[ch];
    }
}

void haze_ray_props(haze_ray_state *rs, double t, double d, haze_props *p)
{
    const haze_medium *md = rs->medium;
    if (md->classify) {
        memset(p, 0, sizeof *p);
        float col[3], opacity;
        haze_transfer_eval(md->vol.transfer, d, col, &opacity);
        if (!(opacity > 0.0f) && !md->illustrate_empty)
            return;
        const double ref = md->vol.material.opacity_step_voxels / rs->voxels_per_t;
        if (md->illustrate) {
            classify_illustrated(rs, t, col, opacity, ref, p);
            if (md->emission_off) /* a layer without the medium's own light (docs/aovs.md) */
                for (int c = 0; c < 3; ++c)
                    p->q[c] = 0.0;
            return;
        }
        const double k = haze_opacity_to_extinction((double)opacity, ref);
        double f[3] = {1.0, 1.0, 1.0};
        if (md->shade) {
            double g[3];
            haze_ray_gradient(rs, t, g);
            shade(rs, g, f);
        }
        for (int c = 0; c < 3; ++c) {
            p->k[c] = k;
            p->q[c] = md->emission_off ? 0.0 : (double)col[c] * f[c];
        }
        return;
    }
    haze_medium_constant(rs->medium, d, p);
    double qs[3], jf[3];
    haze_ray_scatter(rs, t, d, qs);
    for (int c = 0; c < 3; ++c)
        p->q[c] += qs[c];
    tint(rs, t, d, p); /* the density's own sources, not the grids' */
    haze_ray_grid_emission(rs, t, jf);
    for (int c = 0; c < 3; ++c)
        p->j0[c] += jf[c];
}

/* ---- The medium's constants, once per render ------------------------------------------------ */

void haze_medium_init(haze_medium *md, const haze_volume *vol, const haze_integrate_options *opts,
                      bool shadow)
{
    memset(md, 0, sizeof *md);
    md->vol = *vol;
    md->opts = *opts;
    haze_integrate_options_resolve(&md->opts);
    const haze_integrate_options *o = &md->opts;
    const haze_material *mat = &vol->material;
    md->subdivisions = o->estimator == HAZE_ESTIMATOR_REFERENCE ? o->reference_subdivisions : 1;
    md->classify = mat->model == HAZE_MODEL_TRANSFER_FUNCTION && vol->transfer != NULL;
    md->illustrate = md->classify && haze_illustration_active(&mat->illustration);
    md->illustrate_gradient =
        md->illustrate && haze_illustration_needs_gradient(&mat->illustration);
    md->illustrate_empty = md->illustrate && mat->illustration.halo.enabled;
    /* Tone shading takes Blinn-Phong's place. */
    md->shade =
        md->classify && mat->shading.enabled && !(md->illustrate && mat->illustration.tone.enabled);
    md->emits = haze_model_emits(mat->model);
    md->scatters = haze_volume_scatters(vol);
    md->fire = vol->temperature != NULL && vol->blackbody != NULL && md->emits &&
               mat->fire.intensity > 0.0 && mat->fire.reference_kelvin > 0.0;
    md->emission_grid = vol->emission != NULL && md->emits && mat->emission_scale > 0.0;
    md->grid_emits = md->fire || md->emission_grid;
    md->tint = md->emits && vol->color[0] != NULL && vol->color[1] != NULL && vol->color[2] != NULL;
    md->varying = md->scatters || md->tint || md->illustrate;
    md->tau_only = shadow && mat->model == HAZE_MODEL_ABSORPTION && !md->classify &&
                   (o->estimator == HAZE_ESTIMATOR_MARCH || o->estimator == HAZE_ESTIMATOR_EXACT) &&
                   o->compositing == HAZE_COMPOSITE_FRONT_TO_BACK;
    md->back_to_front =
        o->compositing == HAZE_COMPOSITE_BACK_TO_FRONT && o->estimator == HAZE_ESTIMATOR_MARCH;
    if (o->estimator == HAZE_ESTIMATOR_EXACT && md->scatters && o->scatter_step_voxels > 0.0 &&
        isfinite(o->scatter_step_voxels))
        md->scatter_step_voxels = o->scatter_step_voxels;
    md->k_max = 0.0;
    for (int c = 0; c < 3; ++c) {
        const double a = mat->absorption[c] > 0.0f ? (double)mat->absorption[c] : 0.0;
        md->k_sigma[c] = mat->sigma * a;
        if (md->k_sigma[c] > md->k_max)
            md->k_max = md->k_sigma[c];
        md->emit_over_absorb[c] = a > 0.0 ? (double)mat->emission[c] / a : 0.0;
        md->emit_sigma[c] = mat->sigma * (double)mat->emission[c];
        md->density_emits = md->density_emits || (md->emits && mat->emission[c] > 0.0f);
    }
    md->tau_stop = o->t_min > 0.0 ? -log(o->t_min) : HUGE_VAL;
    /* Samples stay inside the clipped data box, which is [min - 1, max + 1]. */
    const haze_tree *tree = vol->density;
    const int32_t limit = (int32_t)HAZE_SAMPLE_INDEX_LIMIT - 8;
    md->in_range = tree != NULL && o->filter != HAZE_FILTER_TRICUBIC;
    md->voxel_length = tree != NULL ? haze_illustrate_voxel_length(tree->world_to_index) : 0.0;
    for (int a = 0; a < 3 && md->in_range; ++a)
        md->in_range = tree->data_bbox.min[a] > -limit && tree->data_bbox.max[a] < limit;
    /* Motion blur: displaced samples may leave the data box, so they are range-checked. */
    if (tree != NULL && haze_motion_moves(vol->motion)) {
        md->motion = vol->motion;
        md->in_range = false;
    }
    md->kernels = haze_sample_kernels_get();
    md->batch_density = md->in_range && o->filter == HAZE_FILTER_TRILINEAR;
}
