/* The reference estimator: exact's cell walk with every cell cut into the medium's subdivisions
 * for a 3-point Gauss-Legendre rule, and exact shadow rays; the ground truth the benchmarks
 * compare against. See docs/estimators.md. */
#include "estimators.h"

void haze_estimate_reference(haze_ray_state *rs, haze_span_stream *spans)
{
    haze_exact_walk(rs, spans, rs->medium->subdivisions);
}
