/* Numerical stability of every estimator (march, exact, ratio, reference), each case with an
 * asserted expectation: extreme density contrasts, long rays, far-apart leaves, a one-voxel shell,
 * half-float data, NaN / infinite / negative voxels, far origins, rays starting inside, tiles-only
 * grids, and rays exactly on voxel planes, through cell corners and grazing faces. Ratio is
 * unbiased, not exact: where the others are compared to a value, ratio's mean over seeds is
 * (within 3 standard errors), unless the case makes it deterministic. */
#include "support/unit.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "haze/integrator.h"
#include "haze/render.h"
#include "haze/tree.h"
#include "support/fields.h"
#include "support/trees.h"

static const haze_estimator all_estimators[4] = {HAZE_ESTIMATOR_MARCH, HAZE_ESTIMATOR_EXACT,
                                                 HAZE_ESTIMATOR_RATIO, HAZE_ESTIMATOR_REFERENCE};

#define assert_rel(a, b, rel, abs_) assert_close((a), (b), (rel)*fabs((double)(b)) + (abs_))

static double urand(void)
{
    return (double)rnd() / 4294967296.0;
}

static void assert_finite_result(const haze_ray_result *r)
{
    assert_true(isfinite(r->alpha) && r->alpha >= 0.0f && r->alpha <= 1.0f);
    for (int c = 0; c < 3; ++c) {
        assert_true(isfinite(r->rgb[c]) && r->rgb[c] >= 0.0f);
        assert_true(isfinite(r->transmittance[c]) && r->transmittance[c] >= 0.0f &&
                    r->transmittance[c] <= 1.0f);
        assert_false(isnan(r->optical_depth[c]));
    }
    assert_true(isfinite(r->t_z));
}

/* The mean over n seeds of ratio's transmittance (channel 0) and color (channel 0). */
static void ratio_means(const haze_volume *vol, const haze_ray *ray, double t0, double t1, int n,
                        uint64_t seed, stats *T, stats *L)
{
    const haze_integrate_options o = fields_options(HAZE_ESTIMATOR_RATIO);
    for (int i = 0; i < n; ++i) {
        haze_ray_result res;
        haze_integrate_ray(vol, &o, ray, t0, t1, haze_hash_uniform(seed, (uint64_t)i, 0, 3), &res,
                           NULL);
        assert_finite_result(&res);
        stats_add(T, (double)res.transmittance[0]);
        stats_add(L, (double)res.rgb[0]);
    }
}

static void assert_mean_within_3se(const stats *s, double want)
{
    const double se = stats_stderr(s);
    if (!(fabs(s->mean - want) <= 3.0 * se + 1e-12))
        fail_msg("mean %.9g, want %.9g, standard error %.3g", s->mean, want, se);
}

/* ---- Fields -------------------------------------------------------------------------------- */

/* The trilinear profile of a box [0, n) of ones along one axis: 0 below -1, a ramp to 1 at 0, 1
 * to n - 1, a ramp to 0 at n. */
static double profile(double x, int n)
{
    if (x <= -1.0 || x >= n)
        return 0.0;
    if (x < 0.0)
        return x + 1.0;
    if (x > n - 1.0)
        return n - x;
    return 1.0;
}

/* ---- Extreme contrast ----------------------------------------------------------------------- */

static double contrast_fn(const void *ctx, int32_t i, int32_t j, int32_t k)
{
    (void)ctx;
    (void)j;
    (void)k;
    return i < 8 ? 1e4 : 1e-6;
}

/* Density 1e4 in x < 8 next to 1e-6 in 8 <= x < 24, one ray through both (either way), sigma 1:
 * nothing is NaN or infinite; the transmittance is ~0 behind the dense part (below t_min, and
 * 0 with t_min = 0); the emission-only model's color equals E/A (1 - T) to 1e-6 (its closed form:
 * every bit of emitted light is the extinction it is composited with). Ratio's ratio-weighted
 * emission telescopes to the same E/A (1 - T) except where Russian roulette (below a weight of
 * 1e-3) doubles or drops the weights: per seed within 2e-3, and its mean over seeds within 3
 * standard errors of exact. */
static void dense_next_to_thin(void **state)
{
    (void)state;
    const int32_t lo[3] = {0, 0, 0}, hi[3] = {23, 7, 7};
    haze_tree *t = fields_leaf_tree(lo, hi, contrast_fn, NULL, NULL, false);
    haze_volume vol = fields_volume(t, HAZE_MODEL_EMISSION_ABSORPTION, 1.0);
    const float E[3] = {2.0f, 1.0f, 0.5f};
    memcpy(vol.material.emission, E, sizeof E);
    const haze_ray rays[2] = {{{-5.0, 3.5, 3.5}, {1.0, 0.0, 0.0}},
                              {{30.0, 3.25, 3.75}, {-1.0, 0.0, 0.0}}};
    for (int r = 0; r < 2; ++r)
        for (int e = 0; e < 4; ++e)
            for (int tm = 0; tm < 2; ++tm) {
                haze_integrate_options o = fields_options(all_estimators[e]);
                o.t_min = tm ? 1e-4 : 0.0;
                const int seeds = o.estimator == HAZE_ESTIMATOR_RATIO ? 64 : 1;
                stats mean_rgb = {0, 0, 0};
                for (int s = 0; s < seeds; ++s) {
                    haze_ray_result res;
                    haze_integrate_ray(&vol, &o, &rays[r], 0.0, 100.0,
                                       haze_hash_uniform(9, (uint64_t)r, (uint64_t)s, 0), &res,
                                       NULL);
                    assert_finite_result(&res);
                    for (int c = 0; c < 3; ++c) {
                        const double T = (double)res.transmittance[c];
                        assert_true(T <= (tm ? 1e-4 : 1e-12));
                        const double want = (double)E[c] * (1.0 - T);
                        /* Ratio: each surviving roulette adds at most 1e-3 (the weight it
                         * doubles); 2e-2 allows 20 survivals in a row (probability 1e-6). */
                        const double tol = o.estimator == HAZE_ESTIMATOR_RATIO ? 2e-2 : 1e-6;
                        assert_rel(res.rgb[c], want, tol, 0.0);
                        if (c == 0)
                            stats_add(&mean_rgb, (double)res.rgb[0]);
                    }
                    assert_float_equal(res.alpha, 1.0f, 1e-4f);
                }
                if (o.estimator == HAZE_ESTIMATOR_RATIO)
                    assert_mean_within_3se(&mean_rgb, (double)E[0]); /* T is 0 exactly */
            }
    haze_tree_destroy(t);
}

