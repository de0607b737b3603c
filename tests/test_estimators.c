/* The estimators (march, exact, ratio, reference) against analytic ground truths, each with its
 * stated error bound: constant boxes (leaves and tiles), a voxelized sphere, a linear ramp, random
 * trilinear cells, single scattering and emission in a slab, march's convergence order, ratio's
 * unbiasedness, the light cache, back-to-front compositing and sparse against dense traversal.
 * References are computed independently (tests/support/fields.c: long double Gauss-Legendre on
 * every piece between integer crossings), never by the integrator. */
#include "support/unit.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "haze/integrator.h"
#include "haze/light_cache.h"
#include "haze/render.h"
#include "haze/tree.h"
#include "support/fields.h"
#include "support/trees.h"

#define PI 3.14159265358979323846

static const haze_estimator all_estimators[4] = {HAZE_ESTIMATOR_MARCH, HAZE_ESTIMATOR_EXACT,
                                                 HAZE_ESTIMATOR_RATIO, HAZE_ESTIMATOR_REFERENCE};

static double urand(void)
{
    return (double)rnd() / 4294967296.0;
}

/* |a - b| <= rel * |b| + abs. */
#define assert_rel(a, b, rel, abs_) assert_close((a), (b), (rel)*fabs((double)(b)) + (abs_))

/* sigma times the reference integral of fn's field along the world ray, over [t0, t1]. */
/* ---- Fields -------------------------------------------------------------------------------- */

typedef struct sphere_ctx {
    double c[3], r0, r1; /* voxels with r0 <= |p - c| <= r1 */
    double v;
} sphere_ctx;

static double sphere_fn(const void *ctx, int32_t i, int32_t j, int32_t k)
{
    const sphere_ctx *s = ctx;
    const double dx = i - s->c[0], dy = j - s->c[1], dz = k - s->c[2];
    const double r = sqrt(dx * dx + dy * dy + dz * dz);
    return r >= s->r0 && r <= s->r1 ? s->v : 0.0;
}

/* A random ray from a sphere of radius `far` around c toward a random point within `spread` of
 * c. */
static void random_ray(const double c[3], double far, double spread, haze_ray *ray)
{
    double d[3], q[3];
    for (;;) {
        for (int a = 0; a < 3; ++a)
            d[a] = 2.0 * urand() - 1.0;
        const double n2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        if (n2 > 1e-4 && n2 <= 1.0)
            break;
    }
    fields_unit(d);
    for (int a = 0; a < 3; ++a) {
        ray->origin[a] = c[a] + far * d[a];
        q[a] = c[a] + spread * (2.0 * urand() - 1.0);
        ray->dir[a] = q[a] - ray->origin[a];
    }
    fields_unit(ray->dir);
}

/* A ray from up to 600 voxels out toward a random point of a random leaf of the model (every
 * tenth one with a zero direction component). */
static bool rays_toward_data(const ref_model *model, haze_ray *ray, int r)
{
    const ref_item *it = NULL;
    while (it == NULL || it->level != 0)
        it = &model->items[rnd() % (uint32_t)model->count];
    for (int a = 0; a < 3; ++a) {
        ray->origin[a] = (double)rnd_range(-600, 600) + 0.37;
        ray->dir[a] = it->origin[a] + 8.0 * urand() - ray->origin[a];
    }
    if (r % 10 == 0)
        ray->dir[r % 3] = 0.0;
    const double n2 =
        ray->dir[0] * ray->dir[0] + ray->dir[1] * ray->dir[1] + ray->dir[2] * ray->dir[2];
    if (!(n2 > 0.0))
        return false;
    fields_unit(ray->dir);
    return true;
}

/* The rays of box_exact: through faces (axis-parallel, on and between voxel planes), along and
 * across edges, and at random angles. n is the box edge in voxels, the box at the origin. */
static int box_rays(int n, haze_ray *rays, int cap)
{
    int count = 0;
    const double offs[] = {-1.0, -0.75, -0.5,    0.0,     0.3,      1.0,      7.0,
                           7.5,  8.0,   n - 1.0, n - 0.5, n - 0.25, (double)n};
    const int noffs = (int)(sizeof offs / sizeof offs[0]);
    /* Axis-parallel through the faces, both ways, at grid and off-grid offsets (edges included:
     * offsets -1, -0.5, 0, n - 1 are the footprint's edge, the ramp, and the box's edge lines). */
    for (int axis = 0; axis < 3 && count < cap; ++axis)
        for (int i = 0; i < noffs && count < cap; i += 2)
            for (int j = 0; j < noffs && count < cap; j += 3) {
                haze_ray *r = &rays[count++];
                const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
                const int sign = (i + j) % 2 ? -1 : 1;
                r->origin[axis] = sign > 0 ? -5.0 : n + 5.0;
                r->origin[a1] = offs[i];
                r->origin[a2] = offs[j];
                r->dir[axis] = sign;
                r->dir[a1] = r->dir[a2] = 0.0;
            }
    /* Diagonals through the box's edge lines and corners. */
    const double diag[][6] = {{-10, -10, 5.5, 1, 1, 0},     {-10, 3.25, -10, 1, 0, 1},
                              {n + 9, n + 9, 0, -1, -1, 0}, {-10, -10, -10, 1, 1, 1},
                              {-10, n + 9, -10, 1, -1, 1},  {-9.5, -10, -0.5, 1, 1, 0},
                              {-20, -10, n - 1.0, 2, 1, 0}, {-10, -1, -10, 1, 0, 1}};
    for (size_t i = 0; i < sizeof diag / sizeof diag[0] && count < cap; ++i) {
        haze_ray *r = &rays[count++];
        for (int a = 0; a < 3; ++a) {
            r->origin[a] = diag[i][a];
            r->dir[a] = diag[i][3 + a];
        }
        fields_unit(r->dir);
    }
    const double c[3] = {0.5 * n, 0.5 * n, 0.5 * n};
    while (count < cap)
        random_ray(c, 2.0 * n, 0.6 * n, &rays[count++]);
    return count;
}

/* Checks exact and reference on one ray against the reference optical depth. */
static void check_exact_ray(const haze_volume *vol, field_fn fn, const void *ctx,
                            const haze_ray *ray, double t0, double t1, double *worst)
{
    const double tau = fields_sigma_tau(vol->density, fn, ctx, ray, vol->material.sigma, t0, t1);
    for (int e = 0; e < 2; ++e) {
        const haze_integrate_options o =
            fields_options(e == 0 ? HAZE_ESTIMATOR_EXACT : HAZE_ESTIMATOR_REFERENCE);
        haze_ray_result res;
        haze_integrate_ray(vol, &o, ray, t0, t1, 0.5, &res, NULL);
        /* 1e-5 relative on the float outputs, 1e-9 on the double optical depth (Simpson is
         * exact for the cubic; what is left is rounding). */
        assert_rel(res.alpha, -expm1(-tau), 1e-5, 1e-9);
        for (int c = 0; c < 3; ++c) {
            assert_rel(res.transmittance[c], exp(-tau), 1e-5, 1e-9);
            assert_rel(res.optical_depth[c], tau, 1e-9, 1e-12);
        }
        const double err = fabs(res.optical_depth[0] - tau) / (tau > 1e-12 ? tau : 1.0);
        if (err > *worst)
            *worst = err;
    }
}

/* Constant boxes as leaves (the DATA path) and as 8^3 tiles, and a voxelized sphere: exact and
 * reference give exp(-sigma * integral) of the trilinear field to 1e-5 (alpha, transmittance). */
