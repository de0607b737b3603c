/* The illustration effects' definitions (illustration.h; docs/illustration.md). */
#include "haze/illustration.h"

#include <math.h>

static double clamp01(double x)
{
    return x > 0.0 ? (x < 1.0 ? x : 1.0) : 0.0; /* NaN -> 0 */
}

bool haze_illustration_active(const haze_illustration *il)
{
    return il->silhouette.enabled || il->boundary.enabled || il->tone.enabled ||
           il->distance.enabled || il->halo.enabled;
}

bool haze_illustration_needs_gradient(const haze_illustration *il)
{
    return il->silhouette.enabled || il->boundary.enabled || il->tone.enabled || il->halo.enabled;
}

double haze_silhouette_opacity(const haze_silhouette *s, double opacity, double nxv)
{
    return clamp01(opacity * (1.0 + s->strength * pow(clamp01(nxv), s->exponent)));
}

double haze_boundary_opacity(const haze_boundary *b, double opacity, double g)
{
    const double m = g > 0.0 && isfinite(g) ? pow(g, b->exponent) : 0.0;
    return clamp01(opacity * (b->constant + b->scale * m));
}

void haze_tone_color(const haze_tone *t, const double base[3], double nl, double out[3])
{
    const double w = 0.5 * (1.0 + (nl > -1.0 ? (nl < 1.0 ? nl : 1.0) : -1.0));
    for (int c = 0; c < 3; ++c) {
        const double warm = (double)t->warm[c] + t->warm_base * base[c];
        const double cool = (double)t->cool[c] + t->cool_base * base[c];
        out[c] = w * warm + (1.0 - w) * cool;
    }
}

double haze_distance_weight(const haze_distance_blend *d, double depth)
{
    if (depth <= d->start)
        return 0.0;
    if (depth >= d->end)
        return 1.0;
    return pow(clamp01((depth - d->start) / (d->end - d->start)), d->exponent);
}

void haze_distance_color(const haze_distance_blend *d, const double c[3], double depth,
                         double out[3])
{
    const double f = haze_distance_weight(d, depth);
    for (int k = 0; k < 3; ++k)
        out[k] = f == 1.0 ? (double)d->color[k] : (1.0 - f) * c[k] + f * (double)d->color[k];
}

double haze_halo_strength(const haze_halo *h, double ring_max, double g)
{
    const double excess = ring_max - (g > 0.0 ? g : 0.0);
    if (!(excess > 0.0) || !isfinite(excess))
        return 0.0;
    return clamp01(h->strength * pow(excess, h->exponent));
}

void haze_halo_composite(const haze_halo *halo, double h, double *opacity, double color[3])
{
    if (!(h > 0.0))
        return;
    const double o = clamp01(*opacity), layer = h * (1.0 - o), total = o + layer;
    if (!(total > 0.0))
        return;
    for (int c = 0; c < 3; ++c)
        color[c] = (o * color[c] + layer * (double)halo->color[c]) / total;
    *opacity = total;
}