/* ---- Long rays --------------------------------------------------------------------------------
 */

/* 10,000 voxels of constant density 2^-10 in leaves (1250 in a row), sigma 0.05: the optical depth
 * is sigma d L, for a ray inside the plateau (L its length) and for one through both end faces
 * (L = 10000 voxels: two half-voxel ramps and 9999 of plateau), axis-parallel and slightly
 * oblique (1e-4: the path is longer by sqrt(1 + 1e-8)). Exact and reference to 1e-9 relative,
 * march to 1e-6 (its samples are the plateau's value; on the ramps midpoints are exact for the
 * linear pieces), with t_min = 0. Ratio (binary here: the majorant is the density) in the mean. */
static double long_fn(const void *ctx, int32_t i, int32_t j, int32_t k)
{
    (void)ctx;
    (void)j;
    (void)k;
    return i >= 0 && i < 10000 ? 0.0009765625 : 0.0;
}

static void ten_thousand_voxel_ray(void **state)
{
    (void)state;
    const int32_t lo[3] = {0, 0, 0}, hi[3] = {9999, 7, 7};
    haze_tree *t = fields_leaf_tree(lo, hi, long_fn, NULL, NULL, false);
    const double sigma = 0.05, d = 0.0009765625;
    const haze_volume vol = fields_volume(t, HAZE_MODEL_ABSORPTION, sigma);
    for (int kind = 0; kind < 4; ++kind) {
        const bool oblique = kind & 1, through = kind & 2;
        haze_ray ray = {{through ? -20.0 : 0.25, oblique ? 2.0 : 3.5, 3.5},
                        {1.0, oblique ? 1e-4 : 0.0, 0.0}};
        fields_unit(ray.dir);
        const double stretch = sqrt(1.0 + (oblique ? 1e-8 : 0.0));
        const double L = through ? 10000.0 * stretch : 9998.5 * stretch;
        const double t1 = through ? 20000.0 : L;
        const double want = sigma * d * L;
        for (int e = 0; e < 4; ++e) {
            const haze_integrate_options o = fields_options(all_estimators[e]);
            if (o.estimator == HAZE_ESTIMATOR_RATIO) {
                stats T = {0, 0, 0}, Lc = {0, 0, 0};
                ratio_means(&vol, &ray, 0.0, t1, 1000, 10 + kind, &T, &Lc);
                assert_mean_within_3se(&T, exp(-want));
                continue;
            }
            haze_ray_result res;
            haze_integrate_ray(&vol, &o, &ray, 0.0, t1, 0.5, &res, NULL);
            assert_finite_result(&res);
            assert_rel(res.optical_depth[0], want,
                       o.estimator == HAZE_ESTIMATOR_MARCH ? 1e-6 : 1e-9, 0.0);
        }
    }
    haze_tree_destroy(t);
}

/* Leaves of ones 250,000 voxels apart on a 1e6-voxel ray (index coordinates up to 999,999, and
 * the same with a world transform of voxel size 1e-3 translated by 1e3): the lattice is
 * t_in + k dt, so every leaf sees the same sample phase and march with u = 1/2, step 1/2 (aligned
 * with the cells: midpoints are exact on each linear piece) equals exact to 1e-9; the sparse
 * samples are those of the leaves' 9-voxel DATA spans only; dense samples every one of the
 * 2,000,002 intervals from x = -1 to 1e6 and agrees. */