static void box_and_sphere_exact(void **state)
{
    (void)state;
    trees_seed(101);
    haze_ray rays[160];
    double worst = 0.0;
    for (int level = 0; level <= 1; ++level) {
        const int n = level == 0 ? 32 : 64;
        const box_ctx box = {{0, 0, 0}, {n, n, n}, 1.0};
        haze_tree *t = fields_box_tree(box.lo, box.hi, 1.0f, level, NULL);
        const haze_volume vol = fields_volume(t, HAZE_MODEL_EMISSION_ABSORPTION, 1.5 / n);
        const int count = box_rays(n, rays, 160);
        for (int r = 0; r < count; ++r)
            check_exact_ray(&vol, box_fn, &box, &rays[r], 0.0, 6.0 * n, &worst);
        haze_tree_destroy(t);
    }
    const sphere_ctx sph = {{16, 16, 16}, 0.0, 12.0, 1.0};
    const int32_t lo[3] = {0, 0, 0}, hi[3] = {31, 31, 31};
    haze_tree *t = fields_leaf_tree(lo, hi, sphere_fn, &sph, NULL, true);
    const haze_volume vol = fields_volume(t, HAZE_MODEL_ABSORPTION, 0.05);
    const int count = box_rays(32, rays, 160);
    for (int r = 0; r < count; ++r)
        check_exact_ray(&vol, sphere_fn, &sph, &rays[r], 0.0, 200.0, &worst);
    /* Rays through the sphere's center region and past its rim. */
    for (int r = 0; r < 100; ++r) {
        haze_ray ray;
        random_ray(sph.c, 40.0, 14.0, &ray);
        check_exact_ray(&vol, sphere_fn, &sph, &ray, 0.0, 100.0, &worst);
    }
    print_message("box/sphere: worst relative optical depth error of exact/reference %.3g\n",
                  worst);
    haze_tree_destroy(t);
}

/* A linear ramp a + b x along x, with rays that start and end where trilinear reconstruction
 * reproduces it: the integral is (a + b x_mid) * length; exact to 1e-5 relative. */
typedef struct ramp_ctx {
    double a, b;
    int axis; /* the ramp runs along this index axis (0: x) */
} ramp_ctx;

static double ramp_fn(const void *ctx, int32_t i, int32_t j, int32_t k)
{
    const ramp_ctx *r = ctx;
    const int32_t ijk[3] = {i, j, k};
    return r->a + r->b * ijk[r->axis];
}

static void linear_ramp_exact(void **state)
{
    (void)state;
    const ramp_ctx rc = {0.25, 1.0 / 32.0, 0};
    const int32_t lo[3] = {0, 0, 0}, hi[3] = {63, 15, 15};
    haze_tree *t = fields_leaf_tree(lo, hi, ramp_fn, &rc, NULL, false);
    const double sigma = 0.02;
    const haze_volume vol = fields_volume(t, HAZE_MODEL_EMISSION_ABSORPTION, sigma);
    trees_seed(102);
    for (int r = 0; r < 300; ++r) {
        double p[3], q[3];
        /* Inside [0, 63] x [0, 15]^2, where every cell's corners are stored voxels. */
        const double ext[3] = {63.0, 15.0, 15.0};
        for (int a = 0; a < 3; ++a) {
            p[a] = ext[a] * urand();
            q[a] = ext[a] * urand();
        }
        if (r < 40) { /* axis-parallel, on voxel planes for half of them */
            for (int a = 0; a < 3; ++a)
                q[a] = p[a];
            if (r % 2 == 0)
                p[1] = q[1] = floor(p[1]), p[2] = q[2] = floor(p[2]);
            const int axis = r % 3;
            p[axis] = 0.0;
            q[axis] = ext[axis];
        }
        haze_ray ray = {{p[0], p[1], p[2]}, {q[0] - p[0], q[1] - p[1], q[2] - p[2]}};
        const double len =
            sqrt(ray.dir[0] * ray.dir[0] + ray.dir[1] * ray.dir[1] + ray.dir[2] * ray.dir[2]);
        if (!(len > 1e-3))
            continue;
        fields_unit(ray.dir);
        const double want = sigma * (rc.a + rc.b * 0.5 * (p[0] + q[0])) * len;
        for (int e = 1; e <= 3; e += 2) {
            const haze_integrate_options o = fields_options(all_estimators[e]);
            haze_ray_result res;
            haze_integrate_ray(&vol, &o, &ray, 0.0, len, 0.5, &res, NULL);
            assert_rel(res.optical_depth[0], want, 1e-5, 1e-12);
            assert_rel(res.alpha, -expm1(-want), 1e-5, 1e-9);
            /* Emission E = A = 1: the color is alpha. */
            assert_rel(res.rgb[1], -expm1(-want), 1e-5, 1e-9);
        }
    }
    haze_tree_destroy(t);
}

/* Random corner values on a 16^3 block of cells (two leaves a side, so the cells cross leaf
 * faces): exact against the independent cubic integral, 1e-5 relative, on random rays,
 * axis-parallel rays (on and off voxel planes), rays grazing a cell face (in it, and 1e-7 off
 * it), rays starting inside the block, and rays through cell corners. */
typedef struct table_ctx {
    float v[18][18][18]; /* voxels -1..16 */
} table_ctx;

static double table_fn(const void *ctx, int32_t i, int32_t j, int32_t k)
{
    const table_ctx *tc = ctx;
    if (i < 0 || j < 0 || k < 0 || i > 15 || j > 15 || k > 15)
        return 0.0;
    return (double)tc->v[i + 1][j + 1][k + 1];
}

static void trilinear_cells_exact(void **state)
{
    (void)state;
    table_ctx *tc = calloc(1, sizeof *tc);
    trees_seed(103);
    for (int i = 0; i < 16; ++i)
        for (int j = 0; j < 16; ++j)
            for (int k = 0; k < 16; ++k)
                tc->v[i + 1][j + 1][k + 1] = (float)(urand() * 2.0);
    const int32_t lo[3] = {0, 0, 0}, hi[3] = {15, 15, 15};
    haze_tree *t = fields_leaf_tree(lo, hi, table_fn, tc, NULL, false);
    const haze_volume vol = fields_volume(t, HAZE_MODEL_ABSORPTION, 0.05);
    double worst = 0.0;
    int checked = 0;
    for (int r = 0; r < 400; ++r) {
        haze_ray ray;
        double t0 = 0.0, t1 = 100.0;
        const int kind = r % 8;
        if (kind == 0) { /* random, from outside */
            const double c[3] = {8, 8, 8};
            random_ray(c, 30.0, 8.0, &ray);
        } else if (kind == 1) { /* axis-parallel, off the voxel planes */
            const int axis = r % 3;
            for (int a = 0; a < 3; ++a) {
                ray.origin[a] = 15.0 * urand();
                ray.dir[a] = a == axis ? 1.0 : 0.0;
            }
            ray.origin[axis] = -3.0;
        } else if (kind == 2) { /* axis-parallel on voxel planes (through cell edges) */
            const int axis = r % 3;
            for (int a = 0; a < 3; ++a) {
                ray.origin[a] = (double)rnd_range(-1, 16);
                ray.dir[a] = a == axis ? -1.0 : 0.0;
            }
            ray.origin[axis] = 20.0;
        } else if (kind == 3 || kind == 4) { /* grazing: in a cell face plane, or 1e-7 off */
            const int axis = r % 3;
            for (int a = 0; a < 3; ++a) {
                ray.origin[a] = 8.0 + 4.0 * (2.0 * urand() - 1.0);
                ray.dir[a] = 2.0 * urand() - 1.0;
            }
            ray.origin[axis] = (double)rnd_range(0, 15) + (kind == 4 ? 1e-7 : 0.0);
            ray.dir[axis] = 0.0;
            fields_unit(ray.dir);
            t0 = -30.0; /* the whole line through the block */
            t1 = 30.0;
        } else if (kind == 5) { /* starting inside (t0 = 0 inside the block) */
            for (int a = 0; a < 3; ++a) {
                ray.origin[a] = 1.0 + 13.0 * urand();
                ray.dir[a] = 2.0 * urand() - 1.0;
            }
            fields_unit(ray.dir);
        } else { /* through cell corners: from a lattice point along an integer direction */
            static const int dirs[][3] = {{1, 1, 1}, {1, 2, 2}, {2, -1, 2}, {-1, 1, 0}, {3, 0, 4}};
            const int *dv = dirs[r % 5];
            for (int a = 0; a < 3; ++a) {
                ray.origin[a] = (double)rnd_range(2, 13);
                ray.dir[a] = dv[a];
            }
            fields_unit(ray.dir);
            t0 = -40.0;
            t1 = 40.0;
        }
        const double tau = fields_sigma_tau(t, table_fn, tc, &ray, vol.material.sigma, t0, t1);
        const haze_integrate_options o = fields_options(HAZE_ESTIMATOR_EXACT);
        haze_ray_result res;
        haze_integrate_ray(&vol, &o, &ray, t0, t1, 0.5, &res, NULL);
        assert_rel(res.optical_depth[0], tau, 1e-5, 1e-12);
        assert_rel(res.alpha, -expm1(-tau), 1e-5, 1e-9);
        const double err = fabs(res.optical_depth[0] - tau) / (tau > 1e-12 ? tau : 1.0);
        worst = err > worst ? err : worst;
        checked += tau > 0.01;
    }
    assert_true(checked > 300);
    print_message("trilinear cells: worst relative optical depth error of exact %.3g\n", worst);
    haze_tree_destroy(t);
    free(tc);
}

