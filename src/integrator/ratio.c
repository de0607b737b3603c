/* The ratio estimator: ratio tracking for transmittance, the ratio-weighted sum for emission and
 * delta tracking for in-scattering, with per-span majorants from the haze tree. See
 * docs/estimators.md. Unbiased: sum.T holds the running ratio-tracking weights (not exp(-tau)). */
#include <math.h>
#include <string.h>

#include "estimators.h"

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
static void sync_tau(haze_ray_state *rs)
{
    for (int c = 0; c < 3; ++c)
        rs->sum.tau[c] = rs->sum.T[c] > 0.0 ? -log(rs->sum.T[c]) : 745.0;
}

static void mark_z(haze_ray_state *rs, double t)
{
    if (!rs->sum.z_found &&
        1.0 - (rs->sum.T[0] + rs->sum.T[1] + rs->sum.T[2]) / 3.0 >= rs->z_alpha) {
        rs->sum.z_found = true;
        rs->sum.t_z = t;
    }
}

static bool roulette(haze_ray_state *rs, tracker *tr)
{
    if (rs->sum.T[0] >= ROULETTE_BELOW || rs->sum.T[1] >= ROULETTE_BELOW ||
        rs->sum.T[2] >= ROULETTE_BELOW)
        return true;
    if (haze_ray_uniform(rs) < 0.5) {
        rs->sum.T[0] = rs->sum.T[1] = rs->sum.T[2] = 0.0;
        sync_tau(rs);
        rs->sum.done = true;
        return false;
    }
    for (int c = 0; c < 3; ++c) {
        rs->sum.T[c] *= 2.0;
        tr->w[c] *= 2.0;
    }
    sync_tau(rs);
    return true;
}

/* A constant-density span: transmittance and emission exactly, in-scattering by sampling the
 * free-flight distance analytically. */
static void ratio_constant(haze_ray_state *rs, tracker *tr, double d, double ta, double tb)
{
    const haze_medium *md = rs->medium;
    rs->c->tile_intervals++;
    const double len = tb - ta;
    if (tr->alive && md->scatters && d > 0.0 && md->k_max > 0.0) {
        const double sm = md->k_max * d;
        const double s = -log1p(-haze_ray_uniform(rs)) / sm;
        if (s < len) {
            double qs[3], add[3];
            haze_ray_scatter(rs, ta + s, d, qs);
            for (int c = 0; c < 3; ++c)
                add[c] = tr->w[c] * exp(-(md->k_sigma[c] * d - sm) * s) *
                         (md->k_sigma[c] / md->k_max) * qs[c];
            haze_ray_add(rs, add);
            tr->alive = false;
        } else {
            for (int c = 0; c < 3; ++c)
                tr->w[c] *= exp(-(md->k_sigma[c] * d - sm) * len);
        }
    }
    double add[3] = {0.0, 0.0, 0.0};
    for (int c = 0; c < 3; ++c) {
        const double k = md->k_sigma[c] * d, dtau = k * len;
        if (md->emits && d > 0.0)
            add[c] = md->k_sigma[c] > 0.0 ? rs->sum.T[c] * md->emit_over_absorb[c] * -expm1(-dtau)
                                          : rs->sum.T[c] * md->emit_sigma[c] * d * len;
        rs->sum.T[c] *= exp(-dtau);
    }
    haze_ray_add(rs, add);
    mark_z(rs, tb);
}

static void exact_fallback(haze_ray_state *rs, tracker *tr, double ta, double tb);

