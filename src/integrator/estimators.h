/* The estimators: each integrates a set-up ray over its spans (NULL: dense traversal, no spans). */
#ifndef HAZE_INTEGRATOR_ESTIMATORS_H
#define HAZE_INTEGRATOR_ESTIMATORS_H

#include "composite.h"
#include "medium.h"
#include "spans.h"

/* march.c: steps of one size, each of constant properties from one sample. */
void haze_estimate_march(haze_ray_state *rs, haze_span_stream *spans);

/* exact.c: per voxel cell, exact optical depth and 2-point Gauss-Legendre sources. */
void haze_estimate_exact(haze_ray_state *rs, haze_span_stream *spans);

/* reference.c: exact with every cell split for a 3-point rule. */
void haze_estimate_reference(haze_ray_state *rs, haze_span_stream *spans);

/* ratio.c: ratio and delta tracking, unbiased. */
void haze_estimate_ratio(haze_ray_state *rs, haze_span_stream *spans);

/* exact.c's machinery, shared: the cell walk over the spans with `sub` quadrature pieces per
 * cell (1: exact's 2-point rule; more: the 3-point rule on that many pieces), and over one DATA
 * span [ta, tb] alone (ratio's fallback). */
void haze_exact_walk(haze_ray_state *rs, haze_span_stream *spans, int sub);
void haze_exact_span(haze_ray_state *rs, double ta, double tb);

/* exact_tau.c: the cells of a shadow ray through an unblurred absorption medium without
 * roulette over [ta, tb], their optical depth added to the ray's (exact.c's cells, bit for bit). */
void haze_exact_tau_cells(haze_ray_state *rs, double ta, double tb);

#endif