/* A shadow ray's exact cells (one tight loop of their own) against a primary ray's through the
 * same absorption medium (the general cell): the same optical depth bit for bit, and the same
 * count of bad samples, on random rays and from inside, through random voxels some of which are
 * NaN, infinite, negative or -0 (the tight loop's bit test sends those cells to the full clean). */
static void exact_shadow_cells_match_general(void **state)
{
    (void)state;
    table_ctx *tc = calloc(1, sizeof *tc);
    trees_seed(107);
    const float odd[] = {NAN, INFINITY, -INFINITY, -1.0f, -0.0f, 0.0f};
    for (int i = 0; i < 16; ++i)
        for (int j = 0; j < 16; ++j)
            for (int k = 0; k < 16; ++k) {
                const double u = urand();
                tc->v[i + 1][j + 1][k + 1] =
                    u < 0.03 ? odd[(i + j + k) % 6] : (float)(urand() * 2.0);
            }
    const int32_t lo[3] = {0, 0, 0}, hi[3] = {15, 15, 15};
    haze_tree *t = fields_leaf_tree(lo, hi, table_fn, tc, NULL, false);
    const haze_volume vol = fields_volume(t, HAZE_MODEL_ABSORPTION, 0.05);
    const haze_integrate_options o = fields_options(HAZE_ESTIMATOR_EXACT);
    haze_integrate_options so = o;
    so.t_min = 1e-9; /* as haze_shadow_setup */
    int bad_rays = 0;
    for (int r = 0; r < 300; ++r) {
        haze_ray ray;
        if (r % 2 == 0) {
            const double c[3] = {8, 8, 8};
            random_ray(c, 30.0, 8.0, &ray);
        } else {
            for (int a = 0; a < 3; ++a) {
                ray.origin[a] = 1.0 + 13.0 * urand();
                ray.dir[a] = 2.0 * urand() - 1.0;
            }
            fields_unit(ray.dir);
        }
        haze_ray_result pr, sr;
        haze_counters pc, sc;
        memset(&pc, 0, sizeof pc);
        memset(&sc, 0, sizeof sc);
        haze_integrate_ray(&vol, &o, &ray, 0.0, 100.0, 0.5, &pr, &pc);
        haze_integrate_shadow_ray(&vol, &so, &ray, 0.0, 100.0, HUGE_VAL, 0.5, &sr, &sc);
        assert_true(sr.optical_depth[0] == pr.optical_depth[0]);
        assert_true(sc.samples == pc.samples);
        assert_true(sc.bad_samples == pc.bad_samples);
        bad_rays += pc.bad_samples > 0;
    }
    assert_true(bad_rays > 30); /* the odd voxels were met */
    haze_tree_destroy(t);
    free(tc);
}

/* ---- Lit and emitting slabs ---------------------------------------------------------------- */

/* Single scattering in a slab of leaves [0, 32)^2 x [0, 256) lit along its normal, the ray up +z
 * at (15.5, 15.5) from z0 to z1 inside the plateau, emission off, albedo a, g = 0 (p = 1/4 pi).
 * Light travelling -z (toward the eye): every point is lit through sigma (255.5 - z), so
 *   L = a sigma p E len exp(-sigma (255.5 - z0)).
 * Light travelling +z (from behind the eye): lit through sigma (z + 0.5), so
 *   L = a p E exp(-sigma (z0 + 0.5)) (1 - exp(-2 sigma len)) / 2. */
static haze_tree *slab_tree(int level, int depth)
{
    const int32_t lo[3] = {0, 0, 0}, hi[3] = {level == 2 ? 256 : 32, level == 2 ? 256 : 32, depth};
    return fields_box_tree(lo, hi, 1.0f, level, NULL);
}

static double slab_closed_form(bool toward_eye, double a, double sigma, double E, double z0,
                               double len, double top)
{
    const double p = 1.0 / (4.0 * PI);
    return toward_eye ? a * sigma * p * E * len * exp(-sigma * (top + 0.5 - z0))
                      : a * p * E * exp(-sigma * (z0 + 0.5)) * -expm1(-2.0 * sigma * len) / 2.0;
}

static haze_volume slab_volume(const haze_tree *t, const haze_light *sun, double sigma, double a)
{
    haze_volume vol = fields_volume(t, HAZE_MODEL_SINGLE_SCATTER, sigma);
    for (int c = 0; c < 3; ++c) {
        vol.material.emission[c] = 0.0f;
        vol.material.albedo[c] = (float)a;
    }
    vol.lights = sun;
    vol.light_count = 1;
    return vol;
}

static void single_scatter_slab_exact_reference(void **state)
{
    (void)state;
    const double sigma = 0.02, E = 3.0, a = 0.8, z0 = 10.0, z1 = 110.0, len = z1 - z0;
    for (int level = 0; level <= 2; level += 2) {
        haze_tree *t = slab_tree(level, 256);
        const double xy = level == 2 ? 100.5 : 15.5;
        for (int toward = 0; toward <= 1; ++toward) {
            const haze_light sun = {
                HAZE_LIGHT_DIRECTIONAL, {0, 0, toward ? -1 : 1}, {0, 0, 0}, {E, E, E}, 0, 0};
            const haze_volume vol = slab_volume(t, &sun, sigma, a);
            const double want = slab_closed_form(toward, a, sigma, E, z0, len, 255.0);
            const haze_ray ray = {{xy, xy, z0}, {0.0, 0.0, 1.0}};
            double err[2];
            for (int e = 0; e < 2; ++e) {
                const haze_integrate_options o =
                    fields_options(e == 0 ? HAZE_ESTIMATOR_EXACT : HAZE_ESTIMATOR_REFERENCE);
                haze_ray_result res;
                haze_integrate_ray(&vol, &o, &ray, 0.0, len, 0.5, &res, NULL);
                err[e] = fabs((double)res.rgb[0] - want) / want;
                assert_rel(res.rgb[0], want, 1e-4, 0.0);
                assert_rel(res.alpha, -expm1(-sigma * len), 1e-5, 0.0);
            }
            /* The reference is at least as close (its quadrature is 8 times finer), within float
             * rounding of the output. */
            assert_true(err[1] <= err[0] + 1e-6);
            print_message("slab %s, light %s: exact %.2e, reference %.2e relative\n",
                          level ? "tiles" : "leaves", toward ? "toward eye" : "from behind", err[0],
                          err[1]);
        }
        haze_tree_destroy(t);
    }
}

/* Emission-absorption in a constant slab, colored: L_c = E_c / A_c (1 - exp(-tau_c)), with
 * tau_c = sigma A_c len, for every estimator inside the plateau of tiles (ratio integrates tiles
 * exactly) and for the deterministic ones inside a box of leaves. 1e-6 relative. */
static void emission_absorption_slab(void **state)
{
    (void)state;
    const float A[3] = {1.0f, 0.5f, 2.0f}, E[3] = {2.0f, 1.0f, 0.5f};
    const double sigma = 0.01;
    for (int level = 0; level <= 2; level += 2) {
        haze_tree *t = slab_tree(level, 256);
        haze_volume vol = fields_volume(t, HAZE_MODEL_EMISSION_ABSORPTION, sigma);
        memcpy(vol.material.absorption, A, sizeof A);
        memcpy(vol.material.emission, E, sizeof E);
        const double xy = level == 2 ? 100.5 : 15.5;
        const haze_ray ray = {{xy, xy, 20.0}, {0.0, 0.0, 1.0}};
        const double len = level == 2 ? 90.0 : 200.0;
        for (int e = 0; e < 4; ++e) {
            if (level == 0 && all_estimators[e] == HAZE_ESTIMATOR_RATIO)
                continue; /* noisy on data: tested for unbiasedness below */
            const haze_integrate_options o = fields_options(all_estimators[e]);
            haze_ray_result res;
            haze_integrate_ray(&vol, &o, &ray, 0.0, len, 0.37, &res, NULL);
            for (int c = 0; c < 3; ++c) {
                const double tau = sigma * (double)A[c] * len;
                assert_rel(res.rgb[c], (double)(E[c] / A[c]) * -expm1(-tau), 1e-6, 0.0);
                assert_rel(res.transmittance[c], exp(-tau), 1e-6, 0.0);
            }
        }
        haze_tree_destroy(t);
    }
}

