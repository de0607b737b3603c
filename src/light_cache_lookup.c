/* Reading a light cache: the cached depth on the cache plane nearest p toward the light, plus the
 * exact depth of the segment from p to that plane. See light_cache.h and docs/estimators.md. */
#include "light_cache_segment.h"

#include "haze/light_cache.h"

#include <math.h>

#include "integrator/sample.h"

/* Simpson's rule between the crossings of the density's cell faces: the trilinear field is a
 * cubic along the segment inside each cell, so each piece is exact. */
double haze_segment_density(haze_accessor *density, const double a[3], const double b[3],
                            uint64_t *samples)
{
    double d[3], next[3], step[3];
    for (int k = 0; k < 3; ++k) {
        d[k] = b[k] - a[k];
        if (d[k] != 0.0) {
            const double face = d[k] > 0.0 ? floor(a[k]) + 1.0 : ceil(a[k]) - 1.0;
            next[k] = (face - a[k]) / d[k];
            step[k] = 1.0 / fabs(d[k]);
        } else {
            next[k] = step[k] = HUGE_VAL;
        }
    }
    bool bad = false;
    double t = 0.0, f0 = haze_sample_clean(density, a, false, &bad), sum = 0.0;
    uint64_t n = 1;
    while (t < 1.0) {
        int k = next[0] < next[1] ? 0 : 1;
        k = next[2] < next[k] ? 2 : k;
        const double t1 = next[k] < 1.0 ? next[k] : 1.0;
        if (t1 > t) {
            const double tm = 0.5 * (t + t1);
            const double pm[3] = {a[0] + tm * d[0], a[1] + tm * d[1], a[2] + tm * d[2]};
            const double p1[3] = {a[0] + t1 * d[0], a[1] + t1 * d[1], a[2] + t1 * d[2]};
            const double fm = haze_sample_clean(density, pm, false, &bad);
            const double f1 = haze_sample_clean(density, p1, false, &bad);
            sum += (t1 - t) * (f0 + 4.0 * fm + f1) / 6.0;
            f0 = f1;
            n += 2;
        }
        t = t1;
        for (int c = 0; c < 3; ++c)
            while (next[c] <= t)
                next[c] += step[c];
    }
    *samples += n;
    return sum;
}

double haze_segment_density_gauss(haze_accessor *density, const double a[3], const double b[3],
                                  uint64_t *samples)
{
    double span = 0.0;
    for (int k = 0; k < 3; ++k)
        span = fabs(b[k] - a[k]) > span ? fabs(b[k] - a[k]) : span;
    const int n = span < 1.0 ? 1 : (span < 64.0 ? (int)ceil(span) : 64);
    const double g = 0.5 / sqrt(3.0); /* 2-point Gauss-Legendre nodes at 1/2 -+ g */
    bool bad = false;
    double sum = 0.0;
    for (int i = 0; i < n; ++i)
        for (int s = -1; s <= 1; s += 2) {
            const double t = ((double)i + 0.5 + s * g) / n;
            const double p[3] = {a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]),
                                 a[2] + t * (b[2] - a[2])};
            sum += haze_sample_clean(density, p, false, &bad);
        }
    *samples += 2u * (uint64_t)n;
    return sum / (2.0 * n);
}

static double length3(const double v[3])
{
    return sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}

double haze_light_segment_depth(const double (*index_to_world)[4], double sigma,
                                haze_accessor *density, const double q0[3], const double q1[3],
                                bool exact, uint64_t *samples)
{
    const haze_tree *dt = density->tree;
    double w0[3], w1[3], a[3], b[3], dw[3];
    haze_affine_point(index_to_world, q0, w0);
    haze_affine_point(index_to_world, q1, w1);
    haze_affine_point((const double(*)[4])dt->world_to_index, w0, a);
    haze_affine_point((const double(*)[4])dt->world_to_index, w1, b);
    for (int k = 0; k < 3; ++k)
        dw[k] = w1[k] - w0[k];
    const double len = length3(dw);
    if (!(len > 0.0))
        return 0.0;
    return sigma * len *
           (exact ? haze_segment_density(density, a, b, samples)
                  : haze_segment_density_gauss(density, a, b, samples));
}

double haze_light_cache_depth(const haze_light_cache *c, haze_accessor *cache_acc,
                              haze_accessor *density_acc, const double p[3], uint64_t *samples)
{
    const double(*m)[4] = (const double(*)[4])c->tree->index_to_world;
    double q[3];
    haze_affine_point((const double(*)[4])c->tree->world_to_index, p, q);
    bool bad = false;
    if (!c->segment)
        return haze_sample_clean(cache_acc, q, false, &bad);
    /* Toward the light in the cache's index space; the plane across its dominant axis. */
    double d[3] = {0.0, 0.0, 1.0};
    if (!c->aligned)
        for (int k = 0; k < 3; ++k)
            d[k] = c->light_index[k] - q[k];
    int a = fabs(d[0]) > fabs(d[1]) ? 0 : 1;
    a = fabs(d[2]) > fabs(d[a]) ? 2 : a;
    if (d[a] == 0.0 || !(fabs(q[a]) < 1e15))
        return haze_sample_clean(cache_acc, q, false, &bad); /* at the light, or out of range */
    if (!c->aligned && fabs(d[a]) <= HAZE_LIGHT_CACHE_NEAR)  /* near the light: all of it */
        return haze_light_segment_depth(m, c->sigma, density_acc, q, c->light_index, false,
                                        samples);
    const double plane = d[a] > 0.0 ? ceil(q[a]) : floor(q[a]);
    const double s = (plane - q[a]) / d[a];
    double r[3];
    for (int k = 0; k < 3; ++k)
        r[k] = q[k] + s * d[k];
    r[a] = plane;
    return haze_sample_clean(cache_acc, r, false, &bad) +
           haze_light_segment_depth(m, c->sigma, density_acc, q, r, false, samples);
}
