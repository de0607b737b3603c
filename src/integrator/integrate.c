/* Ray set-up, optical properties, compositing, spans, lights and the march estimator. See
 * integrator.h; the exact and ratio estimators are in estimator_exact.c and estimator_ratio.c. */
#include "haze/integrator.h"

#include <math.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

#include "haze/blackbody.h"
#include "haze/hdda.h"
#include "haze/shadow_extent.h"
#include "haze/transfer.h"
#include "ray_state.h"

void haze_counters_add(haze_counters *sum, const haze_counters *c)
{
    sum->rays += c->rays;
    sum->samples += c->samples;
    sum->shadow_samples += c->shadow_samples;
    sum->shadow_rays += c->shadow_rays;
    sum->nodes_visited += c->nodes_visited;
    sum->tile_intervals += c->tile_intervals;
    sum->bad_samples += c->bad_samples;
    sum->temperature_lookups += c->temperature_lookups;
    sum->light_cache_lookups += c->light_cache_lookups;
    sum->tentative += c->tentative;
    sum->emission_lookups += c->emission_lookups;
    sum->culled_rays += c->culled_rays;
    sum->color_lookups += c->color_lookups;
}

/* Looks name up in a NULL-terminated table; its index, or -1 when absent (or name is NULL). */
static int name_index(const char *const *names, const char *name)
{
    for (int i = 0; name != NULL && names[i] != NULL; ++i)
        if (strcmp(name, names[i]) == 0)
            return i;
    return -1;
}

static const char *const traversal_names[] = {"sparse", "dense", NULL};
static const char *const estimator_names[] = {"march", "exact", "ratio", "reference", NULL};
static const char *const compositing_names[] = {"front_to_back", "back_to_front", NULL};

int haze_traversal_parse(const char *name)
{
    return name_index(traversal_names, name);
}

const char *haze_traversal_name(haze_traversal t)
{
    return (int)t >= 0 && (int)t < 2 ? traversal_names[t] : "unknown";
}

int haze_estimator_parse(const char *name)
{
    return name_index(estimator_names, name);
}

const char *haze_estimator_name(haze_estimator e)
{
    return (int)e >= 0 && (int)e < 4 ? estimator_names[e] : "unknown";
}

int haze_compositing_parse(const char *name)
{
    return name_index(compositing_names, name);
}

const char *haze_compositing_name(haze_compositing c)
{
    return (int)c >= 0 && (int)c < 2 ? compositing_names[c] : "unknown";
}

/* ---- Back-to-front records ----------------------------------------------------------------- */

/* One composited stretch: what it emits toward the eye and what it lets through. */
typedef struct stretch {
    double src[3];
    double att[3];
} stretch;

typedef struct recorder {
    stretch *items;
    size_t count, cap;
    stretch local[64];
    bool failed; /* out of memory: fall back to front-to-back for the rest */
} recorder;

static bool record(recorder *r, const double src[3], const double att[3])
{
    if (r->count == r->cap) {
        const size_t cap = r->cap * 2;
        stretch *grown = r->items == r->local ? malloc(cap * sizeof *grown)
                                              : realloc(r->items, cap * sizeof *grown);
        if (grown == NULL)
            return false;
        if (r->items == r->local)
            memcpy(grown, r->local, sizeof r->local);
        r->items = grown;
        r->cap = cap;
    }
    stretch *s = &r->items[r->count++];
    memcpy(s->src, src, sizeof s->src);
    memcpy(s->att, att, sizeof s->att);
    return true;
}

/* ---- Samples and properties ---------------------------------------------------------------- */

/* Trilinear reconstruction of the cleaned voxels; *bad when a corner needed cleaning. */
static double trilinear_clean(haze_accessor *acc, const double p[3], bool in_range, bool *bad)
{
    const double lim = (double)HAZE_SAMPLE_COORD_LIMIT;
    if (!in_range && !(fabs(p[0]) < lim && fabs(p[1]) < lim && fabs(p[2]) < lim))
        return haze_clean(acc->tree->background);
    /* floor without libm: truncate, then step down where truncation rounded up. */
    int32_t ijk[3];
    double f[3];
    for (int a = 0; a < 3; ++a) {
        const int32_t t = (int32_t)p[a];
        ijk[a] = t - (p[a] < (double)t);
        f[a] = p[a] - (double)ijk[a];
    }
    float c[8];
    haze_sample_cell(acc, ijk[0], ijk[1], ijk[2], c);
    if (haze_clean_corners(c))
        *bad = true;
    return haze_trilerp_d(c, f[0], f[1], f[2]);
}

static double sample_tree(haze_accessor *acc, haze_filter filter, const double p[3], bool in_range,
                          bool *bad)
{
    if (filter == HAZE_FILTER_TRILINEAR)
        return trilinear_clean(acc, p, in_range, bad);
    const float d = filter == HAZE_FILTER_NEAREST
                        ? haze_sample_nearest(acc, (float)p[0], (float)p[1], (float)p[2])
                        : haze_sample_tricubic(acc, (float)p[0], (float)p[1], (float)p[2]);
    const double v = haze_clean(d);
    if (v == 0.0 && d != 0.0f)
        *bad = true;
    return v;
}

/* The filter's cleaned reconstruction of acc's tree at r(t). */
static double sample_ray(haze_accessor *acc, const haze_iray *r, double t, haze_filter filter,
                         bool in_range, bool *bad)
{
    const double p[3] = {r->origin[0] + t * r->dir[0], r->origin[1] + t * r->dir[1],
                         r->origin[2] + t * r->dir[2]};
    return sample_tree(acc, filter, p, in_range, bad);
}

double haze_rs_density(haze_rs *m, double t)
{
    bool bad = false;
    const double v = sample_ray(&m->acc, &m->ray, t, m->opts->filter, m->in_range, &bad);
    m->c->samples++;
    if (bad)
        m->c->bad_samples++;
    return v;
}

