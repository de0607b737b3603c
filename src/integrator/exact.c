/* The exact and reference estimators: per voxel cell, the optical depth of the trilinear field
 * by Simpson's rule (exact for the cubic it is along a ray), closed-form emission, and 2-point
 * (reference: 3-point) Gauss-Legendre for in-scattering and fire with the exact in-cell
 * transmittance. See docs/estimators.md. */
#include <math.h>
#include <string.h>

#include "cell_walk.h"
#include "estimators.h"

/* Gauss-Legendre on [-1, 1]: 2 points (exact for cubics) for `exact`, 3 (quintics) for
 * `reference`, each point costing one evaluation of the lights (a shadow ray). */
typedef struct rule {
    int n;
    double x[3], w[3];
} rule;

static const rule gl2 = {2, {-0.5773502691896258, 0.5773502691896258, 0.0}, {1.0, 1.0, 0.0}};
static const rule gl3 = {3,
                         {-0.7745966692414834, 0.0, 0.7745966692414834},
                         {0.5555555555555556, 0.8888888888888888, 0.5555555555555556}};

static const rule *rule_for(int sub)
{
    return sub > 1 ? &gl3 : &gl2;
}

/* Largest optical depth a quadrature piece may hold: e^-tau is smooth enough across it for
 * Gauss-Legendre. */
#define PIECE_TAU 0.5
#define MAX_PIECES 4096

/* The sources that vary along the ray at t: in-scattered (per unit extinction) and grid-emitted
 * (per unit length); with a color grid also the density's own emission, tinted (then the closed
 * forms below leave it out). */
static void varying_sources(haze_ray_state *rs, double t, double d, double qs[3], double jf[3])
{
    if (rs->medium->tint && d > 0.0) {
        /* Tinted, every source varies: all of haze_ray_props but the extinction. */
        haze_props p;
        haze_ray_props(rs, t, d, &p);
        memcpy(qs, p.q, sizeof p.q);
        memcpy(jf, p.j0, sizeof p.j0);
        return;
    }
    haze_ray_scatter(rs, t, d, qs);
    haze_ray_grid_emission(rs, t, jf);
}

/* ---- Constant density (tiles) -------------------------------------------------------------- */

static void exact_constant(haze_ray_state *rs, double d, double ta, double tb, int sub)
{
    const haze_medium *md = rs->medium;
    rs->c->tile_intervals++;
    if (md->illustrate) {
        /* The effects vary along a tile (depth, its faces' gradient, halos): pieces of at most a
         * voxel, each composited at its midpoint like a classified cell's. */
        const double n = ceil((tb - ta) * rs->voxels_per_t) * (double)sub;
        const int pieces = n < 1.0 ? 1 : (n > MAX_PIECES ? MAX_PIECES : (int)n);
        for (int i = 0; i < pieces && !rs->sum.done; ++i) {
            const double pa = ta + (tb - ta) * i / pieces,
                         pb = i + 1 == pieces ? tb : ta + (tb - ta) * (i + 1) / pieces;
            haze_props p;
            haze_ray_props(rs, 0.5 * (pa + pb), d, &p);
            haze_ray_composite(rs, &p, pa, pb);
        }
        return;
    }
    if (!md->varying && !md->grid_emits) {
        haze_props p;
        haze_ray_props(rs, 0.5 * (ta + tb), d, &p);
        haze_ray_composite(rs, &p, ta, tb);
        return;
    }
    /* In-scattering varies along the tile: pieces of at most a voxel (and PIECE_TAU). */
    const double len = tb - ta;
    double n = ceil(len * rs->voxels_per_t);
    const double nt = ceil(md->k_max * d * len / PIECE_TAU);
    if (nt > n)
        n = nt;
    n *= (double)sub;
    if (n < 1.0)
        n = 1.0;
    if (n > MAX_PIECES)
        n = MAX_PIECES;
    const int pieces = (int)n;
    for (int i = 0; i < pieces && !rs->sum.done; ++i) {
        const double pa = ta + len * i / pieces,
                     pb = i + 1 == pieces ? tb : ta + len * (i + 1) / pieces;
        const double half = 0.5 * (pb - pa), mid = 0.5 * (pa + pb);
        double add[3] = {0.0, 0.0, 0.0};
        const rule *gl = rule_for(sub);
        for (int g = 0; g < gl->n; ++g) {
            const double s = mid + half * gl->x[g];
            double qs[3], jf[3];
            varying_sources(rs, s, d, qs, jf);
            for (int c = 0; c < 3; ++c) {
                const double k = md->k_sigma[c] * d;
                const double Tn = rs->sum.T[c] * exp(-k * (s - pa));
                add[c] += gl->w[g] * half * Tn * (k * qs[c] + jf[c]);
            }
        }
        haze_ray_add(rs, add);
        /* The constant part (emission, unless tinted above) and the attenuation, exactly. */
        haze_props p;
        haze_medium_constant(md, d, &p);
        if (md->tint) {
            memset(p.q, 0, sizeof p.q);
            memset(p.j0, 0, sizeof p.j0);
        }
        haze_ray_composite(rs, &p, pa, pb);
    }
}

