/* Isosurface hits against the trilinear field evaluated by its definition. A reference evaluator
 * (8 corners through haze_tree_value, lerped in long double) is sampled densely along each ray;
 * the first sign change is refined by bisection. haze_surface_intersect must agree with it to
 * 1e-4 voxel, its hit must lie on the field's surface, and its normal must be the field's gradient
 * (central differences inside the hit's cell) within 0.1 degree. The level sets are sphere SDFs
 * built like OpenVDB's: a narrow band of leaves, interior 8^3 tiles, background = half width. */
#include "support/unit.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "haze/integrator.h"
#include "haze/surface.h"
#include "haze/tree.h"
#include "support/fields.h"
#include "support/trees.h"

/* ---- Level sets ------------------------------------------------------------------------------ */

/* ---- The reference field --------------------------------------------------------------------- */

static long double ref_field(const haze_tree *t, const double p[3])
{
    const double f[3] = {floor(p[0]), floor(p[1]), floor(p[2])};
    const int32_t i = (int32_t)f[0], j = (int32_t)f[1], k = (int32_t)f[2];
    const long double u = p[0] - f[0], v = p[1] - f[1], w = p[2] - f[2];
    long double sum = 0.0L;
    for (int n = 0; n < 8; ++n) {
        const int dx = n >> 2, dy = (n >> 1) & 1, dz = n & 1;
        const long double wt = (dx ? u : 1.0L - u) * (dy ? v : 1.0L - v) * (dz ? w : 1.0L - w);
        sum += wt * (long double)haze_tree_value(t, i + dx, j + dy, k + dz);
    }
    return sum;
}

typedef struct iray {
    double o[3], d[3]; /* index space; t is world distance */
} iray;

static iray to_index(const haze_tree *t, const haze_ray *r)
{
    iray ir;
    for (int a = 0; a < 3; ++a) {
        const double *m = t->world_to_index[a];
        ir.o[a] = m[0] * r->origin[0] + m[1] * r->origin[1] + m[2] * r->origin[2] + m[3];
        ir.d[a] = m[0] * r->dir[0] + m[1] * r->dir[1] + m[2] * r->dir[2];
    }
    return ir;
}

static long double ref_along(const haze_tree *t, const iray *r, double s, double iso)
{
    const double p[3] = {r->o[0] + s * r->d[0], r->o[1] + s * r->d[1], r->o[2] + s * r->d[2]};
    return ref_field(t, p) - iso;
}

static double index_speed(const iray *r)
{
    return sqrt(r->d[0] * r->d[0] + r->d[1] * r->d[1] + r->d[2] * r->d[2]);
}

/* The first crossing by dense sampling (1/64 voxel) refined by bisection; negative when none. */
static double ref_first_hit(const haze_tree *t, const haze_ray *ray, double iso, double t0,
                            double t1)
{
    const iray r = to_index(t, ray);
    const double h = 1.0 / 64.0 / index_speed(&r);
    long double fa = ref_along(t, &r, t0, iso);
    if (fa == 0.0L)
        return t0;
    for (double a = t0; a < t1; a += h) {
        const double b = a + h < t1 ? a + h : t1;
        const long double fb = ref_along(t, &r, b, iso);
        if ((fa < 0) != (fb < 0) || fb == 0.0L) {
            double lo = a, hi = b;
            for (int i = 0; i < 80; ++i) {
                const double m = 0.5 * (lo + hi);
                if ((ref_along(t, &r, m, iso) < 0) == (fa < 0))
                    lo = m;
                else
                    hi = m;
            }
            return 0.5 * (lo + hi);
        }
        fa = fb;
    }
    return -1.0;
}

/* The field's world gradient at the index point p, by central differences in index space inside
 * the cell holding p (the trilinear gradient jumps across cell faces), mapped by M^T. */
static void ref_normal(const haze_tree *t, const double p[3], const double dir[3], double n[3])
{
    double gi[3];
    for (int a = 0; a < 3; ++a) {
        double c = p[a];
        const double f = floor(c);
        const double e = 1e-6;
        if (c - f < e)
            c = f + e;
        if (c - f > 1.0 - e)
            c = f + 1.0 - e;
        double q0[3] = {p[0], p[1], p[2]}, q1[3] = {p[0], p[1], p[2]};
        /* Keep the other coordinates in the same cell as the hit. */
        for (int b = 0; b < 3; ++b) {
            const double fb = floor(p[b]);
            if (p[b] - fb < e)
                q0[b] = q1[b] = fb + e;
            if (p[b] - fb > 1.0 - e)
                q0[b] = q1[b] = fb + 1.0 - e;
        }
        q0[a] = c - 0.5 * e;
        q1[a] = c + 0.5 * e;
        gi[a] = (double)((ref_field(t, q1) - ref_field(t, q0)) / (long double)e);
    }
    double len = 0.0;
    for (int c = 0; c < 3; ++c) {
        n[c] = t->world_to_index[0][c] * gi[0] + t->world_to_index[1][c] * gi[1] +
               t->world_to_index[2][c] * gi[2];
        len += n[c] * n[c];
    }
    len = sqrt(len);
    for (int c = 0; c < 3; ++c)
        n[c] = len > 0 ? n[c] / len : -dir[c];
}

