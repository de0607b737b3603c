/* The default look's two measurements: the optical depth the camera sees through the data (for
 * the density scale) and the luminance percentile of the rendered image (for the exposure). */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>

#include "look.h"

#define PROBE_X 64
#define PROBE_Y 36
#define PROBE_MAX_STEPS 8192 /* per ray; longer rays take longer steps */

static float clean(float v)
{
    return v > 0.0f && isfinite(v) ? v : 0.0f; /* as the samplers read NaN and negative values */
}

/* [t0, t1] of o + t d inside the index box b grown by half a voxel; false when it misses. */
static bool clip(const haze_ibox *b, const double o[3], const double d[3], double *t0, double *t1)
{
    double lo = 0.0, hi = HUGE_VAL;
    for (int a = 0; a < 3; ++a) {
        const double bl = b->min[a] - 0.5, bh = b->max[a] + 0.5;
        if (d[a] == 0.0) {
            if (o[a] < bl || o[a] > bh)
                return false;
            continue;
        }
        double ta = (bl - o[a]) / d[a], tb = (bh - o[a]) / d[a];
        if (ta > tb) {
            const double t = ta;
            ta = tb;
            tb = t;
        }
        lo = fmax(lo, ta);
        hi = fmin(hi, tb);
    }
    *t0 = lo;
    *t1 = hi;
    return lo < hi;
}

/* The density integral along one world ray (unit dir), through the tree's data box. */
static double column(haze_accessor *acc, const haze_tree *t, const haze_ray *ray)
{
    double o[3], d[3];
    haze_affine_point(t->world_to_index, ray->origin, o);
    for (int a = 0; a < 3; ++a)
        d[a] = t->world_to_index[a][0] * ray->dir[0] + t->world_to_index[a][1] * ray->dir[1] +
               t->world_to_index[a][2] * ray->dir[2];
    const double speed = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]); /* voxels per unit t */
    double t0, t1;
    if (!(speed > 0.0) || !clip(&t->data_bbox, o, d, &t0, &t1))
        return 0.0;
    double dt = 0.5 / speed; /* half a voxel */
    if ((t1 - t0) / dt > PROBE_MAX_STEPS)
        dt = (t1 - t0) / PROBE_MAX_STEPS;
    double sum = 0.0;
    for (double s = t0 + 0.5 * dt; s < t1; s += dt) {
        const int32_t i = (int32_t)floor(o[0] + s * d[0] + 0.5);
        const int32_t j = (int32_t)floor(o[1] + s * d[1] + 0.5);
        const int32_t k = (int32_t)floor(o[2] + s * d[2] + 0.5);
        sum += (double)clean(haze_accessor_value(acc, i, j, k)) * dt;
    }
    return sum;
}

static int compare_double(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static int compare_float(const void *a, const void *b)
{
    const float x = *(const float *)a, y = *(const float *)b;
    return (x > y) - (x < y);
}

double haze_cli_look_depth(const haze_tree *density, const haze_camera *cam, double p)
{
    double depth[PROBE_X * PROBE_Y];
    int n = 0;
    haze_accessor acc;
    haze_accessor_init(&acc, density);
    for (int y = 0; y < PROBE_Y; ++y)
        for (int x = 0; x < PROBE_X; ++x) {
            haze_ray ray;
            haze_camera_ray(cam, (x + 0.5) * cam->width / PROBE_X,
                            (y + 0.5) * cam->height / PROBE_Y, &ray);
            const double c = column(&acc, density, &ray);
            if (c > 0.0 && isfinite(c))
                depth[n++] = c;
        }
    if (n == 0)
        return 0.0;
    qsort(depth, (size_t)n, sizeof depth[0], compare_double);
    return depth[(int)(p * (n - 1) + 0.5)];
}

double haze_cli_look_auto_ev(const haze_image *img, double p, double white)
{
    const float *r = haze_image_channel(img, "R"), *g = haze_image_channel(img, "G");
    const float *b = haze_image_channel(img, "B"), *a = haze_image_channel(img, "A");
    if (r == NULL || g == NULL || b == NULL || a == NULL)
        return 0.0;
    const size_t pixels = (size_t)img->width * (size_t)img->height;
    float *lum = malloc(pixels * sizeof *lum);
    if (lum == NULL)
        return 0.0;
    size_t n = 0;
    for (size_t i = 0; i < pixels; ++i)
        if (a[i] > 0.02f) {
            const float y = 0.2126f * r[i] + 0.7152f * g[i] + 0.0722f * b[i]; /* Rec. 709 */
            lum[n++] = isfinite(y) ? y : 0.0f;
        }
    double ev = 0.0;
    if (n > 0) {
        qsort(lum, n, sizeof lum[0], compare_float);
        const double y = (double)lum[(size_t)(p * (double)(n - 1) + 0.5)];
        if (y > 0.0)
            ev = fmin(30.0, fmax(-30.0, log2(white / y)));
    }
    free(lum);
    return ev;
}
