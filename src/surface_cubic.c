/* The cubic of the trilinear field along a ray in a cell, its first root on an interval, and the
 * field's gradient (surface_cubic.h, docs/surfaces.md). */
#include "surface_cubic.h"

#include "haze/surface.h"

#include <math.h>
#include <stdbool.h>

static int sign_of(double v)
{
    return (v > 0.0) - (v < 0.0);
}

/* The root of c in [a, b], where c(a) and c(b) have opposite signs and c is monotone: Newton
 * steps from the secant's point, each kept inside the shrinking bracket (bisection when a step
 * would leave it), until a step moves less than 1e-15 of the bracket's scale. */
static double refine(const double c[4], double a, double b, double fa)
{
    const double fb = haze_cubic_at(c, b);
    double x = a + (b - a) * (fa / (fa - fb));
    if (!(x > a && x < b))
        x = 0.5 * (a + b);
    for (int it = 0; it < 100; ++it) {
        const double fx = haze_cubic_at(c, x);
        if (fx == 0.0)
            return x;
        if (sign_of(fx) == sign_of(fa)) {
            a = x;
            fa = fx;
        } else {
            b = x;
        }
        const double tol = 1e-15 * (fabs(a) + fabs(b));
        if (!(b - a > tol))
            break;
        const double dfx = (3.0 * c[3] * x + 2.0 * c[2]) * x + c[1];
        double n = dfx != 0.0 ? x - fx / dfx : 0.5 * (a + b);
        if (!(n > a && n < b))
            n = 0.5 * (a + b);
        if (n == a || n == b)
            break;
        const double step = fabs(n - x);
        x = n;
        if (step <= tol)
            return x;
    }
    return x > a && x < b ? x : 0.5 * (a + b);
}

/* The first root in [0, len], refined when exact, else the start of the piece that holds it. */
static double first_root(const double c[4], double len, bool exact)
{
    if (!(len >= 0.0))
        return -1.0;
    /* Split [0, len] at the extrema (the derivative's roots), so each piece is monotone. */
    double cuts[4] = {0.0, 0.0, 0.0, 0.0};
    int n = 1;
    const double qa = 3.0 * c[3], qb = 2.0 * c[2], qc = c[1];
    double r[2];
    int nr = 0;
    /* |qa s^2 + qb s| < |qc| on [0, len] with a margin: the derivative keeps its sign there and
     * its roots are further than len (by 5e-4 of it, far above their rounding), so the scalar
     * roots would add no cut: skip the square root and divisions. */
    const double bend = (fabs(qa) * len + fabs(qb)) * len;
    if (fabs(qc) > 1.001 * bend && isfinite(qc)) {
        /* no extremum inside */
    } else if (qa != 0.0) {
        const double disc = qb * qb - 4.0 * qa * qc;
        if (disc >= 0.0) {
            /* The cancellation-free pair of roots. */
            const double q = -0.5 * (qb + copysign(sqrt(disc), qb));
            if (q != 0.0) {
                r[nr++] = q / qa;
                r[nr++] = qc / q;
            } else {
                r[nr++] = 0.0;
            }
        }
    } else if (qb != 0.0) {
        r[nr++] = -qc / qb;
    }
    if (nr == 2 && r[0] > r[1]) {
        const double tmp = r[0];
        r[0] = r[1];
        r[1] = tmp;
    }
    for (int i = 0; i < nr; ++i)
        if (r[i] > cuts[n - 1] && r[i] < len)
            cuts[n++] = r[i];
    cuts[n++] = len;
    double fa = haze_cubic_at(c, 0.0);
    if (fa == 0.0)
        return 0.0;
    for (int i = 0; i + 1 < n; ++i) {
        const double a = cuts[i], b = cuts[i + 1];
        const double fb = haze_cubic_at(c, b);
        if (fb == 0.0)
            return b;
        if (sign_of(fa) != sign_of(fb))
            return exact ? refine(c, a, b, fa) : a;
        fa = fb;
    }
    return -1.0;
}

double haze_cubic_first_root(const double c[4], double len)
{
    return first_root(c, len, true);
}

bool haze_cubic_has_root(const double c[4], double len)
{
    return first_root(c, len, false) >= 0.0;
}

/* Two doubles in one SSE2 register (GCC and Clang vector extension): the cubic's coefficients
 * are summed as (c0, c1) and (c2, c3), each lane with the scalar operations in the scalar order,
 * so the sums round exactly as one coefficient at a time. */
