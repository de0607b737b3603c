/* haze/blackbody.h: the colour of a blackbody (Planckian radiator) at a temperature.
 *
 * Chromaticity comes from Planck's law (CODATA 2018 c2) summed against the CIE 1931 2-degree
 * colour matching functions every 5 nm over 360..830 nm (the CIE's table, in src/blackbody.c). It
 * matches published Planckian-locus chromaticities to 1.2e-4 in x and y from 1000 to 10000 K and
 * CIE illuminant A (2856 K) to 5e-5 (tests/test_blackbody.c).
 *
 * RGB is linear Rec.709/sRGB (D65 white). Below 1901 K the locus leaves the sRGB gamut: blue, and
 * below 964 K green too, would be negative and are clipped to 0 (from 500 to 964 K the colour is
 * pure red). The clipped colour is then scaled so that its luminance 0.2126 r + 0.7152 g +
 * 0.0722 b is 1 at every temperature: the colour carries no intensity, the caller scales it.
 *
 * Everything here is pure and thread-safe; there is no global state. */
#ifndef HAZE_BLACKBODY_H
#define HAZE_BLACKBODY_H

#include <math.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Temperatures are clamped to this range (kelvin). */
#define HAZE_BLACKBODY_MIN_K 500.0
#define HAZE_BLACKBODY_MAX_K 40000.0

/* CIE 1931 xy chromaticity of a blackbody at kelvin (clamped to [500, 40000] K). T <= 0 or
 * non-finite gives xy = (0, 0). Integrates the spectrum: too slow to call per sample. */
void haze_blackbody_xy(double kelvin, double xy[2]);

/* Linear sRGB colour of a blackbody at kelvin (clamped to [500, 40000] K): negative components
 * clipped to 0, then luminance 1. T <= 0 or non-finite gives 0, 0, 0. Integrates the
 * spectrum: per sample, use haze_blackbody_lookup. */
void haze_blackbody_rgb(double kelvin, float rgb[3]);

/* ---- Lookup table ---------------------------------------------------------------------------
 *
 * Entries are spaced uniformly in reciprocal temperature (mired, 1e6 / T), 1.93 mired apart, from
 * 25 mired (40000 K, entry 0) to 2000 mired (500 K, the last entry): the colour is a smooth
 * function of 1/T, and the spacing resolves low temperatures finely (entries 0.5 K apart at
 * 500 K, 8 K at 2000 K, 190 K at 10000 K, 3000 K at 40000 K). Linear interpolation differs from
 * haze_blackbody_rgb by at most HAZE_BLACKBODY_TABLE_ERROR in any component (components reach
 * 4.7, pure red): the worst is 1.7e-3 at the kinks where green (964 K) and blue (1901 K) clip to
 * 0; from 2000 K up it is 1.5e-5 (measured every 0.002% of T over [500, 40000] K). */
#define HAZE_BLACKBODY_TABLE_SIZE 1024
#define HAZE_BLACKBODY_MIRED_MIN (1e6 / HAZE_BLACKBODY_MAX_K)
#define HAZE_BLACKBODY_MIRED_MAX (1e6 / HAZE_BLACKBODY_MIN_K)
#define HAZE_BLACKBODY_TABLE_ERROR 2e-3

typedef struct haze_blackbody_table {
    float rgb[HAZE_BLACKBODY_TABLE_SIZE][3]; /* entry n at 25 + n * (1975 / 1023) mired */
} haze_blackbody_table;

/* Fills t (caller owns it; 12 KB) with haze_blackbody_rgb at every entry, once per render. Then
 * any number of threads may look up in t. */
void haze_blackbody_table_init(haze_blackbody_table *t);

/* haze_blackbody_rgb(kelvin) interpolated linearly from t, with the same clamping and zero
 * rules; within HAZE_BLACKBODY_TABLE_ERROR of it. Thread-safe. */
static inline void haze_blackbody_lookup(const haze_blackbody_table *t, double kelvin, float rgb[3])
{
    if (!(kelvin > 0.0) || !isfinite(kelvin)) {
        rgb[0] = rgb[1] = rgb[2] = 0.0f;
        return;
    }
    /* Clamping the table position clamps the temperature (and keeps the int conversion
     * defined for any positive kelvin). */
    const double last = (double)(HAZE_BLACKBODY_TABLE_SIZE - 1);
    const double scale = last / (HAZE_BLACKBODY_MIRED_MAX - HAZE_BLACKBODY_MIRED_MIN);
    double pos = (1e6 / kelvin - HAZE_BLACKBODY_MIRED_MIN) * scale;
    pos = pos < 0.0 ? 0.0 : (pos > last ? last : pos);
    int n = (int)pos;
    n = n > HAZE_BLACKBODY_TABLE_SIZE - 2 ? HAZE_BLACKBODY_TABLE_SIZE - 2 : n;
    const float f = (float)(pos - (double)n);
    const float *a = t->rgb[n], *b = t->rgb[n + 1];
    for (int c = 0; c < 3; ++c)
        rgb[c] = a[c] + (b[c] - a[c]) * f;
}

#ifdef __cplusplus
}
#endif
#endif