/* ---- Color grids ------------------------------------------------------------------------------
 */

static double within_3se(const stats *st, double want, const char *what);

/* The integral over [0, L] of e^{-k t} (a + b t): a (1 - e^{-kL}) / k + b (1 - e^{-kL} (1 + kL))
 * / k^2 (a L + b L^2 / 2 when k = 0). */
static double exp_linear_integral(double k, double a, double b, double L)
{
    if (k == 0.0)
        return a * L + b * L * L / 2.0;
    const double e = exp(-k * L);
    return a * -expm1(-k * L) / k + b * (1.0 - e * (1.0 + k * L)) / (k * k);
}

/* A color grid tints the density's emission and albedo by its value at each point. In the slabs
 * of the tests above with a color rising linearly along the ray, c(t) = a_c + b_c (z0 + t):
 *   emission-absorption: L_c = sigma E_c * int e^{-sigma A_c t} c(t) dt (closed form above);
 *   single scattering, light toward the eye: L_c = a sigma p E e^{-sigma (255.5 - z0)} int c.
 * exact to 1e-5 (tiles and leaves), reference to 1e-7, march at step 1/4 to 1e-3, ratio exact on
 * tiles (they are integrated deterministically when tinted) and unbiased on leaves. Extinction
 * is unchanged; color lookups are counted only where they happen. */
