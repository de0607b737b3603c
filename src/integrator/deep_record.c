/* A ray's log of stretches. See deep_record.h; the merging into samples is haze_deep_build. */
#include "deep_record.h"

void haze_deep_record_init(haze_deep_record *r, haze_deep_log *log)
{
    r->log = log;
    r->pending[0] = r->pending[1] = r->pending[2] = 0.0;
    r->Tm_mark = 1.0;
}

void haze_deep_record_mark(haze_deep_record *r, const haze_ray_state *rs, double ta, double tb)
{
    const double T = (rs->sum.T[0] + rs->sum.T[1] + rs->sum.T[2]) / 3.0;
    const double *C = r->pending;
    const bool emits = C[0] != 0.0 || C[1] != 0.0 || C[2] != 0.0;
    if (!emits && T == r->Tm_mark)
        return; /* empty: the gap between samples */
    haze_deep_stretch s = {ta, tb, {rs->sum.T[0], rs->sum.T[1], rs->sum.T[2]}, {C[0], C[1], C[2]}};
    (void)haze_deep_log_push(r->log, &s);
    r->Tm_mark = T;
    r->pending[0] = r->pending[1] = r->pending[2] = 0.0;
}

void haze_deep_record_finish(haze_deep_record *r)
{
    if (r->log->count == 0)
        return;
    for (int c = 0; c < 3; ++c)
        r->log->items[r->log->count - 1].C[c] += r->pending[c];
}