typedef double double2 __attribute__((vector_size(16)));

/* Corner n's term of the cubic below: each weight is linear in s, w = p + q s (1 - x for the low
 * corner, x for the high). Inlined with n a constant, so the corner's choices fold away. Lane by
 * lane: c0 += v pp p2, c1 += v (pp q2 + pq p2), c2 += v (pq q2 + qq p2), c3 += v qq q2, the
 * missing products of c0 and c3 padded by -0 * 0 = -0 (x + -0 is x for every x). */
static inline __attribute__((always_inline)) void corner_term(int n, const float f[8], double iso,
                                                              const double a[3], const double d[3],
                                                              double2 *c01, double2 *c23)
{
    double p[3], q[3];
    for (int ax = 0; ax < 3; ++ax) {
        const int bit = (n >> (2 - ax)) & 1;
        p[ax] = bit ? a[ax] : 1.0 - a[ax];
        q[ax] = bit ? d[ax] : -d[ax];
    }
    const double v = (double)f[n] - iso;
    const double pp = p[0] * p[1], pq = p[0] * q[1] + q[0] * p[1], qq = q[0] * q[1];
    const double2 vv = {v, v};
    const double2 x01 =
        (double2){pp, pp} * (double2){p[2], q[2]} + (double2){-0.0, pq} * (double2){0.0, p[2]};
    const double2 x23 =
        (double2){pq, qq} * (double2){q[2], q[2]} + (double2){qq, -0.0} * (double2){p[2], 0.0};
    *c01 += vv * x01;
    *c23 += vv * x23;
}

/* The cubic in s = t - ta of the trilinear field minus iso along the ray in the cell whose corners
 * are f (ordered dx*4 + dy*2 + dz), where the ray at ta is at local position a in [0, 1]^3. The
 * corners are summed in order 0..7 (the sums' rounding is part of every hit). */
void haze_cell_cubic(const float f[8], double iso, const double a[3], const double d[3],
                     double c[4])
{
    /* On the stack (c might alias the inputs), copied out once. */
    const double aa[3] = {a[0], a[1], a[2]}, dd[3] = {d[0], d[1], d[2]};
    double2 c01 = {0.0, 0.0}, c23 = {0.0, 0.0};
    corner_term(0, f, iso, aa, dd, &c01, &c23);
    corner_term(1, f, iso, aa, dd, &c01, &c23);
    corner_term(2, f, iso, aa, dd, &c01, &c23);
    corner_term(3, f, iso, aa, dd, &c01, &c23);
    corner_term(4, f, iso, aa, dd, &c01, &c23);
    corner_term(5, f, iso, aa, dd, &c01, &c23);
    corner_term(6, f, iso, aa, dd, &c01, &c23);
    corner_term(7, f, iso, aa, dd, &c01, &c23);
    c[0] = c01[0];
    c[1] = c01[1];
    c[2] = c23[0];
    c[3] = c23[1];
}

/* The trilinear field's gradient in index space at local position a of the cell with corners f. */
void haze_cell_gradient(const float f[8], const double a[3], double g[3])
{
    double u = a[0], v = a[1], s = a[2];
    u = u < 0.0 ? 0.0 : (u > 1.0 ? 1.0 : u);
    v = v < 0.0 ? 0.0 : (v > 1.0 ? 1.0 : v);
    s = s < 0.0 ? 0.0 : (s > 1.0 ? 1.0 : s);
    double F[8];
    for (int n = 0; n < 8; ++n)
        F[n] = (double)f[n];
        /* Bilinear in the other two coordinates of the differences along each axis. */
#define BL(a00, a01, a10, a11, x, y)                                                               \
    ((a00) * (1 - (x)) * (1 - (y)) + (a01) * (1 - (x)) * (y) + (a10) * (x) * (1 - (y)) +           \
     (a11) * (x) * (y))
    g[0] = BL(F[4] - F[0], F[5] - F[1], F[6] - F[2], F[7] - F[3], v, s);
    g[1] = BL(F[2] - F[0], F[3] - F[1], F[6] - F[4], F[7] - F[5], u, s);
    g[2] = BL(F[1] - F[0], F[3] - F[2], F[5] - F[4], F[7] - F[6], u, v);
#undef BL
}