/* ---- Voxel cells -------------------------------------------------------------------------- */

typedef struct cell {
    float c[8];
    double base[3]; /* the ray origin relative to the cell corner */
    const double *dir;
    /* Motion blur: the ray whose blurred density the cell reads at each t (not a trilinear cubic
     * any more, so the rules below are quadrature on it); NULL unblurred. */
    haze_ray_state *blurred;
} cell;

static double cell_value(const cell *k, double t)
{
    if (k->blurred != NULL)
        return haze_ray_density(k->blurred, t);
    return haze_trilerp_d(k->c, k->base[0] + t * k->dir[0], k->base[1] + t * k->dir[1],
                          k->base[2] + t * k->dir[2]);
}

/* The integral of the cell's field over [a, b]: Simpson, exact for the cubic. */
static double cell_integral(const cell *k, double a, double b, double fa, double fb)
{
    return (b - a) / 6.0 * (fa + 4.0 * cell_value(k, 0.5 * (a + b)) + fb);
}

/* A classification (transfer function) cell: the properties are not polynomial in the density,
 * so the segment is cut into 4 * sub pieces composited at their midpoints. */
static void classify_cell(haze_ray_state *rs, const cell *k, double ta, double tb, int sub)
{
    const int pieces = 4 * sub;
    for (int i = 0; i < pieces && !rs->sum.done; ++i) {
        const double pa = ta + (tb - ta) * i / pieces,
                     pb = i + 1 == pieces ? tb : ta + (tb - ta) * (i + 1) / pieces;
        const double mid = 0.5 * (pa + pb), d = cell_value(k, mid);
        haze_props p;
        haze_ray_props(rs, mid, d > 0.0 ? d : 0.0, &p);
        haze_ray_composite(rs, &p, pa, pb);
    }
}

/* Pieces a cell of optical depth k_max D is cut into for its quadrature: each at most PIECE_TAU
 * deep, 1 to 64. */
static int tau_pieces(const haze_ray_state *rs, double D)
{
    const double n = ceil(rs->medium->k_max * D / PIECE_TAU);
    return n < 1.0 ? 1 : (n > 64.0 ? 64 : (int)n);
}

/* What a cell hands the next one along the ray: the field's value where it ends (the field is
 * continuous, so it is the next cell's value where it starts) and, under the light lattice,
 * the in-scattered light there. Valid at t only. */
typedef struct carry {
    double t_f, f;
    double t_q, q[3];
} carry;

/* The in-scattered light per unit extinction at t under the light lattice, whatever the
 * density there, reusing the carried value at the same t. */
static void light_q(haze_ray_state *rs, carry *cy, double t, double q[3])
{
    if (cy->t_q != t) {
        haze_ray_scatter_field(rs, t, cy->q);
        cy->t_q = t;
    }
    memcpy(q, cy->q, sizeof cy->q);
}

/* In-scattering of a cell under the light lattice (exact with a scatter step, no tint or grid
 * emission), added to add[]. The cell is cut into pieces of at most PIECE_TAU, and those at the
 * lattice's points, where the interpolated light has its kinks. On each piece [a, b] the light q
 * per unit extinction is taken quadratic through its values at a, the middle m and b; with
 * sigma T = -dT/dt per channel, by parts,
 *   int_a^b sigma T q dt = T_a q_a - T_b q_b + int_a^b T q' dt,
 * exact for constant q, with the last integral by Simpson from T and q' at a, m and b (T is
 * smooth across a piece). Three field values and two of the light per piece, the first of each
 * carried from the piece before. */
