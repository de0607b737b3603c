/* haze/keyframes.h: values animated over frames. A curve is a list of keys (frame, value) with
 * frames strictly increasing; between keys it interpolates linearly or with a Catmull-Rom spline
 * (a C1 cubic through every key, tangents from the neighbouring keys, for uneven frame spacing
 * too); before the first key and after the last it holds their values. At a key's frame the value
 * is the key's exactly. The mathematics: docs/animation.md. Pure functions; thread-safe. */
#ifndef HAZE_KEYFRAMES_H
#define HAZE_KEYFRAMES_H

#include <stdbool.h>

#ifdef __cplusplus
extern "C" {
#endif

#define HAZE_CURVE_MAX_KEYS 32

typedef enum haze_interpolation {
    HAZE_INTERPOLATION_CATMULL_ROM,
    HAZE_INTERPOLATION_LINEAR,
} haze_interpolation;

/* "catmull_rom", "linear": the value, or -1 when unknown (or NULL); the name, or "unknown". */
int haze_interpolation_parse(const char *name);
const char *haze_interpolation_name(haze_interpolation i);

/* Up to 3 components per value; count 0 is a curve that does not animate. */
typedef struct haze_curve {
    int count;
    double frame[HAZE_CURVE_MAX_KEYS];
    double value[HAZE_CURVE_MAX_KEYS][3];
} haze_curve;

/* Appends a key; false when the curve is full or frame is not after the last key's (or either
 * is not finite). */
bool haze_curve_add(haze_curve *c, double frame, const double value[3]);

/* The curve's value at frame into out (all 3 components); c->count must be >= 1. */
void haze_curve_eval(const haze_curve *c, haze_interpolation interpolation, double frame,
                     double out[3]);

#ifdef __cplusplus
}
#endif
#endif
