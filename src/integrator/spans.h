/* The span stream: the spans of the volume along a ray, the density tree's merged with those of
 * the temperature and emission trees when the medium reads them. */
#ifndef HAZE_INTEGRATOR_SPANS_H
#define HAZE_INTEGRATOR_SPANS_H

#include <stdbool.h>
#include <stdint.h>

#include "haze/hdda.h"

/* Up to three trees' DDAs walked together; emission is where any of them has data. */
typedef struct haze_span_stream {
    haze_hdda it[3];
    int n;
    int density; /* index of the density tree's iterator, -1 when the ray misses it */
    haze_span cur[3];
    bool live[3]; /* cur[i] is a span not yet used up */
    double t, t_end;
    bool blurred; /* the trees are a motion's reach: TILE is DATA there, and no leaf is a hint */
} haze_span_stream;

/* The next span of the merged stream: TILE only where the density is constant and no other tree
 * has data, EMPTY where none has. False past the end. */
bool haze_span_next(haze_span_stream *s, haze_span *out);

/* Blocks the stream's DDAs classified so far. */
uint64_t haze_span_stream_visited(const haze_span_stream *s);

#endif
