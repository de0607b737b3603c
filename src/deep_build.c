/* A ray's deep samples from its log of stretches: stretches merged while the opacity they add to
 * the pixel (T0 - T1, T0 the mean transmittance in front) stays within the step, a stretch that
 * adds more split into equal pieces, and the AOV layers' values carried along. See deep.h and
 * docs/deep.md. */
#include "haze/deep.h"

#include <math.h>
#include <string.h>

#define MAX_PIECES 1024

/* The sample being merged, and what the layers added to it. */
typedef struct open_sample {
    bool open;
    double z0, z1;
    double C[3];
    double Tm; /* mean transmittance in front of it */
    double T[3];
    double layer_C[HAZE_DEEP_MAX_LAYERS][3];
} open_sample;

typedef struct builder {
    const haze_deep_layers *layers; /* NULL: no AOV values */
    haze_deep_samples *out;
    haze_deep_values *values;
    double step;
    size_t cursor[HAZE_DEEP_MAX_LAYERS]; /* per layer: its next stretch */
    double tau_sum[3];                   /* the optical depth the samples hold so far */
} builder;

static double mean3(const double v[3])
{
    return (v[0] + v[1] + v[2]) / 3.0;
}

/* One sample of color C / T0 and alpha a; with layers, their colors scaled alike, and the
 * segment's own transmittance T1 / T0 per channel (and its optical depth). */
static void push(builder *b, double z0, double z1, const double C[3], double T0, double a,
                 double num, double den, const double (*layer_C)[3], const double T0c[3],
                 const double T1c[3], double pieces)
{
    haze_deep_sample s;
    s.z = (float)z0;
    s.z_back = (float)z1;
    for (int c = 0; c < 3; ++c)
        s.rgba[c] = (float)(C[c] / T0 * num / den); /* a piece of a split: num / den of it */
    s.rgba[3] = (float)(a > 0.0 ? (a < 1.0 ? a : 1.0) : 0.0);
    if (!haze_deep_samples_push(b->out, &s) || b->layers == NULL)
        return;
    const haze_deep_layers *L = b->layers;
    float *v = haze_deep_values_grow(b->values, (size_t)L->stride);
    if (v == NULL)
        return;
    for (int l = 0; l < L->count; ++l)
        for (int c = 0; c < 3; ++c)
            v[3 * l + c] = (float)(layer_C[l][c] / T0 * num / den);
    for (int c = 0; c < 3; ++c) {
        const double own = T0c[c] > 0.0 ? pow(T1c[c] / T0c[c], 1.0 / pieces) : 1.0;
        /* An opaque channel keeps the rest of the ray's optical depth. */
        const double tau = own > 0.0 ? -log(own) : L->ray_tau[c] - b->tau_sum[c];
        b->tau_sum[c] += tau;
        if (L->T_offset >= 0)
            v[L->T_offset + c] = (float)own;
        if (L->tau_offset >= 0)
            v[L->tau_offset + c] = (float)tau;
    }
}

/* A sample over [z0, z1] that added C while the mean transmittance went from T0 to T1: its
 * premultiplied color is C / T0 (what "over" multiplies by T0 again), its alpha 1 - T1 / T0. */
static void close_open(builder *b, open_sample *o, const double T1c[3])
{
    if (o->open && o->Tm > 0.0) /* nothing behind an opaque front can be seen */
        push(b, o->z0, o->z1, o->C, o->Tm, 1.0 - mean3(T1c) / o->Tm, 1.0, 1.0,
             (const double(*)[3])o->layer_C, o->T, T1c, 1.0);
    o->open = false;
}

/* A stretch that adds more than the step: n pieces of equal length and equal alpha a_p, each with
 * the same color, so that together they composite to exactly the stretch (docs/deep.md); the
 * first piece adds the most, T0 a_p <= step. */
static void split(builder *b, double ta, double tb, const double C[3], double T0, double T1,
                  const double (*layer_C)[3], const double T0c[3], const double T1c[3])
{
    const double a = 1.0 - T1 / T0;
    double n = ceil(log1p(-a) / log1p(-b->step / T0));
    n = n < 1.0 ? 1.0 : (n > MAX_PIECES ? MAX_PIECES : n);
    const int pieces = (int)n;
    const double ap = 1.0 - pow(T1 / T0, 1.0 / n);
    for (int i = 0; i < pieces; ++i) {
        const double z0 = ta + (tb - ta) * i / n;
        const double z1 = i + 1 == pieces ? tb : ta + (tb - ta) * (i + 1) / n;
        push(b, z0, z1, C, T0, ap, ap, a, layer_C, T0c, T1c, n);
    }
}

