/* Compositing constant stretches into the ray. See composite.h. */
#include "composite.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void haze_recorder_init(haze_recorder *r)
{
    r->count = 0;
    r->failed = false;
    r->items = r->local;
    r->cap = sizeof r->local / sizeof r->local[0];
}

static bool record(haze_recorder *r, const double src[3], const double att[3])
{
    if (r->count == r->cap) {
        const size_t cap = r->cap * 2;
        haze_stretch *grown = r->items == r->local ? malloc(cap * sizeof *grown)
                                                   : realloc(r->items, cap * sizeof *grown);
        if (grown == NULL)
            return false;
        if (r->items == r->local)
            memcpy(grown, r->local, sizeof r->local);
        r->items = grown;
        r->cap = cap;
    }
    haze_stretch *s = &r->items[r->count++];
    memcpy(s->src, src, sizeof s->src);
    memcpy(s->att, att, sizeof s->att);
    return true;
}

/* 1 - exp(-x) over x, stable at 0. */
static double expm1_ratio(double x)
{
    return x > 1e-8 ? -expm1(-x) / x : 1.0 - 0.5 * x;
}

static double mean_alpha(const double tau[3], double s, const double k[3])
{
    double t = 0.0;
    for (int c = 0; c < 3; ++c)
        t += exp(-(tau[c] + k[c] * s));
    return 1.0 - t / 3.0;
}

/* A shadow ray whose weighted transmittance estimate fell below HAZE_SHADOW_ROULETTE_T: it goes
 * on with probability P, weighted 1 / P, or ends with transmittance 0. */
static void roulette(haze_ray_state *rs)
{
    if (haze_ray_uniform(rs) < HAZE_SHADOW_ROULETTE_P) {
        rs->sum.log_weight -= log(HAZE_SHADOW_ROULETTE_P);
        return;
    }
    rs->sum.killed = true;
    rs->sum.done = true;
}

double haze_ray_gain(const haze_ray_state *rs, double t)
{
    return 1.0 / (1.0 + rs->medium->vol.light_gain * rs->voxels_per_t * t);
}

/* vdb_render's light gain over [ta, tb] of a shadow ray (t from its start): the mean of
 * 1 / (1 + g s) with s = t voxels_per_t, exactly, ln((1 + g sb) / (1 + g sa)) / (g (sb - sa)). */
static double gain_weight(const haze_ray_state *rs, double ta, double tb)
{
    const double g = rs->medium->vol.light_gain * rs->voxels_per_t;
    const double a = 1.0 + g * ta, x = g * (tb - ta);
    return x > 0.0 ? log1p(x / a) / x : 1.0 / a;
}

/* Updates tau, T, Z and termination for extinction k over [ta, tb] (constant inside), weighed
 * by a shadow ray's light gain when `weigh`. */
static void advance(haze_ray_state *rs, const double k[3], double ta, double tb, bool weigh)
{
    const haze_medium *md = rs->medium;
    const double len = tb - ta;
    if (md->tau_only) {
        const double w = weigh && md->vol.light_gain > 0.0 ? gain_weight(rs, ta, tb) : 1.0;
        double least = HUGE_VAL;
        for (int c = 0; c < 3; ++c) {
            rs->sum.tau[c] += k[c] * len * w;
            if (rs->sum.tau[c] < least)
                least = rs->sum.tau[c];
        }
        if (least >= md->tau_stop)
            rs->sum.done = true;
        else if (md->roulette && least - rs->sum.log_weight >= md->roulette_tau)
            roulette(rs);
        return;
    }
    double tau_new[3], T_new[3];
    for (int c = 0; c < 3; ++c) {
        tau_new[c] = rs->sum.tau[c] + k[c] * len;
        /* Grey media (the common case) need one exponential, not three. */
        T_new[c] = c > 0 && tau_new[c] == tau_new[c - 1] ? T_new[c - 1] : exp(-tau_new[c]);
    }
    if (!rs->sum.z_found) {
        const double alpha_new = 1.0 - (T_new[0] + T_new[1] + T_new[2]) / 3.0;
        if (alpha_new >= rs->z_alpha) {
            /* Alpha is monotone in s: bisect for where it crosses inside the stretch. */
            double lo = 0.0, hi = len;
            for (int it = 0; it < 48; ++it) {
                const double mid = 0.5 * (lo + hi);
                if (mean_alpha(rs->sum.tau, mid, k) >= rs->z_alpha)
                    hi = mid;
                else
                    lo = mid;
            }
            rs->sum.z_found = true;
            rs->sum.t_z = ta + hi;
        }
    }
    double least = tau_new[0];
    for (int c = 0; c < 3; ++c) {
        rs->sum.tau[c] = tau_new[c];
        rs->sum.T[c] = T_new[c];
        if (tau_new[c] < least)
            least = tau_new[c];
    }
    if (least >= md->tau_stop)
        rs->sum.done = true;
}

void haze_ray_composite(haze_ray_state *rs, const haze_props *p, double ta, double tb)
{
    const double len = tb - ta;
    if (!(len > 0.0))
        return;
    if (rs->medium->tau_only) {
        advance(rs, p->k, ta, tb, true); /* an absorption medium: no source */
        return;
    }
    double src[3];
    bool any = false;
    double absorbed[3]; /* 1 - e^-dtau */
    for (int c = 0; c < 3; ++c) {
        const double dtau = p->k[c] * len;
        absorbed[c] = c > 0 && p->k[c] == p->k[c - 1] ? absorbed[c - 1] : -expm1(-dtau);
        src[c] = p->q[c] * absorbed[c];
        if (p->j0[c] != 0.0)
            src[c] += p->j0[c] * len * expm1_ratio(dtau);
        any = any || p->k[c] > 0.0 || src[c] != 0.0;
    }
    if (!any)
        return;
    if (rs->deep != NULL) {
        double add[3];
        for (int c = 0; c < 3; ++c)
            add[c] = rs->sum.T[c] * src[c];
        haze_deep_record_add(rs->deep, add);
    }
    haze_recorder *r = rs->recorder;
    double att[3] = {1.0, 1.0, 1.0};
    if (r != NULL)
        for (int c = 0; c < 3; ++c)
            att[c] = exp(-p->k[c] * len);
    if (r == NULL || r->failed || !record(r, src, att)) {
        if (r != NULL)
            r->failed = true;
        for (int c = 0; c < 3; ++c)
            rs->sum.rgb[c] += rs->sum.T[c] * src[c];
    }
    advance(rs, p->k, ta, tb, false);
    if (rs->deep != NULL)
        haze_deep_record_mark(rs->deep, rs, ta, tb);
}

void haze_ray_attenuate(haze_ray_state *rs, const double dtau[3], double ta, double tb)
{
    const double len = tb - ta;
    if (!(len > 0.0))
        return;
    double k[3];
    for (int c = 0; c < 3; ++c)
        k[c] = dtau[c] / len;
    advance(rs, k, ta, tb, false);
    if (rs->deep != NULL)
        haze_deep_record_mark(rs->deep, rs, ta, tb);
}

void haze_recorder_finish(haze_recorder *r, haze_ray_state *rs)
{
    /* Blend from the far end: C = src_i + att_i C. */
    double C[3] = {0.0, 0.0, 0.0};
    for (size_t i = r->count; i-- > 0;)
        for (int c = 0; c < 3; ++c)
            C[c] = r->items[i].src[c] + r->items[i].att[c] * C[c];
    for (int c = 0; c < 3; ++c)
        rs->sum.rgb[c] += C[c]; /* anything composited front-to-back after an allocation failure */
    if (r->items != r->local)
        free(r->items);
}