static void ratio_span(haze_ray_state *rs, tracker *tr, double ta, double tb,
                       double majorant_density)
{
    const haze_medium *md = rs->medium;
    const double kmaj = md->k_max * (majorant_density > 0.0 ? majorant_density : 0.0);
    /* Fire emits where there is no extinction: draw at least one point per voxel there. */
    double rate = kmaj;
    if (md->grid_emits && rate < rs->voxels_per_t)
        rate = rs->voxels_per_t;
    if (!(rate > 0.0))
        return;
    if (!(rate * (tb - ta) <= MAX_TENTATIVE_PER_SPAN)) {
        exact_fallback(rs, tr, ta, tb);
        return;
    }
    double t = ta;
    for (;;) {
        const double next = t - log1p(-haze_ray_uniform(rs)) / rate;
        if (!(next > t) && t < tb) {
            exact_fallback(rs, tr, t, tb); /* the flight is below t's resolution */
            return;
        }
        t = next;
        if (!(t < tb))
            break;
        rs->c->tentative++;
        const double d = haze_ray_density(rs, t);
        double k[3];
        for (int c = 0; c < 3; ++c)
            k[c] = md->k_sigma[c] * d;
        double col[3] = {1.0, 1.0, 1.0}; /* the color grid's tint of the density's sources */
        if (md->tint && d > 0.0)
            haze_ray_color(rs, t, col);
        if (md->emits || md->grid_emits) {
            /* Emission only: in-scattering is the delta path's. */
            haze_props e;
            double jf[3];
            haze_medium_constant(md, d, &e);
            haze_ray_grid_emission(rs, t, jf);
            double add[3];
            for (int c = 0; c < 3; ++c)
                add[c] = rs->sum.T[c] * ((k[c] * e.q[c] + e.j0[c]) * col[c] + jf[c]) / rate;
            haze_ray_add(rs, add);
        }
        if (tr->alive && md->scatters && d > 0.0) {
            const double sm = md->k_max * d;
            if (haze_ray_uniform(rs) * rate < sm) {
                double qs[3], add[3];
                haze_ray_scatter(rs, t, d, qs);
                for (int c = 0; c < 3; ++c)
                    add[c] = tr->w[c] * (k[c] / sm) * qs[c] * col[c];
                haze_ray_add(rs, add);
                tr->alive = false;
            } else {
                for (int c = 0; c < 3; ++c)
                    tr->w[c] *= (rate - k[c]) / (rate - sm);
            }
        }
        for (int c = 0; c < 3; ++c) {
            const double r = 1.0 - k[c] / rate;
            rs->sum.T[c] *= r > 0.0 ? r : 0.0;
        }
        mark_z(rs, t);
        if (!roulette(rs, tr))
            return;
    }
}

/* A span whose majorant is not finite (an infinite voxel, cleaned to 0, sits in its block): it is
 * integrated deterministically by the exact estimator instead, and the delta path is carried
 * across it with the span's transmittance (it cannot collide there; exact adds the span's
 * in-scattering itself). */
static void exact_fallback(haze_ray_state *rs, tracker *tr, double ta, double tb)
{
    sync_tau(rs);
    double before[3];
    memcpy(before, rs->sum.tau, sizeof before);
    haze_exact_span(rs, ta, tb);
    for (int c = 0; c < 3; ++c)
        tr->w[c] *= exp(-(rs->sum.tau[c] - before[c]));
}

void haze_estimate_ratio(haze_ray_state *rs, haze_span_stream *s)
{
    const haze_medium *md = rs->medium;
    tracker tr;
    tr.alive = md->scatters;
    tr.w[0] = tr.w[1] = tr.w[2] = 1.0;
    if (s == NULL) {
        ratio_span(rs, &tr, rs->t_in, rs->t_out, (double)md->vol.density->max);
    } else {
        haze_span sp;
        while (!rs->sum.done && haze_span_next(s, &sp)) {
            haze_ray_hint(rs, &sp);
            if (sp.kind == HAZE_SPAN_EMPTY)
                continue;
            if (sp.kind == HAZE_SPAN_TILE && !md->tint)
                ratio_constant(rs, &tr, haze_clean(sp.value), sp.t0, sp.t1);
            else if (sp.kind == HAZE_SPAN_TILE)
                exact_fallback(rs, &tr, sp.t0, sp.t1); /* tinted: the sources vary in the tile */
            else if (sp.max < 3.4e38f)
                ratio_span(rs, &tr, sp.t0, sp.t1, (double)sp.max);
            else
                exact_fallback(rs, &tr, sp.t0, sp.t1);
            if (!rs->sum.done && !roulette(rs, &tr))
                break;
        }
    }
    sync_tau(rs);
}