/* What each layer added over the beauty's stretch ending at tb: its own stretches up to tb (the
 * same steps; a layer skips the stretches where it adds nothing and the transmittance stays). */
static void layers_over(builder *b, double tb, bool last, double (*layer_C)[3])
{
    const haze_deep_layers *L = b->layers;
    for (int l = 0; L != NULL && l < L->count; ++l) {
        layer_C[l][0] = layer_C[l][1] = layer_C[l][2] = 0.0;
        const haze_deep_log *log = &L->logs[l];
        while (b->cursor[l] < log->count && (last || log->items[b->cursor[l]].tb <= tb)) {
            for (int c = 0; c < 3; ++c)
                layer_C[l][c] += log->items[b->cursor[l]].C[c];
            b->cursor[l]++;
        }
    }
}

void haze_deep_build(const haze_deep_log *log, const haze_deep_surface *surface, double alpha_step,
                     const haze_deep_layers *layers, haze_deep_samples *out,
                     haze_deep_values *values)
{
    builder b;
    memset(&b, 0, sizeof b);
    b.layers = layers != NULL && layers->count <= HAZE_DEEP_MAX_LAYERS ? layers : NULL;
    b.out = out;
    b.values = values;
    b.step = alpha_step > 0.0 && alpha_step <= 1.0 ? alpha_step : 1.0;
    open_sample o;
    memset(&o, 0, sizeof o);
    double Tc_mark[3] = {1.0, 1.0, 1.0}, Tm_mark = 1.0;
    double layer_C[HAZE_DEEP_MAX_LAYERS][3];
    for (size_t i = 0; i < log->count; ++i) {
        const haze_deep_stretch *s = &log->items[i];
        const double T = mean3(s->T);
        layers_over(&b, s->tb, i + 1 == log->count, layer_C);
        const int nl = b.layers != NULL ? b.layers->count : 0;
        if (o.open && s->ta <= o.z1 + 1e-9 * (fabs(o.z1) + 1.0) && o.Tm - T <= b.step) {
            o.z1 = s->tb; /* merged: "over" inside one sample composites exactly */
            for (int c = 0; c < 3; ++c) {
                o.C[c] += s->C[c];
                for (int l = 0; l < nl; ++l)
                    o.layer_C[l][c] += layer_C[l][c];
            }
        } else {
            close_open(&b, &o, Tc_mark);
            if (Tm_mark - T > b.step && b.step < Tm_mark && T > 0.0) {
                split(&b, s->ta, s->tb, s->C, Tm_mark, T, (const double(*)[3])layer_C, Tc_mark,
                      s->T);
            } else {
                o.open = true;
                o.z0 = s->ta;
                o.z1 = s->tb;
                o.Tm = Tm_mark;
                memcpy(o.T, Tc_mark, sizeof o.T);
                memcpy(o.C, s->C, sizeof o.C);
                for (int l = 0; l < nl; ++l)
                    memcpy(o.layer_C[l], layer_C[l], sizeof o.layer_C[l]);
            }
        }
        Tm_mark = T;
        memcpy(Tc_mark, s->T, sizeof Tc_mark);
    }
    close_open(&b, &o, Tc_mark);
    if (surface == NULL || !surface->found)
        return;
    /* The surface: an opaque sample of no depth behind the fog's. */
    const haze_deep_sample ds = {
        (float)surface->t,
        (float)surface->t,
        {(float)surface->rgb[0], (float)surface->rgb[1], (float)surface->rgb[2], 1.0f}};
    if (!haze_deep_samples_push(out, &ds) || b.layers == NULL)
        return;
    const haze_deep_layers *L = b.layers;
    float *v = haze_deep_values_grow(values, (size_t)L->stride);
    if (v == NULL)
        return;
    for (int l = 0; l < L->count; ++l)
        for (int c = 0; c < 3; ++c)
            v[3 * l + c] = (float)L->surfaces[l].rgb[c];
    for (int c = 0; c < 3; ++c) { /* opaque: the rest of the ray's optical depth is its own */
        if (L->T_offset >= 0)
            v[L->T_offset + c] = 0.0f;
        if (L->tau_offset >= 0)
            v[L->tau_offset + c] = (float)(L->ray_tau[c] - b.tau_sum[c]);
    }
}
