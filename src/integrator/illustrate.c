/* The illustration effects on a ray's samples. See illustrate.h. */
#include "illustrate.h"

#include <math.h>

#include "haze/illustration.h"

double haze_illustrate_voxel_length(const double w[4][4])
{
    const double det = w[0][0] * (w[1][1] * w[2][2] - w[1][2] * w[2][1]) -
                       w[0][1] * (w[1][0] * w[2][2] - w[1][2] * w[2][0]) +
                       w[0][2] * (w[1][0] * w[2][1] - w[1][1] * w[2][0]);
    const double vox = fabs(det) > 0.0 && isfinite(det) ? 1.0 / cbrt(fabs(det)) : 0.0;
    return isfinite(vox) ? vox : 0.0;
}

static double dot3(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/* a / |a| into out; false (out untouched) when a has no usable length. */
static bool unit3(const double a[3], double out[3])
{
    const double len = sqrt(dot3(a, a));
    if (!(len > 1e-12) || !isfinite(len))
        return false;
    for (int k = 0; k < 3; ++k)
        out[k] = a[k] / len;
    return true;
}

/* The unit direction toward the light: the first directional light's, else a headlight. */
static void light_direction(const haze_ray_state *rs, const double v[3], double l[3])
{
    const haze_volume *vol = &rs->medium->vol;
    for (int i = 0; i < vol->light_count; ++i) {
        const haze_light *li = &vol->lights[i];
        const double d[3] = {-li->direction[0], -li->direction[1], -li->direction[2]};
        if (li->type == HAZE_LIGHT_DIRECTIONAL && unit3(d, l))
            return;
    }
    for (int a = 0; a < 3; ++a)
        l[a] = -v[a];
}

/* Whether every voxel in the index box [lo, hi] (inclusive) is 0 after cleaning, as far as the
 * tree's tiles tell: each 8^3 block of the box is probed once, and a leaf there counts as data.
 * Then every density sample that reads only voxels of the box is 0, and so is every gradient. */
static bool box_is_empty(haze_accessor *acc, const double lo[3], const double hi[3])
{
    int32_t a[3], b[3];
    for (int k = 0; k < 3; ++k) {
        if (!(lo[k] > -1e9 && hi[k] < 1e9))
            return false; /* far out (or NaN): leave it to the sampler */
        a[k] = (int32_t)floor(lo[k]);
        b[k] = (int32_t)floor(hi[k]);
    }
    for (int32_t i = a[0] & ~7; i <= b[0]; i += 8)
        for (int32_t j = a[1] & ~7; j <= b[1]; j += 8)
            for (int32_t k = a[2] & ~7; k <= b[2]; k += 8) {
                const haze_probe pr = haze_accessor_probe(acc, i, j, k);
                if (pr.level == HAZE_LEVEL_LEAF || haze_clean(pr.value) != 0.0)
                    return false;
            }
    return true;
}

/* The largest gradient magnitude (per voxel) on the halo's ring around the sample at t: radius
 * radius_voxels voxel lengths in the plane perpendicular to v, HAZE_HALO_RING points starting on
 * u1 = unit(v x e), e the coordinate axis least parallel to v, and turning toward u2 = v x u1. */
static double ring_max(haze_ray_state *rs, double t, const double v[3])
{
    const haze_medium *md = rs->medium;
    int axis = 0;
    for (int a = 1; a < 3; ++a)
        if (fabs(v[a]) < fabs(v[axis]))
            axis = a;
    const double e[3] = {axis == 0, axis == 1, axis == 2};
    const double ve[3] = {v[1] * e[2] - v[2] * e[1], v[2] * e[0] - v[0] * e[2],
                          v[0] * e[1] - v[1] * e[0]};
    double u1[3], u2[3];
    if (!unit3(ve, u1))
        return 0.0;
    u2[0] = v[1] * u1[2] - v[2] * u1[1];
    u2[1] = v[2] * u1[0] - v[0] * u1[2];
    u2[2] = v[0] * u1[1] - v[1] * u1[0];
    const double radius = md->vol.material.illustration.halo.radius_voxels * md->voxel_length;
    const double(*w)[4] = md->vol.density->world_to_index;
    const haze_iray *r = &rs->grid.density.ray;
    /* The ring and every sample its gradients read lie within the ring's index extent plus 3
     * voxels (the central difference's one and the widest filter's two); with no data there, G
     * is 0 and the ring need not be read. */
    double lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
        const double c = r->origin[a] + t * r->dir[a];
        const double ext =
            radius * sqrt(w[a][0] * w[a][0] + w[a][1] * w[a][1] + w[a][2] * w[a][2]) + 3.0;
        lo[a] = c - ext;
        hi[a] = c + ext;
    }
    if (box_is_empty(&rs->grid.density.acc, lo, hi))
        return 0.0;
    double best = 0.0;
    /* The ring's angles 2 pi k / 8: cosines and sines. */
    static const double h = 0.70710678118654752440;
    static const double cs[HAZE_HALO_RING] = {1.0, h, 0.0, -h, -1.0, -h, 0.0, h};
    static const double sn[HAZE_HALO_RING] = {0.0, h, 1.0, h, 0.0, -h, -1.0, -h};
    for (int k = 0; k < HAZE_HALO_RING; ++k) {
        double off[3], p[3], g[3];
        for (int a = 0; a < 3; ++a)
            off[a] = radius * (cs[k] * u1[a] + sn[k] * u2[a]);
        for (int a = 0; a < 3; ++a)
            p[a] = r->origin[a] + t * r->dir[a] + w[a][0] * off[0] + w[a][1] * off[1] +
                   w[a][2] * off[2];
        haze_density_gradient(rs, p, g);
        const double m = sqrt(dot3(g, g)) * md->voxel_length;
        if (m > best && isfinite(m))
            best = m;
    }
    return best;
}

void haze_ray_illustrate(haze_ray_state *rs, double t, const double g[3], double *opacity,
                         double color[3])
{
    const haze_medium *md = rs->medium;
    const haze_illustration *il = &md->vol.material.illustration;
    rs->c->illustrated_samples++;
    double v[3] = {0.0, 0.0, 1.0}, n[3] = {0.0, 0.0, 0.0};
    unit3(rs->ray_ws.dir, v);
    const double len = sqrt(dot3(g, g)), mag = len * md->voxel_length;
    const double gv = isfinite(mag) ? mag : 0.0;
    const double minus_g[3] = {-g[0], -g[1], -g[2]};
    const bool has_normal = unit3(minus_g, n); /* outward: toward lower density */
    double o = *opacity;
    if (il->boundary.enabled)
        o = haze_boundary_opacity(&il->boundary, o, gv);
    if (il->silhouette.enabled) {
        const double nv = has_normal ? dot3(n, v) : 1.0, s2 = 1.0 - nv * nv;
        o = haze_silhouette_opacity(&il->silhouette, o, s2 > 0.0 ? sqrt(s2) : 0.0);
    }
    if (il->tone.enabled) {
        double l[3];
        light_direction(rs, v, l);
        haze_tone_color(&il->tone, color, has_normal ? dot3(n, l) : 0.0, color);
    }
    if (il->halo.enabled)
        haze_halo_composite(&il->halo, haze_halo_strength(&il->halo, ring_max(rs, t, v), gv), &o,
                            color);
    if (il->distance.enabled) {
        const double depth = t * sqrt(dot3(rs->ray_ws.dir, rs->ray_ws.dir));
        haze_distance_color(&il->distance, color, depth, color);
    }
    *opacity = o;
}
