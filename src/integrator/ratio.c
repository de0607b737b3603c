/* The ratio estimator: ratio tracking for transmittance, the ratio-weighted sum for emission and
 * delta tracking for in-scattering, with per-span majorants from the haze tree. See
 * integrator.h. Unbiased: m->T holds the running ratio-tracking weights (not exp(-tau)). */
#include <math.h>
#include <string.h>

#include "ray_state.h"

/* Russian roulette once every channel's weight is below this (keeps the estimate unbiased). */
#define ROULETTE_BELOW 1e-3

/* A span expecting more tentative collisions than this is integrated exactly instead: tracking
 * would cost more than walking its cells, and with a huge majorant (a voxel of 1e30) the free
 * flights fall below the resolution of t and the walk would never end. */
#define MAX_TENTATIVE_PER_SPAN 1e6

typedef struct tracker {
    bool alive;  /* the delta-tracking path has not collided yet */
    double w[3]; /* its spectral weights */
} tracker;

/* tau = -ln T, so the deterministic parts (tiles, the exact fallback) compose with the weights. */
static void sync_tau(haze_rs *m)
{
    for (int c = 0; c < 3; ++c)
        m->tau[c] = m->T[c] > 0.0 ? -log(m->T[c]) : 745.0;
}

static void mark_z(haze_rs *m, double t)
{
    if (!m->z_found && 1.0 - (m->T[0] + m->T[1] + m->T[2]) / 3.0 >= m->opts->z_alpha) {
        m->z_found = true;
        m->t_z = t;
    }
}

static bool roulette(haze_rs *m, tracker *tr)
{
    if (m->T[0] >= ROULETTE_BELOW || m->T[1] >= ROULETTE_BELOW || m->T[2] >= ROULETTE_BELOW)
        return true;
    if (haze_rs_uniform(m) < 0.5) {
        m->T[0] = m->T[1] = m->T[2] = 0.0;
        sync_tau(m);
        m->done = true;
        return false;
    }
    for (int c = 0; c < 3; ++c) {
        m->T[c] *= 2.0;
        tr->w[c] *= 2.0;
    }
    sync_tau(m);
    return true;
}

/* A constant-density span: transmittance and emission exactly, in-scattering by sampling the
 * free-flight distance analytically. */
static void ratio_constant(haze_rs *m, tracker *tr, double d, double ta, double tb)
{
    m->c->tile_intervals++;
    const double len = tb - ta;
    if (tr->alive && m->scatters && d > 0.0 && m->k_max > 0.0) {
        const double sm = m->k_max * d;
        const double s = -log1p(-haze_rs_uniform(m)) / sm;
        if (s < len) {
            double qs[3], add[3];
            haze_rs_scatter(m, ta + s, d, qs);
            for (int c = 0; c < 3; ++c)
                add[c] = tr->w[c] * exp(-(m->k_sigma[c] * d - sm) * s) *
                         (m->k_sigma[c] / m->k_max) * qs[c];
            haze_rs_add(m, add);
            tr->alive = false;
        } else {
            for (int c = 0; c < 3; ++c)
                tr->w[c] *= exp(-(m->k_sigma[c] * d - sm) * len);
        }
    }
    double add[3] = {0.0, 0.0, 0.0};
    for (int c = 0; c < 3; ++c) {
        const double k = m->k_sigma[c] * d, dtau = k * len;
        if (m->emits && d > 0.0)
            add[c] = m->k_sigma[c] > 0.0 ? m->T[c] * m->emit_over_absorb[c] * -expm1(-dtau)
                                         : m->T[c] * m->emit_sigma[c] * d * len;
        m->T[c] *= exp(-dtau);
    }
    haze_rs_add(m, add);
    mark_z(m, tb);
}

static void exact_fallback(haze_rs *m, tracker *tr, double ta, double tb);

