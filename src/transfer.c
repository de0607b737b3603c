#include "haze/transfer.h"

#include <math.h>
#include <string.h>

static haze_status bad_point(haze_error *err, int n, const char *what, double got)
{
    return haze_fail(err, HAZE_ERR_INVALID_ARG, "transfer function: point %d: %s (got %g)", n, what,
                     got);
}

/* Channel c (0..2 colour, 3 opacity) of a point. */
static double channel(const haze_transfer_point *p, int c)
{
    const float v[4] = {p->r, p->g, p->b, p->opacity};
    return (double)v[c];
}

haze_status haze_transfer_init(haze_transfer *tf, const haze_transfer_point *pts, int n,
                               haze_error *err)
{
    tf->count = 0;
    if (pts == NULL || n < 1 || n > HAZE_TRANSFER_MAX_POINTS)
        return haze_fail(err, HAZE_ERR_INVALID_ARG,
                         "transfer function: needs 1 to %d points (got %d)",
                         HAZE_TRANSFER_MAX_POINTS, pts == NULL ? 0 : n);

    /* ---- Validate ---- */
    for (int i = 0; i < n; ++i) {
        const haze_transfer_point *p = &pts[i];
        if (!isfinite(p->value))
            return bad_point(err, i, "value is not finite", p->value);
        if (i > 0 && !(p->value > pts[i - 1].value))
            return bad_point(err, i, "value is not greater than the previous point's", p->value);
        for (int c = 0; c < 3; ++c) {
            const double v = channel(p, c);
            if (!(v >= 0.0) || !isfinite(v))
                return bad_point(err, i, "colour must be finite and >= 0", v);
        }
        if (!(p->opacity >= 0.0f && p->opacity <= 1.0f))
            return bad_point(err, i, "opacity must be in [0, 1]", (double)p->opacity);
    }
    if (!isfinite(pts[n - 1].value - pts[0].value))
        return haze_fail(err, HAZE_ERR_INVALID_ARG,
                         "transfer function: value range %g .. %g is too wide for a double",
                         pts[0].value, pts[n - 1].value);
    memcpy(tf->points, pts, (size_t)n * sizeof *pts);
    tf->count = n;

    /* ---- Table: the exact function at uniform positions ---- */
    const double lo = pts[0].value, hi = pts[n - 1].value;
    const double last = (double)(HAZE_TRANSFER_TABLE_SIZE - 1);
    tf->table_min = lo;
    tf->table_scale = n > 1 ? last / (hi - lo) : 0.0;
    for (int e = 0; e < HAZE_TRANSFER_TABLE_SIZE; ++e) {
        /* The last entry is hi exactly, so values at and beyond the end read the end point. */
        const double v =
            e == HAZE_TRANSFER_TABLE_SIZE - 1 ? hi : lo + (hi - lo) * ((double)e / last);
        float rgb[3], opacity;
        haze_transfer_eval(tf, v, rgb, &opacity);
        tf->table[e][0] = rgb[0];
        tf->table[e][1] = rgb[1];
        tf->table[e][2] = rgb[2];
        tf->table[e][3] = opacity;
    }

    /* ---- Error of the table: both functions are piecewise linear, so the largest difference
     * is at a break of one of them, a control point or a table entry (where it is rounding). */
    float worst = 0.0f;
    for (int i = 0; i < n; ++i) {
        float a[4], b[4];
        haze_transfer_eval(tf, pts[i].value, a, &a[3]);
        haze_transfer_eval_fast(tf, pts[i].value, b, &b[3]);
        for (int c = 0; c < 4; ++c)
            worst = fmaxf(worst, fabsf(a[c] - b[c]));
    }
    tf->fast_error = worst;
    return HAZE_OK;
}

void haze_transfer_eval(const haze_transfer *tf, double value, float rgb[3], float *opacity)
{
    if (isnan(value)) {
        rgb[0] = rgb[1] = rgb[2] = *opacity = 0.0f;
        return;
    }
    const haze_transfer_point *p = tf->points;
    const int n = tf->count;
    const haze_transfer_point *a, *b;
    if (!(value > p[0].value)) {
        a = b = &p[0];
    } else if (!(value < p[n - 1].value)) {
        a = b = &p[n - 1];
    } else {
        /* p[lo].value < value < p[hi].value; narrow to adjacent points. */
        int lo = 0, hi = n - 1;
        while (hi - lo > 1) {
            const int mid = (lo + hi) / 2;
            if (p[mid].value <= value)
                lo = mid;
            else
                hi = mid;
        }
        a = &p[lo];
        b = &p[hi];
    }
    if (a == b) {
        rgb[0] = a->r;
        rgb[1] = a->g;
        rgb[2] = a->b;
        *opacity = a->opacity;
        return;
    }
    const double t = (value - a->value) / (b->value - a->value);
    rgb[0] = (float)((double)a->r + ((double)b->r - (double)a->r) * t);
    rgb[1] = (float)((double)a->g + ((double)b->g - (double)a->g) * t);
    rgb[2] = (float)((double)a->b + ((double)b->b - (double)a->b) * t);
    *opacity = (float)((double)a->opacity + ((double)b->opacity - (double)a->opacity) * t);
}

void haze_transfer_eval_fast(const haze_transfer *tf, double value, float rgb[3], float *opacity)
{
    if (isnan(value)) {
        rgb[0] = rgb[1] = rgb[2] = *opacity = 0.0f;
        return;
    }
    const double last = (double)(HAZE_TRANSFER_TABLE_SIZE - 1);
    double pos = (value - tf->table_min) * tf->table_scale;
    pos = pos > 0.0 ? (pos < last ? pos : last) : 0.0;
    int e = (int)pos;
    e = e > HAZE_TRANSFER_TABLE_SIZE - 2 ? HAZE_TRANSFER_TABLE_SIZE - 2 : e;
    const float f = (float)(pos - (double)e);
    const float *a = tf->table[e], *b = tf->table[e + 1];
    rgb[0] = a[0] + (b[0] - a[0]) * f;
    rgb[1] = a[1] + (b[1] - a[1]) * f;
    rgb[2] = a[2] + (b[2] - a[2]) * f;
    *opacity = a[3] + (b[3] - a[3]) * f;
}

double haze_opacity_correct(double opacity, double step, double ref_step)
{
    HAZE_ASSERT(ref_step > 0.0);
    if (!(step > 0.0) || !(opacity > 0.0))
        return 0.0;
    if (opacity >= 1.0)
        return 1.0;
    if (step == ref_step)
        return opacity;
    /* 1 - (1 - a)^s = -expm1(s log(1 - a)): no cancellation for small a or small s. */
    return -expm1(step / ref_step * log1p(-opacity));
}

double haze_opacity_to_extinction(double opacity, double ref_step)
{
    HAZE_ASSERT(ref_step > 0.0);
    if (!(opacity > 0.0))
        return 0.0;
    if (opacity >= 1.0)
        return HAZE_OPACITY_MAX_TAU / ref_step;
    const double tau = -log1p(-opacity);
    return (tau < HAZE_OPACITY_MAX_TAU ? tau : HAZE_OPACITY_MAX_TAU) / ref_step;
}