static double angle_deg(const double a[3], const double b[3])
{
    const double c = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    const double x[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                         a[0] * b[1] - a[1] * b[0]};
    return atan2(sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]), c) * 180.0 / 3.14159265358979323846;
}

static void unit(double d[3])
{
    const double l = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    for (int a = 0; a < 3; ++a)
        d[a] /= l;
}

static double urand(void)
{
    return (double)rnd() / 2147483648.0;
}

typedef struct check_stats {
    int hits, misses;
    double max_err_vox, max_angle_deg, max_sphere_angle_deg;
} check_stats;

/* One ray against the reference: same hit or miss, hit within 1e-4 voxel, normal within 0.1
 * degree of the field's gradient; sp (may be NULL) is the analytic sphere for a looser check. */
static void check_ray(const haze_tree *t, double iso, const haze_ray *ray, double t0, double t1,
                      const sphere *sp, check_stats *cs, const char *what)
{
    haze_surface_hit hit;
    const bool h = haze_surface_intersect(t, iso, ray, t0, t1, &hit, NULL);
    const double ref = ref_first_hit(t, ray, iso, t0, t1);
    const iray r = to_index(t, ray);
    const double vox = index_speed(&r);
    if (ref < 0.0) {
        /* The reference may step over a chord shorter than its step; a haze hit must then still
         * be a point of the surface with no crossing before it. */
        if (h) {
            const long double f = ref_along(t, &r, hit.t, iso);
            if (!(fabsl(f) < 1e-4L))
                fail_msg("%s: haze hit at t %.17g (field %Lg) where the reference sees none", what,
                         hit.t, f);
        }
        cs->misses++;
        return;
    }
    if (!h)
        fail_msg("%s: the reference crosses at t %.17g, haze misses (origin %.17g %.17g %.17g dir "
                 "%.17g %.17g %.17g)",
                 what, ref, ray->origin[0], ray->origin[1], ray->origin[2], ray->dir[0],
                 ray->dir[1], ray->dir[2]);
    const double err = fabs(hit.t - ref) * vox;
    if (!(err <= 1e-4))
        fail_msg("%s: hit t %.17g, reference %.17g: %.3g voxels apart", what, hit.t, ref, err);
    double n[3];
    ref_normal(t, hit.index_pos, ray->dir, n);
    const double ang = angle_deg(n, hit.normal);
    if (!(ang <= 0.1))
        fail_msg("%s: normal off the field's gradient by %.4g degrees", what, ang);
    if (sp != NULL) {
        double sn[3];
        for (int a = 0; a < 3; ++a)
            sn[a] = hit.position[a] - sp->center[a];
        unit(sn);
        const double sa = angle_deg(sn, hit.normal);
        if (sa > cs->max_sphere_angle_deg)
            cs->max_sphere_angle_deg = sa;
    }
    if (err > cs->max_err_vox)
        cs->max_err_vox = err;
    if (ang > cs->max_angle_deg)
        cs->max_angle_deg = ang;
    cs->hits++;
}

/* Rays from a shell around the sphere toward random points near it (hits, misses, grazing). */
static void random_rays(const haze_tree *t, const sphere *s, double voxel, int count,
                        check_stats *cs, const char *what)
{
    for (int i = 0; i < count; ++i) {
        double o[3], target[3];
        for (int a = 0; a < 3; ++a) {
            o[a] = urand() - 0.5;
            target[a] = s->center[a] + (urand() - 0.5) * 2.4 * s->radius;
        }
        unit(o);
        haze_ray ray;
        for (int a = 0; a < 3; ++a) {
            ray.origin[a] = s->center[a] + o[a] * (s->radius + 8.0 * voxel);
            ray.dir[a] = target[a] - ray.origin[a];
        }
        unit(ray.dir);
        check_ray(t, 0.0, &ray, 0.0, 4.0 * s->radius, s, cs, what);
    }
}

static void test_sphere_random_rays(void **state)
{
    (void)state;
    trees_seed(11);
    /* Centered on a lower-node corner so rays cross leaf and node borders and negative indices. */
    sphere s;
    haze_tree *t = sphere_at_node_corner(&s);
    check_stats cs = {0};
    random_rays(t, &s, 1.0, 1500, &cs, "sphere");
    assert_true(cs.hits > 500 && cs.misses > 100);
    /* The reconstructed sphere's normals lean off the analytic ones by the trilinear error,
     * about 0.5 / radius radians: a sanity bound, not the accuracy claim. */
    assert_true(cs.max_sphere_angle_deg < 3.0);
    print_message("sphere: %d hits, %d misses, max error %.3g voxel, normal %.3g deg (analytic "
                  "%.3g deg)\n",
                  cs.hits, cs.misses, cs.max_err_vox, cs.max_angle_deg, cs.max_sphere_angle_deg);
    haze_tree_destroy(t);
}