static void in_scatter(haze_rs *m, double t, double L[3]);
static void in_scatter_lattice(haze_rs *m, double t, double L[3]);

/* Blinn-Phong factor (per channel) for the classification color at t. */
static void shade(haze_rs *m, double t, double f[3])
{
    const haze_shading *sh = &m->vol->material.shading;
    const float x = (float)(m->ray.origin[0] + t * m->ray.dir[0]);
    const float y = (float)(m->ray.origin[1] + t * m->ray.dir[1]);
    const float z = (float)(m->ray.origin[2] + t * m->ray.dir[2]);
    float gi[3];
    haze_sample_gradient(&m->acc, m->opts->filter, x, y, z, gi);
    m->c->samples += 6;
    /* World gradient: the transpose of world_to_index applied to the index gradient. */
    const double(*w)[4] = m->vol->density->world_to_index;
    double n[3], len2 = 0.0;
    for (int a = 0; a < 3; ++a) {
        n[a] = -(w[0][a] * (double)gi[0] + w[1][a] * (double)gi[1] + w[2][a] * (double)gi[2]);
        len2 += n[a] * n[a];
    }
    const double *v = m->ray_ws.dir; /* toward the eye is -v */
    for (int c = 0; c < 3; ++c)
        f[c] = (double)sh->ambient;
    if (!(len2 > 1e-24) || !isfinite(len2)) {
        /* No gradient (a flat region): lit as if facing the light. */
        for (int c = 0; c < 3; ++c)
            f[c] += (double)sh->diffuse;
        return;
    }
    const double inv = 1.0 / sqrt(len2);
    for (int a = 0; a < 3; ++a)
        n[a] *= inv;
    int lit = 0;
    for (int i = 0; i <= m->vol->light_count; ++i) {
        double l[3], col[3] = {1.0, 1.0, 1.0};
        if (i < m->vol->light_count) {
            const haze_light *li = &m->vol->lights[i];
            if (li->type != HAZE_LIGHT_DIRECTIONAL)
                continue;
            for (int a = 0; a < 3; ++a) {
                l[a] = -li->direction[a];
                col[a] = li->color[a];
            }
        } else {
            if (lit > 0)
                break;
            for (int a = 0; a < 3; ++a)
                l[a] = -v[a]; /* headlight */
        }
        ++lit;
        double h[3], hl = 0.0;
        for (int a = 0; a < 3; ++a) {
            h[a] = l[a] - v[a];
            hl += h[a] * h[a];
        }
        const double nl = fabs(n[0] * l[0] + n[1] * l[1] + n[2] * l[2]);
        double nh = hl > 0.0 ? fabs(n[0] * h[0] + n[1] * h[1] + n[2] * h[2]) / sqrt(hl) : 0.0;
        const double spec = pow(nh, (double)sh->shininess);
        for (int c = 0; c < 3; ++c)
            f[c] += col[c] * ((double)sh->diffuse * nl + (double)sh->specular * spec);
    }
}

void haze_rs_constant(const haze_rs *m, double d, haze_props *p)
{
    memset(p, 0, sizeof *p);
    for (int c = 0; c < 3; ++c)
        p->k[c] = m->k_sigma[c] * d;
    if (m->emits && d > 0.0)
        for (int c = 0; c < 3; ++c) {
            if (m->k_sigma[c] > 0.0)
                p->q[c] = m->emit_over_absorb[c];
            else
                p->j0[c] = m->emit_sigma[c] * d;
        }
}

void haze_rs_scatter_field(haze_rs *m, double t, double qs[3])
{
    qs[0] = qs[1] = qs[2] = 0.0;
    if (!m->scatters)
        return;
    double L[3];
    if (m->ds > 0.0)
        in_scatter_lattice(m, t, L);
    else
        in_scatter(m, t, L);
    for (int c = 0; c < 3; ++c)
        qs[c] = (double)m->vol->material.albedo[c] * L[c];
}

void haze_rs_scatter(haze_rs *m, double t, double d, double qs[3])
{
    if (d > 0.0) {
        haze_rs_scatter_field(m, t, qs);
        return;
    }
    qs[0] = qs[1] = qs[2] = 0.0;
}

void haze_rs_color(haze_rs *m, double t, double col[3])
{
    bool bad = false;
    for (int c = 0; c < 3; ++c)
        col[c] = sample_ray(&m->color_acc[c], &m->color_ray[c], t, m->opts->filter, false, &bad);
    m->c->color_lookups++;
}

void haze_rs_tint(haze_rs *m, double t, double d, haze_props *p)
{
    if (!m->tint || !(d > 0.0))
        return;
    double col[3];
    haze_rs_color(m, t, col);
    for (int c = 0; c < 3; ++c) {
        p->q[c] *= col[c];
        p->j0[c] *= col[c];
    }
}

void haze_rs_grid_emission(haze_rs *m, double t, double jf[3])
{
    jf[0] = jf[1] = jf[2] = 0.0;
    const haze_material *mat = &m->vol->material;
    bool bad = false;
    if (m->emission_grid) {
        const double e = sample_ray(&m->emit_acc, &m->emit_ray, t, m->opts->filter, false, &bad);
        m->c->emission_lookups++;
        for (int c = 0; c < 3; ++c)
            jf[c] += mat->emission_scale * e * (double)mat->emission[c];
    }
    if (m->fire) {
        const double raw = sample_ray(&m->temp_acc, &m->temp_ray, t, m->opts->filter, false, &bad);
        m->c->temperature_lookups++;
        const double kelvin = raw * mat->fire.temperature_scale + mat->fire.temperature_offset;
        if (raw > 0.0 && kelvin > 0.0) {
            float bb[3];
            haze_blackbody_lookup(m->vol->blackbody, kelvin, bb);
            const double r = kelvin / mat->fire.reference_kelvin, power = r * r * r * r;
            for (int c = 0; c < 3; ++c)
                jf[c] += mat->fire.intensity * power * (double)bb[c];
        }
    }
}

