/* Motion blur along a ray. See blur.h. */
#include "blur.h"

#include <math.h>

#include "haze/motion.h"

void haze_ray_blur_init(haze_ray_blur *b, const haze_motion *motion, double time_s,
                        const haze_ray *ray_ws)
{
    b->motion = motion;
    b->time_s = time_s;
    const haze_tree *v = motion->velocity[0];
    for (int c = 0; c < 3; ++c)
        haze_accessor_init(&b->vel[c], motion->velocity[c]);
    for (int r = 0; r < 3; ++r) {
        const double *w = v->world_to_index[r];
        b->vel_ray.origin[r] =
            w[0] * ray_ws->origin[0] + w[1] * ray_ws->origin[1] + w[2] * ray_ws->origin[2] + w[3];
        b->vel_ray.dir[r] = w[0] * ray_ws->dir[0] + w[1] * ray_ws->dir[1] + w[2] * ray_ws->dir[2];
    }
    b->t_last = (double)NAN;
}

/* The velocity's component c at index point p: trilinear over the raw (signed) voxels. */
static double velocity_at(haze_accessor *acc, const double p[3])
{
    const double lim = HAZE_SAMPLE_INDEX_LIMIT;
    if (!(fabs(p[0]) < lim && fabs(p[1]) < lim && fabs(p[2]) < lim))
        return (double)acc->tree->background;
    int32_t ijk[3];
    double f[3];
    haze_index_cell(p, ijk, f);
    float c[8];
    haze_sample_cell(acc, ijk[0], ijk[1], ijk[2], c);
    return haze_trilerp_d(c, f[0], f[1], f[2]);
}

void haze_ray_blur_displace(haze_ray_blur *b, const haze_tree *tree, double t, double p[3])
{
    if (t != b->t_last) {
        const haze_iray *r = &b->vel_ray;
        const double q[3] = {r->origin[0] + t * r->dir[0], r->origin[1] + t * r->dir[1],
                             r->origin[2] + t * r->dir[2]};
        double v[3];
        for (int c = 0; c < 3; ++c)
            v[c] = velocity_at(&b->vel[c], q);
        const double(*m)[3] = b->motion->to_world;
        for (int a = 0; a < 3; ++a)
            b->displacement_ws[a] = -(m[a][0] * v[0] + m[a][1] * v[1] + m[a][2] * v[2]) * b->time_s;
        b->t_last = t;
    }
    const double *d = b->displacement_ws;
    for (int a = 0; a < 3; ++a) {
        const double *w = tree->world_to_index[a];
        p[a] += w[0] * d[0] + w[1] * d[1] + w[2] * d[2];
    }
}
