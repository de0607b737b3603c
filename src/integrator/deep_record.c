/* A ray's deep samples: stretches merged while the opacity they add to the pixel (T0 - T1, T0 the
 * transmittance in front) stays within the step, a stretch that adds more split into equal
 * pieces. See deep_record.h and docs/deep.md. */
#include "deep_record.h"

#include <math.h>

#define MAX_PIECES 1024

void haze_deep_record_init(haze_deep_record *r, haze_deep_samples *out, double step)
{
    r->out = out;
    r->step = step > 0.0 && step <= 1.0 ? step : 1.0;
    r->pending[0] = r->pending[1] = r->pending[2] = 0.0;
    r->Tm_mark = 1.0;
    r->open = false;
}

/* A sample over [z0, z1] that added C while the mean transmittance went from T0 to T1: its
 * premultiplied color is C / T0 (what "over" multiplies by T0 again), its alpha 1 - T1 / T0. */
static void emit(haze_deep_record *r, double z0, double z1, const double C[3], double T0, double T1)
{
    if (!(T0 > 0.0))
        return; /* nothing behind an opaque front can be seen */
    haze_deep_sample s;
    s.z = (float)z0;
    s.z_back = (float)z1;
    for (int c = 0; c < 3; ++c)
        s.rgba[c] = (float)(C[c] / T0);
    const double a = 1.0 - T1 / T0;
    s.rgba[3] = (float)(a > 0.0 ? (a < 1.0 ? a : 1.0) : 0.0);
    haze_deep_samples_push(r->out, &s);
}

static void close_open(haze_deep_record *r)
{
    if (r->open)
        emit(r, r->z0, r->z1, r->C, r->Tm_open, r->Tm_mark);
    r->open = false;
}

/* A stretch that adds more than the step: n pieces of equal length and equal alpha a_p, each with
 * the same color, so that together they composite to exactly the stretch (docs/deep.md); the
 * first piece adds the most, T0 a_p <= step. */
static void split(haze_deep_record *r, double ta, double tb, const double C[3], double T0,
                  double T1)
{
    const double a = 1.0 - T1 / T0;
    double n = ceil(log1p(-a) / log1p(-r->step / T0));
    n = n < 1.0 ? 1.0 : (n > MAX_PIECES ? MAX_PIECES : n);
    const int pieces = (int)n;
    const double keep = pow(T1 / T0, 1.0 / n); /* 1 - a_p */
    const double ap = 1.0 - keep;
    for (int i = 0; i < pieces; ++i) {
        haze_deep_sample s;
        s.z = (float)(ta + (tb - ta) * i / n);
        s.z_back = (float)(i + 1 == pieces ? tb : ta + (tb - ta) * (i + 1) / n);
        for (int c = 0; c < 3; ++c)
            s.rgba[c] = (float)(C[c] / T0 * ap / a);
        s.rgba[3] = (float)ap;
        haze_deep_samples_push(r->out, &s);
    }
}

void haze_deep_record_mark(haze_deep_record *r, const haze_ray_state *rs, double ta, double tb)
{
    const double T = (rs->sum.T[0] + rs->sum.T[1] + rs->sum.T[2]) / 3.0;
    const double *C = r->pending;
    const bool emits = C[0] != 0.0 || C[1] != 0.0 || C[2] != 0.0;
    if (!emits && T == r->Tm_mark)
        return; /* empty: the gap between samples */
    if (r->open && ta <= r->z1 + 1e-9 * (fabs(r->z1) + 1.0) && r->Tm_open - T <= r->step) {
        r->z1 = tb; /* merged: "over" inside one sample composites exactly */
        for (int c = 0; c < 3; ++c)
            r->C[c] += C[c];
    } else {
        close_open(r);
        if (r->Tm_mark - T > r->step && r->step < r->Tm_mark && T > 0.0) {
            split(r, ta, tb, C, r->Tm_mark, T);
        } else {
            r->open = true;
            r->z0 = ta;
            r->z1 = tb;
            r->Tm_open = r->Tm_mark;
            for (int c = 0; c < 3; ++c)
                r->C[c] = C[c];
        }
    }
    r->Tm_mark = T;
    r->pending[0] = r->pending[1] = r->pending[2] = 0.0;
}

void haze_deep_record_finish(haze_deep_record *r)
{
    if (r->pending[0] != 0.0 || r->pending[1] != 0.0 || r->pending[2] != 0.0) {
        /* Radiance after the last stretch (none of the estimators leaves any): the last sample's.
         */
        if (r->open) {
            for (int c = 0; c < 3; ++c)
                r->C[c] += r->pending[c];
        }
    }
    close_open(r);
}