static void ratio_span(haze_rs *m, tracker *tr, double ta, double tb, double majorant_density)
{
    const double kmaj = m->k_max * (majorant_density > 0.0 ? majorant_density : 0.0);
    /* Fire emits where there is no extinction: draw at least one point per voxel there. */
    double rate = kmaj;
    if (m->grid_emits && rate < m->voxels_per_t)
        rate = m->voxels_per_t;
    if (!(rate > 0.0))
        return;
    if (!(rate * (tb - ta) <= MAX_TENTATIVE_PER_SPAN)) {
        exact_fallback(m, tr, ta, tb);
        return;
    }
    double t = ta;
    for (;;) {
        const double next = t - log1p(-haze_rs_uniform(m)) / rate;
        if (!(next > t) && t < tb) {
            exact_fallback(m, tr, t, tb); /* the flight is below t's resolution */
            return;
        }
        t = next;
        if (!(t < tb))
            break;
        m->c->tentative++;
        const double d = haze_rs_density(m, t);
        double k[3];
        for (int c = 0; c < 3; ++c)
            k[c] = m->k_sigma[c] * d;
        double col[3] = {1.0, 1.0, 1.0}; /* the color grid's tint of the density's sources */
        if (m->tint && d > 0.0)
            haze_rs_color(m, t, col);
        if (m->emits || m->grid_emits) {
            /* Emission only: in-scattering is the delta path's. */
            haze_props e;
            double jf[3];
            haze_rs_constant(m, d, &e);
            haze_rs_grid_emission(m, t, jf);
            double add[3];
            for (int c = 0; c < 3; ++c)
                add[c] = m->T[c] * ((k[c] * e.q[c] + e.j0[c]) * col[c] + jf[c]) / rate;
            haze_rs_add(m, add);
        }
        if (tr->alive && m->scatters && d > 0.0) {
            const double sm = m->k_max * d;
            if (haze_rs_uniform(m) * rate < sm) {
                double qs[3], add[3];
                haze_rs_scatter(m, t, d, qs);
                for (int c = 0; c < 3; ++c)
                    add[c] = tr->w[c] * (k[c] / sm) * qs[c] * col[c];
                haze_rs_add(m, add);
                tr->alive = false;
            } else {
                for (int c = 0; c < 3; ++c)
                    tr->w[c] *= (rate - k[c]) / (rate - sm);
            }
        }
        for (int c = 0; c < 3; ++c) {
            const double r = 1.0 - k[c] / rate;
            m->T[c] *= r > 0.0 ? r : 0.0;
        }
        mark_z(m, t);
        if (!roulette(m, tr))
            return;
    }
}

/* A span whose majorant is not finite (an infinite voxel, cleaned to 0, sits in its block): it is
 * integrated deterministically by the exact estimator instead, and the delta path is carried
 * across it with the span's transmittance (it cannot collide there; exact adds the span's
 * in-scattering itself). */
static void exact_fallback(haze_rs *m, tracker *tr, double ta, double tb)
{
    sync_tau(m);
    double before[3];
    memcpy(before, m->tau, sizeof before);
    haze_exact_span(m, ta, tb);
    for (int c = 0; c < 3; ++c)
        tr->w[c] *= exp(-(m->tau[c] - before[c]));
}

void haze_estimate_ratio(haze_rs *m, haze_span_stream *s)
{
    tracker tr;
    tr.alive = m->scatters;
    tr.w[0] = tr.w[1] = tr.w[2] = 1.0;
    if (s == NULL) {
        ratio_span(m, &tr, m->t_in, m->t_out, (double)m->vol->density->max);
    } else {
        haze_span sp;
        while (!m->done && haze_span_next(s, &sp)) {
            haze_rs_hint(m, &sp);
            if (sp.kind == HAZE_SPAN_EMPTY)
                continue;
            if (sp.kind == HAZE_SPAN_TILE && !m->tint)
                ratio_constant(m, &tr, haze_clean(sp.value), sp.t0, sp.t1);
            else if (sp.kind == HAZE_SPAN_TILE)
                exact_fallback(m, &tr, sp.t0, sp.t1); /* tinted: the sources vary in the tile */
            else if (sp.max < 3.4e38f)
                ratio_span(m, &tr, sp.t0, sp.t1, (double)sp.max);
            else
                exact_fallback(m, &tr, sp.t0, sp.t1);
            if (!m->done && !roulette(m, &tr))
                break;
        }
    }
    sync_tau(m);
}
