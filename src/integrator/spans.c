/* The span stream. See spans.h. */
#include "spans.h"

#include <math.h>

static bool stream_fill(haze_span_stream *s, int i)
{
    if (!s->live[i])
        s->live[i] = haze_hdda_step(&s->it[i], &s->cur[i]);
    return s->live[i];
}

bool haze_span_next(haze_span_stream *s, haze_span *out)
{
    if (s->n == 1 && s->density == 0 && !s->blurred)
        return haze_hdda_step(&s->it[0], out);
    if (!(s->t < s->t_end))
        return false;
    /* What each tree does from s->t on: its current span, or EMPTY up to where its next begins. */
    haze_span_kind density = HAZE_SPAN_EMPTY;
    bool others_empty = true;
    out->leaf = NULL;
    out->lower = NULL;
    float value = 0.0f, max = 0.0f;
    double end = s->t_end;
    for (int i = 0; i < s->n; ++i) {
        while (stream_fill(s, i) && s->cur[i].t1 <= s->t)
            s->live[i] = false;
        if (!s->live[i])
            continue;
        if (s->cur[i].t0 > s->t) {
            end = fmin(end, s->cur[i].t0);
            continue;
        }
        end = fmin(end, s->cur[i].t1);
        if (i == s->density) {
            density = s->cur[i].kind;
            value = s->cur[i].value;
            max = s->cur[i].max;
            out->leaf = s->cur[i].t0 == s->t ? s->cur[i].leaf : NULL;
            out->lower = s->cur[i].t0 == s->t ? s->cur[i].lower : NULL;
        } else if (s->cur[i].kind != HAZE_SPAN_EMPTY) {
            others_empty = false;
        }
    }
    out->t0 = s->t;
    out->t1 = end > s->t ? end : s->t_end;
    /* Density decides TILE (constant extinction, and no emission grid has data there). */
    if (density == HAZE_SPAN_EMPTY && others_empty)
        out->kind = HAZE_SPAN_EMPTY;
    else if (density == HAZE_SPAN_TILE && others_empty)
        out->kind = HAZE_SPAN_TILE;
    else
        out->kind = HAZE_SPAN_DATA;
    if (s->blurred) {
        /* A reach tile bounds the blurred field; it is not its value. */
        if (out->kind == HAZE_SPAN_TILE) {
            out->kind = HAZE_SPAN_DATA;
            max = value;
        }
        out->leaf = NULL;
        out->lower = NULL;
    }
    out->value = out->kind == HAZE_SPAN_TILE ? value : 0.0f;
    out->max = density == HAZE_SPAN_EMPTY ? 0.0f : max;
    s->t = out->t1;
    return true;
}

uint64_t haze_span_stream_visited(const haze_span_stream *s)
{
    uint64_t v = 0;
    for (int i = 0; i < s->n; ++i)
        v += s->it[i].visited;
    return v;
}