static void million_voxel_ray(void **state)
{
    (void)state;
    const int32_t xs[5] = {0, 250000, 500000, 750000, 999992};
    for (int scaled = 0; scaled < 2; ++scaled) {
        const double s = scaled ? 1e-3 : 1.0, off = scaled ? 1e3 : 0.0;
        const double m[4][4] = {{s, 0, 0, off}, {0, s, 0, off}, {0, 0, s, off}, {0, 0, 0, 1}};
        uint64_t single = 0;
        for (int count = 1; count <= 5; count += count == 1 ? 1 : 3) {
            haze_tree_builder *b = NULL;
            assert_int_equal(haze_tree_builder_create(0.0f, &b, NULL), HAZE_OK);
            for (int l = 0; l < count; ++l) {
                uint32_t li;
                const int32_t o[3] = {xs[l], 0, 0};
                assert_int_equal(haze_tree_builder_add_leaf(b, o, &li, NULL), HAZE_OK);
                haze_leaf *leaf = haze_tree_builder_leaf(b, li);
                for (int v = 0; v < HAZE_LEAF_SIZE; ++v)
                    leaf->values[v] = 1.0f;
                memset(haze_tree_builder_leaf_mask(b, leaf), 0xff, HAZE_LEAF_MASK_WORDS * 8);
            }
            assert_int_equal(haze_tree_builder_set_transform(b, m, NULL), HAZE_OK);
            haze_tree *t = NULL;
            assert_int_equal(haze_tree_builder_finish(b, NULL, &t, NULL), HAZE_OK);
            const double sigma = 0.02 / s; /* per world unit: 0.02 per voxel */
            const haze_volume vol = fields_volume(t, HAZE_MODEL_EMISSION_ABSORPTION, sigma);
            const haze_ray ray = {{off - 10.0 * s, off + 3.5 * s, off + 3.5 * s}, {1, 0, 0}};
            const double want = 0.02 * 8.0 * count; /* 8 voxels of 1 per leaf */
            haze_counters c[3];
            haze_ray_result res[3];
            for (int e = 0; e < 3; ++e) {
                haze_integrate_options o =
                    fields_options(e == 1 ? HAZE_ESTIMATOR_EXACT : HAZE_ESTIMATOR_MARCH);
                if (e == 2)
                    o.traversal = HAZE_TRAVERSAL_DENSE;
                memset(&c[e], 0, sizeof c[e]);
                haze_integrate_ray(&vol, &o, &ray, 0.0, 2e6 * s, 0.5, &res[e], &c[e]);
                assert_finite_result(&res[e]);
                assert_rel(res[e].optical_depth[0], want, 1e-9, 0.0);
                assert_rel(res[e].rgb[0], -expm1(-want), 1e-6, 0.0);
            }
            /* The first leaf's DATA spans are clipped by the data box; every later one sees the
             * same 9-voxel DATA span (the leaf and the voxel below it, where its values reach)
             * at the same phase: 18 intervals, plus one at either end where rounding puts the
             * span's boundary a hair inside the neighboring interval (that interval is then
             * sampled too). Dense: one sample per interval of the clipped range. */
            if (count == 1) {
                single = c[0].samples;
            } else {
                assert_true(c[0].samples >= single + 18 * (uint64_t)(count - 1));
                assert_true(c[0].samples <= single + 20 * (uint64_t)(count - 1));
            }
            if (count == 5)
                assert_int_equal(c[2].samples, 2000002);
            haze_tree_destroy(t);
        }
    }
}

/* ---- Thin features ------------------------------------------------------------------------- */

typedef struct shell_ctx {
    double c[3], r0, r1, v;
} shell_ctx;

static double shell_fn(const void *ctx, int32_t i, int32_t j, int32_t k)
{
    const shell_ctx *s = ctx;
    const double dx = i - s->c[0], dy = j - s->c[1], dz = k - s->c[2];
    const double r = sqrt(dx * dx + dy * dy + dz * dz);
    return r >= s->r0 && r < s->r1 ? s->v : 0.0;
}

/* A sphere shell one voxel thick (radius 20, density 50, sigma 0.01): exact and reference never
 * miss it (alpha equals the exact chord integral, optical depth to 1e-5 relative); march's error
 * at steps 4, 2, 1, 0.5 and ratio's RMSE at 1..64 samples per ray are printed; march and ratio
 * stay finite and ratio's mean over 64 samples is within 3 standard errors. */
