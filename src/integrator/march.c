/* The march estimator: steps of one size along the ray, each of constant properties from its
 * sample at t_in + (k + u) dt, composited exactly. See docs/estimators.md. */
#include <math.h>

#include "estimators.h"
#include "haze/sample_kernels.h"

/* Where march step k starts: t_in + k dt, clipped to t_out. */
static double step_start(const haze_ray_state *rs, int64_t k)
{
    const double t = rs->t_in + (double)k * rs->dt;
    return t < rs->t_out ? t : rs->t_out;
}

/* The sample time of step k, which ends at `end`: t_in + (k + u) dt, or the same fraction of a
 * clipped last step. */
static double sample_time(const haze_ray_state *rs, int64_t k, double end)
{
    const double start = step_start(rs, k);
    if (end < rs->t_in + (double)(k + 1) * rs->dt)
        return start + rs->u * (end - start); /* the clipped last interval */
    return rs->t_in + ((double)k + rs->u) * rs->dt;
}

static void interval(haze_ray_state *rs, double d, double ta, double tb, double ts)
{
    haze_props p;
    haze_ray_props(rs, ts, d, &p);
    haze_ray_composite(rs, &p, ta, tb);
}

typedef enum { CLS_NONE, CLS_EMPTY, CLS_TILE, CLS_DATA } interval_class;

static void merge_class(interval_class *cls, float *value, const haze_span *s)
{
    const interval_class k =
        s->kind == HAZE_SPAN_EMPTY ? CLS_EMPTY : (s->kind == HAZE_SPAN_TILE ? CLS_TILE : CLS_DATA);
    if (*cls == CLS_NONE) {
        *cls = k;
        *value = s->value;
    } else if (*cls != k || (k == CLS_TILE && *value != s->value)) {
        *cls = CLS_DATA;
    }
}

static void finish_interval(haze_ray_state *rs, int64_t k, interval_class cls, float value)
{
    const double ta = step_start(rs, k), tb = step_start(rs, k + 1);
    if (!(tb > ta))
        return; /* t_out on a step boundary: nothing left */
    const double ts = sample_time(rs, k, tb);
    switch (cls) {
    case CLS_NONE:
    case CLS_EMPTY:
        return;
    case CLS_TILE:
        rs->c->tile_intervals++;
        interval(rs, haze_clean(value), ta, tb, ts);
        return;
    case CLS_DATA:
        interval(rs, haze_ray_density(rs, ts), ta, tb, ts);
        return;
    }
}

/* Index of the last step boundary at or before t. */
static int64_t step_index(const haze_ray_state *rs, double t)
{
    int64_t k = (int64_t)floor((t - rs->t_in) / rs->dt);
    if (k < 0)
        k = 0;
    while (k > 0 && rs->t_in + (double)k * rs->dt > t)
        --k;
    while (rs->t_in + (double)(k + 1) * rs->dt <= t)
        ++k;
    return k;
}

/* Composites intervals [k, last) of constant density d as one stretch, but only as many as dense
 * traversal would before early termination, so both stop at the same interval. Returns how many. */
static int64_t tile_run(haze_ray_state *rs, double d, int64_t k, int64_t last)
{
    const haze_medium *md = rs->medium;
    if (md->varying) {
        /* The properties vary along the run (shadows): one interval at a time, no samples. */
        int64_t i = k;
        for (; i < last && !rs->sum.done; ++i) {
            const double tb = step_start(rs, i + 1);
            interval(rs, d, step_start(rs, i), tb, sample_time(rs, i, tb));
        }
        return i - k;
    }
    haze_props p;
    haze_ray_props(rs, sample_time(rs, k, step_start(rs, k + 1)), d, &p);
    int64_t n = last - k;
    if (isfinite(md->tau_stop) && !(md->tau_only && md->vol.light_gain > 0.0)) {
        int64_t need = 0; /* (with a light gain the stretch's depth is not k len) */
        for (int c = 0; c < 3; ++c) {
            const double per = p.k[c] * rs->dt;
            if (!(per > 0.0)) {
                need = n; /* this channel never terminates */
                break;
            }
            const double left = (md->tau_stop - rs->sum.tau[c]) / per;
            const int64_t nc = left <= 0.0 ? 1 : (left >= (double)n ? n : (int64_t)ceil(left));
            if (nc > need)
                need = nc;
        }
        if (need < n)
            n = need < 1 ? 1 : need;
    }
    haze_ray_composite(rs, &p, step_start(rs, k), step_start(rs, k + n));
    if (n < last - k)
        rs->sum.done = true;
    return n;
}