/* The index against brute force over the cells around the data of a tree built over [lo, hi]:
 * every cell whose 8 corners straddle the isovalue lies in an 8^3 block, a 2^3 block and a 32^3
 * superblock the index says straddle, and inside its box; every block the index calls one-sided
 * has all its cells' corners on that side. Two isovalues (the
 * second makes tiles and background straddle nothing). */
static void check_index_cells(const haze_tree *t, double iso, const int32_t lo[3],
                              const int32_t hi[3])
{
    haze_surface_index *ix = NULL;
    assert_int_equal(haze_surface_index_build(t, iso, NULL, &ix, NULL), HAZE_OK);
    haze_accessor acc;
    haze_accessor_init(&acc, t);
    int crossing = 0;
    /* Outside [lo - 16, hi + 16] the field is the background. */
    for (int64_t x = lo[0] - 16; x <= hi[0] + 16; ++x)
        for (int64_t y = lo[1] - 16; y <= hi[1] + 16; ++y)
            for (int64_t z = lo[2] - 16; z <= hi[2] + 16; ++z) {
                float vlo = INFINITY, vhi = -INFINITY;
                for (int n = 0; n < 8; ++n) {
                    const float v =
                        haze_accessor_value(&acc, (int32_t)(x + (n >> 2)),
                                            (int32_t)(y + ((n >> 1) & 1)), (int32_t)(z + (n & 1)));
                    vlo = fminf(vlo, v);
                    vhi = fmaxf(vhi, v);
                }
                const int side = (double)vlo > iso ? 1 : ((double)vhi < iso ? -1 : 0);
                const haze_probe p = haze_accessor_probe(&acc, (int32_t)x, (int32_t)y, (int32_t)z);
                if (side == 0) {
                    crossing++;
                    assert_true(x >= ix->box_min[0] && x + 1 <= ix->box_max[0]);
                    assert_true(y >= ix->box_min[1] && y + 1 <= ix->box_max[1]);
                    assert_true(z >= ix->box_min[2] && z + 1 <= ix->box_max[2]);
                }
                if (p.lower == NULL)
                    continue;
                const uint32_t li = (uint32_t)(p.lower - t->lowers);
                const uint32_t n = haze_lower_offset((int32_t)x, (int32_t)y, (int32_t)z);
                const haze_surface_lower_bits *lb = &ix->lowers[li];
                const bool block = haze_mask_on(lb->straddle, n);
                const bool super = lb->super_straddle >> haze_super_offset(x, y, z) & 1u;
                if (side == 0) {
                    assert_true(block && super);
                    if (p.leaf != NULL) {
                        const uint32_t pi = haze_surface_pair_offset(x, y, z);
                        assert_true(ix->leaves[p.leaf - t->leaves].straddle >> pi & 1u);
                    }
                } else if (!block) {
                    assert_int_equal(haze_mask_on(lb->above, n) ? 1 : -1, side);
                }
            }
    assert_true(crossing > 0);
    assert_int_equal(ix->outside_side, (double)t->background > iso ? 1 : -1);
    haze_surface_index_destroy(ix);
}

static void test_index_against_cells(void **state)
{
    (void)state;
    /* Across a lower-node corner at the origin, so blocks read neighbors in other nodes. */
    const sphere s = {{0.4, -0.3, 0.2}, 14.0};
    const int32_t lo[3] = {-20, -20, -20}, hi[3] = {20, 20, 20};
    haze_tree *t = sphere_level_set(&s, lo, hi, 3.0, NULL);
    check_index_cells(t, 0.0, lo, hi);
    check_index_cells(t, 1.7, lo, hi);
    haze_tree_destroy(t);
}

/* The occlusion query says "a crossing" exactly when the nearest-hit query finds one, over the
 * whole ray and over a segment that stops short of the hit or just after it. */
static void test_occluded_matches_hit(void **state)
{
    (void)state;
    trees_seed(5);
    sphere s;
    haze_tree *t = sphere_at_node_corner(&s);
    haze_surface_index *ix = NULL;
    assert_int_equal(haze_surface_index_build(t, 0.0, NULL, &ix, NULL), HAZE_OK);
    int hits = 0, misses = 0;
    for (int i = 0; i < 2000; ++i) {
        double o[3], target[3];
        for (int a = 0; a < 3; ++a) {
            o[a] = urand() - 0.5;
            target[a] = s.center[a] + (urand() - 0.5) * 2.4 * s.radius;
        }
        unit(o);
        haze_ray ray;
        for (int a = 0; a < 3; ++a) {
            ray.origin[a] = s.center[a] + o[a] * (s.radius + 8.0);
            ray.dir[a] = target[a] - ray.origin[a];
        }
        unit(ray.dir);
        haze_surface_hit hit;
        const bool h = haze_surface_index_intersect(ix, &ray, 0.0, 80.0, &hit, NULL);
        assert_int_equal(haze_surface_occluded(ix, &ray, 0.0, 80.0, NULL), h);
        if (h) {
            hits++;
            assert_false(haze_surface_occluded(ix, &ray, 0.0, hit.t - 1e-3, NULL));
            assert_true(haze_surface_occluded(ix, &ray, 0.0, hit.t + 1e-3, NULL));
        } else {
            misses++;
        }
    }
    assert_true(hits > 500 && misses > 100);
    haze_surface_index_destroy(ix);
    haze_tree_destroy(t);
}