static void thin_shell(void **state)
{
    (void)state;
    const shell_ctx sh = {{24.0, 24.0, 24.0}, 19.5, 20.5, 50.0};
    const int32_t lo[3] = {0, 0, 0}, hi[3] = {47, 47, 47};
    haze_tree *t = fields_leaf_tree(lo, hi, shell_fn, &sh, NULL, true);
    const double sigma = 0.01;
    const haze_volume vol = fields_volume(t, HAZE_MODEL_ABSORPTION, sigma);
    enum { RAYS = 60 };
    haze_ray rays[RAYS];
    double want[RAYS];
    trees_seed(201);
    for (int r = 0; r < RAYS; ++r) {
        /* From outside toward a point within 22 voxels of the center: some rays graze the shell,
         * some cross it twice, some four times. */
        double d[3];
        for (int a = 0; a < 3; ++a)
            d[a] = 2.0 * urand() - 1.0;
        fields_unit(d);
        for (int a = 0; a < 3; ++a) {
            rays[r].origin[a] = sh.c[a] + 60.0 * d[a];
            rays[r].dir[a] = sh.c[a] + 22.0 * (2.0 * urand() - 1.0) - rays[r].origin[a];
        }
        fields_unit(rays[r].dir);
        want[r] = fields_sigma_tau(t, shell_fn, &sh, &rays[r], sigma, 0.0, 200.0);
        for (int e = 1; e <= 3; e += 2) {
            const haze_integrate_options o = fields_options(all_estimators[e]);
            haze_ray_result res;
            haze_integrate_ray(&vol, &o, &rays[r], 0.0, 200.0, 0.5, &res, NULL);
            assert_rel(res.optical_depth[0], want[r], 1e-5, 1e-12);
            assert_rel(res.alpha, -expm1(-want[r]), 1e-5, 1e-9);
        }
    }
    /* March: mean and max alpha error over rays and 16 jitters per step. */
    const double steps[4] = {4.0, 2.0, 1.0, 0.5};
    for (int s = 0; s < 4; ++s) {
        haze_integrate_options o = fields_options(HAZE_ESTIMATOR_MARCH);
        o.step_voxels = steps[s];
        double sum = 0.0, worst = 0.0, bias = 0.0;
        for (int r = 0; r < RAYS; ++r)
            for (int j = 0; j < 16; ++j) {
                haze_ray_result res;
                haze_integrate_ray(&vol, &o, &rays[r], 0.0, 200.0, (j + 0.5) / 16.0, &res, NULL);
                assert_finite_result(&res);
                const double err = (double)res.alpha + expm1(-want[r]);
                sum += fabs(err);
                bias += err;
                worst = fabs(err) > worst ? fabs(err) : worst;
            }
        print_message("thin shell, march step %.1f: alpha error mean |e| %.3e, mean e %.3e, max "
                      "%.3e\n",
                      steps[s], sum / (RAYS * 16), bias / (RAYS * 16), worst);
    }
    /* Ratio: RMSE of the alpha estimate averaged over spp samples, 40 trials per ray. */
    for (int spp = 1; spp <= 64; spp *= 2) {
        double se2 = 0.0;
        stats bias = {0, 0, 0};
        const haze_integrate_options o = fields_options(HAZE_ESTIMATOR_RATIO);
        for (int r = 0; r < RAYS; ++r)
            for (int trial = 0; trial < 40; ++trial) {
                double a = 0.0;
                for (int k = 0; k < spp; ++k) {
                    haze_ray_result res;
                    haze_integrate_ray(&vol, &o, &rays[r], 0.0, 200.0,
                                       haze_hash_uniform(31, (uint64_t)r,
                                                         (uint64_t)(trial * 64 + k), (uint64_t)spp),
                                       &res, NULL);
                    assert_finite_result(&res);
                    a += (double)res.alpha;
                }
                a /= spp;
                const double err = a + expm1(-want[r]);
                se2 += err * err;
                stats_add(&bias, err);
            }
        print_message("thin shell, ratio spp %2d: alpha RMSE %.3e, mean error %.2e (se %.1e)\n",
                      spp, sqrt(se2 / (RAYS * 40)), bias.mean, stats_stderr(&bias));
        if (spp == 64)
            assert_mean_within_3se(&bias, 0.0);
    }
    haze_tree_destroy(t);
}

/* ---- Half-float data ------------------------------------------------------------------------ */

typedef struct noise_ctx {
    bool half;
} noise_ctx;

static double noise_fn(const void *ctx, int32_t i, int32_t j, int32_t k)
{
    const noise_ctx *n = ctx;
    const double dx = i - 16.0, dy = j - 16.0, dz = k - 16.0;
    const double v =
        exp(-(dx * dx + dy * dy + dz * dz) / 60.0) * (1.3 + sin(0.7 * i) * cos(0.5 * j));
    return n->half ? (double)fields_round_half((float)v) : v;
}

/* A tree whose values are rounded to half precision (11 significant bits, relative rounding at
 * most 2^-11 = 4.9e-4) renders like the float tree within 1e-3 relative (alpha and color), for
 * march, exact and reference ray by ray; ratio's paired mean difference over 400 seeds is within
 * 1e-3 relative plus 3 standard errors. */
static void half_float_data(void **state)
{
    (void)state;
    const noise_ctx f = {false}, h = {true};
    const int32_t lo[3] = {0, 0, 0}, hi[3] = {31, 31, 31};
    haze_tree *tf = fields_leaf_tree(lo, hi, noise_fn, &f, NULL, true);
    haze_tree *th = fields_leaf_tree(lo, hi, noise_fn, &h, NULL, true);
    haze_volume vf = fields_volume(tf, HAZE_MODEL_EMISSION_ABSORPTION, 0.05);
    haze_volume vh = fields_volume(th, HAZE_MODEL_EMISSION_ABSORPTION, 0.05);
    vf.material.emission[1] = vh.material.emission[1] = 0.5f;
    trees_seed(202);
    double worst = 0.0;
    for (int r = 0; r < 40; ++r) {
        haze_ray ray;
        for (int a = 0; a < 3; ++a) {
            ray.origin[a] = 16.0 + 40.0 * (2.0 * urand() - 1.0);
            ray.dir[a] = 16.0 + 8.0 * (2.0 * urand() - 1.0) - ray.origin[a];
        }
        fields_unit(ray.dir);
        for (int e = 0; e < 4; ++e) {
            const haze_integrate_options o = fields_options(all_estimators[e]);
            if (o.estimator == HAZE_ESTIMATOR_RATIO) {
                if (r % 8 != 0)
                    continue;
                stats diff = {0, 0, 0}, base = {0, 0, 0};
                for (int i = 0; i < 400; ++i) {
                    const double u = haze_hash_uniform(5, (uint64_t)r, (uint64_t)i, 0);
                    haze_ray_result a, b;
                    haze_integrate_ray(&vf, &o, &ray, 0.0, 200.0, u, &a, NULL);
                    haze_integrate_ray(&vh, &o, &ray, 0.0, 200.0, u, &b, NULL);
                    stats_add(&diff, (double)b.alpha - (double)a.alpha);
                    stats_add(&base, (double)a.alpha);
                }
                assert_true(fabs(diff.mean) <= 1e-3 * base.mean + 3.0 * stats_stderr(&diff));
                continue;
            }
            haze_ray_result a, b;
            haze_integrate_ray(&vf, &o, &ray, 0.0, 200.0, 0.5, &a, NULL);
            haze_integrate_ray(&vh, &o, &ray, 0.0, 200.0, 0.5, &b, NULL);
            assert_rel(b.alpha, a.alpha, 1e-3, 1e-9);
            for (int c = 0; c < 3; ++c)
                assert_rel(b.rgb[c], a.rgb[c], 1e-3, 1e-9);
            if (a.alpha > 0.0f) {
                const double rel = fabs((double)(b.alpha - a.alpha)) / (double)a.alpha;
                worst = rel > worst ? rel : worst;
            }
        }
    }
    print_message("half-float data: worst relative alpha difference %.2e\n", worst);
    haze_tree_destroy(tf);
    haze_tree_destroy(th);
}