void haze_rs_props(haze_rs *m, double t, double d, haze_props *p)
{
    if (m->classify) {
        memset(p, 0, sizeof *p);
        float col[3], opacity;
        haze_transfer_eval(m->vol->transfer, d, col, &opacity);
        if (!(opacity > 0.0f))
            return;
        const double ref = m->vol->material.opacity_step_voxels / m->voxels_per_t;
        const double k = haze_opacity_to_extinction(opacity, ref);
        double f[3] = {1.0, 1.0, 1.0};
        if (m->shade)
            shade(m, t, f);
        for (int c = 0; c < 3; ++c) {
            p->k[c] = k;
            p->q[c] = (double)col[c] * f[c];
        }
        return;
    }
    haze_rs_constant(m, d, p);
    double qs[3], jf[3];
    haze_rs_scatter(m, t, d, qs);
    for (int c = 0; c < 3; ++c)
        p->q[c] += qs[c];
    haze_rs_tint(m, t, d, p); /* the density's own sources, not the grids' */
    haze_rs_grid_emission(m, t, jf);
    for (int c = 0; c < 3; ++c)
        p->j0[c] += jf[c];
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

/* Updates tau, T, Z and termination for extinction k over [ta, tb] (constant inside). */
static void advance(haze_rs *m, const double k[3], double ta, double tb)
{
    const double len = tb - ta;
    if (m->tau_only) {
        double least = HUGE_VAL;
        for (int c = 0; c < 3; ++c) {
            m->tau[c] += k[c] * len;
            if (m->tau[c] < least)
                least = m->tau[c];
        }
        if (least >= m->tau_stop)
            m->done = true;
        return;
    }
    double tau_new[3], T_new[3];
    for (int c = 0; c < 3; ++c) {
        tau_new[c] = m->tau[c] + k[c] * len;
        /* Grey media (the common case) need one exponential, not three. */
        T_new[c] = c > 0 && tau_new[c] == tau_new[c - 1] ? T_new[c - 1] : exp(-tau_new[c]);
    }
    if (!m->z_found) {
        const double alpha_new = 1.0 - (T_new[0] + T_new[1] + T_new[2]) / 3.0;
        if (alpha_new >= m->opts->z_alpha) {
            /* Alpha is monotone in s: bisect for where it crosses inside the stretch. */
            double lo = 0.0, hi = len;
            for (int it = 0; it < 48; ++it) {
                const double mid = 0.5 * (lo + hi);
                if (mean_alpha(m->tau, mid, k) >= m->opts->z_alpha)
                    hi = mid;
                else
                    lo = mid;
            }
            m->z_found = true;
            m->t_z = ta + hi;
        }
    }
    double least = tau_new[0];
    for (int c = 0; c < 3; ++c) {
        m->tau[c] = tau_new[c];
        m->T[c] = T_new[c];
        if (tau_new[c] < least)
            least = tau_new[c];
    }
    if (least >= m->tau_stop)
        m->done = true;
}

static recorder *rs_recorder(haze_rs *m);

void haze_rs_composite(haze_rs *m, const haze_props *p, double ta, double tb)
{
    const double len = tb - ta;
    if (!(len > 0.0))
        return;
    if (m->tau_only) {
        advance(m, p->k, ta, tb); /* an absorption medium: no source */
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
    recorder *r = rs_recorder(m);
    double att[3] = {1.0, 1.0, 1.0};
    if (r != NULL)
        for (int c = 0; c < 3; ++c)
            att[c] = exp(-p->k[c] * len);
    if (r == NULL || r->failed || !record(r, src, att)) {
        if (r != NULL)
            r->failed = true;
        for (int c = 0; c < 3; ++c)
            m->rgb[c] += m->T[c] * src[c];
    }
    advance(m, p->k, ta, tb);
}

void haze_rs_attenuate(haze_rs *m, const double dtau[3], double ta, double tb)
{
    const double len = tb - ta;
    if (!(len > 0.0))
        return;
    double k[3];
    for (int c = 0; c < 3; ++c)
        k[c] = dtau[c] / len;
    advance(m, k, ta, tb);
}

/* ---- Spans ----------------------------------------------------------------------------------- */

static bool stream_fill(haze_span_stream *s, int i)
{
    if (!s->live[i])
        s->live[i] = haze_hdda_step(&s->it[i], &s->cur[i]);
    return s->live[i];
}

bool haze_span_next(haze_span_stream *s, haze_span *out)
{
    if (s->n == 1 && s->density == 0)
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
    out->value = out->kind == HAZE_SPAN_TILE ? value : 0.0f;
    out->max = density == HAZE_SPAN_EMPTY ? 0.0f : max;
    s->t = out->t1;
    return true;
}

void haze_rs_hint(haze_rs *m, const haze_span *s)
{
    /* The DDA found the leaf this DATA span starts in: the density accessor starts there, so the
     * first sample needs no descent from the root. */
    if (s->leaf == NULL)
        return;
    haze_accessor *acc = &m->acc;
    acc->leaf = s->leaf;
    for (int a = 0; a < 3; ++a)
        acc->leaf_key[a] = s->leaf->origin[a];
    if (s->lower != NULL) {
        acc->lower = s->lower;
        for (int a = 0; a < 3; ++a)
            acc->lower_key[a] = s->lower->origin[a];
    }
}

static uint64_t stream_visited(const haze_span_stream *s)
{
    uint64_t v = 0;
    for (int i = 0; i < s->n; ++i)
        v += s->it[i].visited;
    return v;
}

/* ---- The march estimator ------------------------------------------------------------------- */

static double lattice(const haze_rs *m, int64_t k)
{
    const double t = m->t_in + (double)k * m->dt;
    return t < m->t_out ? t : m->t_out;
}

/* The sample time of interval k, which ends at `end`: the jittered lattice point, or the same
 * fraction of a clipped last interval. */
static double sample_time(const haze_rs *m, int64_t k, double end)
{
    const double start = lattice(m, k);
    if (end < m->t_in + (double)(k + 1) * m->dt)
        return start + m->u * (end - start); /* the clipped last interval */
    return m->t_in + ((double)k + m->u) * m->dt;
}

static void interval(haze_rs *m, double d, double ta, double tb, double ts)
{
    haze_props p;
    haze_rs_props(m, ts, d, &p);
    haze_rs_composite(m, &p, ta, tb);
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

static void finish_interval(haze_rs *m, int64_t k, interval_class cls, float value)
{
    const double ta = lattice(m, k), tb = lattice(m, k + 1);
    if (!(tb > ta))
        return; /* t_out on a lattice point: nothing left */
    const double ts = sample_time(m, k, tb);
    switch (cls) {
    case CLS_NONE:
    case CLS_EMPTY:
        return;
    case CLS_TILE:
        m->c->tile_intervals++;
        interval(m, haze_clean(value), ta, tb, ts);
        return;
    case CLS_DATA:
        interval(m, haze_rs_density(m, ts), ta, tb, ts);
        return;
    }
}

/* Index of the last lattice point at or before t. */
static int64_t lattice_index(const haze_rs *m, double t)
{
    int64_t k = (int64_t)floor((t - m->t_in) / m->dt);
    if (k < 0)
        k = 0;
    while (k > 0 && m->t_in + (double)k * m->dt > t)
        --k;
    while (m->t_in + (double)(k + 1) * m->dt <= t)
        ++k;
    return k;
}

/* Composites intervals [k, last) of constant density d as one stretch, but only as many as dense
 * traversal would before early termination, so both stop at the same interval. Returns how many. */
static int64_t tile_run(haze_rs *m, double d, int64_t k, int64_t last)
{
    if (m->varying) {
        /* The properties vary along the run (shadows): one interval at a time, no samples. */
        int64_t i = k;
        for (; i < last && !m->done; ++i) {
            const double tb = lattice(m, i + 1);
            interval(m, d, lattice(m, i), tb, sample_time(m, i, tb));
        }
        return i - k;
    }
    haze_props p;
    haze_rs_props(m, sample_time(m, k, lattice(m, k + 1)), d, &p);
    int64_t n = last - k;
    if (isfinite(m->tau_stop)) {
        int64_t need = 0;
        for (int c = 0; c < 3; ++c) {
            const double per = p.k[c] * m->dt;
            if (!(per > 0.0)) {
                need = n; /* this channel never terminates */
                break;
            }
            const double left = (m->tau_stop - m->tau[c]) / per;
            const int64_t nc = left <= 0.0 ? 1 : (left >= (double)n ? n : (int64_t)ceil(left));
            if (nc > need)
                need = nc;
        }
        if (need < n)
            n = need < 1 ? 1 : need;
    }
    haze_rs_composite(m, &p, lattice(m, k), lattice(m, k + n));
    if (n < last - k)
        m->done = true;
    return n;
}

static void march_sparse(haze_rs *m, haze_span_stream *st)
{
    int64_t k = 0;
    interval_class cls = CLS_NONE;
    float value = 0.0f;
    haze_span s;
    while (!m->done && haze_span_next(st, &s)) {
        haze_rs_hint(m, &s);
        if (m->opts->filter == HAZE_FILTER_TRICUBIC && s.kind == HAZE_SPAN_EMPTY)
            s.kind = HAZE_SPAN_DATA; /* the B-spline reaches past the trilinear footprint */
        for (;;) {
            const double end = lattice(m, k + 1);
            if (s.t1 < end) {
                merge_class(&cls, &value, &s); /* the span ends inside interval k */
                break;
            }
            merge_class(&cls, &value, &s);
            finish_interval(m, k, cls, value);
            ++k;
            cls = CLS_NONE;
            if (m->done || lattice(m, k) >= m->t_out)
                break;
            /* Whole intervals inside an EMPTY or TILE span need no samples; inside a DATA span
             * they are sampled in a tight loop, exactly as dense traversal does. */
            const int64_t last = lattice_index(m, s.t1);
            if (s.kind == HAZE_SPAN_DATA) {
                double ta = lattice(m, k);
                for (; k < last && !m->done; ++k) {
                    const double tb = lattice(m, k + 1), ts = sample_time(m, k, tb);
                    interval(m, haze_rs_density(m, ts), ta, tb, ts);
                    ta = tb;
                }
                if (m->done)
                    break;
            } else if (last > k) {
                if (s.kind == HAZE_SPAN_TILE) {
                    const int64_t n = tile_run(m, haze_clean(s.value), k, last);
                    m->c->tile_intervals += (uint64_t)n;
                    k += n;
                    if (m->done)
                        break;
                } else {
                    k = last;
                }
            }
        }
        if (lattice(m, k) >= m->t_out)
            break;
    }
}

static void march_dense(haze_rs *m)
{
    for (int64_t k = 0; !m->done; ++k) {
        const double ta = lattice(m, k), tb = lattice(m, k + 1);
        if (!(tb > ta))
            break;
        const double ts = sample_time(m, k, tb);
        interval(m, haze_rs_density(m, ts), ta, tb, ts);
    }
}

/* ---- Set-up -------------------------------------------------------------------------------- */

static void to_index(const haze_tree *tree, const haze_ray *ray, haze_iray *out)
{
    for (int r = 0; r < 3; ++r) {
        const double *w = tree->world_to_index[r];
        out->origin[r] =
            w[0] * ray->origin[0] + w[1] * ray->origin[1] + w[2] * ray->origin[2] + w[3];
        out->dir[r] = w[0] * ray->dir[0] + w[1] * ray->dir[1] + w[2] * ray->dir[2];
    }
}

/* The recorder of the ray being integrated (back-to-front compositing), found through the rs. */
typedef struct rs_with_recorder {
    haze_rs rs;
    recorder rec;
    bool recording;
} rs_with_recorder;

static recorder *rs_recorder(haze_rs *m)
{
    rs_with_recorder *w = (rs_with_recorder *)(void *)m;
    return w->recording ? &w->rec : NULL;
}

static void integrate(const haze_volume *vol, const haze_integrate_options *opts,
                      const haze_ray *ray, double t0, double t1, double t_field_end, double u,
                      haze_ray_result *out, haze_counters *counters, bool shadow)
{
    haze_counters scratch;
    memset(&scratch, 0, sizeof scratch);
    memset(out, 0, sizeof *out);
    out->t_z = -1.0;
    out->transmittance[0] = out->transmittance[1] = out->transmittance[2] = 1.0f;
    rs_with_recorder w; /* the recorder (3 KB) is only initialized for back-to-front */
    /* All but the scatter lattice's points, which lattice_ok (false here) guards. */
    memset(&w.rs, 0, offsetof(haze_rs, lattice));
    w.recording = false;
    haze_rs *m = &w.rs;
    m->vol = vol;
    m->opts = opts;
    haze_shadow_ctx shadow_ctx; /* filled on the first shadow ray */
    shadow_ctx.ready = false;
    m->shadow = shadow ? NULL : &shadow_ctx;
    m->c = counters ? counters : &scratch;
    m->c->rays++;
    const haze_tree *tree = vol->density;
    if (tree == NULL)
        return;
    const haze_material *mat = &vol->material;
    haze_accessor_init(&m->acc, tree);
    to_index(tree, ray, &m->ray);
    m->voxels_per_t = sqrt(m->ray.dir[0] * m->ray.dir[0] + m->ray.dir[1] * m->ray.dir[1] +
                           m->ray.dir[2] * m->ray.dir[2]);
    if (!(m->voxels_per_t > 0.0) || !isfinite(m->voxels_per_t) || !(opts->step_voxels > 0.0))
        return;
    m->dt = opts->step_voxels / m->voxels_per_t;
    if (t_field_end < t1) {
        /* The field is 0 beyond t_field_end: end on the first lattice point past it (the lattice
         * starts where the data box clip does), so every interval and sample stays as it was. */
        double a, b;
        if (!haze_hdda_clip(tree, &m->ray, t0, t1, &a, &b) || !(t_field_end > a))
            return;
        const double end = a + ceil((t_field_end - a) / m->dt) * m->dt;
        if (end < t1)
            t1 = end;
    }
    m->u = u >= 0.0 && u < 1.0 ? u : 0.5;
    {
        uint64_t bits;
        memcpy(&bits, &m->u, sizeof bits);
        m->rng = bits ^ 0x5851f42d4c957f2dull;
    }
    m->classify = mat->model == HAZE_MODEL_TRANSFER_FUNCTION && vol->transfer != NULL;
    m->shade = m->classify && mat->shading.enabled;
    m->emits =
        mat->model == HAZE_MODEL_EMISSION_ABSORPTION || mat->model == HAZE_MODEL_SINGLE_SCATTER;
    m->scatters = mat->model == HAZE_MODEL_SINGLE_SCATTER && vol->light_count > 0;
    m->fire = vol->temperature != NULL && vol->blackbody != NULL && m->emits &&
              mat->fire.intensity > 0.0 && mat->fire.reference_kelvin > 0.0;
    m->emission_grid = vol->emission != NULL && m->emits && mat->emission_scale > 0.0;
    m->grid_emits = m->fire || m->emission_grid;
    m->tint = m->emits && vol->color[0] != NULL && vol->color[1] != NULL && vol->color[2] != NULL;
    m->varying = m->scatters || m->tint;
    m->tau_only =
        shadow && mat->model == HAZE_MODEL_ABSORPTION && !m->classify &&
        (opts->estimator == HAZE_ESTIMATOR_MARCH || opts->estimator == HAZE_ESTIMATOR_EXACT) &&
        opts->compositing == HAZE_COMPOSITE_FRONT_TO_BACK;
    m->ray_ws = *ray;
    m->k_max = 0.0;
    for (int c = 0; c < 3; ++c) {
        const double a = mat->absorption[c] > 0.0f ? (double)mat->absorption[c] : 0.0;
        m->k_sigma[c] = mat->sigma * a;
        if (m->k_sigma[c] > m->k_max)
            m->k_max = m->k_sigma[c];
        m->emit_over_absorb[c] = a > 0.0 ? (double)mat->emission[c] / a : 0.0;
        m->emit_sigma[c] = mat->sigma * (double)mat->emission[c];
        m->T[c] = 1.0;
        m->density_emits = m->density_emits || (m->emits && mat->emission[c] > 0.0f);
    }
    m->tau_stop = opts->t_min > 0.0 ? -log(opts->t_min) : HUGE_VAL;
    /* Samples stay inside the clipped data box, which is [min - 1, max + 1]. */
    const int32_t limit = (1 << 30) - 8;
    m->in_range = true;
    for (int a = 0; a < 3; ++a)
        m->in_range =
            m->in_range && tree->data_bbox.min[a] > -limit && tree->data_bbox.max[a] < limit;
    if (opts->filter == HAZE_FILTER_TRICUBIC)
        m->in_range = false;

    /* The traversal: the density tree, and the temperature and emission trees when the model
     * reads them. */
    haze_span_stream st; /* each iterator is set up by haze_hdda_init; the rest here */
    st.n = 0;
    st.density = -1;
    st.live[0] = st.live[1] = st.live[2] = false;
    const haze_tree *trees[3] = {tree, m->fire ? vol->temperature : NULL,
                                 m->emission_grid ? vol->emission : NULL};
    const haze_iray *rays[3] = {&m->ray, &m->temp_ray, &m->emit_ray};
    if (m->fire) {
        haze_accessor_init(&m->temp_acc, vol->temperature);
        to_index(vol->temperature, ray, &m->temp_ray);
    }
    if (m->emission_grid) {
        haze_accessor_init(&m->emit_acc, vol->emission);
        to_index(vol->emission, ray, &m->emit_ray);
    }
    if (m->tint)
        for (int c = 0; c < 3; ++c) {
            haze_accessor_init(&m->color_acc[c], vol->color[c]);
            to_index(vol->color[c], ray, &m->color_ray[c]);
        }
    bool hit = false;
    m->t_in = HUGE_VAL;
    m->t_out = -HUGE_VAL;
    for (int i = 0; i < 3; ++i) {
        if (trees[i] == NULL)
            continue;
        double a, b;
        const bool h = opts->traversal == HAZE_TRAVERSAL_DENSE
                           ? haze_hdda_clip(trees[i], rays[i], t0, t1, &a, &b)
                           : haze_hdda_init(&st.it[st.n], trees[i], rays[i], t0, t1, &a, &b);
        if (!h)
            continue;
        hit = true;
        if (i == 0)
            st.density = st.n;
        st.n++;
        if (a < m->t_in)
            m->t_in = a;
        if (b > m->t_out)
            m->t_out = b;
    }
    if (!hit)
        return;
    st.t = m->t_in;
    st.t_end = m->t_out;
    if (opts->estimator == HAZE_ESTIMATOR_EXACT && m->scatters && opts->scatter_step_voxels > 0.0 &&
        isfinite(opts->scatter_step_voxels))
        m->ds = opts->scatter_step_voxels / m->voxels_per_t;

    const bool back_to_front = opts->compositing == HAZE_COMPOSITE_BACK_TO_FRONT &&
                               opts->estimator == HAZE_ESTIMATOR_MARCH;
    if (back_to_front) {
        w.rec.count = 0;
        w.rec.failed = false;
        w.recording = true;
        w.rec.items = w.rec.local;
        w.rec.cap = sizeof w.rec.local / sizeof w.rec.local[0];
    }
    /* Dense traversal hands the estimators no spans: exact walks every cell, ratio one span with
     * the global majorant. Classification has no majorant, so ratio falls back to exact. */
    const bool dense = opts->traversal == HAZE_TRAVERSAL_DENSE;
    haze_span_stream *spans = dense ? NULL : &st;
    if (opts->estimator == HAZE_ESTIMATOR_MARCH) {
        if (dense)
            march_dense(m);
        else
            march_sparse(m, &st);
    } else if (opts->estimator == HAZE_ESTIMATOR_RATIO && !m->classify) {
        haze_estimate_ratio(m, spans);
    } else {
        const int sub = opts->estimator != HAZE_ESTIMATOR_REFERENCE ? 1
                        : opts->reference_subdivisions > 0          ? opts->reference_subdivisions
                                                                    : 8;
        haze_estimate_exact(m, spans, sub);
    }
    if (opts->traversal != HAZE_TRAVERSAL_DENSE)
        m->c->nodes_visited += stream_visited(&st);
    if (back_to_front) {
        /* Blend from the far end: C = src_i + att_i C. */
        double C[3] = {0.0, 0.0, 0.0};
        for (size_t i = w.rec.count; i-- > 0;)
            for (int c = 0; c < 3; ++c)
                C[c] = w.rec.items[i].src[c] + w.rec.items[i].att[c] * C[c];
        for (int c = 0; c < 3; ++c)
            m->rgb[c] += C[c]; /* anything composited front-to-back after an allocation failure */
        if (w.rec.items != w.rec.local)
            free(w.rec.items);
    }

    if (m->tau_only)
        for (int c = 0; c < 3; ++c)
            m->T[c] = exp(-m->tau[c]);
    for (int c = 0; c < 3; ++c) {
        out->rgb[c] = isfinite(m->rgb[c]) && m->rgb[c] < 3.4e38 ? (float)m->rgb[c] : 0.0f;
        out->transmittance[c] = (float)m->T[c];
        out->optical_depth[c] = m->tau[c];
    }
    const double alpha = 1.0 - (m->T[0] + m->T[1] + m->T[2]) / 3.0;
    out->alpha = isfinite(alpha) ? (float)alpha : 0.0f;
    out->t_z = m->z_found ? m->t_z : -1.0;
}

void haze_integrate_ray(const haze_volume *vol, const haze_integrate_options *opts,
                        const haze_ray *ray, double t0, double t1, double u, haze_ray_result *out,
                        haze_counters *counters)
{
    integrate(vol, opts, ray, t0, t1, HUGE_VAL, u, out, counters, false);
}

void haze_integrate_shadow_ray(const haze_volume *shadow, const haze_integrate_options *so,
                               const haze_ray *ray, double t0, double t1, double t_field_end,
                               double u, haze_ray_result *out, haze_counters *counters)
{
    integrate(shadow, so, ray, t0, t1, t_field_end, u, out, counters, true);
}

/* ---- Lights ---------------------------------------------------------------------------------- */

void haze_shadow_setup(const haze_volume *vol, const haze_integrate_options *opts,
                       haze_volume *shadow, haze_integrate_options *so)
{
    *shadow = *vol;
    shadow->material.model = HAZE_MODEL_ABSORPTION;
    shadow->temperature = NULL;
    shadow->emission = NULL;
    shadow->color[0] = shadow->color[1] = shadow->color[2] = NULL;
    shadow->lights = NULL;
    shadow->light_count = 0;
    shadow->light_cache = NULL;
    shadow->shadow_extent = NULL;
    *so = *opts;
    so->step_voxels = vol->shadow_step_voxels > 0.0 ? vol->shadow_step_voxels : 3.0;
    so->t_min = 1e-9; /* the shadow is multiplied in: stop only once it is negligible */
    so->compositing = HAZE_COMPOSITE_FRONT_TO_BACK;
    if (so->shadow_estimator > 0)
        so->estimator = (haze_estimator)(so->shadow_estimator - 1);
    if (so->estimator == HAZE_ESTIMATOR_REFERENCE)
        so->estimator = HAZE_ESTIMATOR_EXACT; /* transmittance is exact already */
}

void haze_rs_shadow(haze_rs *m, int light, const double p[3], const double dir[3], double dist,
                    double T[3], double tau[3])
{
    const haze_volume *vol = m->vol;
    if (vol->light_cache != NULL && vol->light_cache[light] != NULL) {
        /* The cached optical depth per unit absorption at p. */
        const haze_tree *cache = vol->light_cache[light];
        double q[3];
        haze_affine_point((const double(*)[4])cache->world_to_index, p, q);
        haze_accessor acc;
        haze_accessor_init(&acc, cache);
        bool bad = false;
        const double depth = trilinear_clean(&acc, q, false, &bad);
        m->c->light_cache_lookups++;
        for (int c = 0; c < 3; ++c) {
            const double a =
                vol->material.absorption[c] > 0.0f ? (double)vol->material.absorption[c] : 0.0;
            T[c] = exp(-depth * a);
            if (tau != NULL)
                tau[c] = depth * a;
        }
        return;
    }
    /* A directional light's extent map: nothing toward the light, or where the data ends. */
    double reach = HUGE_VAL;
    if (vol->shadow_extent != NULL && vol->shadow_extent[light] != NULL) {
        reach = haze_shadow_extent_reach(vol->shadow_extent[light], p);
        if (!(reach > 0.0)) {
            for (int c = 0; c < 3; ++c) {
                T[c] = 1.0;
                if (tau != NULL)
                    tau[c] = 0.0;
            }
            return;
        }
    }
    haze_shadow_ctx *sh = m->shadow;
    HAZE_ASSERT(sh != NULL);
    if (!sh->ready) {
        haze_shadow_setup(vol, m->opts, &sh->vol, &sh->opts);
        sh->ready = true;
    }
    const bool ratio = sh->opts.estimator == HAZE_ESTIMATOR_RATIO;
    const double su = ratio ? haze_rs_uniform(m) : m->u;
    const haze_ray ray = {{p[0], p[1], p[2]}, {dir[0], dir[1], dir[2]}};
    haze_counters sc;
    memset(&sc, 0, sizeof sc);
    haze_ray_result r;
    haze_integrate_shadow_ray(&sh->vol, &sh->opts, &ray, 0.0, dist, reach, su, &r, &sc);
    m->c->shadow_samples += sc.samples;
    m->c->shadow_rays += sc.rays;
    m->c->nodes_visited += sc.nodes_visited;
    m->c->tentative += sc.tentative;
    for (int c = 0; c < 3; ++c) {
        T[c] = ratio ? (double)r.transmittance[c] : exp(-r.optical_depth[c]);
        if (tau != NULL) /* ratio: the depth of its estimate, 1000 (T = 0 in double) for none */
            tau[c] = !ratio ? r.optical_depth[c] : (T[c] > 0.0 ? -log(T[c]) : 1000.0);
    }
}

/* Light i arriving at world point p, scattered toward the eye: its radiance times the phase
 * function before the shadow (L0), and the shadow's transmittance (T) and optical depth (tau,
 * when not NULL): L = L0 T. False when nothing arrives; then no shadow ray is traced. */
static bool light_parts(haze_rs *m, int i, const double p[3], const double to_eye[3], double L0[3],
                        double T[3], double tau[3])
{
    const haze_light *l = &m->vol->lights[i];
    double dir[3], dist;
    if (!haze_light_toward(l, p, dir, &dist))
        return false;
    double scale = l->type == HAZE_LIGHT_DIRECTIONAL ? 1.0 : 1.0 / (dist * dist);
    if (l->type == HAZE_LIGHT_SPOT) {
        const double c =
            -(dir[0] * l->direction[0] + dir[1] * l->direction[1] + dir[2] * l->direction[2]);
        double f = (c - l->cos_outer) / (l->cos_inner - l->cos_outer);
        f = f < 0.0 ? 0.0 : (f > 1.0 ? 1.0 : f);
        scale *= f * f * (3.0 - 2.0 * f);
    }
    if (scale == 0.0)
        return false;
    /* The phase angle: light travels along -dir, the scattered light toward the eye. */
    const double cos_theta = -(dir[0] * to_eye[0] + dir[1] * to_eye[1] + dir[2] * to_eye[2]);
    const double phase = haze_phase_hg(cos_theta, (double)m->vol->material.phase_g);
    for (int c = 0; c < 3; ++c)
        L0[c] = l->color[c] * scale * phase;
    haze_rs_shadow(m, i, p, dir, dist, T, tau);
    return true;
}

/* The world point at t on the ray, and the direction toward the eye. */
static void ray_point(const haze_rs *m, double t, double p[3], double to_eye[3])
{
    for (int a = 0; a < 3; ++a) {
        p[a] = m->ray_ws.origin[a] + t * m->ray_ws.dir[a];
        to_eye[a] = -m->ray_ws.dir[a];
    }
}

/* Light i at p toward the eye, shadowed, added to L. */
static void add_light(haze_rs *m, int i, const double p[3], const double to_eye[3], double L[3])
{
    const haze_light *l = &m->vol->lights[i];
    if (l->type == HAZE_LIGHT_AMBIENT) {
        for (int c = 0; c < 3; ++c)
            L[c] += l->color[c];
        return;
    }
    double L0[3], T[3];
    if (light_parts(m, i, p, to_eye, L0, T, NULL))
        for (int c = 0; c < 3; ++c)
            L[c] += L0[c] * T[c];
}

static void in_scatter(haze_rs *m, double t, double L[3])
{
    double p[3], to_eye[3];
    ray_point(m, t, p, to_eye);
    L[0] = L[1] = L[2] = 0.0;
    for (int i = 0; i < m->vol->light_count; ++i)
        add_light(m, i, p, to_eye, L);
}

/* A lattice point of the scatter step: per light (the first HAZE_LATTICE_LIGHTS but ambient
 * ones), the unshadowed radiance and the shadow's optical depth. */
static void lattice_point(haze_rs *m, double t, haze_lattice_point *q)
{
    double p[3], to_eye[3];
    ray_point(m, t, p, to_eye);
    const int n =
        m->vol->light_count < HAZE_LATTICE_LIGHTS ? m->vol->light_count : HAZE_LATTICE_LIGHTS;
    for (int i = 0; i < n; ++i) {
        double T[3];
        if (m->vol->lights[i].type == HAZE_LIGHT_AMBIENT ||
            !light_parts(m, i, p, to_eye, q->L0[i], T, q->tau[i]))
            for (int c = 0; c < 3; ++c)
                q->L0[i][c] = q->tau[i][c] = 0.0;
    }
}

/* The spacing of the next lattice point: ds where the ray is still clear and lit, growing where
 * what the light adds is weighted down: ds / sqrt(T sqrt(W)), at most 16 ds, with T the ray's
 * transmittance and W the shadow transmittance of the brightest lattice light at the last point
 * (1 with an ambient light or lights past the lattice). The interpolation's error grows as the
 * spacing squared, so T alone would keep each interval's share of the pixel's error about the
 * same; W enters at half weight, since a point in deep shadow may be next to a lit one (on the
 * sparse cloud, the full weight traced more shadow rays for the same error). */
static double lattice_spacing(const haze_rs *m)
{
    double T = m->T[0] > m->T[1] ? m->T[0] : m->T[1];
    T = T > m->T[2] ? T : m->T[2];
    if (m->lattice_ok) {
        const haze_lattice_point *q = &m->lattice[1];
        double W = m->vol->light_count > HAZE_LATTICE_LIGHTS ? 1.0 : 0.0;
        for (int i = 0; i < m->vol->light_count && i < HAZE_LATTICE_LIGHTS && W < 1.0; ++i) {
            if (m->vol->lights[i].type == HAZE_LIGHT_AMBIENT) {
                W = 1.0;
                break;
            }
            double least = q->tau[i][0];
            for (int c = 1; c < 3; ++c)
                least = q->tau[i][c] < least ? q->tau[i][c] : least;
            const double w = exp(-least);
            W = w > W ? w : W;
        }
        T *= sqrt(W);
    }
    return T > 1.0 / 256.0 ? m->ds / sqrt(T) : 16.0 * m->ds;
}

/* Moves the lattice window so that it covers t: lattice_t[0] <= t <= lattice_t[1], or with
 * `ahead`, lattice_t[0] <= t < lattice_t[1] (the interval that starts at t). The lattice starts
 * on the base lattice t_in + (k + u) ds and spaces its points by lattice_spacing; points come in
 * increasing t, so the window mostly moves by one point. False when t is outside the lattice's
 * range (not a finite time past t_in). */
static bool lattice_cover(haze_rs *m, double t, bool ahead)
{
#define COVERED                                                                                    \
    (m->lattice_ok && t >= m->lattice_t[0] && (ahead ? t < m->lattice_t[1] : t <= m->lattice_t[1]))
    if (COVERED)
        return true;
    for (int shifts = 0; m->lattice_ok && t >= m->lattice_t[1] && shifts < 4; ++shifts) {
        m->lattice[0] = m->lattice[1];
        m->lattice_t[0] = m->lattice_t[1];
        m->lattice_t[1] += lattice_spacing(m);
        lattice_point(m, m->lattice_t[1], &m->lattice[1]);
        if (COVERED)
            return true;
    }
    /* A fresh start (the first node, or past a gap): the base lattice's point at or before t. */
    const double f = floor((t - m->t_in) / m->ds - m->u);
    if (!(f >= -1.0 && f < 1e15))
        return false;
    m->lattice_t[0] = m->t_in + (f + m->u) * m->ds;
    m->lattice_t[1] = m->lattice_t[0] + lattice_spacing(m);
    if (m->lattice_t[0] > t)
        m->lattice_t[0] = t; /* rounding */
    if (!(m->lattice_t[1] > t))
        m->lattice_t[1] = nextafter(t, HUGE_VAL);
    lattice_point(m, m->lattice_t[0], &m->lattice[0]);
    lattice_point(m, m->lattice_t[1], &m->lattice[1]);
    m->lattice_ok = true;
    return true;
#undef COVERED
}

double haze_rs_lattice_next(haze_rs *m, double t)
{
    return lattice_cover(m, t, true) ? m->lattice_t[1] : HUGE_VAL;
}

/* The lights at t from the lattice: each light's unshadowed radiance and shadow optical depth
 * linear between the two points around t, so the shadow falls off exponentially between them as
 * it does through a uniform medium. Lights past the lattice's HAZE_LATTICE_LIGHTS, and ambient
 * ones, are evaluated at t itself. */
static void in_scatter_lattice(haze_rs *m, double t, double L[3])
{
    if (!lattice_cover(m, t, false)) {
        in_scatter(m, t, L); /* outside the lattice's range: at t itself */
        return;
    }
    const double span = m->lattice_t[1] - m->lattice_t[0];
    const double w = span > 0.0 ? (t - m->lattice_t[0]) / span : 0.0;
    const haze_lattice_point *a = &m->lattice[0], *b = &m->lattice[1];
    double p[3], to_eye[3];
    ray_point(m, t, p, to_eye);
    L[0] = L[1] = L[2] = 0.0;
    for (int i = 0; i < m->vol->light_count; ++i) {
        if (i >= HAZE_LATTICE_LIGHTS || m->vol->lights[i].type == HAZE_LIGHT_AMBIENT) {
            add_light(m, i, p, to_eye, L);
            continue;
        }
        double T = 1.0, tau_prev = 0.0;
        for (int c = 0; c < 3; ++c) {
            const double L0 = a->L0[i][c] + (b->L0[i][c] - a->L0[i][c]) * w;
            const double tau = a->tau[i][c] + (b->tau[i][c] - a->tau[i][c]) * w;
            if (c == 0 || tau != tau_prev) /* grey media: one exponential */
                T = exp(-tau);
            tau_prev = tau;
            L[c] += L0 * T;
        }
    }
}
