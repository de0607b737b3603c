/* Keyframe curves: linear and Catmull-Rom interpolation over uneven frames. */
#include "haze/keyframes.h"

#include <math.h>
#include <string.h>

#include "enum_names.h"

static const char *const interpolation_names[] = {"catmull_rom", "linear"};

int haze_interpolation_parse(const char *name)
{
    return haze_enum_parse(interpolation_names, HAZE_ENUM_COUNT(interpolation_names), name);
}

const char *haze_interpolation_name(haze_interpolation i)
{
    return haze_enum_name(interpolation_names, HAZE_ENUM_COUNT(interpolation_names), (int)i);
}

bool haze_curve_add(haze_curve *c, double frame, const double value[3])
{
    if (c->count >= HAZE_CURVE_MAX_KEYS || !isfinite(frame) ||
        (c->count > 0 && !(frame > c->frame[c->count - 1])))
        return false;
    for (int k = 0; k < 3; ++k)
        if (!isfinite(value[k]))
            return false;
    c->frame[c->count] = frame;
    memcpy(c->value[c->count], value, sizeof c->value[0]);
    ++c->count;
    return true;
}

/* The tangent (value per frame) at key i: the slope between its neighbours, one-sided at the
 * ends, so that the spline's first derivative is continuous at every key. */
static double tangent(const haze_curve *c, int i, int k)
{
    const int lo = i > 0 ? i - 1 : i, hi = i + 1 < c->count ? i + 1 : i;
    return (c->value[hi][k] - c->value[lo][k]) / (c->frame[hi] - c->frame[lo]);
}

void haze_curve_eval(const haze_curve *c, haze_interpolation interpolation, double frame,
                     double out[3])
{
    const int n = c->count;
    if (n == 1 || frame <= c->frame[0] || frame >= c->frame[n - 1]) {
        const int i = n == 1 || frame <= c->frame[0] ? 0 : n - 1;
        memcpy(out, c->value[i], 3 * sizeof *out);
        return;
    }
    int i = 0; /* the segment [frame[i], frame[i + 1]) holding frame */
    while (c->frame[i + 1] <= frame)
        ++i;
    const double h = c->frame[i + 1] - c->frame[i];
    const double t = (frame - c->frame[i]) / h;
    for (int k = 0; k < 3; ++k) {
        const double p0 = c->value[i][k], p1 = c->value[i + 1][k];
        if (interpolation == HAZE_INTERPOLATION_LINEAR) {
            out[k] = p0 + t * (p1 - p0);
            continue;
        }
        /* Cubic Hermite on the segment, tangents scaled to its length. */
        const double m0 = tangent(c, i, k) * h, m1 = tangent(c, i + 1, k) * h;
        const double t2 = t * t, t3 = t2 * t;
        out[k] = (2 * t3 - 3 * t2 + 1) * p0 + (t3 - 2 * t2 + t) * m0 + (-2 * t3 + 3 * t2) * p1 +
                 (t3 - t2) * m1;
    }
}