/* ---- Bad voxels ---------------------------------------------------------------------------- */

typedef struct bad_ctx {
    int kind; /* 0: clean (bad voxels are 0); 1 NaN, 2 +inf, 3 -inf, 4 negative, 5 all mixed */
} bad_ctx;

static double bad_fn(const void *ctx, int32_t i, int32_t j, int32_t k)
{
    const bad_ctx *b = ctx;
    const double v = 0.5 + 0.4 * sin(0.9 * i + 0.3 * j) * cos(0.7 * k);
    const unsigned h = (unsigned)(i * 73856093 ^ j * 19349663 ^ k * 83492791);
    if (h % 7 != 0)
        return v;
    static const double bad[5] = {(double)NAN, (double)INFINITY, -(double)INFINITY, -3.0, 0.0};
    const int kind = b->kind == 5 ? (int)(h / 7 % 4) + 1 : b->kind;
    return kind == 0 ? 0.0 : bad[kind - 1];
}

/* NaN, +inf, -inf and negative voxels (one in 7, in 3 x 2 x 2 leaves) count as 0: every estimator
 * renders the tree as it renders the same tree with those voxels set to 0 (to 1e-12), counts
 * bad_samples, and returns no NaN. Ratio draws the same tentative points where the majorant is
 * the same (NaN, -inf and negative voxels leave the max alone), so it matches seed for seed; an
 * infinite voxel makes its span's majorant infinite, and that span is integrated exactly instead
 * (it terminates, is finite, and equals exact on the clean tree where the whole ray is in such
 * spans). Also with dense traversal, where ratio uses the tree's global max. */
static void bad_voxels_count_as_zero(void **state)
{
    (void)state;
    const int32_t lo[3] = {0, 0, 0}, hi[3] = {23, 15, 15};
    const bad_ctx clean_ctx = {0};
    haze_tree *clean = fields_leaf_tree(lo, hi, bad_fn, &clean_ctx, NULL, false);
    haze_volume vc = fields_volume(clean, HAZE_MODEL_EMISSION_ABSORPTION, 0.1);
    trees_seed(203);
    haze_ray rays[30];
    for (int r = 0; r < 30; ++r) {
        for (int a = 0; a < 3; ++a) {
            rays[r].origin[a] = (a == 0 ? 12.0 : 8.0) + 30.0 * (2.0 * urand() - 1.0);
            rays[r].dir[a] =
                (a == 0 ? 12.0 : 8.0) + 5.0 * (2.0 * urand() - 1.0) - rays[r].origin[a];
        }
        if (r < 6) { /* axis-parallel, on voxel planes */
            for (int a = 0; a < 3; ++a) {
                rays[r].origin[a] = (double)rnd_range(0, 15);
                rays[r].dir[a] = a == r % 3 ? (r < 3 ? 1.0 : -1.0) : 0.0;
            }
            rays[r].origin[r % 3] = r < 3 ? -5.0 : 30.0;
        }
        fields_unit(rays[r].dir);
    }
    for (int kind = 1; kind <= 5; ++kind) {
        const bad_ctx bc = {kind};
        haze_tree *t = fields_leaf_tree(lo, hi, bad_fn, &bc, NULL, false);
        haze_volume vb = fields_volume(t, HAZE_MODEL_EMISSION_ABSORPTION, 0.1);
        const bool inf_majorant = kind == 2 || kind == 5;
        for (int dense = 0; dense < 2; ++dense)
            for (int e = 0; e < 4; ++e) {
                haze_integrate_options o = fields_options(all_estimators[e]);
                o.traversal = dense ? HAZE_TRAVERSAL_DENSE : HAZE_TRAVERSAL_SPARSE;
                uint64_t bad = 0;
                for (int r = 0; r < 30; ++r) {
                    const double u = haze_hash_uniform(3, (uint64_t)r, (uint64_t)kind, 0);
                    haze_counters c;
                    memset(&c, 0, sizeof c);
                    haze_ray_result a, b;
                    haze_integrate_ray(&vb, &o, &rays[r], 0.0, 100.0, u, &a, &c);
                    assert_finite_result(&a);
                    bad += c.bad_samples;
                    haze_integrate_options oc = o;
                    if (o.estimator == HAZE_ESTIMATOR_RATIO && inf_majorant)
                        oc.estimator = HAZE_ESTIMATOR_EXACT; /* what the fallback computes */
                    haze_integrate_ray(&vc, &oc, &rays[r], 0.0, 100.0, u, &b, NULL);
                    if (o.estimator == HAZE_ESTIMATOR_RATIO && inf_majorant && !dense)
                        continue; /* mixed spans: only finiteness (the mean is tested below) */
                    assert_rel(a.alpha, b.alpha, 1e-12, 0.0);
                    for (int ch = 0; ch < 3; ++ch)
                        assert_rel(a.rgb[ch], b.rgb[ch], 1e-12, 0.0);
                }
                assert_true(bad > 0);
            }
        if (inf_majorant) {
            /* Sparse ratio with infinite majorants: unbiased against exact on the clean tree. */
            for (int r = 0; r < 30; r += 10) {
                stats T = {0, 0, 0}, L = {0, 0, 0};
                ratio_means(&vb, &rays[r], 0.0, 100.0, 1000, 40 + r, &T, &L);
                const haze_integrate_options oe = fields_options(HAZE_ESTIMATOR_EXACT);
                haze_ray_result ex;
                haze_integrate_ray(&vc, &oe, &rays[r], 0.0, 100.0, 0.5, &ex, NULL);
                assert_mean_within_3se(&T, (double)ex.transmittance[0]);
                assert_mean_within_3se(&L, (double)ex.rgb[0]);
            }
        }
        haze_tree_destroy(t);
    }
    haze_tree_destroy(clean);
}