/* Rotated, non-uniformly scaled, translated far from the world origin, and far in index space. */
static void test_sphere_transformed_far(void **state)
{
    (void)state;
    trees_seed(12);
    const double sc[3] = {0.5, 1.3, 0.8};
    const double ax = 0.4, ay = -0.7, az = 1.1;
    double R[3][3];
    {
        const double cx = cos(ax), sx = sin(ax), cy = cos(ay), sy = sin(ay), cz = cos(az),
                     sz = sin(az);
        const double Rx[3][3] = {{1, 0, 0}, {0, cx, -sx}, {0, sx, cx}};
        const double Ry[3][3] = {{cy, 0, sy}, {0, 1, 0}, {-sy, 0, cy}};
        const double Rz[3][3] = {{cz, -sz, 0}, {sz, cz, 0}, {0, 0, 1}};
        double T[3][3];
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) {
                T[i][j] = 0;
                for (int k = 0; k < 3; ++k)
                    T[i][j] += Ry[i][k] * Rx[k][j];
            }
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) {
                R[i][j] = 0;
                for (int k = 0; k < 3; ++k)
                    R[i][j] += Rz[i][k] * T[k][j];
            }
    }
    const int32_t ic[3] = {250000, -180000, 90000}; /* the sphere's center in index space */
    const double world_center[3] = {1.0e4, -2.0e4, 3.0e3};
    double m[4][4];
    affine_placed((const double(*)[3])R, sc, ic, world_center, m);
    const sphere s = {{world_center[0], world_center[1], world_center[2]}, 12.0};
    /* In index units the sphere spans radius / 0.5 = 24 voxels along x. */
    const int32_t lo[3] = {ic[0] - 32, ic[1] - 16, ic[2] - 20};
    const int32_t hi[3] = {ic[0] + 32, ic[1] + 16, ic[2] + 20};
    haze_tree *t = sphere_level_set(&s, lo, hi, 1.5, (const double(*)[4])m);
    check_stats cs = {0};
    random_rays(t, &s, 1.3, 800, &cs, "transformed sphere");
    assert_true(cs.hits > 300 && cs.misses > 50);
    print_message("transformed sphere: %d hits, %d misses, max error %.3g voxel, normal %.3g deg\n",
                  cs.hits, cs.misses, cs.max_err_vox, cs.max_angle_deg);
    haze_tree_destroy(t);
}

/* Axis-parallel rays along cell faces and edges (integer coordinates) and through cell interiors,
 * both ways on each axis, and rays that start inside the sphere (the first crossing is the exit).
 */
static void test_axis_parallel_and_inside(void **state)
{
    (void)state;
    const sphere s = {{0.0, 0.0, 0.0}, 13.5};
    const int32_t lo[3] = {-20, -20, -20}, hi[3] = {20, 20, 20};
    haze_tree *t = sphere_level_set(&s, lo, hi, 3.0, NULL);
    check_stats cs = {0};
    const double offsets[] = {0.0, 1.0, 0.5, -3.0, 7.25, 12.0};
    for (int ax = 0; ax < 3; ++ax)
        for (int sg = -1; sg <= 1; sg += 2)
            for (size_t i = 0; i < sizeof offsets / sizeof *offsets; ++i)
                for (size_t j = 0; j < sizeof offsets / sizeof *offsets; ++j) {
                    haze_ray ray = {{0, 0, 0}, {0, 0, 0}};
                    ray.origin[ax] = -sg * 30.0;
                    ray.origin[(ax + 1) % 3] = offsets[i];
                    ray.origin[(ax + 2) % 3] = offsets[j];
                    ray.dir[ax] = sg;
                    check_ray(t, 0.0, &ray, 0.0, 60.0, &s, &cs, "axis-parallel");
                    /* The same line from inside: from the center plane outward. */
                    ray.origin[ax] = 0.0;
                    haze_surface_hit hit;
                    const bool h = haze_surface_intersect(t, 0.0, &ray, 0.0, 60.0, &hit, NULL);
                    const double r2 = offsets[i] * offsets[i] + offsets[j] * offsets[j];
                    if (r2 < 10.0 * 10.0) {
                        assert_true(h);
                        assert_false(hit.entering);
                        /* The exit is on the far side, where the chord's end is. */
                        assert_close(hit.t, sqrt(s.radius * s.radius - r2), 0.05);
                    }
                    check_ray(t, 0.0, &ray, 0.0, 60.0, &s, &cs, "from inside");
                }
    print_message("axis-parallel: %d hits, %d misses, max error %.3g voxel\n", cs.hits, cs.misses,
                  cs.max_err_vox);
    assert_true(cs.hits > 100);
    haze_tree_destroy(t);
}

