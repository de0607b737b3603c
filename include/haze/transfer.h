/* haze/transfer.h: transfer functions, field value -> colour and opacity, for the visualization
 * look, and the opacity arithmetic a marcher needs to apply them at any step size.
 *
 * A transfer function is a sorted list of control points, linear between them and constant
 * beyond the first and last. Opacity is defined per reference step (ref_step, e.g. one voxel):
 * the fraction of light a slab ref_step thick absorbs. haze_opacity_correct rescales it to
 * another step; haze_opacity_to_extinction turns it into the extinction coefficient whose
 * exp(-sigma * ref_step) is 1 - opacity, so a marcher that composites exactly (T *= exp(-sigma
 * dt)) applies opacity correction by itself.
 *
 * Pure and thread-safe: a haze_transfer is plain data, read-only after haze_transfer_init. */
#ifndef HAZE_TRANSFER_H
#define HAZE_TRANSFER_H

#include "haze/status.h"

#ifdef __cplusplus
extern "C" {
#endif

#define HAZE_TRANSFER_MAX_POINTS 64
#define HAZE_TRANSFER_TABLE_SIZE 1024

typedef struct haze_transfer_point {
    double value;  /* field value; strictly increasing along the list, finite */
    float r, g, b; /* linear colour, >= 0 */
    float opacity; /* per ref_step, in [0, 1] */
} haze_transfer_point;

/* Fill with haze_transfer_init; the caller owns it (about 18 KB, so not on a small stack). */
typedef struct haze_transfer {
    int count;
    haze_transfer_point points[HAZE_TRANSFER_MAX_POINTS];
    /* The function sampled at HAZE_TRANSFER_TABLE_SIZE uniform positions from the first to the
     * last point's value, as r, g, b, opacity, for haze_transfer_eval_fast. */
    double table_min, table_scale; /* entry position = (value - table_min) * table_scale */
    float table[HAZE_TRANSFER_TABLE_SIZE][4];
    /* Largest difference between haze_transfer_eval_fast and haze_transfer_eval in any channel
     * over all values, computed by haze_transfer_init (exact: both are piecewise linear, so the
     * difference peaks at a control point or, by rounding only, at an entry). Down to float
     * rounding when every point falls on a table entry. */
    float fast_error;
} haze_transfer;

/* Copies and validates n points (1 <= n <= HAZE_TRANSFER_MAX_POINTS; finite, strictly increasing
 * values; r, g, b >= 0 and finite; opacity in [0, 1]) and builds the table. On failure returns
 * HAZE_ERR_INVALID_ARG with a message naming the first bad point and leaves tf unusable. */
haze_status haze_transfer_init(haze_transfer *tf, const haze_transfer_point *pts, int n,
                               haze_error *err);

/* Colour and opacity at value: linear between the two enclosing points (found by binary search),
 * the end point's beyond either end. A NaN value gives colour 0 and opacity 0. Thread-safe. */
void haze_transfer_eval(const haze_transfer *tf, double value, float rgb[3], float *opacity);

/* The same from the uniform table: no search, one lerp, for per-sample use. Within
 * tf->fast_error (plus float rounding) of haze_transfer_eval; exact (to float rounding) between
 * table entries that enclose no control point. The table spacing is (last - first value) / 1023, so
 * control points closer than that are smoothed. Same end and NaN rules. Thread-safe. */
void haze_transfer_eval_fast(const haze_transfer *tf, double value, float rgb[3], float *opacity);

/* ---- Opacity ----------------------------------------------------------------------------- */

/* Optical depth assigned to opacity 1 by haze_opacity_to_extinction (per ref_step): exp(-1000)
 * is 0 in float and double alike, so the slab is opaque, but the value stays finite. */
#define HAZE_OPACITY_MAX_TAU 1000.0

/* Opacity of a step of length step for a per-ref_step opacity: 1 - (1 - opacity)^(step /
 * ref_step), through log1p/expm1 so small opacities keep their precision. Exact at opacity 0
 * (gives 0) and 1 (gives 1 for step > 0), and returns opacity itself when step == ref_step.
 * opacity is clamped to [0, 1]; step <= 0 gives 0; ref_step must be > 0. */
double haze_opacity_correct(double opacity, double step, double ref_step);

/* Extinction sigma with exp(-sigma * ref_step) = 1 - opacity: -log1p(-opacity) / ref_step.
 * Opacity 1 gives HAZE_OPACITY_MAX_TAU / ref_step; opacity is clamped to [0, 1]; ref_step must
 * be > 0. */
double haze_opacity_to_extinction(double opacity, double ref_step);

#ifdef __cplusplus
}
#endif
#endif