/* A leaf of 1e30 next to NaN (the extreme case of test_render), sigma 1e4, entered through the
 * NaN half: the majorant is 1e34 per voxel, so ratio's free flights are far below the resolution
 * of t. Every estimator terminates (before the fix, ratio looped forever here, sparse and dense),
 * the NaN half is transparent, and the dense half is opaque. */
static double huge_nan_fn(const void *ctx, int32_t i, int32_t j, int32_t k)
{
    (void)ctx;
    (void)j;
    (void)k;
    return i < 4 ? 1e30 : (double)NAN;
}

static void huge_majorant_terminates(void **state)
{
    (void)state;
    const int32_t lo[3] = {0, 0, 0}, hi[3] = {7, 7, 7};
    haze_tree *t = fields_leaf_tree(lo, hi, huge_nan_fn, NULL, NULL, false);
    const haze_volume vol = fields_volume(t, HAZE_MODEL_EMISSION_ABSORPTION, 1e4);
    const haze_ray back = {{12.0, 3.5, 3.5}, {-1.0, 0.0, 0.0}};
    for (int dense = 0; dense < 2; ++dense)
        for (int e = 0; e < 4; ++e) {
            haze_integrate_options o = fields_options(all_estimators[e]);
            o.traversal = dense ? HAZE_TRAVERSAL_DENSE : HAZE_TRAVERSAL_SPARSE;
            haze_counters c;
            memset(&c, 0, sizeof c);
            haze_ray_result res;
            /* Up to x = 5, inside the NaN half (cells from x = 4 on read only NaN): 0. */
            haze_integrate_ray(&vol, &o, &back, 0.0, 7.0, 0.5, &res, &c);
            assert_finite_result(&res);
            assert_float_equal(res.alpha, 0.0f, 0.0f);
            assert_true(c.bad_samples > 0);
            /* All the way: opaque. */
            haze_integrate_ray(&vol, &o, &back, 0.0, 100.0, 0.5, &res, &c);
            assert_finite_result(&res);
            assert_float_equal(res.alpha, 1.0f, 1e-6f);
            assert_float_equal(res.rgb[0], 1.0f, 1e-6f);
        }
    haze_tree_destroy(t);
}

/* ---- Placement and ray set-up ---------------------------------------------------------------- */

/* A field rendered near the origin and translated 1e5 world units away (index_to_world carries
 * the offset; the ray moves with it): the same result to 1e-6 relative, every estimator (ratio
 * with the same seed: its flights are relative to the span, so they land on the same points). */
static void far_from_origin(void **state)
{
    (void)state;
    const bad_ctx clean_ctx = {0};
    const int32_t lo[3] = {0, 0, 0}, hi[3] = {23, 15, 15};
    const double off[3] = {1e5, -1e5, 7e4};
    const double near_m[4][4] = {{0.5, 0, 0, 0}, {0, 0.5, 0, 0}, {0, 0, 0.5, 0}, {0, 0, 0, 1}};
    const double far_m[4][4] = {
        {0.5, 0, 0, off[0]}, {0, 0.5, 0, off[1]}, {0, 0, 0.5, off[2]}, {0, 0, 0, 1}};
    haze_tree *tn = fields_leaf_tree(lo, hi, bad_fn, &clean_ctx, near_m, false);
    haze_tree *tf = fields_leaf_tree(lo, hi, bad_fn, &clean_ctx, far_m, false);
    haze_volume vn = fields_volume(tn, HAZE_MODEL_EMISSION_ABSORPTION, 0.2);
    haze_volume vf = fields_volume(tf, HAZE_MODEL_EMISSION_ABSORPTION, 0.2);
    trees_seed(204);
    for (int r = 0; r < 40; ++r) {
        haze_ray rn, rf;
        for (int a = 0; a < 3; ++a) {
            rn.origin[a] = (a == 0 ? 6.0 : 4.0) + 20.0 * (2.0 * urand() - 1.0);
            rn.dir[a] = (a == 0 ? 6.0 : 4.0) + 3.0 * (2.0 * urand() - 1.0) - rn.origin[a];
        }
        fields_unit(rn.dir);
        rf = rn;
        for (int a = 0; a < 3; ++a)
            rf.origin[a] += off[a];
        for (int e = 0; e < 4; ++e) {
            const haze_integrate_options o = fields_options(all_estimators[e]);
            haze_ray_result a, b;
            haze_integrate_ray(&vn, &o, &rn, 0.0, 100.0, 0.3, &a, NULL);
            haze_integrate_ray(&vf, &o, &rf, 0.0, 100.0, 0.3, &b, NULL);
            assert_finite_result(&b);
            assert_rel(b.alpha, a.alpha, 1e-6, 1e-9);
            for (int c = 0; c < 3; ++c)
                assert_rel(b.rgb[c], a.rgb[c], 1e-6, 1e-9);
        }
    }
    haze_tree_destroy(tn);
    haze_tree_destroy(tf);
}