/* Rays tangent to the reconstructed sphere: slide a ray sideways until it loses the surface; the
 * last hit is a grazing chord far below a voxel, and both sides agree with the reference. */
static void test_grazing(void **state)
{
    (void)state;
    const sphere s = {{0.3, 0.2, 0.1}, 10.0};
    const int32_t lo[3] = {-16, -16, -16}, hi[3] = {16, 16, 16};
    haze_tree *t = sphere_level_set(&s, lo, hi, 3.0, NULL);
    check_stats cs = {0};
    for (int k = 0; k < 24; ++k) {
        const double th = 0.37 + k * 0.26;
        double dir[3] = {cos(th), sin(th), 0.05 * k - 0.6};
        unit(dir);
        double side[3] = {-dir[1], dir[0], 0.0};
        unit(side);
        /* Bisect the sideways offset between hitting and missing. */
        double in = 0.0, out = 2.0 * s.radius;
        for (int i = 0; i < 60; ++i) {
            const double m = 0.5 * (in + out);
            haze_ray ray;
            for (int a = 0; a < 3; ++a) {
                ray.origin[a] = s.center[a] + side[a] * m - dir[a] * 30.0;
                ray.dir[a] = dir[a];
            }
            haze_surface_hit hit;
            if (haze_surface_intersect(t, 0.0, &ray, 0.0, 60.0, &hit, NULL))
                in = m;
            else
                out = m;
        }
        assert_true(out - in < 1e-9);
        haze_ray ray;
        for (int a = 0; a < 3; ++a) {
            ray.origin[a] = s.center[a] + side[a] * in - dir[a] * 30.0;
            ray.dir[a] = dir[a];
        }
        haze_surface_hit hit;
        assert_true(haze_surface_intersect(t, 0.0, &ray, 0.0, 60.0, &hit, NULL));
        /* The grazing hit is a point of the surface, with the field's gradient nearly across the
         * ray (exactly across it inside a cell; the trilinear gradient kinks on cell faces). */
        const iray r = to_index(t, &ray);
        assert_true(fabsl(ref_along(t, &r, hit.t, 0.0)) < 1e-6L);
        const double cosang =
            fabs(hit.normal[0] * dir[0] + hit.normal[1] * dir[1] + hit.normal[2] * dir[2]);
        if (!(cosang < 0.1))
            fail_msg("grazing %d: |n.d| = %g", k, cosang);
        /* Slightly further in, the chord is 1e-3 voxel or more: the reference sees it too. */
        for (int a = 0; a < 3; ++a)
            ray.origin[a] = s.center[a] + side[a] * (in - 1e-4) - dir[a] * 30.0;
        check_ray(t, 0.0, &ray, 0.0, 60.0, &s, &cs, "grazing");
    }
    haze_tree_destroy(t);
}

/* A tree holding the 8 corners f of cell (0,0,0) (the rest of the leaf repeats the nearest
 * corner), for single-cell fields. */
static haze_tree *cell_tree(const double f[8])
{
    haze_tree_builder *b = NULL;
    assert_int_equal(haze_tree_builder_create(1.0f, &b, NULL), HAZE_OK);
    const int32_t o[3] = {0, 0, 0};
    uint32_t li;
    assert_int_equal(haze_tree_builder_add_leaf(b, o, &li, NULL), HAZE_OK);
    haze_leaf *leaf = haze_tree_builder_leaf(b, li);
    for (int n = 0; n < 512; ++n) {
        const int x = (n >> 6) > 0, y = ((n >> 3) & 7) > 0, z = (n & 7) > 0;
        leaf->values[n] = (float)f[x * 4 + y * 2 + z];
    }
    haze_tree *t = NULL;
    assert_int_equal(haze_tree_builder_finish(b, NULL, &t, NULL), HAZE_OK);
    return t;
}

/* f = (x - a)(y - b)(z - c) is trilinear; along the diagonal it is the cubic (s-a)(s-b)(s-c):
 * three crossings in one cell, the first found, from the corner and from inside. */
