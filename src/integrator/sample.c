/* Reconstructing the grids along a ray. See sample.h. */
#include "sample.h"

#include <math.h>

#include "blur.h"

double haze_sample_clean(haze_accessor *acc, const double p[3], bool in_range, bool *bad)
{
    const double lim = HAZE_SAMPLE_INDEX_LIMIT;
    if (!in_range && !(fabs(p[0]) < lim && fabs(p[1]) < lim && fabs(p[2]) < lim))
        return haze_clean(acc->tree->background);
    return haze_sample_trilinear_clean(acc, p, bad);
}

static double sample_tree(haze_accessor *acc, haze_filter filter, const double p[3], bool in_range,
                          bool *bad)
{
    if (filter == HAZE_FILTER_TRILINEAR)
        return haze_sample_clean(acc, p, in_range, bad);
    /* Float coordinates near the origin (as always, so those renders stay bit for bit); beyond
     * 2^20 voxels, where a float resolves no better than 1/8 voxel, double ones. */
    const double near = 1048576.0;
    const bool small = fabs(p[0]) < near && fabs(p[1]) < near && fabs(p[2]) < near;
    float d;
    if (filter == HAZE_FILTER_NEAREST)
        d = small ? haze_sample_nearest(acc, (float)p[0], (float)p[1], (float)p[2])
                  : haze_sample_nearest_d(acc, p);
    else
        d = small ? haze_sample_tricubic(acc, (float)p[0], (float)p[1], (float)p[2])
                  : haze_sample_tricubic_d(acc, p);
    const double v = haze_clean(d);
    if (v == 0.0 && d != 0.0f)
        *bad = true;
    return v;
}

double haze_grid_sample(haze_grid_ray *g, double t, haze_filter filter, bool in_range, bool *bad)
{
    const haze_iray *r = &g->ray;
    double p[3] = {r->origin[0] + t * r->dir[0], r->origin[1] + t * r->dir[1],
                   r->origin[2] + t * r->dir[2]};
    if (g->blur != NULL)
        haze_ray_blur_displace(g->blur, g->acc.tree, t, p);
    return sample_tree(&g->acc, filter, p, in_range, bad);
}

double haze_ray_density(haze_ray_state *rs, double t)
{
    bool bad = false;
    const haze_medium *md = rs->medium;
    const double v = haze_grid_sample(&rs->grid.density, t, md->opts.filter, md->in_range, &bad);
    rs->c->samples++;
    if (bad)
        rs->c->bad_samples++;
    return v;
}

void haze_ray_color(haze_ray_state *rs, double t, double col[3])
{
    bool bad = false;
    for (int c = 0; c < 3; ++c)
        col[c] = haze_grid_sample(&rs->grid.color[c], t, rs->medium->opts.filter, false, &bad);
    rs->c->color_lookups++;
}

void haze_ray_hint(haze_ray_state *rs, const haze_span *s)
{
    /* The DDA found the leaf this DATA span starts in: the density accessor starts there, so the
     * first sample needs no descent from the root. */
    if (s->leaf == NULL)
        return;
    haze_accessor *acc = &rs->grid.density.acc;
    acc->leaf = s->leaf;
    for (int a = 0; a < 3; ++a)
        acc->leaf_key[a] = s->leaf->origin[a];
    if (s->lower != NULL) {
        acc->lower = s->lower;
        for (int a = 0; a < 3; ++a)
            acc->lower_key[a] = s->lower->origin[a];
    }
}

void haze_density_gradient(haze_ray_state *rs, const double p[3], double g_ws[3])
{
    const haze_medium *md = rs->medium;
    float gi[3];
    haze_sample_gradient(&rs->grid.density.acc, md->opts.filter, (float)p[0], (float)p[1],
                         (float)p[2], gi);
    rs->c->samples += 6;
    /* World gradient: the transpose of world_to_index applied to the index gradient. */
    const double(*w)[4] = md->vol.density->world_to_index;
    for (int a = 0; a < 3; ++a)
        g_ws[a] = w[0][a] * (double)gi[0] + w[1][a] * (double)gi[1] + w[2][a] * (double)gi[2];
}

void haze_ray_gradient(haze_ray_state *rs, double t, double g_ws[3])
{
    const haze_iray *r = &rs->grid.density.ray;
    double p[3] = {r->origin[0] + t * r->dir[0], r->origin[1] + t * r->dir[1],
                   r->origin[2] + t * r->dir[2]};
    if (rs->grid.density.blur != NULL)
        haze_ray_blur_displace(rs->grid.density.blur, rs->grid.density.acc.tree, t, p);
    haze_density_gradient(rs, p, g_ws);
}