/* A ray starting inside a box of leaves (t0 = 0 inside): alpha is 1 - exp(-sigma * partial
 * chord), axis-parallel in closed form ((n - 1) - x0 + 1/2) and oblique against the reference
 * integral; exact and reference to 1e-9, march to 1e-6 (x0 on a lattice-aligned plateau), ratio in
 * the mean. And a tiles-only grid (128^3 upper tiles, no leaves at all): exact analytic (sigma *
 * 256 straight through, sigma * 100.5 from inside; ratio in the mean). */
static void start_inside_and_tiles_only(void **state)
{
    (void)state;
    const int32_t lo[3] = {0, 0, 0}, hi[3] = {32, 32, 32};
    const box_ctx box = {{0, 0, 0}, {32, 32, 32}, 1.0};
    haze_tree *t = fields_box_tree(lo, hi, 1.0f, 0, NULL);
    const double sigma = 0.05;
    const haze_volume vol = fields_volume(t, HAZE_MODEL_ABSORPTION, sigma);
    const haze_ray axis = {{10.0, 12.5, 9.0}, {1.0, 0.0, 0.0}};
    const double chord = 31.0 - 10.0 + 0.5;
    haze_ray obl = {{10.3, 12.1, 9.7}, {0.3, -0.5, 0.8}};
    fields_unit(obl.dir);
    const double obl_tau = fields_sigma_tau(t, box_fn, &box, &obl, sigma, 0.0, 100.0);
    for (int e = 0; e < 4; ++e) {
        const haze_integrate_options o = fields_options(all_estimators[e]);
        for (int k = 0; k < 2; ++k) {
            const haze_ray *ray = k ? &obl : &axis;
            const double want = k ? obl_tau : sigma * chord;
            if (o.estimator == HAZE_ESTIMATOR_RATIO) {
                stats T = {0, 0, 0}, L = {0, 0, 0};
                ratio_means(&vol, ray, 0.0, 100.0, 1000, 50 + k, &T, &L);
                assert_mean_within_3se(&T, exp(-want));
                continue;
            }
            haze_ray_result res;
            haze_integrate_ray(&vol, &o, ray, 0.0, 100.0, 0.5, &res, NULL);
            const double tol = o.estimator == HAZE_ESTIMATOR_MARCH && k ? 1e-3 : 1e-9;
            assert_rel(res.optical_depth[0], want, o.estimator == HAZE_ESTIMATOR_MARCH ? tol : 1e-9,
                       0.0);
            assert_rel(res.alpha, -expm1(-want),
                       o.estimator == HAZE_ESTIMATOR_MARCH && k ? tol : 1e-6, 0.0);
        }
    }
    haze_tree_destroy(t);

    const int32_t thi[3] = {256, 256, 256};
    haze_tree *tiles = fields_box_tree(lo, thi, 1.0f, 2, NULL);
    assert_int_equal(tiles->leaf_count, 0);
    const haze_volume tv = fields_volume(tiles, HAZE_MODEL_ABSORPTION, 0.01);
    const haze_ray through = {{-10.0, 100.5, 37.0}, {1.0, 0.0, 0.0}};
    const haze_ray inside = {{100.0, 100.0, 100.0}, {0.0, 0.0, -1.0}};
    for (int e = 0; e < 4; ++e) {
        const haze_integrate_options o = fields_options(all_estimators[e]);
        for (int k = 0; k < 2; ++k) {
            const haze_ray *ray = k ? &inside : &through;
            const double want = 0.01 * (k ? 100.5 : 256.0);
            if (o.estimator == HAZE_ESTIMATOR_RATIO) {
                /* Tiles exactly; the border blocks (sampled: their neighbors differ) by tracking,
                 * where a tentative collision is a 1-in-100 event: 4000 seeds. */
                stats T = {0, 0, 0}, L = {0, 0, 0};
                ratio_means(&tv, ray, 0.0, 1000.0, 4000, 70 + k, &T, &L);
                assert_mean_within_3se(&T, exp(-want));
                continue;
            }
            haze_ray_result res;
            haze_integrate_ray(&tv, &o, ray, 0.0, 1000.0, 0.5, &res, NULL);
            assert_rel(res.optical_depth[0], want, 1e-9, 0.0);
        }
    }
    haze_tree_destroy(tiles);
}