static void color_grid_tints_emission_and_albedo(void **state)
{
    (void)state;
    /* Each color channel rises linearly along z (ramp_fn, axis 2). */
    const ramp_ctx ramps[3] = {
        {0.2, 1.0 / 256.0, 2}, {0.5, 1.0 / 512.0, 2}, {0.9, -0.5 / 256.0, 2}};
    const double sigma = 0.01, z0 = 20.0;
    for (int level = 0; level <= 2; level += 2) {
        haze_tree *t = slab_tree(level, 256);
        const double xy = level == 2 ? 100.5 : 15.5;
        const int32_t clo[3] = {(int32_t)xy - 8, (int32_t)xy - 8, 0},
                      chi[3] = {(int32_t)xy + 8, (int32_t)xy + 8, 255};
        haze_tree *col[3];
        for (int c = 0; c < 3; ++c)
            col[c] = fields_leaf_tree(clo, chi, ramp_fn, &ramps[c], NULL, false);
        const haze_ray ray = {{xy, xy, z0}, {0.0, 0.0, 1.0}};
        const double len = level == 2 ? 90.0 : 200.0;

        /* Emission-absorption, colored absorption too; green emits without absorbing. */
        const float A[3] = {1.0f, 0.0f, 2.0f}, E[3] = {2.0f, 1.0f, 0.5f};
        haze_volume vol = fields_volume(t, HAZE_MODEL_EMISSION_ABSORPTION, sigma);
        memcpy(vol.material.absorption, A, sizeof A);
        memcpy(vol.material.emission, E, sizeof E);
        for (int c = 0; c < 3; ++c)
            vol.color[c] = col[c];
        for (int e = 0; e < 4; ++e) {
            const haze_estimator est = all_estimators[e];
            if (level == 0 && est == HAZE_ESTIMATOR_RATIO)
                continue; /* below */
            haze_integrate_options o = fields_options(est);
            o.step_voxels = 0.25;
            haze_ray_result res;
            haze_counters n;
            memset(&n, 0, sizeof n);
            haze_integrate_ray(&vol, &o, &ray, 0.0, len, 0.37, &res, &n);
            const double tol = est == HAZE_ESTIMATOR_MARCH
                                   ? 1e-3
                                   : (est == HAZE_ESTIMATOR_REFERENCE ? 1e-7 : 1e-5);
            for (int c = 0; c < 3; ++c) {
                const double k = sigma * (double)A[c];
                const double want =
                    sigma * (double)E[c] *
                    exp_linear_integral(k, ramps[c].a + ramps[c].b * z0, ramps[c].b, len);
                assert_rel(res.rgb[c], want, tol, 0.0);
                assert_rel(res.transmittance[c], exp(-k * len), 1e-6, 0.0);
            }
            assert_true(n.color_lookups > 0);
        }
        if (level == 0) {
            /* ratio on leaves: the mean over seeds within 3 standard errors. */
            stats st[3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
            const haze_integrate_options o = fields_options(HAZE_ESTIMATOR_RATIO);
            for (int n = 0; n < 4000; ++n) {
                haze_ray_result res;
                haze_integrate_ray(&vol, &o, &ray, 0.0, len, (n + 0.5) / 4000.0, &res, NULL);
                for (int c = 0; c < 3; ++c)
                    stats_add(&st[c], (double)res.rgb[c]);
            }
            for (int c = 0; c < 3; ++c) {
                const double k = sigma * (double)A[c];
                const double want =
                    sigma * (double)E[c] *
                    exp_linear_integral(k, ramps[c].a + ramps[c].b * z0, ramps[c].b, len);
                within_3se(&st[c], want, "ratio, colored emission");
            }
        }
        /* Without an emitting model the color is never looked up. */
        vol.material.model = HAZE_MODEL_ABSORPTION;
        {
            haze_ray_result res;
            haze_counters n;
            memset(&n, 0, sizeof n);
            const haze_integrate_options o = fields_options(HAZE_ESTIMATOR_EXACT);
            haze_integrate_ray(&vol, &o, &ray, 0.0, len, 0.37, &res, &n);
            assert_int_equal(n.color_lookups, 0);
            assert_rel(res.rgb[0], 0.0, 0.0, 0.0);
        }

        /* Single scattering, light toward the eye, grey medium. */
        const double Es = 3.0, alb = 0.8;
        const haze_light sun = {HAZE_LIGHT_DIRECTIONAL, {0, 0, -1}, {0, 0, 0}, {Es, Es, Es}, 0, 0};
        haze_volume sv = slab_volume(t, &sun, sigma, alb);
        for (int c = 0; c < 3; ++c)
            sv.color[c] = col[c];
        for (int e = 1; e < 4; e += 2) { /* exact and reference */
            const haze_integrate_options o = fields_options(all_estimators[e]);
            haze_ray_result res;
            haze_integrate_ray(&sv, &o, &ray, 0.0, len, 0.5, &res, NULL);
            for (int c = 0; c < 3; ++c) {
                const double integral =
                    (ramps[c].a + ramps[c].b * z0) * len + ramps[c].b * len * len / 2.0;
                const double want =
                    alb * sigma / (4.0 * PI) * Es * exp(-sigma * (255.5 - z0)) * integral;
                assert_rel(res.rgb[c], want, e == 1 ? 1e-4 : 1e-5, 0.0);
            }
        }
        for (int c = 0; c < 3; ++c)
            haze_tree_destroy(col[c]);
        haze_tree_destroy(t);
    }
}

/* ---- March convergence ---------------------------------------------------------------------- */

typedef struct blob_ctx {
    double c[3], s2; /* exp(-|p - c|^2 / (2 s2)) */
} blob_ctx;

static double blob_fn(const void *ctx, int32_t i, int32_t j, int32_t k)
{
    const blob_ctx *b = ctx;
    const double dx = i - b->c[0], dy = j - b->c[1], dz = k - b->c[2];
    return exp(-(dx * dx + dy * dy + dz * dz) / (2.0 * b->s2));
}

/* x y z / 32^3: a product of linear functions, which trilinear reconstruction reproduces exactly
 * (no kinks at cell faces), so along an oblique ray the field is one smooth cubic. */
static double product_fn(const void *ctx, int32_t i, int32_t j, int32_t k)
{
    (void)ctx;
    return (double)i * j * k / 32768.0;
}

/* Least-squares slope of log err against log step. */
static double loglog_slope(const double steps[4], const double err[4])
{
    double sx = 0.0, sy = 0.0, sxx = 0.0, sxy = 0.0;
    for (int s = 0; s < 4; ++s) {
        const double x = log(steps[s]), y = log(err[s]);
        sx += x;
        sy += y;
        sxx += x * x;
        sxy += x * y;
    }
    return (4.0 * sxy - sx * sy) / (4.0 * sxx - sx * sx);
}

/* March's optical depth error against exact at steps 2, 1, 0.5, 0.25 voxels, u = 1/2. */
static double march_slope(const haze_volume *vol, const haze_ray *ray, double t1, bool print,
                          const char *what)
{
    const double steps[4] = {2.0, 1.0, 0.5, 0.25};
    const haze_integrate_options oe = fields_options(HAZE_ESTIMATOR_EXACT);
    haze_ray_result ex;
    haze_integrate_ray(vol, &oe, ray, 0.0, t1, 0.5, &ex, NULL);
    const double tau = ex.optical_depth[0];
    assert_true(tau > 0.1);
    double err[4];
    for (int s = 0; s < 4; ++s) {
        haze_integrate_options o = fields_options(HAZE_ESTIMATOR_MARCH);
        o.step_voxels = steps[s];
        haze_ray_result res;
        haze_integrate_ray(vol, &o, ray, 0.0, t1, 0.5, &res, NULL);
        err[s] = fabs(res.optical_depth[0] - tau);
        assert_true(err[s] > 0.0 && err[s] < 0.05 * tau);
    }
    const double slope = loglog_slope(steps, err);
    if (print)
        print_message("march %s: optical depth %.4f, errors %.2e %.2e %.2e %.2e at steps 2 1 0.5 "
                      "0.25: slope %.3f\n",
                      what, tau, err[0], err[1], err[2], err[3], slope);
    return slope;
}

/* With a fixed jitter u = 1/2 (midpoints) the error of march's optical depth against exact falls
 * as step^2 on a smooth field: the least-squares slope of log error against log step over steps
 * 2, 1, 0.5, 0.25 voxels is at least 1.8, on random oblique rays through x y z / 32^3 in leaves
 * (rays start and end inside, where the reconstruction is the polynomial). On a Gaussian blob the
 * trilinear field has a derivative jump at every cell face; the midpoint error of an interval
 * holding a jump depends on where the jump falls in it, so the error is O(step^2) in size but
 * not monotone in the step: printed, not asserted. With random jitter the mean over u is
 * unbiased: within 3 standard errors of exact, on the blob. */
static void march_converges_second_order(void **state)
{
    (void)state;
    const int32_t lo[3] = {0, 0, 0}, hi[3] = {63, 63, 63};
    haze_tree *t = fields_leaf_tree(lo, hi, product_fn, NULL, NULL, false);
    const haze_volume vol = fields_volume(t, HAZE_MODEL_ABSORPTION, 0.01);
    trees_seed(107);
    double min_slope = HUGE_VAL, max_slope = 0.0;
    for (int r = 0; r < 20; ++r) {
        double p[3], q[3];
        for (int a = 0; a < 3; ++a) {
            p[a] = 1.0 + 8.0 * urand();
            q[a] = 54.0 + 8.0 * urand();
        }
        if (r % 2)
            p[0] = 62.0 - p[0] + 1.0, q[0] = 63.0 - q[0] + 1.0; /* the other diagonal */
        haze_ray ray = {{p[0], p[1], p[2]}, {q[0] - p[0], q[1] - p[1], q[2] - p[2]}};
        fields_unit(ray.dir);
        /* A length that is a whole number of every step, so no interval is clipped: see
         * march_clipped_last_interval for why (the clipped last interval is not sampled at its
         * own midpoint). */
        const double len =
            2.0 * floor(0.5 * sqrt((q[0] - p[0]) * (q[0] - p[0]) + (q[1] - p[1]) * (q[1] - p[1]) +
                                   (q[2] - p[2]) * (q[2] - p[2])));
        const double slope = march_slope(&vol, &ray, len, r < 3, "x y z");
        assert_true(slope >= 1.8);
        min_slope = slope < min_slope ? slope : min_slope;
        max_slope = slope > max_slope ? slope : max_slope;
    }
    print_message("march convergence slope (x y z field, 20 rays, steps 2..0.25, u = 1/2): "
                  "%.3f to %.3f\n",
                  min_slope, max_slope);
    haze_tree_destroy(t);

    const blob_ctx blob = {{40.0, 40.0, 40.0}, 49.0};
    const int32_t bhi[3] = {79, 79, 79};
    t = fields_leaf_tree(lo, bhi, blob_fn, &blob, NULL, true);
    const haze_volume bv = fields_volume(t, HAZE_MODEL_ABSORPTION, 0.05);
    const haze_ray rays[2] = {{{-5.0, 3.3, 7.1}, {0.8, 0.5, 0.6}},
                              {{90.0, 80.0, 3.0}, {-0.7, -0.6, 0.5}}};
    for (int r = 0; r < 2; ++r) {
        haze_ray ray = rays[r];
        fields_unit(ray.dir);
        (void)march_slope(&bv, &ray, 300.0, true, "Gaussian blob");
        const haze_integrate_options oe = fields_options(HAZE_ESTIMATOR_EXACT);
        haze_ray_result ex;
        haze_integrate_ray(&bv, &oe, &ray, 0.0, 300.0, 0.5, &ex, NULL);
        stats st = {0, 0, 0};
        haze_integrate_options o = fields_options(HAZE_ESTIMATOR_MARCH);
        o.step_voxels = 2.0;
        for (int i = 0; i < 1000; ++i) {
            haze_ray_result res;
            haze_integrate_ray(&bv, &o, &ray, 0.0, 300.0, haze_hash_uniform(7, (uint64_t)r, i, 0),
                               &res, NULL);
            stats_add(&st, res.optical_depth[0]);
        }
        const double z = fabs(st.mean - ex.optical_depth[0]) / stats_stderr(&st);
        print_message("march jittered (step 2, 1000 u): mean %.7f exact %.7f, %.2f standard "
                      "errors\n",
                      st.mean, ex.optical_depth[0], z);
        assert_true(z <= 3.0);
    }
    haze_tree_destroy(t);
}

/* The header: "the sample at t_in + (k + u) dt ... (inside the clipped last interval, at the same
 * fraction of it)". On the ramp x / 64 with u = 1/2 every interval, the clipped last one
 * included, is then integrated exactly. (An earlier sample_time kept the lattice point
 * t_in + (k + u) dt whenever it lay before the end, so a clipped last interval longer than u dt
 * was sampled off its midpoint: here 1 voxel into the last 1.5, not 0.75.) */
static void march_clipped_last_interval(void **state)
{
    (void)state;
    const ramp_ctx rc = {0.0, 1.0 / 64.0, 0};
    const int32_t lo[3] = {0, 0, 0}, hi[3] = {63, 15, 15};
    haze_tree *t = fields_leaf_tree(lo, hi, ramp_fn, &rc, NULL, false);
    const double sigma = 0.1;
    const haze_volume vol = fields_volume(t, HAZE_MODEL_ABSORPTION, sigma);
    const double x0 = 2.0, len = 41.5; /* 20 steps of 2, then 1.5 */
    const haze_ray ray = {{x0, 7.5, 7.5}, {1.0, 0.0, 0.0}};
    haze_integrate_options o = fields_options(HAZE_ESTIMATOR_MARCH);
    o.step_voxels = 2.0;
    haze_ray_result res;
    haze_integrate_ray(&vol, &o, &ray, 0.0, len, 0.5, &res, NULL);
    const double want = sigma * rc.b * ((x0 + len) * (x0 + len) - x0 * x0) / 2.0;
    print_message("march clipped last interval: optical depth %.9f, midpoint rule %.9f\n",
                  res.optical_depth[0], want);
    haze_tree_destroy(t);
    assert_rel(res.optical_depth[0], want, 1e-9, 0.0);
}

/* ---- Ratio unbiasedness -----------------------------------------------------------------------
 */

/* The mean of x over n seeds against want: within 3 standard errors. Returns the margin in
 * standard errors. */
static double within_3se(const stats *st, double want, const char *what)
{
    const double se = stats_stderr(st), z = fabs(st->mean - want) / se;
    print_message("ratio %s: mean %.6f want %.6f, se %.2e, %.2f standard errors\n", what, st->mean,
                  want, se, z);
    assert_true(z <= 3.0);
    return z;
}

/* Transmittance and emission on a random tree (leaves and tiles at every level, negative voxels
 * included), and single scattering on the slab: the mean over 4000 seeds is within 3 standard
 * errors of exact (resp. the closed form). */
static void ratio_is_unbiased(void **state)
{
    (void)state;
    trees_seed(104);
    ref_model model;
    haze_tree *t = random_tree(&model, NULL, 300, 40);
    haze_volume vol = fields_volume(t, HAZE_MODEL_EMISSION_ABSORPTION, 0.02);
    const float E[3] = {1.0f, 0.5f, 2.0f};
    memcpy(vol.material.emission, E, sizeof E);
    const int N = 4000;
    int rays_checked = 0;
    double worst = 0.0;
    for (int r = 0; r < 2000 && rays_checked < 4; ++r) {
        haze_ray ray;
        if (!rays_toward_data(&model, &ray, r))
            continue;
        const haze_integrate_options oe = fields_options(HAZE_ESTIMATOR_EXACT);
        haze_ray_result ex;
        haze_integrate_ray(&vol, &oe, &ray, 0.0, 1500.0, 0.5, &ex, NULL);
        if (!(ex.alpha > 0.1f && ex.alpha < 0.95f))
            continue; /* an informative ray: neither transparent nor opaque */
        stats T = {0, 0, 0}, L = {0, 0, 0};
        const haze_integrate_options o = fields_options(HAZE_ESTIMATOR_RATIO);
        for (int i = 0; i < N; ++i) {
            haze_ray_result res;
            haze_integrate_ray(&vol, &o, &ray, 0.0, 1500.0,
                               haze_hash_uniform(2024, (uint64_t)r, (uint64_t)i, 1), &res, NULL);
            stats_add(&T, (double)res.transmittance[0]);
            stats_add(&L, (double)res.rgb[2]);
        }
        double z = within_3se(&T, (double)ex.transmittance[0], "transmittance (random tree)");
        worst = z > worst ? z : worst;
        z = within_3se(&L, (double)ex.rgb[2], "emission (random tree)");
        worst = z > worst ? z : worst;
        ++rays_checked;
    }
    assert_int_equal(rays_checked, 4);
    haze_tree_destroy(t);
    free(model.items);

    /* Single scattering (delta tracking, ratio-tracked shadow rays) on the slab of leaves. */
    const double sigma = 0.02, E0 = 3.0, a = 0.8, z0 = 10.0, len = 100.0;
    haze_tree *slab = slab_tree(0, 256);
    for (int toward = 0; toward <= 1; ++toward) {
        const haze_light sun = {
            HAZE_LIGHT_DIRECTIONAL, {0, 0, toward ? -1 : 1}, {0, 0, 0}, {E0, E0, E0}, 0, 0};
        const haze_volume sv = slab_volume(slab, &sun, sigma, a);
        const double want = slab_closed_form(toward, a, sigma, E0, z0, len, 255.0);
        const haze_ray ray = {{15.5, 15.5, z0}, {0.0, 0.0, 1.0}};
        stats L = {0, 0, 0};
        const haze_integrate_options o = fields_options(HAZE_ESTIMATOR_RATIO);
        for (int i = 0; i < N; ++i) {
            haze_ray_result res;
            haze_integrate_ray(&sv, &o, &ray, 0.0, len, haze_hash_uniform(77, toward, i, 2), &res,
                               NULL);
            stats_add(&L, (double)res.rgb[0]);
        }
        const double z = within_3se(&L, want,
                                    toward ? "single scatter (light toward eye)"
                                           : "single scatter (light from behind)");
        worst = z > worst ? z : worst;
    }
    print_message("ratio unbiasedness: worst margin %.2f standard errors (bound 3)\n", worst);
    haze_tree_destroy(slab);
}

/* ---- Shadow roulette ------------------------------------------------------------------------ */

/* A render's marched shadow rays through a box of density 1: 48 voxels of it at sigma 0.1875,
 * so tau = 9 and T = e^-9 = 1.23e-4, below the roulette's threshold (1e-3). Mean of N rays, each
 * from its own origin and jitter (so its own roulette stream), and the standard error of that mean.
 */
static void shadow_mean(const haze_medium *shadow, int N, stats *T, int *killed, int *weighted)
{
    *killed = *weighted = 0;
    for (int i = 0; i < N; ++i) {
        const double y = 16.0 + 32.0 * haze_hash_uniform(5, (uint64_t)i, 0, 0),
                     z = 16.0 + 32.0 * haze_hash_uniform(5, (uint64_t)i, 1, 0);
        const haze_ray ray = {{8.0, y, z}, {1.0, 0.0, 0.0}};
        haze_ray_result res;
        haze_medium_shadow_ray(shadow, &ray, 0.0, 48.0, HUGE_VAL,
                               haze_hash_uniform(5, (uint64_t)i, 2, 0), &res, NULL);
        const double Ti = exp(-res.optical_depth[0]);
        stats_add(T, Ti);
        *killed += Ti == 0.0;
        *weighted += Ti > 1.5 * exp(-9.0);
    }
}

/* Russian roulette keeps the mean: N = 20000 rays agree with e^-9 within 4 standard errors
 * (about 1e-5 here), while some end early (T = 0) and the survivors carry weights 2, 4, ...;
 * the same rays with vdb_render's plain cutoff (stop once T < sqrt(cutoff / 3) = 0.041 for its
 * default cutoff 0.005, keeping T there) come out hundreds of times too bright. */
static void shadow_roulette_is_unbiased(void **state)
{
    (void)state;
    const int32_t lo[3] = {0, 0, 0}, hi[3] = {64, 64, 64};
    haze_tree *box = fields_box_tree(lo, hi, 1.0f, 0, NULL);
    const haze_volume vol = fields_volume(box, HAZE_MODEL_ABSORPTION, 0.1875);
    haze_integrate_options o = fields_options(HAZE_ESTIMATOR_MARCH);
    haze_integrator in;
    haze_integrator_init(&in, &vol, &o);
    assert_true(in.shadow.roulette);
    const double want = exp(-9.0);
    stats T = {0, 0, 0};
    int killed, weighted;
    const int N = 20000;
    shadow_mean(&in.shadow, N, &T, &killed, &weighted);
    const double mean = T.mean, se = stats_stderr(&T);
    print_message("roulette: mean %.6g want %.6g (se %.2g), %d of %d killed, %d weighted\n", mean,
                  want, se, killed, N, weighted);
    assert_true(fabs(mean - want) < 4.0 * se);
    assert_true(se < 0.05 * want);                    /* a tolerance that can tell a bias of 20% */
    assert_true(killed > N / 2 && weighted > N / 20); /* about 88% and 12% */

    /* The cutoff: no roulette, the ray stops at T < 0.041 and keeps that T. */
    haze_medium cut = in.shadow;
    cut.roulette = false;
    cut.tau_stop = -log(sqrt(0.005 / 3.0));
    stats C = {0, 0, 0};
    shadow_mean(&cut, N, &C, &killed, &weighted);
    const double cmean = C.mean;
    print_message("cutoff: mean %.6g, %.0f standard errors above e^-9\n", cmean,
                  (cmean - want) / se);
    assert_true(cmean > 10.0 * want);
    assert_true(cmean - want > 100.0 * se);
    haze_tree_destroy(box);
}

/* The roulette is the render's alone: a light cache's shadow medium (haze_medium_init directly)
 * and exact shadows stay deterministic, and a ray that never gets below the threshold is the
 * plain march's bit for bit. */
static void shadow_roulette_only_where_meant(void **state)
{
    (void)state;
    const int32_t lo[3] = {0, 0, 0}, hi[3] = {64, 64, 64};
    haze_tree *box = fields_box_tree(lo, hi, 1.0f, 0, NULL);
    const haze_volume vol = fields_volume(box, HAZE_MODEL_ABSORPTION, 0.05);
    haze_integrate_options o = fields_options(HAZE_ESTIMATOR_EXACT);
    haze_integrator in;
    haze_integrator_init(&in, &vol, &o);
    assert_false(in.shadow.roulette);
    o.estimator = HAZE_ESTIMATOR_MARCH;
    haze_integrator_init(&in, &vol, &o);
    haze_medium plain = in.shadow;
    plain.roulette = false;
    /* tau = 0.05 * 48 = 2.4: T = 0.09, never below 1e-3. */
    const haze_ray ray = {{8.0, 20.5, 30.25}, {1.0, 0.0, 0.0}};
    haze_ray_result a, b;
    haze_medium_shadow_ray(&in.shadow, &ray, 0.0, 48.0, HUGE_VAL, 0.3, &a, NULL);
    haze_medium_shadow_ray(&plain, &ray, 0.0, 48.0, HUGE_VAL, 0.3, &b, NULL);
    assert_true(a.optical_depth[0] == b.optical_depth[0]);
    assert_float_equal(a.optical_depth[0], 2.4, 1e-9);
    haze_tree_destroy(box);
}

/* ---- Light cache ---------------------------------------------------------------------------- */

/* exact with a scatter step lights the ray only on a lattice and interpolates each light's shadow
 * optical depth linearly between its points. In the slab that depth is linear along the ray, so
 * the interpolation is exact: the closed form to 1e-4 as for `exact` itself, at spacings of 2
 * and 0.7 voxels, for leaves and tiles (tiles take the same path through their pieces), with the
 * transmittance unchanged (optical depth and alpha equal to `exact`'s exactly). With nine
 * directional lights and an ambient one the lattice holds eight and the ninth and the ambient one
 * are evaluated at every node: the sum of the closed forms, plus a E_amb (1 - e^-tau) for the
 * ambient light, to 1e-4. */
static void scatter_step_slab_exact(void **state)
{
    (void)state;
    const double sigma = 0.02, a = 0.8, z0 = 10.0, z1 = 110.0, len = z1 - z0;
    for (int level = 0; level <= 2; level += 2) {
        haze_tree *t = slab_tree(level, 256);
        const double xy = level == 2 ? 100.5 : 15.5;
        const haze_ray ray = {{xy, xy, z0}, {0.0, 0.0, 1.0}};
        haze_light lights[10];
        double want_all = 0.0;
        for (int i = 0; i < 10; ++i) {
            const double E = 0.5 + 0.25 * i;
            const bool toward = i % 2 == 1, ambient = i == 4;
            lights[i] = (haze_light){ambient ? HAZE_LIGHT_AMBIENT : HAZE_LIGHT_DIRECTIONAL,
                                     {0, 0, toward ? -1 : 1},
                                     {0, 0, 0},
                                     {E, E, E},
                                     0,
                                     0};
            want_all += ambient ? a * E * -expm1(-sigma * len)
                                : slab_closed_form(toward, a, sigma, E, z0, len, 255.0);
        }
        haze_volume vol = slab_volume(t, &lights[0], sigma, a);
        const haze_integrate_options oe = fields_options(HAZE_ESTIMATOR_EXACT);
        for (int n = 1; n <= 10; n += 9) {
            vol.lights = lights;
            vol.light_count = n;
            const double want =
                n == 1 ? slab_closed_form(false, a, sigma, 0.5, z0, len, 255.0) : want_all;
            haze_ray_result ex;
            haze_integrate_ray(&vol, &oe, &ray, 0.0, len, 0.5, &ex, NULL);
            const double spacing[2] = {2.0, 0.7};
            for (int s = 0; s < 2; ++s) {
                haze_integrate_options o = oe;
                o.scatter_step_voxels = spacing[s];
                for (int j = 0; j < 3; ++j) {
                    const double u = 0.1 + 0.4 * j;
                    haze_ray_result res;
                    haze_counters cs, ce;
                    memset(&cs, 0, sizeof cs);
                    memset(&ce, 0, sizeof ce);
                    haze_integrate_ray(&vol, &o, &ray, 0.0, len, u, &res, &cs);
                    haze_integrate_ray(&vol, &oe, &ray, 0.0, len, u, &ex, &ce);
                    assert_rel(res.rgb[0], want, 1e-4, 0.0);
                    assert_true(res.optical_depth[0] == ex.optical_depth[0]);
                    assert_true(res.alpha == ex.alpha);
                    /* The lattice traces fewer shadow rays than the nodes would. */
                    assert_true(cs.shadow_samples < ce.shadow_samples);
                }
            }
        }
        haze_tree_destroy(t);
    }
}

/* On a field whose shadows are not linear along the ray (a Gaussian blob under an oblique light,
 * oblique rays) the scatter step's error against `reference` falls as the spacing squared (linear
 * interpolation of the shadow depth; the quadrature pieces end at lattice points, so its kinks
 * leave no floor, and the adaptive spacing scales with ds): the log-log slope over spacings 4, 2,
 * 1, 0.5 voxels is at least 1.7 (1.87 to 1.93 measured), every error is below 2% of the radiance
 * and the finest below 5e-4. Alpha is exact's at every spacing. */
static void scatter_step_converges(void **state)
{
    (void)state;
    const blob_ctx blob = {{40.0, 40.0, 40.0}, 64.0};
    const int32_t lo[3] = {0, 0, 0}, hi[3] = {79, 79, 79};
    haze_tree *t = fields_leaf_tree(lo, hi, blob_fn, &blob, NULL, true);
    haze_light sun = {HAZE_LIGHT_DIRECTIONAL, {0.3, -0.8, 0.5}, {0, 0, 0}, {2.0, 2.0, 2.0}, 0, 0};
    fields_unit(sun.direction);
    haze_volume vol = fields_volume(t, HAZE_MODEL_SINGLE_SCATTER, 0.08);
    for (int c = 0; c < 3; ++c) {
        vol.material.emission[c] = 0.0f;
        vol.material.albedo[c] = 0.9f;
    }
    vol.lights = &sun;
    vol.light_count = 1;
    const haze_ray rays[3] = {{{-5.0, 3.3, 7.1}, {0.8, 0.5, 0.6}},
                              {{90.0, 80.0, 3.0}, {-0.7, -0.6, 0.5}},
                              {{40.3, -10.0, 38.8}, {0.05, 1.0, 0.02}}};
    haze_integrate_options orf = fields_options(HAZE_ESTIMATOR_REFERENCE);
    orf.reference_subdivisions = 4;
    const haze_integrate_options oe = fields_options(HAZE_ESTIMATOR_EXACT);
    for (int r = 0; r < 3; ++r) {
        haze_ray ray = rays[r];
        fields_unit(ray.dir);
        haze_ray_result ref, ex;
        haze_integrate_ray(&vol, &orf, &ray, 0.0, 300.0, 0.5, &ref, NULL);
        haze_integrate_ray(&vol, &oe, &ray, 0.0, 300.0, 0.5, &ex, NULL);
        assert_true((double)ref.rgb[0] > 0.01);
        const double steps[4] = {4.0, 2.0, 1.0, 0.5};
        double err[4];
        for (int s = 0; s < 4; ++s) {
            haze_integrate_options o = oe;
            o.scatter_step_voxels = steps[s];
            haze_ray_result res;
            haze_integrate_ray(&vol, &o, &ray, 0.0, 300.0, 0.5, &res, NULL);
            err[s] = fabs((double)res.rgb[0] - (double)ref.rgb[0]) / (double)ref.rgb[0];
            assert_true(err[s] < 0.02);
            assert_true(res.alpha == ex.alpha);
        }
        assert_true(err[3] < 5e-4);
        const double slope = loglog_slope(steps, err);
        print_message("scatter step, ray %d: relative errors %.2e %.2e %.2e %.2e at 4 2 1 0.5 "
                      "voxels: slope %.2f\n",
                      r, err[0], err[1], err[2], err[3], slope);
        assert_true(slope >= 1.7);
    }
    haze_tree_destroy(t);
}

/* The slab of leaves [0, 32)^2 x [0, 128) lit along its normal, shadows from a light cache built
 * by haze_light_cache_build at factors 1 and 2: within 1e-2 of the closed form (the cached
 * optical depth is linear in z inside the plateau, so trilinear lookups are nearly exact), with no
 * shadow samples while rendering and one cache lookup per shading point. */
static void light_cache_slab(void **state)
{
    (void)state;
    const double sigma = 0.02, E = 3.0, a = 0.8, z0 = 10.0, len = 100.0;
    haze_tree *t = slab_tree(0, 128);
    for (int toward = 0; toward <= 1; ++toward) {
        const haze_light sun = {
            HAZE_LIGHT_DIRECTIONAL, {0, 0, toward ? -1 : 1}, {0, 0, 0}, {E, E, E}, 0, 0};
        haze_volume vol = slab_volume(t, &sun, sigma, a);
        const double want = slab_closed_form(toward, a, sigma, E, z0, len, 127.0);
        for (int factor = 1; factor <= 2; ++factor) {
            const haze_integrate_options build = fields_options(HAZE_ESTIMATOR_EXACT);
            haze_light_cache *cache = NULL;
            haze_light_cache_info info;
            assert_int_equal(
                haze_light_cache_build(&vol, 0, &build, factor, 0, NULL, &cache, NULL, &info, NULL),
                HAZE_OK);
            assert_int_equal(info.factor, factor);
            const haze_light_cache *caches[1] = {cache};
            vol.light_cache = caches;
            for (int e = 0; e < 2; ++e) {
                haze_integrate_options o =
                    fields_options(e == 0 ? HAZE_ESTIMATOR_MARCH : HAZE_ESTIMATOR_EXACT);
                o.step_voxels = 0.5;
                const haze_ray ray = {{15.5, 15.5, z0}, {0.0, 0.0, 1.0}};
                haze_counters c;
                memset(&c, 0, sizeof c);
                haze_ray_result res;
                haze_integrate_ray(&vol, &o, &ray, 0.0, len, 0.5, &res, &c);
                const double err = fabs((double)res.rgb[0] - want) / want;
                print_message("light cache factor %d, %s, light %s: relative error %.2e\n", factor,
                              haze_estimator_name(o.estimator), toward ? "toward eye" : "behind",
                              err);
                assert_true(err <= 1e-2);
                assert_int_equal(c.shadow_samples, 0);
                assert_true(c.light_cache_lookups > 0);
            }
            /* Through haze_render with the caller's cache: no shadow rays at all. */
            haze_camera_desc d = HAZE_CAMERA_DESC_DEFAULT;
            d.projection = HAZE_PROJECTION_ORTHOGRAPHIC;
            d.eye[0] = d.lookat[0] = 15.5;
            d.eye[1] = d.lookat[1] = 15.5;
            d.eye[2] = -20.0;
            d.lookat[2] = 100.0;
            d.ortho_width = 8.0;
            d.width = d.height = 4;
            haze_camera cam;
            assert_int_equal(haze_camera_init(&cam, &d, NULL), HAZE_OK);
            const char *names[] = {"R", "G", "B", "A", "Z"};
            haze_image *img = NULL;
            assert_int_equal(haze_image_create(4, 4, 5, names, &img, NULL), HAZE_OK);
            haze_render_options ro = HAZE_RENDER_OPTIONS_DEFAULT;
            ro.integrate = fields_options(HAZE_ESTIMATOR_EXACT);
            ro.shadows = HAZE_SHADOWS_CACHED;
            haze_counters rc;
            assert_int_equal(haze_render(&vol, &cam, &ro, NULL, img, &rc, NULL, NULL, NULL),
                             HAZE_OK);
            assert_int_equal(rc.shadow_samples, 0);
            assert_true(rc.light_cache_lookups > 0);
            assert_true(haze_image_channel(img, "R")[5] > 0.0f);
            haze_image_destroy(img);
            vol.light_cache = NULL;
            haze_light_cache_destroy(cache);
        }
    }
    haze_tree_destroy(t);
}

/* ---- Compositing and traversal -------------------------------------------------------------- */

/* Back-to-front compositing of march gives front-to-back's color and alpha to 1e-12 relative,
 * on random trees, with emission and with single scattering (a sun, a point light and ambient). */
static void back_to_front_equals_front_to_back(void **state)
{
    (void)state;
    trees_seed(105);
    ref_model model;
    haze_tree *t = random_tree(&model, NULL, 250, 60);
    const haze_light lights[3] = {
        {HAZE_LIGHT_DIRECTIONAL, {0.6, -0.8, 0.0}, {0, 0, 0}, {2, 2, 2}, 0, 0},
        {HAZE_LIGHT_POINT, {0, 0, 0}, {50, 80, -30}, {4e4, 3e4, 2e4}, 0, 0},
        {HAZE_LIGHT_AMBIENT, {0, 0, 0}, {0, 0, 0}, {0.1, 0.2, 0.3}, 0, 0}};
    int compared = 0;
    for (int model_i = 0; model_i < 2; ++model_i) {
        haze_volume vol = fields_volume(
            t, model_i == 0 ? HAZE_MODEL_EMISSION_ABSORPTION : HAZE_MODEL_SINGLE_SCATTER, 0.03);
        vol.material.emission[1] = 0.3f;
        vol.material.absorption[2] = 0.5f;
        vol.material.phase_g = 0.3f;
        if (model_i == 1) {
            vol.lights = lights;
            vol.light_count = 3;
        }
        for (int r = 0; r < (model_i == 0 ? 400 : 60); ++r) {
            haze_ray ray;
            if (!rays_toward_data(&model, &ray, r))
                continue;
            haze_integrate_options o = HAZE_INTEGRATE_OPTIONS_DEFAULT;
            o.step_voxels = 0.7;
            haze_ray_result f, b;
            haze_integrate_ray(&vol, &o, &ray, 0.0, 3000.0, 0.3, &f, NULL);
            o.compositing = HAZE_COMPOSITE_BACK_TO_FRONT;
            haze_integrate_ray(&vol, &o, &ray, 0.0, 3000.0, 0.3, &b, NULL);
            assert_rel(b.alpha, f.alpha, 1e-12, 0.0);
            for (int c = 0; c < 3; ++c) {
                assert_rel(b.rgb[c], f.rgb[c], 1e-12, 0.0);
                assert_rel(b.optical_depth[c], f.optical_depth[c], 1e-12, 0.0);
            }
            compared += f.rgb[0] > 0.0f;
        }
    }
    assert_true(compared > 50);
    haze_tree_destroy(t);
    free(model.items);
}

/* Sparse and dense traversal agree for exact and reference (both integrate every cell's cubic
 * exactly; sparse does tiles in closed form): optical depth to 1e-9 relative, color and alpha to
 * float rounding (2e-6). Ratio is not meant to agree seed for seed (dense draws with the global
 * majorant, integrator.h), so it is only compared in expectation, by ratio_is_unbiased. */
static void sparse_equals_dense_exact(void **state)
{
    (void)state;
    trees_seed(106);
    ref_model model;
    haze_tree *t = random_tree(&model, NULL, 300, 80);
    haze_volume vol = fields_volume(t, HAZE_MODEL_EMISSION_ABSORPTION, 0.03);
    vol.material.emission[0] = 2.0f;
    int compared = 0;
    for (int r = 0; r < 400; ++r) {
        haze_ray ray;
        if (!rays_toward_data(&model, &ray, r))
            continue;
        for (int e = 1; e <= 3; e += 2) {
            haze_integrate_options o = fields_options(all_estimators[e]);
            o.t_min = r % 2 ? 0.0 : 1e-4;
            haze_ray_result s, d;
            haze_integrate_ray(&vol, &o, &ray, 0.0, 2500.0, 0.5, &s, NULL);
            o.traversal = HAZE_TRAVERSAL_DENSE;
            haze_integrate_ray(&vol, &o, &ray, 0.0, 2500.0, 0.5, &d, NULL);
            /* With early termination on, sparse stops after a whole tile and dense after the
             * first cell past t_min: both are within t_min (times E/A for color) of the end. */
            const double slack = o.t_min * 2.0;
            if (o.t_min == 0.0)
                for (int c = 0; c < 3; ++c)
                    assert_rel(s.optical_depth[c], d.optical_depth[c], 1e-9, 1e-12);
            assert_rel(s.alpha, d.alpha, 2e-6, 1e-9 + slack);
            for (int c = 0; c < 3; ++c)
                assert_rel(s.rgb[c], d.rgb[c], 2e-6, 1e-9 + slack);
            compared += d.alpha > 0.01f;
        }
    }
    assert_true(compared > 100);
    haze_tree_destroy(t);
    free(model.items);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(box_and_sphere_exact),
        cmocka_unit_test(linear_ramp_exact),
        cmocka_unit_test(trilinear_cells_exact),
        cmocka_unit_test(exact_shadow_cells_match_general),
        cmocka_unit_test(single_scatter_slab_exact_reference),
        cmocka_unit_test(scatter_step_slab_exact),
        cmocka_unit_test(scatter_step_converges),
        cmocka_unit_test(emission_absorption_slab),
        cmocka_unit_test(color_grid_tints_emission_and_albedo),
        cmocka_unit_test(march_converges_second_order),
        cmocka_unit_test(march_clipped_last_interval),
        cmocka_unit_test(ratio_is_unbiased),
        cmocka_unit_test(shadow_roulette_is_unbiased),
        cmocka_unit_test(shadow_roulette_only_where_meant),
        cmocka_unit_test(light_cache_slab),
        cmocka_unit_test(back_to_front_equals_front_to_back),
        cmocka_unit_test(sparse_equals_dense_exact),
    };
    return cmocka_run_group_tests_name("estimators", tests, NULL, NULL);
}