static void light_lattice_cell(haze_ray_state *rs, const cell *k, double ta, double tb, double fa,
                               double fm, double fb, double D, carry *cy, double add[3])
{
    const haze_medium *md = rs->medium;
    const int pieces = tau_pieces(rs, D);
    double Ta[3], qa[3], f0 = fa;
    memcpy(Ta, rs->sum.T, sizeof Ta);
    light_q(rs, cy, ta, qa);
    for (int i = 0; i < pieces; ++i) {
        const double pa = ta + (tb - ta) * i / pieces,
                     pb = i + 1 == pieces ? tb : ta + (tb - ta) * (i + 1) / pieces;
        const double f_end = i + 1 == pieces ? fb : cell_value(k, pb);
        double a = pa;
        for (int cuts = 0; a < pb && cuts < 64; ++cuts) {
            const double next = haze_light_lattice_next(rs, a);
            const double b = next < pb && cuts < 63 ? next : pb;
            const double h = b - a, mid = 0.5 * (a + b);
            const double f1 = b == pb ? f_end : cell_value(k, b);
            const double fmid = a == ta && b == tb ? fm : cell_value(k, mid);
            const double Dp = h / 6.0 * (f0 + 4.0 * fmid + f1);
            const double Dh = cell_integral(k, a, mid, f0, fmid);
            double qm[3], qb[3], Tm[3], Tb[3];
            haze_ray_scatter_field(rs, mid, qm);
            light_q(rs, cy, b, qb);
            for (int c = 0; c < 3; ++c) {
                const bool same =
                    c > 0 && md->k_sigma[c] == md->k_sigma[c - 1] && Ta[c] == Ta[c - 1];
                Tm[c] = same ? Tm[c - 1] : Ta[c] * exp(-md->k_sigma[c] * Dh);
                Tb[c] = same ? Tb[c - 1] : Ta[c] * exp(-md->k_sigma[c] * Dp);
                /* h q' of the quadratic at a, m and b. */
                const double da = -3.0 * qa[c] + 4.0 * qm[c] - qb[c], dm = qb[c] - qa[c],
                             db = qa[c] - 4.0 * qm[c] + 3.0 * qb[c];
                add[c] += Ta[c] * qa[c] - Tb[c] * qb[c] +
                          (Ta[c] * da + 4.0 * Tm[c] * dm + Tb[c] * db) / 6.0;
                Ta[c] = Tb[c];
                qa[c] = qb[c];
            }
            a = b;
            f0 = f1;
        }
    }
}

/* A shadow ray's cell depth with vdb_render's light gain: Simpson's rule on the field times the
 * gain's weight (smooth across a cell: about 5e-5 of the integral at gain 0.2). */
static double gained_depth(const haze_ray_state *rs, double ta, double tb, double fa, double fm,
                           double fb)
{
    return (tb - ta) / 6.0 *
           (fa * haze_ray_gain(rs, ta) + 4.0 * fm * haze_ray_gain(rs, 0.5 * (ta + tb)) +
            fb * haze_ray_gain(rs, tb));
}