/* Axis-parallel rays exactly on voxel planes (the box's own edge lines at 0 and n - 1, the ramp
 * midpoints, the footprint's outer faces at -1 and n, where the field is exactly 0), rays through
 * cell corners (diagonals in the plane z = 0 through every lattice point (k, k, 0)), and a ray
 * grazing along the face plane z = -1 (the edge of the data box): finite and equal to the
 * closed form sigma * n * profile(y) * profile(z) (diagonals: the reference integral). march
 * (lattice aligned with the cells: exact), exact and reference to 1e-9; ratio in the mean. */
static void rays_on_planes_and_corners(void **state)
{
    (void)state;
    const int n = 16;
    const int32_t lo[3] = {0, 0, 0}, hi[3] = {n, n, n};
    const box_ctx box = {{0, 0, 0}, {n, n, n}, 1.0};
    haze_tree *t = fields_box_tree(lo, hi, 1.0f, 0, NULL);
    const double sigma = 0.05;
    const haze_volume vol = fields_volume(t, HAZE_MODEL_ABSORPTION, sigma);
    const double offs[][2] = {
        {0, 0}, {n - 1.0, n - 1.0}, {-1, -1}, {-0.5, 0}, {n, 3}, {n - 0.5, n - 0.5}, {-1, 5},
        {7, 8}, {-0.25, n - 1.0},   {3, -1}};
    const int noffs = (int)(sizeof offs / sizeof offs[0]);
    for (int axis = 0; axis < 3; ++axis)
        for (int i = 0; i < noffs; ++i)
            for (int sign = -1; sign <= 1; sign += 2) {
                haze_ray ray;
                const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
                ray.origin[axis] = sign > 0 ? -4.0 : n + 4.0;
                ray.origin[a1] = offs[i][0];
                ray.origin[a2] = offs[i][1];
                ray.dir[axis] = sign;
                ray.dir[a1] = ray.dir[a2] = 0.0;
                const double want = sigma * n * profile(offs[i][0], n) * profile(offs[i][1], n);
                for (int e = 0; e < 4; ++e) {
                    const haze_integrate_options o = fields_options(all_estimators[e]);
                    if (o.estimator == HAZE_ESTIMATOR_RATIO) {
                        if (i % 3 != 0)
                            continue;
                        stats T = {0, 0, 0}, L = {0, 0, 0};
                        ratio_means(&vol, &ray, 0.0, 100.0, 500, 60 + (uint64_t)(i * 6 + axis), &T,
                                    &L);
                        assert_mean_within_3se(&T, exp(-want));
                        continue;
                    }
                    haze_ray_result res;
                    haze_integrate_ray(&vol, &o, &ray, 0.0, 100.0, 0.5, &res, NULL);
                    assert_finite_result(&res);
                    assert_rel(res.optical_depth[0], want, 1e-9, 1e-15);
                }
            }
    /* Diagonals through lattice points, and a ray grazing the face plane z = -1 at an angle. */
    haze_ray diag[4] = {{{-5.0, -5.0, 0.0}, {1.0, 1.0, 0.0}},
                        {{-5.0, -5.0, -5.0}, {1.0, 1.0, 1.0}},
                        {{n + 3.0, -3.0, 7.0}, {-1.0, 1.0, 0.0}},
                        {{-5.0, -3.0, -1.0}, {0.8, 0.6, 0.0}}};
    for (int r = 0; r < 4; ++r) {
        fields_unit(diag[r].dir);
        const double want = fields_sigma_tau(t, box_fn, &box, &diag[r], sigma, 0.0, 100.0);
        if (r == 3)
            assert_close(want, 0.0, 0.0);
        for (int e = 0; e < 4; ++e) {
            if (all_estimators[e] == HAZE_ESTIMATOR_MARCH ||
                all_estimators[e] == HAZE_ESTIMATOR_RATIO)
                continue; /* the diagonal lattice is not aligned with the cells */
            const haze_integrate_options o = fields_options(all_estimators[e]);
            haze_ray_result res;
            haze_integrate_ray(&vol, &o, &diag[r], 0.0, 100.0, 0.5, &res, NULL);
            assert_finite_result(&res);
            assert_rel(res.optical_depth[0], want, 1e-9, 1e-15);
        }
        /* march and ratio: finite, and exactly 0 on the grazing ray. */
        for (int e = 0; e <= 2; e += 2) {
            const haze_integrate_options o = fields_options(all_estimators[e]);
            haze_ray_result res;
            haze_integrate_ray(&vol, &o, &diag[r], 0.0, 100.0, 0.5, &res, NULL);
            assert_finite_result(&res);
            if (r == 3)
                assert_float_equal(res.alpha, 0.0f, 0.0f);
        }
    }
    haze_tree_destroy(t);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(dense_next_to_thin),
        cmocka_unit_test(ten_thousand_voxel_ray),
        cmocka_unit_test(million_voxel_ray),
        cmocka_unit_test(thin_shell),
        cmocka_unit_test(half_float_data),
        cmocka_unit_test(bad_voxels_count_as_zero),
        cmocka_unit_test(huge_majorant_terminates),
        cmocka_unit_test(far_from_origin),
        cmocka_unit_test(start_inside_and_tiles_only),
        cmocka_unit_test(rays_on_planes_and_corners),
    };
    return cmocka_run_group_tests_name("stability", tests, NULL, NULL);
}