static void test_first_of_three_crossings(void **state)
{
    (void)state;
    const double a = 0.2, bb = 0.5, c = 0.8;
    double f[8];
    for (int n = 0; n < 8; ++n)
        f[n] = ((n >> 2) - a) * (((n >> 1) & 1) - bb) * ((n & 1) - c);
    haze_tree *t = cell_tree(f);
    const double k = 1.0 / sqrt(3.0);
    haze_ray ray = {{0, 0, 0}, {k, k, k}};
    haze_surface_hit hit;
    const double len = sqrt(3.0); /* the diagonal: t in world units */
    assert_true(haze_surface_intersect(t, 0.0, &ray, 0.0, len, &hit, NULL));
    assert_close(hit.t, a * len, 1e-12);
    /* From inside the cell, past the first root: the second. */
    assert_true(haze_surface_intersect(t, 0.0, &ray, 0.3 * len, len, &hit, NULL));
    assert_close(hit.t, bb * len, 1e-12);
    assert_true(haze_surface_intersect(t, 0.0, &ray, 0.6 * len, len, &hit, NULL));
    assert_close(hit.t, c * len, 1e-12);
    assert_false(haze_surface_intersect(t, 0.0, &ray, 0.85 * len, 0.99 * len, &hit, NULL));
    haze_tree_destroy(t);
}

/* f = e + (x - 1/2)(1/2 - y) along x = s, y = 1 - s is e + (s - 1/2)^2: positive at both ends of
 * the cell, dipping to e in the middle. A crossing no end-point test sees. */
static void test_dip_inside_one_cell(void **state)
{
    (void)state;
    const double es[] = {-1e-4, -1e-8, 1e-8};
    for (size_t i = 0; i < sizeof es / sizeof *es; ++i) {
        const double e = es[i];
        double f[8];
        for (int n = 0; n < 8; ++n)
            f[n] = e + ((n >> 2) - 0.5) * (0.5 - ((n >> 1) & 1));
        /* Floats hold e + 1/4 and e - 1/4 only to 2^-25: the field is that of the rounded corners,
         * whose dip is e' = mean of the four corners' offsets. */
        float fr[8];
        for (int n = 0; n < 8; ++n)
            fr[n] = (float)f[n];
        const double e_r = 0.25 * ((double)fr[0] + (double)fr[2] + (double)fr[4] + (double)fr[6]);
        haze_tree *t = cell_tree(f);
        const double k = 1.0 / sqrt(2.0);
        haze_ray ray = {{0.0, 1.0, 0.5}, {k, -k, 0.0}};
        haze_surface_hit hit;
        const bool h = haze_surface_intersect(t, 0.0, &ray, 0.0, sqrt(2.0), &hit, NULL);
        if (e_r < 0.0) {
            assert_true(h);
            assert_close(hit.t, (0.5 - sqrt(-e_r)) * sqrt(2.0), 1e-9);
        } else {
            assert_false(h);
        }
        haze_tree_destroy(t);
    }
}

static void test_cubic_roots(void **state)
{
    (void)state;
    /* (s - 0.2)(s - 0.5)(s - 0.8) = s^3 - 1.5 s^2 + 0.66 s - 0.08 */
    const double three[4] = {-0.08, 0.66, -1.5, 1.0};
    assert_close(haze_cubic_first_root(three, 1.0), 0.2, 1e-14);
    assert_close(haze_cubic_first_root(three, 0.1), -1.0, 0.0);
    /* A double root: it touches zero at its extremum. */
    const double touch[4] = {0.25, -1.0, 1.0, 0.0};
    assert_close(haze_cubic_first_root(touch, 1.0), 0.5, 1e-7);
    /* Linear and constant. */
    const double lin[4] = {-1.0, 4.0, 0.0, 0.0};
    assert_close(haze_cubic_first_root(lin, 1.0), 0.25, 1e-15);
    const double flat[4] = {1.0, 0.0, 0.0, 0.0};
    assert_true(haze_cubic_first_root(flat, 1.0) < 0.0);
}

/* Axis-aligned slab z = 0.5 (trilinear reproduces it exactly) hit at a grazing slope. */
static void test_plane_grazing(void **state)
{
    (void)state;
    haze_tree_builder *b = NULL;
    assert_int_equal(haze_tree_builder_create(3.0f, &b, NULL), HAZE_OK);
    for (int32_t x = -16; x < 48; x += 8)
        for (int32_t y = -8; y < 8; y += 8)
            for (int32_t z = -8; z < 8; z += 8) {
                const int32_t o[3] = {x, y, z};
                uint32_t li;
                assert_int_equal(haze_tree_builder_add_leaf(b, o, &li, NULL), HAZE_OK);
                haze_leaf *leaf = haze_tree_builder_leaf(b, li);
                for (int n = 0; n < 512; ++n)
                    leaf->values[n] = (float)(z + (n & 7) - 0.5);
            }
    haze_tree *t = NULL;
    assert_int_equal(haze_tree_builder_finish(b, NULL, &t, NULL), HAZE_OK);
    const double slopes[] = {1e-2, 1e-4, 1e-6};
    for (size_t i = 0; i < 3; ++i) {
        double d[3] = {1.0, 0.3, slopes[i]};
        unit(d);
        haze_ray ray = {{-10.0, -2.0, 0.5 - 20.0 * d[2] / d[0]}, {d[0], d[1], d[2]}};
        haze_surface_hit hit;
        assert_true(haze_surface_intersect(t, 0.0, &ray, 0.0, 40.0, &hit, NULL));
        /* z(t) = z0 + t d_z = 0.5 at t = 20 / d_x (world = index here). */
        assert_close(hit.position[2], 0.5, 1e-9);
        assert_close(hit.t, 20.0 / d[0], 1e-6);
        assert_close(hit.normal[2], 1.0, 1e-12);
    }
    haze_tree_destroy(t);
}