static void exact_cell(haze_ray_state *rs, const int32_t ijk[3], double ta, double tb, int sub,
                       carry *cy)
{
    const haze_medium *md = rs->medium;
    cell k;
    k.blurred = NULL;
    bool any = false;
    if (md->motion != NULL) {
        k.blurred = rs; /* the corners say nothing of the displaced field */
        any = true;
    } else {
        haze_sample_cell(&rs->grid.density.acc, ijk[0], ijk[1], ijk[2], k.c);
        rs->c->samples++;
        if (haze_clean_corners(k.c))
            rs->c->bad_samples++;
        for (int n = 0; n < 8; ++n)
            any = any || k.c[n] > 0.0f;
    }
    if (!any && !md->grid_emits && !md->illustrate_empty) {
        cy->t_f = tb; /* every corner 0: so is the field on the far face */
        cy->f = 0.0;
        return;
    }
    for (int a = 0; a < 3; ++a)
        k.base[a] = rs->grid.density.ray.origin[a] - (double)ijk[a];
    k.dir = rs->grid.density.ray.dir;
    if (md->classify) {
        classify_cell(rs, &k, ta, tb, sub);
        return;
    }
    const double fa = cy->t_f == ta ? cy->f : cell_value(&k, ta), fb = cell_value(&k, tb);
    cy->t_f = tb;
    cy->f = fb;
    const double fm = any ? cell_value(&k, 0.5 * (ta + tb)) : 0.0;
    const double D = any ? (tb - ta) / 6.0 * (fa + 4.0 * fm + fb) : 0.0;
    const double Dt = any && md->tau_only && md->vol.light_gain > 0.0
                          ? gained_depth(rs, ta, tb, fa, fm, fb)
                          : D; /* a shadow ray's light gain weighs its depth alone */
    double dtau[3], add[3] = {0.0, 0.0, 0.0};
    for (int c = 0; c < 3; ++c)
        dtau[c] = md->k_sigma[c] * Dt;
    if (md->density_emits && !md->tint && D > 0.0)
        for (int c = 0; c < 3; ++c)
            add[c] += md->k_sigma[c] > 0.0
                          ? rs->sum.T[c] * md->emit_over_absorb[c] * -expm1(-dtau[c])
                          : rs->sum.T[c] * md->emit_sigma[c] * D;
    if (rs->light_lattice.ds > 0.0 && !md->tint && !md->grid_emits) {
        if (D > 0.0)
            light_lattice_cell(rs, &k, ta, tb, fa, fm, fb, D, cy, add);
    } else if (((md->scatters || md->tint) && D > 0.0) || md->grid_emits) {
        const int pieces = tau_pieces(rs, D) * sub;
        for (int i = 0; i < pieces; ++i) {
            const double pa = ta + (tb - ta) * i / pieces,
                         pb = i + 1 == pieces ? tb : ta + (tb - ta) * (i + 1) / pieces;
            const double half = 0.5 * (pb - pa), mid = 0.5 * (pa + pb);
            const rule *gl = rule_for(sub);
            for (int g = 0; g < gl->n; ++g) {
                const double s = mid + half * gl->x[g], fs = cell_value(&k, s);
                const double Ds = any ? cell_integral(&k, ta, s, fa, fs) : 0.0;
                double qs[3], jf[3];
                varying_sources(rs, s, fs > 0.0 ? fs : 0.0, qs, jf);
                for (int c = 0; c < 3; ++c) {
                    const double Tn = rs->sum.T[c] * exp(-md->k_sigma[c] * Ds);
                    add[c] += gl->w[g] * half * Tn * (md->k_sigma[c] * fs * qs[c] + jf[c]);
                }
            }
        }
    }
    haze_ray_add(rs, add);
    haze_ray_attenuate(rs, dtau, ta, tb);
}

/* Walks the voxel cells the ray crosses over [ta, tb] (cell_walk.h). A shadow ray through an
 * unblurred absorption medium takes exact_tau.c's loop: the same cells, the same bits. */
static void exact_cells(haze_ray_state *rs, double ta, double tb, int sub)
{
    const haze_medium *md = rs->medium;
    if (md->tau_only && sub == 1 && rs->deep == NULL && md->motion == NULL && !md->roulette &&
        !(md->vol.light_gain > 0.0)) { /* the light gain weighs depth in exact_cell */
        haze_exact_tau_cells(rs, ta, tb);
        return;
    }
    const double *o = rs->grid.density.ray.origin, *d = rs->grid.density.ray.dir;
    haze_cell_walk w;
    if (!haze_cell_walk_init(&w, o, d, ta))
        return; /* beyond int32's index space (less a margin): the field is 0 there */
    const double bound = 3.0 * ((tb - ta) * rs->voxels_per_t + 4.0);
    carry cy = {(double)NAN, 0.0, (double)NAN, {0.0, 0.0, 0.0}};
    double t = ta;
    for (double n = 0.0; t < tb && !rs->sum.done && n < bound; n += 1.0) {
        const int axis = haze_cell_walk_axis(&w);
        const double te = w.t_next[axis] < tb ? w.t_next[axis] : tb;
        if (te > t) {
            exact_cell(rs, w.ijk, t, te, sub, &cy);
            t = te;
        }
        if (w.t_next[axis] >= tb)
            break;
        haze_cell_walk_step(&w, o, d, axis);
    }
}

void haze_exact_span(haze_ray_state *rs, double ta, double tb)
{
    exact_cells(rs, ta, tb, 1);
}

void haze_exact_walk(haze_ray_state *rs, haze_span_stream *s, int sub)
{
    if (s == NULL) {
        exact_cells(rs, rs->t_in, rs->t_out, sub); /* dense traversal: every cell */
        return;
    }
    haze_span sp;
    while (!rs->sum.done && haze_span_next(s, &sp)) {
        haze_ray_hint(rs, &sp);
        if (sp.kind == HAZE_SPAN_EMPTY && !rs->medium->illustrate_empty)
            continue; /* halos live in empty space beside the features: walked as data */
        if (sp.kind == HAZE_SPAN_TILE)
            exact_constant(rs, haze_clean(sp.value), sp.t0, sp.t1, sub);
        else
            exact_cells(rs, sp.t0, sp.t1, sub);
    }
}

void haze_estimate_exact(haze_ray_state *rs, haze_span_stream *spans)
{
    haze_exact_walk(rs, spans, 1);
}