/* Steps [k, last) inside a DATA span, their densities a batch at a time through the medium's
 * sample kernels (the same values as haze_ray_density's, bit for bit); only the samples the ray
 * uses before it ends are counted. Batches start small and grow, so a ray that ends early
 * wastes few. Returns the next step. */
static int64_t data_run_batched(haze_ray_state *rs, int64_t k, int64_t last)
{
    double ts[HAZE_SAMPLE_BATCH], tb[HAZE_SAMPLE_BATCH], d[HAZE_SAMPLE_BATCH];
    double ta = step_start(rs, k);
    int want = 4;
    while (k < last && !rs->sum.done) {
        const int n = last - k < want ? (int)(last - k) : want;
        for (int i = 0; i < n; ++i) {
            tb[i] = step_start(rs, k + i + 1);
            ts[i] = sample_time(rs, k + i, tb[i]);
        }
        uint64_t bad = 0;
        rs->medium->kernels->trilinear(&rs->grid.density.acc, &rs->grid.density.ray, ts, n, d,
                                       &bad);
        for (int i = 0; i < n && !rs->sum.done; ++i, ++k) {
            rs->c->samples++;
            rs->c->bad_samples += (bad >> i) & 1u;
            interval(rs, d[i], ta, tb[i], ts[i]);
            ta = tb[i];
        }
        want = want * 2 < HAZE_SAMPLE_BATCH ? want * 2 : HAZE_SAMPLE_BATCH;
    }
    return k;
}

static void march_sparse(haze_ray_state *rs, haze_span_stream *st)
{
    int64_t k = 0;
    interval_class cls = CLS_NONE;
    float value = 0.0f;
    haze_span s;
    while (!rs->sum.done && haze_span_next(st, &s)) {
        haze_ray_hint(rs, &s);
        if (rs->medium->opts.filter == HAZE_FILTER_TRICUBIC && s.kind == HAZE_SPAN_EMPTY)
            s.kind = HAZE_SPAN_DATA; /* the B-spline reaches past the trilinear footprint */
        if (rs->medium->illustrate_empty && s.kind == HAZE_SPAN_EMPTY)
            s.kind = HAZE_SPAN_DATA; /* halos live in empty space beside the features */
        for (;;) {
            const double end = step_start(rs, k + 1);
            if (s.t1 < end) {
                merge_class(&cls, &value, &s); /* the span ends inside interval k */
                break;
            }
            merge_class(&cls, &value, &s);
            finish_interval(rs, k, cls, value);
            ++k;
            cls = CLS_NONE;
            if (rs->sum.done || step_start(rs, k) >= rs->t_out)
                break;
            /* Whole intervals inside an EMPTY or TILE span need no samples; inside a DATA span
             * they are sampled in a tight loop, exactly as dense traversal does. */
            const int64_t last = step_index(rs, s.t1);
            if (s.kind == HAZE_SPAN_DATA) {
                if (rs->medium->batch_density) {
                    k = data_run_batched(rs, k, last);
                } else {
                    double ta = step_start(rs, k);
                    for (; k < last && !rs->sum.done; ++k) {
                        const double tb = step_start(rs, k + 1), ts = sample_time(rs, k, tb);
                        interval(rs, haze_ray_density(rs, ts), ta, tb, ts);
                        ta = tb;
                    }
                }
                if (rs->sum.done)
                    break;
            } else if (last > k) {
                if (s.kind == HAZE_SPAN_TILE) {
                    const int64_t n = tile_run(rs, haze_clean(s.value), k, last);
                    rs->c->tile_intervals += (uint64_t)n;
                    k += n;
                    if (rs->sum.done)
                        break;
                } else {
                    k = last;
                }
            }
        }
        if (step_start(rs, k) >= rs->t_out)
            break;
    }
}

static void march_dense(haze_ray_state *rs)
{
    for (int64_t k = 0; !rs->sum.done; ++k) {
        const double ta = step_start(rs, k), tb = step_start(rs, k + 1);
        if (!(tb > ta))
            break;
        const double ts = sample_time(rs, k, tb);
        interval(rs, haze_ray_density(rs, ts), ta, tb, ts);
    }
}

void haze_estimate_march(haze_ray_state *rs, haze_span_stream *spans)
{
    if (spans == NULL)
        march_dense(rs);
    else
        march_sparse(rs, spans);
}