/* ---- A sphere inside a uniform fog box: the closed form ------------------------------------- */

typedef struct fog_scene {
    haze_tree *sphere, *box;
    box_ctx box_field;
    haze_surface surface;
    haze_surface_index *index;
    haze_light light;
    haze_volume vol;
} fog_scene;

/* A sphere of radius 6 at the origin inside a box of density 1 over voxels [-16, 16)^3 (world =
 * index), the absorption model with sigma 0.05: the fog only attenuates, so every ray's result
 * is the transmittance of the trilinear field times what the surface sends. */
static void fog_scene_init(fog_scene *fs, haze_shader shader, int z_hi)
{
    const sphere s = {{0.0, 0.0, 0.0}, 6.0};
    const int32_t lo[3] = {-10, -10, -10}, hi[3] = {10, 10, 10};
    fs->sphere = sphere_level_set(&s, lo, hi, 3.0, NULL);
    const int32_t blo[3] = {-16, -16, -16}, bhi[3] = {16, 16, z_hi};
    fs->box = fields_box_tree(blo, bhi, 1.0f, 0, NULL);
    box_ctx bc = {{-16, -16, -16}, {16, 16, z_hi}, 1.0};
    fs->box_field = bc;
    haze_surface sf = {fs->sphere, 0.0, shader, {0.3, 0.6, 0.9}, {-6, -6, -6}, {6, 6, 6}, NULL};
    fs->surface = sf;
    assert_int_equal(haze_surface_index_build(fs->sphere, 0.0, NULL, &fs->index, NULL), HAZE_OK);
    fs->surface.index = fs->index;
    /* Light arriving from the camera's side, travelling +z, irradiance pi. */
    haze_light l = {HAZE_LIGHT_DIRECTIONAL,
                    {0, 0, 1},
                    {0, 0, 0},
                    {3.14159265358979323846, 3.14159265358979323846, 3.14159265358979323846},
                    0,
                    0};
    fs->light = l;
    fs->vol = fields_volume(fs->box, HAZE_MODEL_ABSORPTION, 0.05);
    fs->vol.surface = &fs->surface;
    fs->vol.lights = &fs->light;
    fs->vol.light_count = 1;
}

static void fog_scene_free(fog_scene *fs)
{
    haze_surface_index_destroy(fs->index);
    haze_tree_destroy(fs->sphere);
    haze_tree_destroy(fs->box);
}

/* Fog in front is composited over the surface; fog behind it changes nothing; a ray that misses
 * the sphere sees the whole box. */
static void test_sphere_in_fog_matte(void **state)
{
    (void)state;
    fog_scene fs, deep;
    fog_scene_init(&fs, HAZE_SHADER_MATTE, 16);
    fog_scene_init(&deep, HAZE_SHADER_MATTE, 40); /* more fog, all of it behind the sphere */
    const haze_integrate_options o = fields_options(HAZE_ESTIMATOR_EXACT);
    const haze_ray ray = {{0.3, 0.2, -40.0}, {0.0, 0.0, 1.0}};
    haze_ray_result r, rd;
    haze_integrate_ray(&fs.vol, &o, &ray, 0.0, HUGE_VAL, 0.5, &r, NULL);
    haze_integrate_ray(&deep.vol, &o, &ray, 0.0, HUGE_VAL, 0.5, &rd, NULL);
    assert_true(r.surface.found);
    const double th = r.surface.hit.t;
    const double T = exp(-fields_sigma_tau(fs.box, box_fn, &fs.box_field, &ray, 0.05, 0.0, th));
    for (int c = 0; c < 3; ++c) {
        assert_close(r.rgb[c], fs.surface.color[c] * T, 2e-6);
        assert_close(r.surface.rgb[c], fs.surface.color[c], 1e-7);
        assert_true(r.rgb[c] == rd.rgb[c]);
    }
    assert_close(r.alpha, 1.0, 0.0);
    assert_close(r.t_z, th, 1e-12); /* the fog in front stays below alpha 0.5: Z is the hit */
    /* Past the sphere's side: the whole box, nothing else. */
    const haze_ray miss = {{8.0, 0.2, -40.0}, {0.0, 0.0, 1.0}};
    haze_integrate_ray(&fs.vol, &o, &miss, 0.0, HUGE_VAL, 0.5, &r, NULL);
    assert_false(r.surface.found);
    const double Tm =
        exp(-fields_sigma_tau(fs.box, box_fn, &fs.box_field, &miss, 0.05, 0.0, 200.0));
    assert_close(r.transmittance[0], Tm, 1e-6);
    assert_close(r.rgb[0], 0.0, 0.0);
    fog_scene_free(&fs);
    fog_scene_free(&deep);
}

/* The fog shadows the surface: diffuse = color / pi * E * cos * T(shadow ray through the box),
 * seen through T(primary): both transmittances from the exact integral of the trilinear field. */
static void test_sphere_in_fog_diffuse_shadowed(void **state)
{
    (void)state;
    fog_scene fs;
    fog_scene_init(&fs, HAZE_SHADER_DIFFUSE, 16);
    const haze_integrate_options o = fields_options(HAZE_ESTIMATOR_EXACT);
    const haze_ray ray = {{1.1, -0.7, -40.0}, {0.0, 0.0, 1.0}};
    haze_ray_result r;
    haze_integrate_ray(&fs.vol, &o, &ray, 0.0, HUGE_VAL, 0.5, &r, NULL);
    assert_true(r.surface.found);
    const haze_surface_hit *h = &r.surface.hit;
    const double Tp = exp(-fields_sigma_tau(fs.box, box_fn, &fs.box_field, &ray, 0.05, 0.0, h->t));
    /* The shadow ray leaves 1e-3 voxel off the surface toward the light (-z). */
    const haze_ray sr = {{h->position[0] + 1e-3 * h->normal[0],
                          h->position[1] + 1e-3 * h->normal[1],
                          h->position[2] + 1e-3 * h->normal[2]},
                         {0.0, 0.0, -1.0}};
    const double Ts = exp(-fields_sigma_tau(fs.box, box_fn, &fs.box_field, &sr, 0.05, 0.0, 200.0));
    const double cosine = -h->normal[2];
    assert_true(cosine > 0.9);
    for (int c = 0; c < 3; ++c)
        assert_close(r.rgb[c], fs.surface.color[c] * cosine * Ts * Tp, 2e-6);
    /* Without the fog the same surface is brighter by exactly those two transmittances. */
    haze_volume bare = fs.vol;
    bare.density = NULL;
    haze_ray_result rb;
    haze_integrate_ray(&bare, &o, &ray, 0.0, HUGE_VAL, 0.5, &rb, NULL);
    for (int c = 0; c < 3; ++c)
        assert_close(rb.rgb[c], fs.surface.color[c] * cosine, 1e-6);
    fog_scene_free(&fs);
}

/* The surface shadows the fog: a shadow ray from behind the sphere (as the light sees it) is
 * opaque; one beside it has the box's closed-form transmittance. */
static void test_sphere_shadows_fog(void **state)
{
    (void)state;
    fog_scene fs;
    fog_scene_init(&fs, HAZE_SHADER_DIFFUSE, 16);
    const haze_integrate_options o = fields_options(HAZE_ESTIMATOR_EXACT);
    haze_volume sv;
    haze_integrate_options so;
    haze_shadow_setup(&fs.vol, &o, &sv, &so);
    assert_true(sv.surface == &fs.surface);
    const haze_ray behind = {{0.5, 0.5, 10.0}, {0.0, 0.0, -1.0}};
    haze_ray_result r;
    haze_integrate_shadow_ray(&sv, &so, &behind, 0.0, HUGE_VAL, HUGE_VAL, 0.5, &r, NULL);
    assert_close(r.transmittance[0], 0.0, 0.0);
    assert_true(exp(-r.optical_depth[0]) == 0.0);
    const haze_ray beside = {{7.5, 0.5, 10.0}, {0.0, 0.0, -1.0}};
    haze_integrate_shadow_ray(&sv, &so, &beside, 0.0, HUGE_VAL, HUGE_VAL, 0.5, &r, NULL);
    const double T =
        exp(-fields_sigma_tau(fs.box, box_fn, &fs.box_field, &beside, 0.05, 0.0, 200.0));
    assert_close(exp(-r.optical_depth[0]), T, 1e-6);
    fog_scene_free(&fs);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_cubic_roots),
        cmocka_unit_test(test_first_of_three_crossings),
        cmocka_unit_test(test_dip_inside_one_cell),
        cmocka_unit_test(test_plane_grazing),
        cmocka_unit_test(test_sphere_random_rays),
        cmocka_unit_test(test_index_against_cells),
        cmocka_unit_test(test_occluded_matches_hit),
        cmocka_unit_test(test_sphere_transformed_far),
        cmocka_unit_test(test_axis_parallel_and_inside),
        cmocka_unit_test(test_grazing),
        cmocka_unit_test(test_sphere_in_fog_matte),
        cmocka_unit_test(test_sphere_in_fog_diffuse_shadowed),
        cmocka_unit_test(test_sphere_shadows_fog),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
