/* The hierarchical DDA against brute force. Every span haze_hdda_step returns is checked against
 * the trilinear field evaluated by its definition (8 corner voxels through plain lookups, lerped
 * in double), at points placed densely along the span: EMPTY spans must see exactly 0, TILE spans
 * exactly their value, DATA spans at most their max. Coverage (contiguous, ordered, non-empty,
 * from t_in to t_out), the clip (no density outside [t_in, t_out]) and a visit bound are checked
 * for every ray. Trees are random (tests/support) or hand-built with known span tables, and the
 * hard rays of ANCHORS.md section 6 are a table. */
#include "support/unit.h"

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "haze/hdda.h"
#include "haze/sampler.h"
#include "haze/tree.h"
#include "support/trees.h"

/* ---- The ray under test, for failure messages ---------------------------------------------- */

static struct {
    const char *name;
    haze_iray ray;
    double t0, t1;
} cur;

static void describe_ray(void)
{
    print_error(
        "ray '%s': origin (%.17g, %.17g, %.17g) dir (%.17g, %.17g, %.17g) t [%.17g, %.17g]\n",
        cur.name, cur.ray.origin[0], cur.ray.origin[1], cur.ray.origin[2], cur.ray.dir[0],
        cur.ray.dir[1], cur.ray.dir[2], cur.t0, cur.t1);
}

/* fail_msg with the ray that failed printed first. */
#define EXPECT(cond, ...)                                                                          \
    do {                                                                                           \
        if (!(cond)) {                                                                             \
            describe_ray();                                                                        \
            fail_msg(__VA_ARGS__);                                                                 \
        }                                                                                          \
    } while (0)

static haze_iray make_ray(double ox, double oy, double oz, double dx, double dy, double dz)
{
    haze_iray r = {{ox, oy, oz}, {dx, dy, dz}};
    return r;
}

static void point_at(double t, double p[3])
{
    for (int a = 0; a < 3; ++a)
        p[a] = cur.ray.origin[a] + t * cur.ray.dir[a];
}

static double urand(void)
{
    return (double)rnd() / 2147483648.0; /* rnd() has 31 bits */
}

/* ---- The field by its definition ------------------------------------------------------------ */

/* Trilinear reconstruction at p in double: the cell floor(p), its 8 corner voxels through plain
 * lookups, lerped z, then y, then x (BoxSampler's order). It is exactly 0 when every corner with
 * non-zero weight is 0 and exactly v when they are all v, so EMPTY and TILE compare with ==.
 * Corners beyond int32 hold no voxel: the background. */
static double field_at(haze_accessor *acc, const double p[3])
{
    const double bg = (double)acc->tree->background;
    int64_t c[3];
    double w[3];
    for (int a = 0; a < 3; ++a) {
        if (!(fabs(p[a]) < 4e9))
            return bg;
        const double f = floor(p[a]);
        c[a] = (int64_t)f;
        w[a] = p[a] - f;
    }
    double v[8];
    for (int n = 0; n < 8; ++n) {
        const int64_t x = c[0] + (n >> 2), y = c[1] + ((n >> 1) & 1), z = c[2] + (n & 1);
        const bool in = x >= INT32_MIN && x <= INT32_MAX && y >= INT32_MIN && y <= INT32_MAX &&
                        z >= INT32_MIN && z <= INT32_MAX;
        v[n] = in ? (double)haze_accessor_value(acc, (int32_t)x, (int32_t)y, (int32_t)z) : bg;
    }
    const double c00 = v[0] + (v[1] - v[0]) * w[2];
    const double c01 = v[2] + (v[3] - v[2]) * w[2];
    const double c10 = v[4] + (v[5] - v[4]) * w[2];
    const double c11 = v[6] + (v[7] - v[6]) * w[2];
    const double c0 = c00 + (c01 - c00) * w[1];
    const double c1 = c10 + (c11 - c10) * w[1];
    return c0 + (c1 - c0) * w[0];
}

static double field_xyz(haze_accessor *acc, double x, double y, double z)
{
    const double p[3] = {x, y, z};
    return field_at(acc, p);
}

/* ---- Walking and checking one ray ----------------------------------------------------------- */

enum { MAX_SPANS = 1 << 15 };
static haze_span spans[MAX_SPANS];

typedef struct walk {
    bool hit;
    double t_in, t_out;
    int n;        /* spans, in spans[] */
    int kinds[3]; /* spans of each kind */
    uint64_t visited, steps, max_steps;
    long samples; /* field evaluations compared */
    int slivers;  /* spans shorter than 1e-6 of the sample spacing (midpoint only) */
} walk;

static const char *kind_name(haze_span_kind k)
{
    return k == HAZE_SPAN_EMPTY ? "EMPTY" : (k == HAZE_SPAN_TILE ? "TILE" : "DATA");
}

static void dump_spans(const walk *w)
{
    for (int i = 0; i < w->n; ++i)
        print_error("  span %d: [%.17g, %.17g] %s value %.9g max %.9g\n", i, spans[i].t0,
                    spans[i].t1, kind_name(spans[i].kind), (double)spans[i].value,
                    (double)spans[i].max);
}

/* The largest per-axis rate, so h / dmax in t is h voxels in the max norm. */
static double dir_max(const haze_iray *r)
{
    double m = 0.0;
    for (int a = 0; a < 3; ++a)
        m = fmax(m, fabs(r->dir[a]));
    return m;
}

/* Compares the field at t against what span s claims there. */
static void check_at(haze_accessor *acc, const haze_span *s, double t, walk *w)
{
    double p[3];
    point_at(t, p);
    const double f = field_at(acc, p);
    w->samples++;
    if (s->kind == HAZE_SPAN_EMPTY)
        EXPECT(f == 0.0,
               "EMPTY span [%.17g, %.17g]: field %.9g at t %.17g, p (%.17g, %.17g, %.17g)", s->t0,
               s->t1, f, t, p[0], p[1], p[2]);
    else if (s->kind == HAZE_SPAN_TILE)
        EXPECT(
            f == (double)s->value,
            "TILE span [%.17g, %.17g] value %.9g: field %.9g at t %.17g, p (%.17g, %.17g, %.17g)",
            s->t0, s->t1, (double)s->value, f, t, p[0], p[1], p[2]);
    /* The double lerp of values <= max can exceed max only by rounding. */
    EXPECT(f <= (double)s->max + 1e-9 * (1.0 + fabs((double)s->max)),
           "%s span [%.17g, %.17g] max %.9g: field %.9g at t %.17g, p (%.17g, %.17g, %.17g)",
           kind_name(s->kind), s->t0, s->t1, (double)s->max, f, t, p[0], p[1], p[2]);
}

/* Samples one span: both ends nudged inside, every h near each end (1.5 voxels), and at least
 * every max(h, len / 200) in between. */
static void check_span(haze_accessor *acc, const haze_span *s, double h, walk *w)
{
    const double len = s->t1 - s->t0;
    if (len < 1e-6 * h) {
        /* Too short to nudge inside: the midpoint only. */
        w->slivers++;
        check_at(acc, s, s->t0 + 0.5 * len, w);
        return;
    }
    const double nudge = 1e-6 * fmin(len, h);
    check_at(acc, s, s->t0 + nudge, w);
    check_at(acc, s, s->t1 - nudge, w);
    for (int k = 1; k <= 30 && (double)k * h < 0.5 * len; ++k) {
        check_at(acc, s, s->t0 + (double)k * h, w);
        check_at(acc, s, s->t1 - (double)k * h, w);
    }
    const double inner = len - 60.0 * h;
    if (inner <= 0.0)
        return;
    const double step = fmax(h, inner / 200.0);
    const double jitter = urand();
    const long m = (long)(inner / step);
    for (long i = 0; i < m; ++i)
        check_at(acc, s, s->t0 + 30.0 * h + ((double)i + jitter) * step, w);
}

/* The span holding t (the last one with t0 <= t). */
static int span_index(const walk *w, double t)
{
    int lo = 0, hi = w->n - 1;
    while (lo < hi) {
        const int mid = (lo + hi + 1) / 2;
        if (spans[mid].t0 <= t)
            lo = mid;
        else
            hi = mid - 1;
    }
    return lo;
}

/* An independent slab test (not haze_ray_box), to find where the ray passes near the data. Only an
 * exactly zero component is parallel: a ray moves along every other axis, however slowly. */
static bool slab(const haze_iray *r, const double lo[3], const double hi[3], double t0, double t1,
                 double *a, double *b)
{
    for (int k = 0; k < 3; ++k) {
        const double o = r->origin[k], d = r->dir[k];
        if (d == 0.0) {
            if (o < lo[k] || o > hi[k])
                return false;
            continue;
        }
        double ta = (lo[k] - o) / d, tb = (hi[k] - o) / d;
        if (ta > tb) {
            const double s = ta;
            ta = tb;
            tb = s;
        }
        t0 = fmax(t0, ta);
        t1 = fmin(t1, tb);
    }
    if (!(t1 >= t0))
        return false;
    *a = t0;
    *b = t1;
    return true;
}

/* The field is exactly 0 on [ta, tb] (a part of the ray the clip dropped). */
static void check_zero_range(haze_accessor *acc, double ta, double tb, double h, walk *w)
{
    if (!(tb >= ta))
        return;
    const double step = fmax(h, (tb - ta) / 3000.0);
    const long m = (long)((tb - ta) / step) + 1;
    for (long i = 0; i <= m; ++i) {
        const double t = i == m ? tb : ta + (double)i * step;
        if (t > tb)
            break;
        double p[3];
        point_at(t, p);
        const double f = field_at(acc, p);
        w->samples++;
        EXPECT(f == 0.0,
               "field %.9g at t %.17g, p (%.17g, %.17g, %.17g), outside the clip [%.17g, %.17g]", f,
               t, p[0], p[1], p[2], w->t_in, w->t_out);
    }
}

/* Upper bound of the blocks a correct DDA classifies on [t_in, t_out]: per level, the start block
 * plus one per boundary crossed on each axis (+2 per level for rounding at the ends). */
static double visit_bound(const haze_iray *r, double t_in, double t_out)
{
    static const double size[4] = {8.0, 32.0, 128.0, 4096.0}; /* the DDA's four levels */
    double bound = 0.0;
    for (int l = 0; l < 4; ++l) {
        bound += 3.0;
        for (int a = 0; a < 3; ++a)
            bound += 1.0 + (t_out - t_in) * fabs(r->dir[a]) / size[l];
    }
    return bound;
}

/* Walks one ray and checks everything the contract promises. With `sound` false only coverage,
 * order, the clip and the bounds are checked (cheap). */
static walk check_ray_opt(const haze_tree *tree, const char *name, const haze_iray *r, double t0,
                          double t1, bool sound)
{
    cur.name = name;
    cur.ray = *r;
    cur.t0 = t0;
    cur.t1 = t1;
    walk w;
    memset(&w, 0, sizeof w);

    /* init and clip agree; a miss leaves the outputs alone and yields no span. */
    double ci = -7.0, co = -7.0, ti = -7.0, to = -7.0;
    const bool clipped = haze_hdda_clip(tree, r, t0, t1, &ci, &co);
    haze_hdda it;
    w.hit = haze_hdda_init(&it, tree, r, t0, t1, &ti, &to);
    EXPECT(w.hit == clipped, "init says %d, clip says %d", w.hit, clipped);
    haze_span s;
    if (!w.hit) {
        EXPECT(ti == -7.0 && to == -7.0, "a miss wrote t_in %.17g t_out %.17g", ti, to);
        EXPECT(ci == -7.0 && co == -7.0, "a missed clip wrote %.17g %.17g", ci, co);
        EXPECT(!haze_hdda_step(&it, &s), "a miss produced a span");
    } else {
        EXPECT(ti == ci && to == co, "init [%.17g, %.17g] vs clip [%.17g, %.17g]", ti, to, ci, co);
        EXPECT(isfinite(ti) && isfinite(to) && t0 <= ti && ti < to && to <= t1,
               "clipped range [%.17g, %.17g] not inside [%.17g, %.17g]", ti, to, t0, t1);
        w.t_in = ti;
        w.t_out = to;
        while (haze_hdda_step(&it, &s)) {
            EXPECT(w.n < MAX_SPANS, "more than %d spans", MAX_SPANS);
            spans[w.n++] = s;
        }
        EXPECT(!haze_hdda_step(&it, &s), "a span after the end");
        w.visited = it.visited;
        w.steps = it.steps;
        w.max_steps = it.max_steps;
    }

    if (w.hit) {
        /* Coverage and order, exactly. */
        EXPECT(w.n >= 1, "no spans on a hit");
        if (spans[0].t0 != w.t_in || spans[w.n - 1].t1 != w.t_out) {
            dump_spans(&w);
            EXPECT(false, "spans run [%.17g, %.17g], clip is [%.17g, %.17g]", spans[0].t0,
                   spans[w.n - 1].t1, w.t_in, w.t_out);
        }
        for (int i = 0; i < w.n; ++i) {
            const haze_span *p = &spans[i];
            EXPECT(p->t0 < p->t1, "span %d [%.17g, %.17g] is empty or reversed", i, p->t0, p->t1);
            EXPECT(p->kind == HAZE_SPAN_EMPTY || p->kind == HAZE_SPAN_TILE ||
                       p->kind == HAZE_SPAN_DATA,
                   "span %d has kind %d", i, (int)p->kind);
            w.kinds[p->kind]++;
            if (p->kind == HAZE_SPAN_EMPTY)
                EXPECT(p->value == 0.0f && p->max >= 0.0f, "EMPTY span %d value %.9g max %.9g", i,
                       (double)p->value, (double)p->max);
            if (p->kind == HAZE_SPAN_TILE)
                EXPECT(p->max >= p->value, "TILE span %d value %.9g max %.9g", i, (double)p->value,
                       (double)p->max);
            if (i + 1 < w.n) {
                const haze_span *q = &spans[i + 1];
                EXPECT(p->t1 == q->t0, "gap or overlap: span %d ends %.17g, span %d starts %.17g",
                       i, p->t1, i + 1, q->t0);
                EXPECT(!(p->kind == q->kind && (p->kind == HAZE_SPAN_DATA || p->value == q->value)),
                       "spans %d and %d (%s) were not merged", i, i + 1, kind_name(p->kind));
            }
        }
        /* Termination by completion, not by the step guard, within the DDA visit bound. */
        EXPECT(w.steps < w.max_steps, "stopped by the step guard (%llu of %llu)",
               (unsigned long long)w.steps, (unsigned long long)w.max_steps);
        const double vb = visit_bound(r, w.t_in, w.t_out);
        EXPECT((double)w.visited <= vb, "visited %llu blocks, a DDA crosses at most %.0f",
               (unsigned long long)w.visited, vb);
        EXPECT((uint64_t)w.n <= w.visited, "%d spans from %llu visited blocks", w.n,
               (unsigned long long)w.visited);
    }
    if (!sound)
        return w;

    haze_accessor acc;
    haze_accessor_init(&acc, tree);
    const double dmax = dir_max(r);
    const double h = dmax > 0.0 ? 0.05 / dmax : 1.0; /* 0.05 voxel in t */
    if (w.hit) {
        /* Soundness: each span against the field on it. */
        for (int i = 0; i < w.n; ++i)
            check_span(&acc, &spans[i], h, &w);
        /* Completeness, independently of span boundaries: a uniform grid over the clip. */
        const double len = w.t_out - w.t_in;
        const double g = fmax(h, len / 4000.0);
        const double eps = 1e-6 * h;
        const long m = (long)(len / g);
        const double jitter = urand();
        for (long k = 0; k < m; ++k) {
            const double t = w.t_in + ((double)k + jitter) * g;
            const haze_span *p = &spans[span_index(&w, t)];
            if (t - p->t0 < eps || p->t1 - t < eps)
                continue;
            check_at(&acc, p, t, &w);
        }
    }
    /* The clip loses nothing: where [t0, t1] passes within 3 voxels of the data box but outside
     * [t_in, t_out], the field is exactly 0. */
    const haze_ibox *db = &tree->data_bbox;
    if (tree->background == 0.0f && db->min[0] <= db->max[0] && db->min[1] <= db->max[1] &&
        db->min[2] <= db->max[2] && dmax > 0.0 && !isnan(t0) && !isnan(t1)) {
        double lo[3], hi[3], ga, gb;
        for (int a = 0; a < 3; ++a) {
            lo[a] = (double)db->min[a] - 3.0;
            hi[a] = (double)db->max[a] + 3.0;
        }
        if (slab(r, lo, hi, t0, t1, &ga, &gb) && isfinite(ga) && isfinite(gb)) {
            if (!w.hit) {
                check_zero_range(&acc, ga, gb, h, &w);
            } else {
                const double eps = 1e-6 * h;
                check_zero_range(&acc, ga, fmin(w.t_in - eps, gb), h, &w);
                check_zero_range(&acc, fmax(w.t_out + eps, ga), gb, h, &w);
            }
        }
    }
    return w;
}

static walk check_ray(const haze_tree *tree, const char *name, const haze_iray *r, double t0,
                      double t1)
{
    return check_ray_opt(tree, name, r, t0, t1, true);
}

/* A span the walk must produce, for hand-built trees whose answer is known exactly. */
typedef struct want_span {
    double t0, t1;
    haze_span_kind kind;
    float value; /* TILE */
    float max;   /* NAN: not checked */
} want_span;

static void expect_spans(const haze_tree *tree, const char *name, const haze_iray *r, double t0,
                         double t1, const want_span *want, int n)
{
    const walk w = check_ray(tree, name, r, t0, t1);
    EXPECT(w.hit, "no hit");
    bool same = w.n == n;
    for (int i = 0; same && i < n; ++i) {
        const haze_span *s = &spans[i];
        same = s->t0 == want[i].t0 && s->t1 == want[i].t1 && s->kind == want[i].kind &&
               (s->kind != HAZE_SPAN_TILE || s->value == want[i].value) &&
               (isnan(want[i].max) || s->max == want[i].max);
    }
    if (!same) {
        print_error("got:\n");
        dump_spans(&w);
        print_error("want:\n");
        for (int i = 0; i < n; ++i)
            print_error("  span %d: [%.17g, %.17g] %s value %.9g max %.9g\n", i, want[i].t0,
                        want[i].t1, kind_name(want[i].kind), (double)want[i].value,
                        (double)want[i].max);
        EXPECT(false, "span table differs");
    }
}

/* ---- Hand-built trees ---------------------------------------------------------------------- */

static haze_tree_builder *begin_tree(float background)
{
    haze_tree_builder *b = NULL;
    assert_int_equal(haze_tree_builder_create(background, &b, NULL), HAZE_OK);
    return b;
}

/* Adds the leaf at (x, y, z); its values stay the background until filled. */
static haze_leaf *add_leaf(haze_tree_builder *b, int32_t x, int32_t y, int32_t z)
{
    uint32_t li;
    const int32_t o[3] = {x, y, z};
    assert_int_equal(haze_tree_builder_add_leaf(b, o, &li, NULL), HAZE_OK);
    return haze_tree_builder_leaf(b, li);
}

static void add_tile(haze_tree_builder *b, haze_level level, int32_t x, int32_t y, int32_t z,
                     float v, bool active)
{
    const int32_t o[3] = {x, y, z};
    assert_int_equal(haze_tree_builder_add_tile(b, level, o, v, active, NULL), HAZE_OK);
}

static haze_tree *end_tree(haze_tree_builder *b)
{
    haze_tree *t = NULL;
    assert_int_equal(haze_tree_builder_finish(b, NULL, &t, NULL), HAZE_OK);
    return t;
}

/* A leaf whose voxels follow a pattern of -0.5, 0, 0.5, 1, 1.5 over global coordinates: zeros and
 * negative values beside positive ones. */
static void fill_pattern(haze_tree_builder *b, haze_leaf *leaf, const int32_t o[3])
{
    for (int v = 0; v < HAZE_LEAF_SIZE; ++v) {
        const int64_t x = o[0] + (v >> 6), y = o[1] + ((v >> 3) & 7), z = o[2] + (v & 7);
        const int64_t m = ((x * 7 + y * 3 + z * 5) % 5 + 5) % 5;
        leaf->values[v] = (float)(m - 1) * 0.5f;
        haze_tree_builder_leaf_mask(b, leaf)[v >> 6] |= (uint64_t)(m != 1) << (v & 63);
    }
}

static void add_pattern_leaf(haze_tree_builder *b, int32_t x, int32_t y, int32_t z)
{
    const int32_t o[3] = {x, y, z};
    fill_pattern(b, add_leaf(b, x, y, z), o);
}

/* One non-zero voxel at (x, y, z) in an otherwise empty tree. */
static haze_tree *one_voxel_tree(int32_t x, int32_t y, int32_t z, float v)
{
    haze_tree_builder *b = begin_tree(0.0f);
    haze_leaf *leaf = add_leaf(b, x & ~7, y & ~7, z & ~7);
    const uint32_t n = haze_leaf_offset(x, y, z);
    leaf->values[n] = v;
    haze_tree_builder_leaf_mask(b, leaf)[n >> 6] |= (uint64_t)1 << (n & 63);
    return end_tree(b);
}

/* Leaves and tiles around leaf, lower-node and root corners and faces, at negative and positive
 * coordinates, for the hard rays. */
static haze_tree *hard_tree(void)
{
    haze_tree_builder *b = begin_tree(0.0f);
    static const int32_t leaves[][3] = {
        {0, 0, 0},          {0, 8, 0},           {0, 0, 120},     {0, 0, 128},
        {-8, -8, -8},       {120, 120, 120},     {128, 128, 128}, {4088, 4088, 4088},
        {4096, 4096, 4096}, {-4104, 4088, 4088},
    };
    for (size_t i = 0; i < sizeof leaves / sizeof leaves[0]; ++i)
        add_pattern_leaf(b, leaves[i][0], leaves[i][1], leaves[i][2]);
    add_tile(b, HAZE_LEVEL_LOWER, 8, 8, 8, 1.25f, true);
    add_tile(b, HAZE_LEVEL_UPPER, 128, 0, 0, 2.0f, true);
    add_tile(b, HAZE_LEVEL_ROOT, -4096, 0, 0, 0.75f, false);
    add_tile(b, HAZE_LEVEL_ROOT, 0, -8192, 0, 3.0f, true);
    return end_tree(b);
}

/* ---- Random rays ----------------------------------------------------------------------------- */

/* A coordinate in [-range, range]: often exactly on a leaf, lower-node or voxel plane. */
static double random_coord(int32_t range)
{
    const double base = (double)rnd_range(-range, range);
    switch (rnd() % 8) {
    case 0:
        return 8.0 * floor(base / 8.0);
    case 1:
        return 128.0 * floor(base / 128.0);
    case 2:
        return base;
    default:
        return base + urand();
    }
}

/* A random ray with a random t range: segments, rays to infinity, ranges starting inside, zero
 * direction components, diagonals through block corners. */
static void random_ray(haze_iray *r, double *t0, double *t1, int32_t range)
{
    double a[3], b[3];
    for (int k = 0; k < 3; ++k) {
        a[k] = random_coord(range);
        b[k] = random_coord(range);
    }
    const uint32_t shape = rnd() % 12;
    if (shape == 0) {
        const int k = (int)(rnd() % 3);
        b[k] = a[k];
    } else if (shape == 1) {
        const int k = (int)(rnd() % 3);
        b[(k + 1) % 3] = a[(k + 1) % 3];
        b[(k + 2) % 3] = a[(k + 2) % 3];
    } else if (shape == 2) {
        /* A diagonal through lattice points (block corners when a is on them). */
        const double s = (double)(1 + rnd() % 64);
        for (int k = 0; k < 3; ++k)
            b[k] = a[k] + (rnd() % 2 ? s : -s);
    }
    if (a[0] == b[0] && a[1] == b[1] && a[2] == b[2])
        b[0] += 1.0;
    for (int k = 0; k < 3; ++k) {
        r->origin[k] = a[k];
        r->dir[k] = b[k] - a[k];
    }
    switch (rnd() % 4) {
    case 0:
        *t0 = 0.0;
        *t1 = 1.0;
        break;
    case 1:
        *t0 = 0.0;
        *t1 = HUGE_VAL;
        break;
    case 2:
        *t0 = -1.0;
        *t1 = 2.0;
        break;
    default:
        *t0 = 0.25;
        *t1 = 0.75;
        break;
    }
}

/* ---- Tests --------------------------------------------------------------------------------- */

/* A clustered random tree with sparse leaves (1 voxel in 12 non-zero, some leaves all zero or
 * constant), 8^3 and 128^3 tiles among them (some active zeros, some equal to leaf values), and a
 * root tile beside the cluster: many EMPTY/DATA/TILE transitions, and many voxels on the faces of
 * their leaves whose footprint reaches the lower neighboring block. */
static haze_tree *sparse_tree(int leaves, int tiles)
{
    static const float values[] = {-1.0f, 0.5f, 1.0f, 2.5f, 0.0f};
    haze_tree_builder *b = begin_tree(0.0f);
    for (int n = 0; n < tiles; ++n) {
        const bool upper = rnd() % 4 == 0;
        const int32_t s = upper ? 128 : 8, span = upper ? 2 : 14;
        const int32_t o[3] = {rnd_range(-span, span - 1) * s, rnd_range(-span, span - 1) * s,
                              rnd_range(-span, span - 1) * s};
        const float v = values[rnd() % 5];
        (void)haze_tree_builder_add_tile(b, upper ? HAZE_LEVEL_UPPER : HAZE_LEVEL_LOWER, o, v,
                                         rnd() % 2 == 0, NULL);
    }
    const int32_t root_tile[3] = {-4096, 0, -4096};
    (void)haze_tree_builder_add_tile(b, HAZE_LEVEL_ROOT, root_tile, 1.0f, true, NULL);
    for (int n = 0; n < leaves; ++n) {
        const int32_t o[3] = {rnd_range(-14, 13) * 8, rnd_range(-14, 13) * 8,
                              rnd_range(-14, 13) * 8};
        uint32_t li;
        if (haze_tree_builder_add_leaf(b, o, &li, NULL) != HAZE_OK)
            continue;
        haze_leaf *leaf = haze_tree_builder_leaf(b, li);
        const uint32_t style = rnd() % 8;
        for (int v = 0; v < HAZE_LEAF_SIZE; ++v) {
            float x = 0.0f;
            if (style == 0)
                x = 1.0f; /* constant, like a 1.0 tile beside it */
            else if (style >= 2 && rnd() % 12 == 0)
                x = values[rnd() % 4];
            leaf->values[v] = x;
            if (x != 0.0f)
                haze_tree_builder_leaf_mask(b, leaf)[v >> 6] |= (uint64_t)1 << (v & 63);
        }
    }
    return end_tree(b);
}

/* A ray through or near the items of a model: both ends within a voxel or two of random items
 * (often exactly on their faces), with the t ranges of random_ray. */
static void aimed_ray(const ref_model *m, haze_iray *r, double *t0, double *t1)
{
    random_ray(r, t0, t1, 8);
    double e[2][3];
    for (int k = 0; k < 2; ++k) {
        const ref_item *it = &m->items[rnd() % (uint32_t)m->count];
        const int32_t d = ref_dim_of(it->level) > 256 ? 256 : ref_dim_of(it->level);
        for (int a = 0; a < 3; ++a) {
            const uint32_t c = rnd() % 6;
            const double off = c == 0 ? 0.0 : (c == 1 ? (double)d : (c == 2 ? -1.0 : 0.0));
            e[k][a] = (double)it->origin[a] + (c < 3 ? off : (double)(d + 2) * urand() - 1.0);
        }
    }
    if (rnd() % 5 == 0) /* keep one of random_ray's zero components */
        for (int a = 0; a < 3; ++a)
            if (r->dir[a] == 0.0)
                e[1][a] = e[0][a];
    if (e[0][0] == e[1][0] && e[0][1] == e[1][1] && e[0][2] == e[1][2])
        e[1][0] += 1.0;
    for (int a = 0; a < 3; ++a) {
        r->origin[a] = e[0][a];
        r->dir[a] = e[1][a] - e[0][a];
    }
}

/* The sparse tree's items, as a model for aimed_ray (leaves only). */
static void leaves_as_model(const haze_tree *t, ref_model *m)
{
    m->background = t->background;
    m->count = (int)t->leaf_count;
    m->items = calloc(t->leaf_count + 1, sizeof(ref_item));
    for (uint32_t n = 0; n < t->leaf_count; ++n) {
        m->items[n].level = 0;
        memcpy(m->items[n].origin, t->leaves[n].origin, sizeof m->items[n].origin);
    }
}

/* 1. Coverage and order on random trees: many rays, checked exactly but without sampling. */
static void random_rays_cover_the_clip_exactly(void **state)
{
    (void)state;
    trees_seed(101);
    long hits = 0, total_spans = 0, rays = 0;
    for (int trial = 0; trial < 3; ++trial) {
        ref_model m;
        haze_tree *t;
        if (trial < 2) {
            t = random_tree(&m, NULL, trial == 0 ? 300 : 100, trial == 0 ? 80 : 150);
        } else {
            t = sparse_tree(600, 120);
            leaves_as_model(t, &m);
        }
        for (int n = 0; n < 3000; ++n, ++rays) {
            haze_iray r;
            double t0, t1;
            if (n % 2)
                aimed_ray(&m, &r, &t0, &t1);
            else
                random_ray(&r, &t0, &t1, n % 5 == 0 ? 6000 : 400);
            const walk w = check_ray_opt(t, "random coverage", &r, t0, t1, false);
            hits += w.hit;
            total_spans += w.n;
        }
        haze_tree_destroy(t);
        free(m.items);
    }
    /* The rays are aimed at the data: nearly all hit, and cross several spans on average. */
    assert_true(hits > rays * 9 / 10);
    assert_true(total_spans > 3 * hits);
}

/* 2. Soundness and completeness against brute force on random trees. */
static void random_rays_are_sound_against_brute_force(void **state)
{
    (void)state;
    trees_seed(202);
    long samples = 0, kinds[3] = {0, 0, 0};
    for (int trial = 0; trial < 3; ++trial) {
        ref_model m;
        haze_tree *t;
        if (trial < 2) {
            t = random_tree(&m, NULL, trial == 0 ? 250 : 60, trial == 0 ? 60 : 120);
        } else {
            t = sparse_tree(500, 100);
            leaves_as_model(t, &m);
        }
        for (int n = 0; n < 400; ++n) {
            haze_iray r;
            double t0, t1;
            if (n % 3)
                aimed_ray(&m, &r, &t0, &t1);
            else
                random_ray(&r, &t0, &t1, n % 6 == 0 ? 5000 : 360);
            const walk w = check_ray(t, "random soundness", &r, t0, t1);
            samples += w.samples;
            for (int k = 0; k < 3; ++k)
                kinds[k] += w.kinds[k];
        }
        haze_tree_destroy(t);
        free(m.items);
    }
    /* Every kind was exercised, at many points. */
    assert_true(kinds[HAZE_SPAN_EMPTY] > 1000);
    assert_true(kinds[HAZE_SPAN_TILE] > 200);
    assert_true(kinds[HAZE_SPAN_DATA] > 1000);
    assert_true(samples > 1000000);
}

/* 3. One non-zero voxel: the field is non-zero only in the open 2x2x2-voxel cube around it,
 * including the cells below it, which belong to the lower neighboring blocks (across a leaf, a
 * lower node, a root region, or zero). Rays through that cube from every direction must put the
 * point in a DATA span whose max is the voxel value. */
static void single_voxel_is_found_from_every_side(void **state)
{
    (void)state;
    static const int32_t where[][3] = {
        {0, 0, 0}, {8, 8, 8},     {128, 128, 128}, {4096, 4096, 4096}, {-1, -1, -1},
        {3, 7, 5}, {-4096, 0, 7}, {7, 7, 7},       {-8, 128, -4096},
    };
    trees_seed(303);
    for (size_t wi = 0; wi < sizeof where / sizeof where[0]; ++wi) {
        const int32_t *v = where[wi];
        haze_tree *t = one_voxel_tree(v[0], v[1], v[2], 1.5f);
        haze_accessor acc;
        haze_accessor_init(&acc, t);
        /* The brute force sees the voxel and its support. */
        assert_true(field_xyz(&acc, v[0], v[1], v[2]) == 1.5);
        assert_true(field_xyz(&acc, v[0] - 0.5, v[1] - 0.5, v[2] - 0.5) == 1.5 / 8.0);
        assert_true(field_xyz(&acc, v[0] - 1.0, v[1] - 0.5, v[2]) == 0.0);
        assert_true(field_xyz(&acc, v[0] + 0.5, v[1] + 1.0, v[2]) == 0.0);
        for (int n = 0; n < 60; ++n) {
            /* A point q in the support; the ray passes through it at t = 20. */
            double q[3], d[3];
            for (int a = 0; a < 3; ++a) {
                const uint32_t c = rnd() % 4;
                q[a] = (double)v[a] + (c == 0 ? 0.0 : (c == 1 ? -0.5 : 2.0 * urand() - 1.0));
                if (fabs(q[a] - (double)v[a]) >= 1.0)
                    q[a] = (double)v[a];
            }
            const uint32_t shape = (uint32_t)n % 6;
            for (int a = 0; a < 3; ++a)
                d[a] = shape == 0   ? (a == n % 3 ? 1.0 : 0.0)    /* one axis */
                       : shape == 1 ? (a == n % 3 ? 0.0 : 1.0)    /* two axes */
                       : shape == 2 ? ((n >> a) & 1 ? -1.0 : 1.0) /* diagonals */
                                    : 2.0 * urand() - 1.0;        /* generic */
            if (shape == 0 && n % 2)
                d[n % 3] = -1.0;
            const haze_iray r = make_ray(q[0] - 20.0 * d[0], q[1] - 20.0 * d[1], q[2] - 20.0 * d[2],
                                         d[0], d[1], d[2]);
            const walk w = check_ray(t, "through one voxel", &r, 0.0, 40.0);
            double p[3];
            point_at(20.0, p);
            const double f = field_at(&acc, p);
            if (f == 0.0)
                continue; /* q landed on the support's boundary */
            EXPECT(w.hit, "missed the voxel");
            const haze_span *s = &spans[span_index(&w, 20.0)];
            EXPECT(s->kind == HAZE_SPAN_DATA && s->max == 1.5f,
                   "the point with field %.9g is in a %s span with max %.9g", f, kind_name(s->kind),
                   (double)s->max);
        }
        /* Rays that graze the support's boundary (field 0 along them) or pass just inside. */
        for (int a = 0; a < 3; ++a)
            for (int side = -1; side <= 1; side += 2)
                for (int inset = 0; inset < 2; ++inset) {
                    double o[3] = {v[0] + 0.25, v[1] + 0.25, v[2] + 0.25};
                    const int b = (a + 1) % 3;
                    o[b] = (double)v[b] + side * (inset ? 0.999 : 1.0);
                    o[a] -= 30.0;
                    double d[3] = {0.0, 0.0, 0.0};
                    d[a] = 1.0;
                    const haze_iray r = make_ray(o[0], o[1], o[2], d[0], d[1], d[2]);
                    check_ray(t, "grazing one voxel", &r, 0.0, HUGE_VAL);
                }
        haze_tree_destroy(t);
    }
}

/* 3b. The exact answers for one voxel, axis-parallel rays: a leaf at the origin with voxel
 * (0,0,0) = 1.5. The data box is [-1, 8]^3. */
static void single_voxel_span_tables(void **state)
{
    (void)state;
    haze_tree *t = one_voxel_tree(0, 0, 0, 1.5f);
    /* Along x through the support: the block below (x in [-1, 0), in root region -1) and the
     * leaf's field box (x in [0, 1]: the cells that read the voxel) are one DATA span of max 1.5;
     * the rest of the leaf is EMPTY. */
    const haze_iray r1 = make_ray(-100.0, 0.5, 0.5, 1.0, 0.0, 0.0);
    const want_span w1[] = {{99.0, 101.0, HAZE_SPAN_DATA, 0.0f, 1.5f},
                            {101.0, 108.0, HAZE_SPAN_EMPTY, 0.0f, 0.0f}};
    expect_spans(t, "x through the voxel's support", &r1, 0.0, HUGE_VAL, w1, 2);
    /* The same from +x toward -x. */
    const haze_iray r2 = make_ray(100.0, -0.5, 0.5, -1.0, 0.0, 0.0);
    const want_span w2[] = {{92.0, 101.0, HAZE_SPAN_DATA, 0.0f, 1.5f}};
    expect_spans(t, "-x through the voxel's support", &r2, 0.0, HUGE_VAL, w2, 1);
    /* On the plane y = 8 (the leaf's upper y face, x in [-1, 8]): the cells there read voxels
     * y = 8 and 9 only, all background, so the whole ray is EMPTY. */
    const haze_iray r3 = make_ray(-100.0, 8.0, 0.5, 1.0, 0.0, 0.0);
    const want_span w3[] = {{99.0, 108.0, HAZE_SPAN_EMPTY, 0.0f, 0.0f}};
    expect_spans(t, "on the face y = 8", &r3, 0.0, HUGE_VAL, w3, 1);
    /* On the edge y = 8, z = 8 likewise. */
    const haze_iray r4 = make_ray(-100.0, 8.0, 8.0, 1.0, 0.0, 0.0);
    expect_spans(t, "on the edge y = z = 8", &r4, 0.0, HUGE_VAL, w3, 1);
    /* On the plane y = -1 (the data box's lower face): inside the box, and DATA (the block below
     * the voxel reads it), though the field there is 0. */
    const haze_iray r5 = make_ray(-100.0, -1.0, 0.5, 1.0, 0.0, 0.0);
    const walk w5 = check_ray(t, "on the face y = -1", &r5, 0.0, HUGE_VAL);
    assert_true(w5.hit);
    assert_true(w5.t_in == 99.0 && w5.t_out == 108.0);
    /* Just outside the data box: a miss. */
    const haze_iray r6 = make_ray(-100.0, -1.0 - 1e-9, 0.5, 1.0, 0.0, 0.0);
    assert_false(check_ray(t, "just below the box", &r6, 0.0, HUGE_VAL).hit);
    haze_tree_destroy(t);
}

/* 4. Tiles at each level beside leaves and beside background: exact span tables. TILE only where
 * a block and the blocks across its upper faces are one value; DATA at the borders. */
static void tiles_at_every_level_beside_leaves_and_background(void **state)
{
    (void)state;
    haze_tree_builder *b = begin_tree(0.0f);
    haze_leaf *leaf = add_leaf(b, 0, 0, 0);
    for (int v = 0; v < HAZE_LEAF_SIZE; ++v) /* 1 + (x + y + z) / 16: max 2.3125 at (7,7,7) */
        leaf->values[v] = 1.0f + (float)((v >> 6) + ((v >> 3) & 7) + (v & 7)) / 16.0f;
    add_tile(b, HAZE_LEVEL_LOWER, 8, 0, 0, 2.0f, true);   /* beside the leaf, +x */
    add_tile(b, HAZE_LEVEL_LOWER, -8, 0, 0, 2.5f, true);  /* beside it, -x, root region -1 */
    add_tile(b, HAZE_LEVEL_UPPER, 128, 0, 0, 3.0f, true); /* beside the leaf's lower node */
    haze_leaf *ones = add_leaf(b, 120, 64, 64);           /* a leaf of 1 beside that tile */
    for (int v = 0; v < HAZE_LEAF_SIZE; ++v)
        ones->values[v] = 1.0f;
    add_tile(b, HAZE_LEVEL_ROOT, 4096, 0, 0, 4.0f, true);     /* beside the leaf's upper node */
    add_tile(b, HAZE_LEVEL_LOWER, 800, 800, 800, 5.0f, true); /* beside background */
    add_tile(b, HAZE_LEVEL_UPPER, 1024, 2048, 1024, 6.0f, false);
    add_tile(b, HAZE_LEVEL_ROOT, 0, 8192, 0, 7.0f, true);
    haze_tree *t = end_tree(b);

    /* Lower tiles either side of the leaf: one DATA span from the data box (x = -9) to x = 16;
     * its max is the largest of 2.5, the leaf's 2.3125 and 2. */
    const haze_iray r1 = make_ray(-20.0, 3.5, 3.5, 1.0, 0.0, 0.0);
    const want_span w1[] = {{11.0, 36.0, HAZE_SPAN_DATA, 0.0f, 2.5f},
                            {36.0, 60.0, HAZE_SPAN_EMPTY, 0.0f, 0.0f}};
    expect_spans(t, "lower tiles beside a leaf", &r1, 0.0, 60.0, w1, 2);

    /* The 128^3 tile of 3 beside the leaf of 1 at (120, 64, 64), along x at y = z = 64.5: the
     * voxel below the leaf (its value reaches x = 119, the lower node's field box) and the leaf
     * are DATA, and the leaf's max is 3, not its own 1, because its cells at x in [127, 128) read
     * the tile. */
    const haze_iray r2 = make_ray(100.0, 64.5, 64.5, 1.0, 0.0, 0.0);
    const want_span w2[] = {{0.0, 19.0, HAZE_SPAN_EMPTY, 0.0f, 0.0f},
                            {19.0, 28.0, HAZE_SPAN_DATA, 0.0f, 3.0f},
                            {28.0, 148.0, HAZE_SPAN_TILE, 3.0f, 3.0f},
                            {148.0, 156.0, HAZE_SPAN_DATA, 0.0f, 3.0f},
                            {156.0, 200.0, HAZE_SPAN_EMPTY, 0.0f, 0.0f}};
    expect_spans(t, "upper tile beside a lower node", &r2, 0.0, 200.0, w2, 5);

    /* The 4096^3 root tile of 4 beside the upper node, along x at y = z = 2000.5: it ends at the
     * data box, x = 8192. */
    const haze_iray r3 = make_ray(4000.0, 2000.5, 2000.5, 1.0, 0.0, 0.0);
    const want_span w3[] = {{0.0, 88.0, HAZE_SPAN_EMPTY, 0.0f, 0.0f},
                            {88.0, 96.0, HAZE_SPAN_DATA, 0.0f, 4.0f},
                            {96.0, 4184.0, HAZE_SPAN_TILE, 4.0f, 4.0f},
                            {4184.0, 4192.0, HAZE_SPAN_DATA, 0.0f, 4.0f}};
    expect_spans(t, "root tile beside an upper node", &r3, 0.0, 4300.0, w3, 4);

    /* An 8^3 tile alone: never TILE (its own upper faces touch background). */
    const haze_iray r4 = make_ray(780.0, 803.5, 803.5, 1.0, 0.0, 0.0);
    const want_span w4[] = {{0.0, 19.0, HAZE_SPAN_EMPTY, 0.0f, 0.0f},
                            {19.0, 28.0, HAZE_SPAN_DATA, 0.0f, 5.0f},
                            {28.0, 40.0, HAZE_SPAN_EMPTY, 0.0f, 0.0f}};
    expect_spans(t, "lower tile beside background", &r4, 0.0, 40.0, w4, 3);

    /* A 128^3 tile alone (inactive: it still has a value). */
    const haze_iray r5 = make_ray(1000.0, 2112.5, 1088.5, 1.0, 0.0, 0.0);
    const want_span w5[] = {{0.0, 16.0, HAZE_SPAN_EMPTY, 0.0f, 0.0f},
                            {16.0, 24.0, HAZE_SPAN_DATA, 0.0f, 6.0f},
                            {24.0, 144.0, HAZE_SPAN_TILE, 6.0f, 6.0f},
                            {144.0, 152.0, HAZE_SPAN_DATA, 0.0f, 6.0f},
                            {152.0, 200.0, HAZE_SPAN_EMPTY, 0.0f, 0.0f}};
    expect_spans(t, "upper tile beside background", &r5, 0.0, 200.0, w5, 5);

    /* A root tile alone, along y; the data box ends at y = 12288. */
    const haze_iray r6 = make_ray(2000.5, 8000.0, 2000.5, 0.0, 1.0, 0.0);
    const want_span w6[] = {{0.0, 184.0, HAZE_SPAN_EMPTY, 0.0f, 0.0f},
                            {184.0, 192.0, HAZE_SPAN_DATA, 0.0f, 7.0f},
                            {192.0, 4280.0, HAZE_SPAN_TILE, 7.0f, 7.0f},
                            {4280.0, 4288.0, HAZE_SPAN_DATA, 0.0f, 7.0f}};
    expect_spans(t, "root tile beside background", &r6, 0.0, HUGE_VAL, w6, 4);

    /* The same tiles along -x, -y and diagonals, against brute force (no table). */
    const struct {
        double o[3], d[3];
    } more[] = {
        {{200.0, 64.5, 64.5}, {-1.0, 0.0, 0.0}},     {{2000.5, 12500.0, 2000.5}, {0.0, -1.0, 0.0}},
        {{-20.0, -20.0, -20.0}, {1.0, 1.0, 1.0}},    {{100.0, 100.0, 100.0}, {1.0, -1.0, -1.0}},
        {{1000.0, 2030.0, 1000.0}, {1.0, 1.0, 1.0}}, {{8300.0, 4200.0, 4200.0}, {-1.0, -1.0, -1.0}},
        {{790.0, 790.0, 790.0}, {0.5, 0.75, 1.0}},   {{4000.0, 128.0, 128.0}, {1.0, 0.0, 0.0}},
        {{-30.0, 8.0, 8.0}, {1.0, 0.0, 0.0}},        {{120.0, 128.0, 64.0}, {1.0, 0.0, 0.0}},
    };
    for (size_t i = 0; i < sizeof more / sizeof more[0]; ++i) {
        const haze_iray r = make_ray(more[i].o[0], more[i].o[1], more[i].o[2], more[i].d[0],
                                     more[i].d[1], more[i].d[2]);
        check_ray(t, "tiles, more directions", &r, 0.0, 5000.0);
    }
    haze_tree_destroy(t);
}

/* 4b. A leaf's DATA bound covers all seven blocks across its upper faces: for each offset c, a
 * leaf of 1 whose seven upper neighbors are 8^3 tiles of 1 except the one at c, of 5, and a short
 * ray that stays inside the leaf's cells that read that tile (so no other span merges in): the
 * field there is 1 + 4 / 2^|c| and the single span's max must be 5. */
static void leaf_bound_covers_all_seven_upper_neighbors(void **state)
{
    (void)state;
    for (int c = 1; c < 8; ++c) {
        haze_tree_builder *b = begin_tree(0.0f);
        haze_leaf *leaf = add_leaf(b, 0, 0, 0);
        for (int v = 0; v < HAZE_LEAF_SIZE; ++v)
            leaf->values[v] = 1.0f;
        for (int e = 1; e < 8; ++e)
            add_tile(b, HAZE_LEVEL_LOWER, 8 * (e & 1), 8 * ((e >> 1) & 1), 8 * (e >> 2),
                     e == c ? 5.0f : 1.0f, true);
        haze_tree *t = end_tree(b);
        double q[3];
        for (int a = 0; a < 3; ++a)
            q[a] = (c >> a) & 1 ? 7.5 : 3.5;
        haze_accessor acc;
        haze_accessor_init(&acc, t);
        const int bits = (c & 1) + ((c >> 1) & 1) + (c >> 2);
        assert_true(field_at(&acc, q) == 1.0 + 4.0 / (double)(1 << bits));
        const haze_iray r = make_ray(q[0], q[1], q[2], -0.25, -0.125, -0.0625);
        const want_span w[] = {{0.0, 1.0, HAZE_SPAN_DATA, 0.0f, 5.0f}};
        expect_spans(t, "inside a leaf beside a tile", &r, 0.0, 1.0, w, 1);
        haze_tree_destroy(t);
    }
}

/* 5. Two adjacent 128^3 tiles of 1 and 3: TILE inside each, DATA where one's footprint reaches
 * the other, and where the second reaches background; the field is exactly each value inside. */
static void adjacent_tiles_of_different_values(void **state)
{
    (void)state;
    haze_tree_builder *b = begin_tree(0.0f);
    add_tile(b, HAZE_LEVEL_UPPER, 0, 0, 0, 1.0f, true);
    add_tile(b, HAZE_LEVEL_UPPER, 128, 0, 0, 3.0f, true);
    add_tile(b, HAZE_LEVEL_LOWER, 16, 200, 16, 1.0f, true); /* two 8^3 tiles side by side */
    add_tile(b, HAZE_LEVEL_LOWER, 24, 200, 16, 3.0f, true);
    haze_tree *t = end_tree(b);
    const haze_iray r = make_ray(-50.0, 64.5, 64.5, 1.0, 0.0, 0.0);
    const want_span w[] = {{49.0, 50.0, HAZE_SPAN_DATA, 0.0f, 1.0f},
                           {50.0, 170.0, HAZE_SPAN_TILE, 1.0f, 1.0f},
                           {170.0, 178.0, HAZE_SPAN_DATA, 0.0f, 3.0f},
                           {178.0, 298.0, HAZE_SPAN_TILE, 3.0f, 3.0f},
                           {298.0, 306.0, HAZE_SPAN_DATA, 0.0f, 3.0f}};
    expect_spans(t, "two upper tiles", &r, 0.0, HUGE_VAL, w, 5);
    /* Reversed: the same blocks, mirrored. */
    const haze_iray rr = make_ray(300.0, 64.5, 64.5, -1.0, 0.0, 0.0);
    const want_span wr[] = {{44.0, 52.0, HAZE_SPAN_DATA, 0.0f, 3.0f},
                            {52.0, 172.0, HAZE_SPAN_TILE, 3.0f, 3.0f},
                            {172.0, 180.0, HAZE_SPAN_DATA, 0.0f, 3.0f},
                            {180.0, 300.0, HAZE_SPAN_TILE, 1.0f, 1.0f},
                            {300.0, 301.0, HAZE_SPAN_DATA, 0.0f, 1.0f}};
    expect_spans(t, "two upper tiles, reversed", &rr, 0.0, HUGE_VAL, wr, 5);
    /* The two 8^3 tiles: all DATA from x = 15 to 32 (the first tile's value reaches x = 15). */
    const haze_iray r2 = make_ray(0.0, 203.5, 19.5, 1.0, 0.0, 0.0);
    const want_span w2[] = {{0.0, 15.0, HAZE_SPAN_EMPTY, 0.0f, 0.0f},
                            {15.0, 32.0, HAZE_SPAN_DATA, 0.0f, 3.0f},
                            {32.0, 40.0, HAZE_SPAN_EMPTY, 0.0f, 0.0f}};
    expect_spans(t, "two lower tiles", &r2, 0.0, 40.0, w2, 3);
    /* Across the shared face diagonally and at grazing angles, against brute force. */
    for (int n = 0; n < 40; ++n) {
        const double a = 0.05 * n;
        const haze_iray g = make_ray(100.0, 64.5 + (double)n, 120.0, 1.0, cos(a), sin(a) - 0.3);
        check_ray(t, "across adjacent tiles", &g, 0.0, 200.0);
    }
    haze_tree_destroy(t);
}

/* 6. Active tiles of value 0 are EMPTY (and not in the data box), next to data. */
static void active_zero_tiles_are_empty(void **state)
{
    (void)state;
    haze_tree_builder *b = begin_tree(0.0f);
    add_pattern_leaf(b, 0, 0, 0);
    add_tile(b, HAZE_LEVEL_LOWER, 16, 0, 0, 0.0f, true);
    add_pattern_leaf(b, 32, 0, 0);
    add_tile(b, HAZE_LEVEL_UPPER, 128, 0, 0, 0.0f, true);
    add_tile(b, HAZE_LEVEL_ROOT, 4096, 0, 0, 0.0f, true);
    haze_tree *t = end_tree(b);
    assert_int_equal(t->data_bbox.max[0], 39);
    /* x in [-1, 8) DATA (leaf and block below), [8, 24) EMPTY (background and the zero tile),
     * [24, 40] DATA (block [24, 32) reads the second leaf). */
    const haze_iray r = make_ray(-10.0, 2.5, 3.5, 1.0, 0.0, 0.0);
    const want_span w[] = {{9.0, 18.0, HAZE_SPAN_DATA, 0.0f, 1.5f},
                           {18.0, 34.0, HAZE_SPAN_EMPTY, 0.0f, 0.0f},
                           {34.0, 50.0, HAZE_SPAN_DATA, 0.0f, 1.5f}};
    expect_spans(t, "zero tile between leaves", &r, 0.0, HUGE_VAL, w, 3);
    /* A tree of active zero tiles only holds no data: every ray misses. */
    haze_tree_builder *b2 = begin_tree(0.0f);
    add_tile(b2, HAZE_LEVEL_ROOT, 0, 0, 0, 0.0f, true);
    add_tile(b2, HAZE_LEVEL_UPPER, 4096, 0, 0, 0.0f, true);
    haze_tree *t2 = end_tree(b2);
    const haze_iray r2 = make_ray(100.0, 100.0, 100.0, 1.0, 0.5, 0.25);
    assert_false(check_ray(t2, "zero tiles only", &r2, 0.0, HUGE_VAL).hit);
    haze_tree_destroy(t2);
    haze_tree_destroy(t);
}

/* 7. The hard rays of ANCHORS.md section 6, against the hard tree, each checked for coverage,
 * soundness, the clip and the visit bound. */
typedef struct hard_ray {
    const char *name;
    double o[3], d[3];
    double t0, t1;
    bool hit;
} hard_ray;

static void hard_rays_table(void **state)
{
    (void)state;
    haze_tree *t = hard_tree();
    const double inf = HUGE_VAL;
    const hard_ray table[] = {
        {"parallel to x", {-20, 3.25, 4.5}, {1, 0, 0}, 0, 200, true},
        {"on the leaf face y = 8", {-20, 8, 3.5}, {1, 0, 0}, 0, inf, true},
        {"on the lower-node face z = 128", {-20, 3.5, 128}, {1, 0, 0}, 0, inf, true},
        {"on the face z = 128, -x", {300, 3.5, 128}, {-1, 0, 0}, 0, inf, true},
        {"on the leaf edge y = z = 8", {-20, 8, 8}, {1, 0, 0}, 0, 100, true},
        {"on the lower edge y = z = 128", {-50, 128, 128}, {1, 0, 0}, 0, 400, true},
        {"on the root edge y = z = 4096", {4000, 4096, 4096}, {1, 0, 0}, 0, 200, true},
        {"on the root edge, -x", {4200, 4096, 4096}, {-1, 0, 0}, 0, inf, true},
        {"on the root face x = 0", {0, 3.5, -100}, {0, 0.25, 1}, 0, inf, true},
        {"parallel to y", {3.5, -20, 123.5}, {0, 1, 0}, 0, 300, true},
        {"parallel to z, on the edge x = y = 0", {0, 0, -30}, {0, 0, 1}, 0, 200, true},
        {"parallel to z, down the edge x = y = 8", {8, 8, 300}, {0, 0, -1}, 0, inf, true},
        {"parallel to z, on the edge x = y = 128", {128, 128, 300}, {0, 0, -1}, 0, inf, true},
        {"in the plane z = 8, diagonal", {-10, -10, 8}, {1, 1, 0}, 0, inf, true},
        {"(1,1,1) through block corners", {-10, -10, -10}, {1, 1, 1}, 0, inf, true},
        {"(1,1,1) through the root corner", {4000, 4000, 4000}, {1, 1, 1}, 0, 200, true},
        {"(-1,-1,-1) through corners", {200, 200, 200}, {-1, -1, -1}, 0, inf, true},
        {"(1,-1,1) through (8,8,8)", {-12, 28, -12}, {1, -1, 1}, 0, 40, true},
        {"(-1,1,-1) through (0,0,0)", {20, -20, 20}, {-1, 1, -1}, 0, 40, true},
        {"generic through the corner (8,8,8)", {-12, -2, 3}, {1, 0.5, 0.25}, 0, 40, true},
        {"generic through (128,128,128)", {108, 118, 123}, {1, 0.5, 0.25}, 0, 40, true},
        {"starts inside a leaf", {3.3, 2.2, 1.1}, {0.3, -0.5, 0.7}, 0, inf, true},
        {"starts on a corner, t0 = 0", {8, 8, 8}, {1, 1, 1}, 0, 20, true},
        {"starts on a corner, backwards", {8, 8, 8}, {-1, -1, -1}, 0, 20, true},
        {"starts on the origin corner, -x", {0, 0, 0}, {-1, 0, 0}, 0, 30, true},
        {"starts inside a tile", {200, 64, 64}, {-1, 0.1, 0.05}, 0, 500, true},
        {"starts inside, tiny range", {3.3, 2.2, 1.1}, {1, 1, 1}, 0, 1e-9, true},
        {"t0 > 0, origin outside", {-100, 3.5, 3.5}, {1, 0, 0}, 95, 110, true},
        {"negative t0", {3.5, 3.5, 3.5}, {1, 0.25, 0}, -50, 50, true},
        {"misses", {-20, 5000, 5000}, {1, 0, 0}, 0, inf, false},
        {"points away", {-5000, 3.5, 3.5}, {-1, 0, 0}, 0, inf, false},
        {"parallel, outside in y", {-20, 4200, 3.5}, {1, 0, 0}, 0, inf, false},
        {"ends before the data", {-5000, 3.5, 3.5}, {1, 0, 0}, 0, 500, false},
        {"negative components", {300, 200, 100}, {-1, -0.7, -0.3}, 0, inf, true},
        {"negative coordinates", {-3.5, -4.5, -20}, {0.1, 0.2, 1}, 0, 40, true},
        {"through a root tile and leaves", {-5000, 3.5, 3.5}, {1, 0, 0}, 0, inf, true},
        {"negative root corner (-4096, 4096)", {-4200, 4200, 4000}, {1, -1, 1}, 0, 300, true},
        {"on the data box face y = -8193", {0.5, -8193, 3.5}, {1, 0, 0}, 0, inf, true},
        {"on the data box face, z = -9", {-5000, 3.5, -9}, {1, 0, 0}, 0, inf, true},
        {"grazing a face at 1e-12", {-20, 8 + 1e-12, 3.5}, {1, 0, 0}, 0, 60, true},
        {"shallow angle to a face", {-20, 7.99, 3.5}, {1, 1e-4, 0}, 0, 500, true},
        {"shallow angle across faces", {-20, 1.0, 3.5}, {1, 0.125, 1e-3}, 0, 300, true},
        {"long, t1 = inf, generic", {-9000, -9000, -3000}, {1.3, 1.1, 0.7}, 0, inf, true},
    };
    for (size_t i = 0; i < sizeof table / sizeof table[0]; ++i) {
        const hard_ray *h = &table[i];
        const haze_iray r = make_ray(h->o[0], h->o[1], h->o[2], h->d[0], h->d[1], h->d[2]);
        const walk w = check_ray(t, h->name, &r, h->t0, h->t1);
        EXPECT(w.hit == h->hit, "hit %d, want %d", w.hit, h->hit);
        if (w.hit) {
            EXPECT(w.n >= 1 && w.samples > 0, "%d spans, %ld samples", w.n, w.samples);
            if (h->t1 - h->t0 > 1e-3)
                EXPECT(w.slivers == 0, "%d spans shorter than 1e-6 of the sample spacing",
                       w.slivers);
        }
    }
    /* Starting inside: t_in is t0 itself. */
    const haze_iray in = make_ray(3.3, 2.2, 1.1, 0.3, -0.5, 0.7);
    const walk wi = check_ray(t, "inside", &in, 0.0, HUGE_VAL);
    assert_true(wi.t_in == 0.0);
    /* t0 > 0 with the segment inside the data box: the clip is [t0, t1] exactly. */
    const haze_iray part = make_ray(-100.0, 3.5, 3.5, 1.0, 0.0, 0.0);
    const walk wp = check_ray(t, "part", &part, 4100.0, 4150.0);
    assert_true(wp.t_in == 4100.0 && wp.t_out == 4150.0);
    haze_tree_destroy(t);
}

/* 7b. Rays far from the origin: eye 1e5 and 1e6 voxels away, and data placed 1e5 and 1e6 voxels
 * out with rays passing near it. Double setup keeps span boundaries exact there. */
static void far_from_the_origin(void **state)
{
    (void)state;
    haze_tree_builder *b = begin_tree(0.0f);
    add_pattern_leaf(b, 0, 0, 0);
    add_pattern_leaf(b, 8, 0, 0);
    haze_tree *near = end_tree(b);
    /* From 1e6 along -x: the data box is x in [-1, 16], so t_in = 1e6 - 16, t_out = 1e6 + 1. */
    const haze_iray r1 = make_ray(1e6, 3.5, 2.25, -1.0, 0.0, 0.0);
    const walk w1 = check_ray(near, "from 1e6 along -x", &r1, 0.0, HUGE_VAL);
    assert_true(w1.hit && w1.t_in == 1e6 - 16.0 && w1.t_out == 1e6 + 1.0);
    const struct {
        const char *name;
        double o[3], target[3];
    } aims[] = {
        {"from (1e5, 1e5, 1e5)", {1e5, 1e5, 1e5}, {3.5, 2.5, 1.5}},
        {"from (-1e6, 3, 4)", {-1e6, 3.0, 4.0}, {12.25, 3.5, 4.5}},
        {"from (1e6, -1e6, 1e6)", {1e6, -1e6, 1e6}, {8.0, 0.0, 0.0}},
        {"from (-1e6, -1e6, -1e6) through (0,0,0)", {-1e6, -1e6, -1e6}, {0.0, 0.0, 0.0}},
        {"from (1e5 + 0.3, 7.7, -1e5)", {1e5 + 0.3, 7.7, -1e5}, {7.9, 0.1, 7.9}},
    };
    for (size_t i = 0; i < sizeof aims / sizeof aims[0]; ++i) {
        const double *o = aims[i].o, *q = aims[i].target;
        /* Through the target at t = 1, onward to t = 2. */
        const haze_iray r = make_ray(o[0], o[1], o[2], q[0] - o[0], q[1] - o[1], q[2] - o[2]);
        const walk w = check_ray(near, aims[i].name, &r, 0.0, 2.0);
        assert_true(w.hit);
        assert_true(w.kinds[HAZE_SPAN_DATA] >= 1);
        /* The clip starts within a voxel-sized t of the target (t = 1 there; 1/|d| per voxel). */
        assert_true(w.t_in > 1.0 - 30.0 / dir_max(&r) && w.t_in < 1.0);
    }
    haze_tree_destroy(near);

    /* Data at 1e5 and 1e6 voxels, rays nearby in every direction. */
    static const int32_t far_origin[][3] = {{100000, 0, 0}, {1000000, -1000000, 1000000}};
    trees_seed(77);
    for (size_t fi = 0; fi < 2; ++fi) {
        const int32_t *fo = far_origin[fi];
        haze_tree_builder *bf = begin_tree(0.0f);
        add_pattern_leaf(bf, fo[0], fo[1], fo[2]);
        add_pattern_leaf(bf, fo[0] - 8, fo[1], fo[2] - 8);
        add_tile(bf, HAZE_LEVEL_LOWER, fo[0] + 8, fo[1], fo[2], 2.0f, true);
        haze_tree *t = end_tree(bf);
        const double x = fo[0], y = fo[1], z = fo[2];
        const struct {
            double o[3], d[3];
        } rays[] = {
            {{x - 30.25, y + 3.5, z + 4.5}, {1, 0, 0}},
            {{x + 3.5, y - 20, z + 3.5}, {0, 1, 0}},
            {{x - 10, y - 10, z - 10}, {1, 1, 1}},
            {{x + 40, y + 30, z + 20}, {-1, -0.75, -0.5}},
            {{x, y, z - 30}, {0, 0, 1}},
            {{x + 8, y + 8, z + 40}, {0, 0, -1}},
            {{x - 20, y + 8, z}, {1, 0, 0}},
            {{x - 20, y + 0.5, z + 0.5}, {1, 1e-30, 0}},
        };
        for (size_t i = 0; i < sizeof rays / sizeof rays[0]; ++i) {
            const haze_iray r = make_ray(rays[i].o[0], rays[i].o[1], rays[i].o[2], rays[i].d[0],
                                         rays[i].d[1], rays[i].d[2]);
            const walk w = check_ray(t, "near far data", &r, 0.0, HUGE_VAL);
            assert_true(w.hit);
        }
        for (int n = 0; n < 40; ++n) {
            haze_iray r;
            double t0, t1;
            random_ray(&r, &t0, &t1, 40);
            for (int a = 0; a < 3; ++a)
                r.origin[a] += (double)fo[a];
            check_ray(t, "random near far data", &r, t0, t1);
        }
        haze_tree_destroy(t);
    }
}

/* 7c. Near-zero direction components: 1e-30 beside 1 is a real (if slow) motion; 1e-250 beside 1
 * moves the ray by less than 1e-240 voxels over the data box, so it is as good as zero. (Tiny
 * directions as a whole, e.g. (1e-250, 0, 0), are rays too: see the regression test below.) */
static void near_zero_direction_components(void **state)
{
    (void)state;
    haze_tree *t = hard_tree();
    const double inf = HUGE_VAL;
    const hard_ray table[] = {
        {"on the face y = 8, rising by 1e-30", {-20, 8, 3.5}, {1, 1e-30, 0}, 0, inf, true},
        {"on the face y = 8, falling by 1e-30", {-20, 8, 3.5}, {1, -1e-30, 0}, 0, inf, true},
        {"on the edge y = z = 8, 1e-250", {-20, 8, 8}, {1, 1e-250, -1e-250}, 0, inf, true},
        {"on the face x = 8, 1e-30 in x", {8, -20, 3.5}, {1e-30, 1, 0}, 0, inf, true},
        {"on the face x = 8, -1e-30 in x", {8, -20, 3.5}, {-1e-30, 1, 0}, 0, inf, true},
        {"just below x = 8, 1e-30 in x", {8 - 1e-13, -20, 3.5}, {1e-30, 1, 0}, 0, inf, true},
        {"1e-30 in x only", {-20, 3.5, 3.5}, {1e-30, 0, 0}, 0, inf, true},
        {"-1e-30 in z only", {3.5, 3.5, 200}, {0, 0, -1e-30}, 0, inf, true},
        {"1e-199 in x only", {-20, 3.5, 3.5}, {1e-199, 0, 0}, 0, inf, true},
        {"1e-30 everywhere but y", {3.5, -20, 3.5}, {1e-30, 1, -1e-30}, 0, inf, true},
        {"1e-250 beside 1 in y and z", {-20, 3.5, 8}, {1, 1e-250, -1e-250}, 0, inf, true},
    };
    for (size_t i = 0; i < sizeof table / sizeof table[0]; ++i) {
        const hard_ray *h = &table[i];
        const haze_iray r = make_ray(h->o[0], h->o[1], h->o[2], h->d[0], h->d[1], h->d[2]);
        const walk w = check_ray(t, h->name, &r, h->t0, h->t1);
        EXPECT(w.hit == h->hit, "hit %d, want %d", w.hit, h->hit);
        if (w.hit)
            EXPECT(w.n >= 1 && w.n < 200, "%d spans", w.n);
    }
    /* 1e-30 alone: the ray crosses the data box, x in [-4105, 4104], at 1e30 of t per voxel. */
    const haze_iray slow = make_ray(-5000.0, 3.5, 3.5, 1e-30, 0.0, 0.0);
    const walk ws = check_ray(t, "1e-30 alone", &slow, 0.0, HUGE_VAL);
    assert_true(ws.hit);
    assert_true(fabs(ws.t_in - (-4105.0 + 5000.0) * 1e30) <= 1e-12 * ws.t_in);
    assert_true(fabs(ws.t_out - (4104.0 + 5000.0) * 1e30) <= 1e-12 * ws.t_out);
    haze_tree_destroy(t);
}

/* 8. Rays init must refuse: zero direction, NaN or infinite origin or direction, empty ranges. */
static void invalid_rays_are_refused(void **state)
{
    (void)state;
    haze_tree *t = one_voxel_tree(0, 0, 0, 1.0f);
    const double nan = (double)NAN, inf = HUGE_VAL;
    const hard_ray table[] = {
        {"zero direction", {3, 3, 3}, {0, 0, 0}, 0, 10, false},
        {"zero direction, outside", {-30, 3, 3}, {0, 0, 0}, 0, inf, false},
        {"NaN origin", {nan, 3, 3}, {1, 0, 0}, 0, inf, false},
        {"NaN origin on a parallel axis", {-30, nan, 3}, {1, 0, 0}, 0, inf, false},
        {"infinite origin", {-inf, 3, 3}, {1, 0, 0}, 0, inf, false},
        {"infinite origin on a parallel axis", {-30, 3, inf}, {1, 0, 0}, 0, inf, false},
        {"NaN direction", {-30, 3, 3}, {1, nan, 0}, 0, inf, false},
        {"infinite direction", {-30, 3, 3}, {inf, 0, 0}, 0, inf, false},
        {"t1 == t0", {-30, 3, 3}, {1, 0, 0}, 31, 31, false},
        {"t1 < t0", {-30, 3, 3}, {1, 0, 0}, 35, 31, false},
        {"NaN t0", {-30, 3, 3}, {1, 0, 0}, nan, 40, false},
        {"NaN t1", {-30, 3, 3}, {1, 0, 0}, 0, nan, false},
    };
    for (size_t i = 0; i < sizeof table / sizeof table[0]; ++i) {
        const hard_ray *h = &table[i];
        const haze_iray r = make_ray(h->o[0], h->o[1], h->o[2], h->d[0], h->d[1], h->d[2]);
        const walk w = check_ray_opt(t, h->name, &r, h->t0, h->t1, false);
        EXPECT(!w.hit, "accepted");
    }
    haze_tree_destroy(t);
    /* An empty tree: nothing to walk, even to infinity. */
    haze_tree *e = end_tree(begin_tree(0.0f));
    const haze_iray r = make_ray(0.5, 0.5, 0.5, 1.0, 0.25, 0.0);
    assert_false(check_ray(e, "empty tree", &r, 0.0, HUGE_VAL).hit);
    assert_false(check_ray(e, "empty tree from -inf", &r, -HUGE_VAL, HUGE_VAL).hit);
    haze_tree_destroy(e);
}

/* 9. The same segment walked both ways gives the same blocks, mirrored: as many spans, the same
 * kinds, values and bounds in reverse order, boundaries at t and 1 - t. Segments are chosen so
 * that B = A + d and -d are exact. */
static void walk_a_segment(const haze_tree *t, const char *name, const double a[3],
                           const double d[3])
{
    static haze_span fwd[MAX_SPANS];
    const haze_iray rf = make_ray(a[0], a[1], a[2], d[0], d[1], d[2]);
    const walk wf = check_ray_opt(t, name, &rf, 0.0, 1.0, false);
    memcpy(fwd, spans, (size_t)wf.n * sizeof fwd[0]);
    const haze_iray rb = make_ray(a[0] + d[0], a[1] + d[1], a[2] + d[2], -d[0], -d[1], -d[2]);
    const walk wb = check_ray_opt(t, name, &rb, 0.0, 1.0, false);
    EXPECT(wf.hit == wb.hit, "forward hit %d, backward %d", wf.hit, wb.hit);
    if (!wf.hit)
        return;
    const double tol = 1e-12;
    EXPECT(fabs(wf.t_in - (1.0 - wb.t_out)) <= tol && fabs(wf.t_out - (1.0 - wb.t_in)) <= tol,
           "clip [%.17g, %.17g] vs mirrored [%.17g, %.17g]", wf.t_in, wf.t_out, 1.0 - wb.t_out,
           1.0 - wb.t_in);
    bool same = wf.n == wb.n;
    for (int i = 0; same && i < wf.n; ++i) {
        const haze_span *f = &fwd[i], *g = &spans[wb.n - 1 - i];
        same = f->kind == g->kind && f->value == g->value && f->max == g->max &&
               fabs(f->t0 - (1.0 - g->t1)) <= tol && fabs(f->t1 - (1.0 - g->t0)) <= tol;
    }
    if (!same) {
        print_error("forward:\n");
        for (int i = 0; i < wf.n; ++i)
            print_error("  [%.17g, %.17g] %s %.9g %.9g\n", fwd[i].t0, fwd[i].t1,
                        kind_name(fwd[i].kind), (double)fwd[i].value, (double)fwd[i].max);
        print_error("backward, mirrored:\n");
        for (int i = wb.n - 1; i >= 0; --i)
            print_error("  [%.17g, %.17g] %s %.9g %.9g\n", 1.0 - spans[i].t1, 1.0 - spans[i].t0,
                        kind_name(spans[i].kind), (double)spans[i].value, (double)spans[i].max);
        EXPECT(false, "forward and backward walks differ");
    }
}

static void forward_and_reverse_walks_mirror(void **state)
{
    (void)state;
    haze_tree *h = hard_tree();
    const struct {
        const char *name;
        double a[3], d[3];
    } fixed[] = {
        {"x on the face y = 8", {-20, 8, 3.5}, {200, 0, 0}},
        {"x on the edge y = z = 128", {-50, 128, 128}, {400, 0, 0}},
        {"z on the edge x = y = 8", {8, 8, -30}, {0, 0, 330}},
        {"(1,1,1) through corners", {-10, -10, -10}, {300, 300, 300}},
        {"(1,-1,1) through (8,8,8)", {-12, 28, -12}, {40, -40, 40}},
        {"generic through (8,8,8)", {-12, -2, 3}, {40, 20, 10}},
        {"through the root tile", {-5000, 3.5, 3.5}, {9000, 0, 0}},
        {"root corner", {4000, 4000, 4000}, {200, 200, 200}},
        {"starting inside", {3.25, 2.25, 1.125}, {60, -100, 140}},
    };
    for (size_t i = 0; i < sizeof fixed / sizeof fixed[0]; ++i)
        walk_a_segment(h, fixed[i].name, fixed[i].a, fixed[i].d);
    haze_tree_destroy(h);

    trees_seed(909);
    ref_model m;
    haze_tree *t = random_tree(&m, NULL, 250, 60);
    for (int n = 0; n < 1500; ++n) {
        /* Dyadic endpoints (multiples of 1/64, some on block planes), so B = A + d exactly. */
        double a[3], b[3], d[3];
        for (int k = 0; k < 3; ++k) {
            a[k] = floor(random_coord(n % 7 == 0 ? 5000 : 350) * 64.0) / 64.0;
            b[k] = floor(random_coord(n % 7 == 0 ? 5000 : 350) * 64.0) / 64.0;
        }
        if (n % 9 == 0)
            b[n % 3] = a[n % 3];
        for (int k = 0; k < 3; ++k)
            d[k] = b[k] - a[k];
        if (d[0] == 0.0 && d[1] == 0.0 && d[2] == 0.0)
            d[0] = 1.0;
        walk_a_segment(t, "random segment", a, d);
    }
    haze_tree_destroy(t);
    free(m.items);
}

/* 10. Empty space is skipped hierarchically: two small leaves 3000 voxels apart, and rays to
 * infinity against a small tree, visit few blocks and return few spans. */
static void empty_space_is_skipped_hierarchically(void **state)
{
    (void)state;
    haze_tree_builder *b = begin_tree(0.0f);
    add_pattern_leaf(b, 0, 0, 0);
    add_pattern_leaf(b, 3000, 0, 0);
    haze_tree *t = end_tree(b);
    /* Along x: DATA x in [-1, 8) (the voxel below + leaf), EMPTY to 2999 (where the second
     * leaf's values reach), DATA to the box end 3008. */
    const haze_iray r = make_ray(-50.0, 3.5, 2.5, 1.0, 0.0, 0.0);
    const want_span w[] = {{49.0, 58.0, HAZE_SPAN_DATA, 0.0f, 1.5f},
                           {58.0, 3049.0, HAZE_SPAN_EMPTY, 0.0f, 0.0f},
                           {3049.0, 3058.0, HAZE_SPAN_DATA, 0.0f, 1.5f}};
    expect_spans(t, "two leaves 3000 apart", &r, 0.0, HUGE_VAL, w, 3);
    haze_hdda it;
    double ti, to;
    assert_true(haze_hdda_init(&it, t, &r, 0.0, HUGE_VAL, &ti, &to));
    haze_span s;
    while (haze_hdda_step(&it, &s)) {
    }
    /* A flat DDA would classify 376 8^3 blocks. The hierarchy classifies 68: 2 root regions; 1 +
     * 24 128^3 blocks (x from -1, and 0 to 3008); 8^3 blocks in the three 128^3 blocks that are
     * not uniform: 1 below the first leaf, 16 in the first leaf's block, 16 in block 22 (its +x
     * neighbor holds the second leaf) and 8 in block 23 up to the box end. */
    assert_true(it.visited <= 70);
    /* Oblique, from one leaf to the other and beyond. */
    const haze_iray o = make_ray(3.5, 3.5, 3.5, 3000.0, 2.0, 1.5);
    const walk wo = check_ray(t, "oblique between leaves", &o, -1.0, HUGE_VAL);
    assert_true(wo.n <= 40);
    assert_true(wo.visited <= 150);
    assert_int_equal(wo.kinds[HAZE_SPAN_TILE], 0);
    /* t1 = inf from far away and from inside: few spans, few blocks. */
    const haze_iray far = make_ray(-1e4, 3.5, 2.5, 1.0, 1e-4, 0.0);
    const walk wf = check_ray(t, "t1 = inf from -1e4", &far, 0.0, HUGE_VAL);
    assert_true(wf.n <= 5 && wf.visited <= 80);
    const haze_iray in = make_ray(3.5, 3.5, 3.5, 0.3, -0.4, 0.5);
    const walk wi = check_ray(t, "t1 = inf from inside", &in, 0.0, HUGE_VAL);
    assert_true(wi.n <= 5 && wi.visited <= 30);
    haze_tree_destroy(t);

    /* A single leaf, a ray to infinity in each octant direction from inside it. */
    haze_tree *one = one_voxel_tree(3, 3, 3, 1.0f);
    for (int oct = 0; oct < 8; ++oct) {
        const haze_iray ro = make_ray(3.25, 3.5, 3.75, oct & 1 ? -1.0 : 0.7, oct & 2 ? -0.3 : 1.0,
                                      oct & 4 ? -0.2 : 0.45);
        const walk wr = check_ray(one, "octant from inside", &ro, 0.0, HUGE_VAL);
        assert_true(wr.hit && wr.n <= 3 && wr.visited <= 20);
    }
    haze_tree_destroy(one);
}

/* 10b. A long walk: 1000 leaves along the diagonal, the (1,1,1) ray through all their corners
 * (three DDA steps per leaf, two of them zero-length touches) is completed, not cut short by the
 * step guard: one DATA span over the whole clip, about 1070 blocks visited. */
static void long_walks_are_completed(void **state)
{
    (void)state;
    haze_tree_builder *b = begin_tree(0.0f);
    for (int32_t i = 0; i < 1000; ++i)
        add_pattern_leaf(b, 8 * i, 8 * i, 8 * i);
    haze_tree *t = end_tree(b);
    const haze_iray r = make_ray(-10.0, -10.0, -10.0, 1.0, 1.0, 1.0);
    const want_span w[] = {{9.0, 8010.0, HAZE_SPAN_DATA, 0.0f, 1.5f}};
    expect_spans(t, "diagonal of 1000 leaves", &r, 0.0, HUGE_VAL, w, 1);
    haze_hdda it;
    double ti, to;
    assert_true(haze_hdda_init(&it, t, &r, 0.0, HUGE_VAL, &ti, &to));
    haze_span s;
    while (haze_hdda_step(&it, &s)) {
    }
    /* 1001 8^3 blocks (the leaves and the one below the first), about 250 32^3 superblocks, 64
     * 128^3 blocks, 3 root regions. */
    assert_true(it.visited >= 1001 && it.visited <= 1400);
    assert_true(it.steps > 3000 && it.steps < it.max_steps);
    /* Off the diagonal: crossings at distinct times, EMPTY and DATA between the leaves. */
    const haze_iray o = make_ray(-10.0, -10.25, -9.75, 1.0, 1.0009765625, 0.9990234375);
    const walk wo = check_ray(t, "near the diagonal", &o, 0.0, HUGE_VAL);
    assert_true(wo.hit && wo.kinds[HAZE_SPAN_DATA] >= 1);
    haze_tree_destroy(t);
}

/* 10c'. No drift: a row of 2000 leaves 24 voxels apart walked along x with a non-dyadic speed
 * alternates DATA (a leaf and the voxel below it) and EMPTY; after thousands of steps every
 * boundary is still within 4 ulp of (x - o) / d, where summing t += delta would have drifted. */
static void span_boundaries_do_not_drift(void **state)
{
    (void)state;
    haze_tree_builder *b = begin_tree(0.0f);
    for (int32_t k = 0; k < 2000; ++k)
        add_pattern_leaf(b, 24 * k, 0, 0);
    haze_tree *t = end_tree(b);
    const double o = -30.3, d = 0.7;
    const haze_iray r = make_ray(o, 3.5, 4.5, d, 0.0, 0.0);
    const walk w = check_ray_opt(t, "a row of 2000 leaves", &r, 0.0, HUGE_VAL, false);
    /* DATA [24k - 1, 24k + 8) and EMPTY [24k + 8, 24k + 23) for every k, from x = -1 to 47992,
     * where a leaf's 32^3 superblock holds only that leaf (its field box starts where the leaf's
     * values reach); where it holds two, the union box covers the gap between them and the
     * block below the second leaf is DATA whole: DATA [24k - 8, 24k + 8). */
    assert_int_equal(w.n, 2 * 2000 - 1);
    double worst = 0.0;
    for (int i = 0; i < w.n; ++i) {
        const int k = i / 2;
        assert_int_equal(spans[i].kind, i % 2 ? HAZE_SPAN_EMPTY : HAZE_SPAN_DATA);
        if (i + 1 == w.n)
            break;
        double x = 24.0 * k + (i % 2 ? 23.0 : 8.0);
        if (i % 2 && fabs(spans[i].t1 - (x - 7.0 - o) / d) < fabs(spans[i].t1 - (x - o) / d))
            x -= 7.0;
        const double exact = (x - o) / d;
        worst = fmax(worst, fabs(spans[i].t1 - exact) / (DBL_EPSILON * exact));
    }
    assert_true(worst <= 4.0);
    haze_tree_destroy(t);
}

/* 10c. Data at the ends of the int32 index range: the last leaf below 2^31 and the first at -2^31.
 * Blocks beyond int32 are background; the cells below -2^31 (whose lower corner is no voxel) are
 * covered by rays entering from below (rays leaving that way: the regression test after this). */
static void data_at_the_int32_limits(void **state)
{
    (void)state;
    const int32_t hi_leaf = INT32_MAX - 7, lo_leaf = INT32_MIN;
    haze_tree_builder *b = begin_tree(0.0f);
    add_pattern_leaf(b, hi_leaf, 0, 0);
    add_pattern_leaf(b, hi_leaf - 8, 8, 0);
    add_pattern_leaf(b, 0, INT32_MAX - 7, INT32_MAX - 7);
    haze_tree *t = end_tree(b);
    const double top = 2147483648.0; /* 2^31: the data box's upper x face */
    const haze_iray r1 = make_ray(top - 100.0, 3.5, 2.5, 1.0, 0.0, 0.0);
    const walk w1 = check_ray(t, "up to 2^31 along x", &r1, 0.0, HUGE_VAL);
    assert_true(w1.hit && w1.t_out == 100.0);
    assert_true(spans[w1.n - 1].kind == HAZE_SPAN_DATA);
    const haze_iray r2 = make_ray(3e9, 7.5, 0.5, -1.0, 0.0, 0.0);
    const walk w2 = check_ray(t, "from 3e9 along -x", &r2, 0.0, 1e9);
    assert_true(w2.hit && w2.t_in == 3e9 - top);
    const haze_iray r3 = make_ray(top - 40.0, -30.0, 0.5, 1.0, 1.0, 0.0);
    check_ray(t, "diagonal near 2^31", &r3, 0.0, HUGE_VAL);
    const haze_iray r4 = make_ray(3.5, top - 30.0, top - 20.0, 0.0, 1.0, 1.0);
    const walk w4 = check_ray(t, "diagonal to (.., 2^31, 2^31)", &r4, 0.0, HUGE_VAL);
    assert_true(w4.hit && w4.t_out == 20.0); /* z reaches 2^31 first */
    haze_tree_destroy(t);

    haze_tree_builder *b2 = begin_tree(0.0f);
    add_pattern_leaf(b2, lo_leaf, 0, 0);
    add_pattern_leaf(b2, lo_leaf, lo_leaf, lo_leaf);
    haze_tree *t2 = end_tree(b2);
    const double bottom = -2147483648.0;
    const haze_iray r5 = make_ray(-3e9, 3.5, 2.5, 1.0, 0.0, 0.0);
    const walk w5 = check_ray(t2, "from -3e9 along +x", &r5, 0.0, 2e9);
    /* The clip starts one voxel below -2^31, and the first span there is DATA. */
    assert_true(w5.hit && w5.t_in == bottom - 1.0 + 3e9);
    assert_true(spans[0].kind == HAZE_SPAN_DATA);
    const haze_iray r6 = make_ray(bottom - 20.0, bottom - 20.0, bottom - 20.0, 1.0, 1.0, 1.0);
    const walk w6 = check_ray(t2, "diagonal into the corner (-2^31)^3", &r6, 0.0, HUGE_VAL);
    assert_true(w6.hit && w6.t_in == 19.0);
    haze_tree_destroy(t2);
}

/* 10d. Regression test (a bug this suite found, now fixed): a ray moving toward -inf into data at
 * -2^31 loses the last voxel of its clip. The clip rightly reaches one voxel below the data box, to
 * -2^31 - 1, where the cells read the voxels at -2^31; but init clamps the top-level block range to
 * INT32_MIN / 4096, the root block that starts at -2^31, so the walk leaves its region at -2^31 and
 * the spans end one voxel short of t_out (on every axis and the diagonal). */
static void rays_leaving_below_int32_min_keep_their_last_voxel(void **state)
{
    (void)state;
    haze_tree_builder *b = begin_tree(0.0f);
    haze_leaf *leaf = add_leaf(b, INT32_MIN, INT32_MIN, INT32_MIN);
    for (int v = 0; v < HAZE_LEAF_SIZE; ++v)
        leaf->values[v] = 1.0f;
    haze_tree *t = end_tree(b);
    const double bottom = -2147483648.0;
    haze_accessor acc;
    haze_accessor_init(&acc, t);
    /* The density that goes missing: half a voxel below -2^31, the field is 0.5. */
    assert_true(field_xyz(&acc, bottom + 3.5, bottom - 0.5, bottom + 2.5) == 0.5);
    const double rays[][6] = {
        {bottom + 100.0, bottom + 3.5, bottom + 2.5, -1.0, 0.0, 0.0},
        {bottom + 3.5, bottom + 100.0, bottom + 2.5, 0.0, -1.0, 0.0},
        {bottom + 3.5, bottom + 2.5, bottom + 100.0, 0.0, 0.0, -1.0},
        {bottom + 50.0, bottom + 50.0, bottom + 50.0, -1.0, -1.0, -1.0},
    };
    int short_walks = 0;
    for (int i = 0; i < 4; ++i) {
        const haze_iray r =
            make_ray(rays[i][0], rays[i][1], rays[i][2], rays[i][3], rays[i][4], rays[i][5]);
        haze_hdda it;
        double ti, to, end = -1.0;
        assert_true(haze_hdda_init(&it, t, &r, 0.0, HUGE_VAL, &ti, &to));
        assert_true(to == (i < 3 ? 101.0 : 51.0)); /* the clip is right: one voxel below -2^31 */
        haze_span s;
        while (haze_hdda_step(&it, &s))
            end = s.t1;
        if (end != to) {
            print_error("regression: ray %d toward -inf: spans end at t %.17g, the clip at %.17g\n",
                        i, end, to);
            ++short_walks;
        }
    }
    haze_tree_destroy(t);
    assert_int_equal(short_walks, 0);
}

/* 11. A ray inside a big constant region (two 4096^3 root tiles of 2 side by side) is one TILE
 * span over the whole clipped range, found with few visits. */
static void constant_region_is_one_tile_span(void **state)
{
    (void)state;
    haze_tree_builder *b = begin_tree(0.0f);
    add_tile(b, HAZE_LEVEL_ROOT, 0, 0, 0, 2.0f, true);
    add_tile(b, HAZE_LEVEL_ROOT, 4096, 0, 0, 2.0f, false);
    haze_tree *t = end_tree(b);
    const haze_iray r = make_ray(100.0, 2000.5, 1500.25, 1.0, 0.125, -0.0625);
    const want_span w[] = {{0.0, 7900.0, HAZE_SPAN_TILE, 2.0f, 2.0f}};
    expect_spans(t, "inside two root tiles", &r, 0.0, 7900.0, w, 1);
    haze_hdda it;
    double ti, to;
    assert_true(haze_hdda_init(&it, t, &r, 0.0, 7900.0, &ti, &to));
    haze_span s;
    while (haze_hdda_step(&it, &s)) {
    }
    /* 2 root regions and about 62 + 8 + 4 128^3 blocks; never the 8^3 level. */
    assert_true(it.visited <= 100);
    /* Reversed, and a ray to infinity that leaves through the +x end: TILE, then DATA. */
    const haze_iray rr = make_ray(8000.0, 2987.5, 1006.25, -1.0, -0.125, 0.0625);
    const want_span wr[] = {{0.0, 7900.0, HAZE_SPAN_TILE, 2.0f, 2.0f}};
    expect_spans(t, "inside two root tiles, reversed", &rr, 0.0, 7900.0, wr, 1);
    const haze_iray out = make_ray(100.0, 2000.5, 1500.25, 1.0, 0.0, 0.0);
    const want_span wo[] = {{0.0, 8084.0, HAZE_SPAN_TILE, 2.0f, 2.0f},
                            {8084.0, 8092.0, HAZE_SPAN_DATA, 0.0f, 2.0f}};
    expect_spans(t, "out of two root tiles", &out, 0.0, HUGE_VAL, wo, 2);
    haze_tree_destroy(t);
}

/* 12. The slab test on its own. */
static void ray_box_slabs(void **state)
{
    (void)state;
    const double lo[3] = {0.0, 0.0, 0.0}, hi[3] = {1.0, 1.0, 1.0};
    double a = -7.0, b = -7.0;
    /* A NaN or infinite origin misses (NaN would otherwise pass every slab comparison). */
    const haze_iray nan_ray = make_ray((double)NAN, 0.5, 0.5, 1.0, 0.0, 0.0);
    assert_false(haze_ray_box(&nan_ray, lo, hi, 0.0, HUGE_VAL, &a, &b));
    const haze_iray inf_ray = make_ray(0.5, (double)INFINITY, 0.5, 0.0, 0.0, 1.0);
    assert_false(haze_ray_box(&inf_ray, lo, hi, 0.0, HUGE_VAL, &a, &b));
    assert_true(a == -7.0 && b == -7.0);
    /* Straight through: [1, 2]. */
    haze_iray r = make_ray(0.5, 0.5, -1.0, 0.0, 0.0, 1.0);
    assert_true(haze_ray_box(&r, lo, hi, 0.0, HUGE_VAL, &a, &b));
    assert_true(a == 1.0 && b == 2.0);
    /* The eye exactly on the planes x = 0 and y = 1, zero direction there: inside. */
    r = make_ray(0.0, 1.0, -1.0, 0.0, 0.0, 1.0);
    assert_true(haze_ray_box(&r, lo, hi, 0.0, HUGE_VAL, &a, &b));
    assert_true(a == 1.0 && b == 2.0);
    /* So is a direction below 1e-200 there, and nothing is NaN. */
    r = make_ray(0.0, 1.0, -1.0, 1e-300, -1e-300, 1.0);
    assert_true(haze_ray_box(&r, lo, hi, 0.0, HUGE_VAL, &a, &b));
    assert_true(a == 1.0 && b == 2.0);
    /* Just off the plane: a miss, outputs untouched. */
    a = b = -7.0;
    r = make_ray(-1e-15, 0.5, -1.0, 0.0, 0.0, 1.0);
    assert_false(haze_ray_box(&r, lo, hi, 0.0, HUGE_VAL, &a, &b));
    r = make_ray(0.5, 1.0 + 1e-15, -1.0, 0.0, 0.0, 1.0);
    assert_false(haze_ray_box(&r, lo, hi, 0.0, HUGE_VAL, &a, &b));
    assert_true(a == -7.0 && b == -7.0);
    /* From inside: t_in = t0, t_out the nearest exit (z: 0.5 / 4). */
    r = make_ray(0.5, 0.5, 0.5, 1.0, 2.0, -4.0);
    assert_true(haze_ray_box(&r, lo, hi, 0.0, HUGE_VAL, &a, &b));
    assert_true(a == 0.0 && b == 0.125);
    /* Negative direction: [1, 1.5]. */
    r = make_ray(0.5, 0.5, 3.0, 0.0, 0.0, -2.0);
    assert_true(haze_ray_box(&r, lo, hi, 0.0, HUGE_VAL, &a, &b));
    assert_true(a == 1.0 && b == 1.5);
    /* The t range clips: [1.25, 1.75] inside [1, 2]; ranges before or after miss. */
    r = make_ray(0.5, 0.5, -1.0, 0.0, 0.0, 1.0);
    assert_true(haze_ray_box(&r, lo, hi, 1.25, 1.75, &a, &b));
    assert_true(a == 1.25 && b == 1.75);
    assert_false(haze_ray_box(&r, lo, hi, 0.0, 0.5, &a, &b));
    assert_false(haze_ray_box(&r, lo, hi, 2.5, HUGE_VAL, &a, &b));
    /* Negative t: the box behind the eye is found for t in (-inf, 0]. */
    assert_true(haze_ray_box(&r, lo, hi, -HUGE_VAL, 0.0, &a, &b) == false);
    r = make_ray(0.5, 0.5, 3.0, 0.0, 0.0, 1.0);
    assert_true(haze_ray_box(&r, lo, hi, -10.0, 0.0, &a, &b));
    assert_true(a == -3.0 && b == -2.0);
    /* Along an edge of the box (two slab planes at once): inside. */
    r = make_ray(1.0, 0.0, -1.0, 0.0, 0.0, 1.0);
    assert_true(haze_ray_box(&r, lo, hi, 0.0, HUGE_VAL, &a, &b));
    assert_true(a == 1.0 && b == 2.0);
    /* Oblique: enters through x = 0 at t = 1, leaves through y = 1 at t = 1.5. */
    r = make_ray(-1.0, -0.5, 0.5, 1.0, 1.0, 0.0);
    assert_true(haze_ray_box(&r, lo, hi, 0.0, HUGE_VAL, &a, &b));
    assert_true(a == 1.0 && b == 1.5);
    /* Zero direction inside: the whole range. */
    r = make_ray(0.5, 0.5, 0.5, 0.0, 0.0, 0.0);
    assert_true(haze_ray_box(&r, lo, hi, 2.0, 3.0, &a, &b));
    assert_true(a == 2.0 && b == 3.0);
    /* A big box far away, hit from 1e6: exact in double. */
    const double flo[3] = {-4097.0, -1.0, -1.0}, fhi[3] = {8.0, 8.0, 8.0};
    r = make_ray(1e6, 3.5, 2.5, -1.0, 0.0, 0.0);
    assert_true(haze_ray_box(&r, flo, fhi, 0.0, HUGE_VAL, &a, &b));
    assert_true(a == 1e6 - 8.0 && b == 1e6 + 4097.0);
}

/* 12b. dir need not be unit length: scaling dir by 2^k and t by 2^-k is the same ray, and every
 * step of the walk commutes with a power-of-two scale, so the span tables must agree exactly (while
 * no component crosses the zero threshold). */
static void compare_scaled(const haze_tree *t, const char *name, const haze_iray *r, double t0,
                           double t1, int k)
{
    static haze_span base[MAX_SPANS];
    const walk w = check_ray_opt(t, name, r, t0, t1, false);
    memcpy(base, spans, (size_t)w.n * sizeof base[0]);
    haze_iray rs = *r;
    for (int a = 0; a < 3; ++a)
        rs.dir[a] = ldexp(r->dir[a], k);
    const walk ws = check_ray(t, name, &rs, ldexp(t0, -k), ldexp(t1, -k));
    EXPECT(ws.hit == w.hit, "scaled by 2^%d: hit %d, unscaled %d", k, ws.hit, w.hit);
    if (!w.hit)
        return;
    EXPECT(ws.t_in == ldexp(w.t_in, -k) && ws.t_out == ldexp(w.t_out, -k),
           "scaled by 2^%d: clip [%.17g, %.17g], want [%.17g, %.17g]", k, ws.t_in, ws.t_out,
           ldexp(w.t_in, -k), ldexp(w.t_out, -k));
    bool same = ws.n == w.n;
    for (int i = 0; same && i < w.n; ++i)
        same = spans[i].t0 == ldexp(base[i].t0, -k) && spans[i].t1 == ldexp(base[i].t1, -k) &&
               spans[i].kind == base[i].kind && spans[i].value == base[i].value &&
               spans[i].max == base[i].max;
    if (!same) {
        print_error("unscaled (%d spans), t scaled by 2^%d:\n", w.n, -k);
        for (int i = 0; i < w.n; ++i)
            print_error("  [%.17g, %.17g] %s\n", ldexp(base[i].t0, -k), ldexp(base[i].t1, -k),
                        kind_name(base[i].kind));
        print_error("scaled:\n");
        dump_spans(&ws);
        EXPECT(false, "scaling dir by 2^%d changed the spans", k);
    }
}

static void scaled_directions_walk_the_same_spans(void **state)
{
    (void)state;
    trees_seed(1212);
    haze_tree *t = sparse_tree(400, 80);
    ref_model m;
    leaves_as_model(t, &m);
    /* 2^-600 ~ 2.4e-181 keeps components >= 1e-3 well above 1e-200. */
    static const int scales[] = {-600, -300, -40, 40, 300, 600};
    int done = 0;
    for (int n = 0; n < 300; ++n) {
        haze_iray r;
        double t0, t1;
        aimed_ray(&m, &r, &t0, &t1);
        bool small = false;
        for (int a = 0; a < 3; ++a)
            small = small || (r.dir[a] != 0.0 && fabs(r.dir[a]) < 1e-3);
        if (small)
            continue;
        compare_scaled(t, "scaled", &r, t0, t1, scales[n % 6]);
        ++done;
    }
    assert_true(done > 200);
    haze_tree_destroy(t);
    free(m.items);
}

/* 12c. Regression test (a bug this suite found, now fixed): direction components below 1e-200 are
 * taken as zero in absolute terms (TINY_DIR), not relative to the ray's other components. A
 * direction that is tiny as a whole, e.g. (1e-250, 0, 0) or (2, 1, 0) * 2^-665, is a valid ray (dir
 * need not be unit length; its t range, ~1e250, is finite), but init refuses it or freezes the axis
 * that is below the threshold while the others move just as far: the walk then misses data the ray
 * crosses. */
static void tiny_directions_are_rays_too(void **state)
{
    (void)state;
    haze_tree_builder *b = begin_tree(0.0f);
    haze_leaf *leaf = add_leaf(b, 0, 48, 0);
    for (int v = 0; v < HAZE_LEAF_SIZE; ++v)
        leaf->values[v] = 1.0f;
    haze_tree *t = end_tree(b);
    /* (2, 1, 0) from (-100, 0.5, 3.5) crosses the leaf at x in [0, 8), y in [50.5, 54.5]. */
    const haze_iray r = make_ray(-100.0, 0.5, 3.5, 2.0, 1.0, 0.0);
    const walk w = check_ray(t, "(2, 1, 0)", &r, 0.0, HUGE_VAL);
    assert_true(w.hit && w.kinds[HAZE_SPAN_DATA] >= 1);
    /* 2^-664 ~ 1.3e-200 and 2^-665 ~ 6.5e-201 straddle TINY_DIR = 1e-200: y is frozen at 0.5. */
    bool failed = false;
    haze_iray rs = r;
    rs.dir[0] = ldexp(1.0, -664);
    rs.dir[1] = ldexp(1.0, -665);
    double ti = -7.0, to = -7.0;
    haze_hdda it;
    if (!haze_hdda_init(&it, t, &rs, 0.0, HUGE_VAL, &ti, &to) || ti != ldexp(w.t_in, 665) ||
        to != ldexp(w.t_out, 665)) {
        print_error("regression: dir (2^-664, 2^-665, 0): clip [%.17g, %.17g], want [%.17g, "
                    "%.17g] (the unscaled clip times 2^665)\n",
                    ti, to, ldexp(w.t_in, 665), ldexp(w.t_out, 665));
        failed = true;
    }
    /* (1e-250, 0, 0) along a leaf: init refuses a ray that crosses it. */
    const haze_iray slow = make_ray(-20.0, 50.5, 3.5, 1e-250, 0.0, 0.0);
    ti = to = -7.0;
    if (!haze_hdda_init(&it, t, &slow, 0.0, HUGE_VAL, &ti, &to)) {
        print_error("regression: dir (1e-250, 0, 0) through the leaf: init returned false\n");
        failed = true;
    } else if (!(fabs(ti - 19e250) <= 1e-12 * 19e250 && fabs(to - 28e250) <= 1e-12 * 28e250)) {
        print_error(
            "regression: dir (1e-250, 0, 0): clip [%.17g, %.17g], want [1.9e251, 2.8e251]\n", ti,
            to);
        failed = true;
    }
    haze_tree_destroy(t);
    assert_false(failed);
}

/* 13. The documented contract for a non-zero background (hdda.h): the walk covers the data box
 * only, so the background outside it carries no density; inside the box, background blocks are
 * TILE spans of its value and sound. (Fog volumes have background 0, where the two agree.) */
/* A walk whose node cache starts from an accessor (haze_hdda_seed: a shadow ray from the primary
 * ray's tree position) hands out the very spans of one that starts from the root, whether the
 * accessor last looked where the ray starts, somewhere else, or at another tree (then it is
 * ignored); the seeded cache is the accessor's. */
static int walk_spans(const haze_tree *t, const haze_iray *r, double t0, double t1,
                      const haze_accessor *seed, haze_span *out, int cap)
{
    haze_hdda it;
    double a, b;
    if (!haze_hdda_init(&it, t, r, t0, t1, &a, &b))
        return 0;
    haze_hdda_seed(&it, seed);
    if (seed != NULL && seed->tree == t)
        assert_ptr_equal(it.acc.leaf, seed->leaf);
    int n = 0;
    haze_span s;
    while (haze_hdda_step(&it, &s) && n < cap)
        out[n++] = s;
    return n;
}

static void seeded_walks_give_the_same_spans(void **state)
{
    (void)state;
    trees_seed(211);
    ref_model m, m2;
    haze_tree *t = random_tree(&m, NULL, 300, 80), *other = random_tree(&m2, NULL, 50, 10);
    enum { CAP = 4096 };
    haze_span *ref = malloc(CAP * sizeof *ref), *got = malloc(CAP * sizeof *got);
    int seeded_in_leaf = 0;
    for (int n = 0; n < 2000; ++n) {
        haze_iray r;
        double t0, t1;
        if (n % 2)
            aimed_ray(&m, &r, &t0, &t1);
        else
            random_ray(&r, &t0, &t1, 400);
        const int nr = walk_spans(t, &r, t0, t1, NULL, ref, CAP);
        if (nr == 0)
            continue;
        int first = 0; /* the first DATA span: where a shadow ray's primary sample would be */
        while (first + 1 < nr && ref[first].kind != HAZE_SPAN_DATA)
            ++first;
        haze_accessor acc;
        const haze_tree *trees[3] = {t, t, other};
        for (int k = 0; k < 3; ++k) {
            haze_accessor_init(&acc, trees[k]);
            const double ts = k == 0 ? 0.5 * (ref[first].t0 + ref[first].t1)
                                     : 0.5 * (ref[0].t0 + ref[nr - 1].t1) + 37.0;
            int32_t ijk[3];
            for (int a = 0; a < 3; ++a)
                ijk[a] = (int32_t)floor(r.origin[a] + ts * r.dir[a]);
            seeded_in_leaf += k == 0 && haze_accessor_leaf(&acc, ijk[0], ijk[1], ijk[2]) != NULL;
            if (k > 0)
                (void)haze_accessor_probe(&acc, ijk[0], ijk[1], ijk[2]);
            const int ng = walk_spans(t, &r, t0, t1, &acc, got, CAP);
            assert_int_equal(ng, nr);
            for (int i = 0; i < nr; ++i) {
                assert_true(got[i].t0 == ref[i].t0 && got[i].t1 == ref[i].t1);
                assert_int_equal(got[i].kind, ref[i].kind);
                assert_true(got[i].value == ref[i].value && got[i].max == ref[i].max);
                assert_ptr_equal(got[i].leaf, ref[i].leaf);
                assert_ptr_equal(got[i].lower, ref[i].lower);
            }
        }
    }
    assert_true(seeded_in_leaf > 100); /* many walks began inside the seed's leaf */
    free(ref);
    free(got);
    haze_tree_destroy(t);
    haze_tree_destroy(other);
    free(m.items);
    free(m2.items);
}

static void nonzero_background_is_clipped_to_the_data_box(void **state)
{
    (void)state;
    haze_tree_builder *b = begin_tree(0.5f);
    haze_leaf *leaf = add_leaf(b, 0, 0, 0);
    leaf->values[0] = 2.0f;
    haze_tree *t = end_tree(b);
    const haze_iray r = make_ray(-50.0, 3.5, 3.5, 1.0, 0.0, 0.0);
    const walk w = check_ray(t, "background 0.5", &r, 0.0, 100.0);
    assert_true(w.hit);
    /* Every slot of the upper node the leaf lives in holds the (non-zero) background, so the data
     * box is that node, [0, 4095]^3, grown by one voxel below: the ray enters at x = -1. */
    assert_close(w.t_in, 49.0, 0.0);
    assert_close(w.t_out, 100.0, 0.0);
    haze_tree_destroy(t);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(random_rays_cover_the_clip_exactly),
        cmocka_unit_test(random_rays_are_sound_against_brute_force),
        cmocka_unit_test(single_voxel_is_found_from_every_side),
        cmocka_unit_test(single_voxel_span_tables),
        cmocka_unit_test(tiles_at_every_level_beside_leaves_and_background),
        cmocka_unit_test(leaf_bound_covers_all_seven_upper_neighbors),
        cmocka_unit_test(adjacent_tiles_of_different_values),
        cmocka_unit_test(active_zero_tiles_are_empty),
        cmocka_unit_test(hard_rays_table),
        cmocka_unit_test(far_from_the_origin),
        cmocka_unit_test(near_zero_direction_components),
        cmocka_unit_test(invalid_rays_are_refused),
        cmocka_unit_test(forward_and_reverse_walks_mirror),
        cmocka_unit_test(empty_space_is_skipped_hierarchically),
        cmocka_unit_test(long_walks_are_completed),
        cmocka_unit_test(span_boundaries_do_not_drift),
        cmocka_unit_test(data_at_the_int32_limits),
        cmocka_unit_test(rays_leaving_below_int32_min_keep_their_last_voxel),
        cmocka_unit_test(constant_region_is_one_tile_span),
        cmocka_unit_test(ray_box_slabs),
        cmocka_unit_test(scaled_directions_walk_the_same_spans),
        cmocka_unit_test(tiny_directions_are_rays_too),
        cmocka_unit_test(seeded_walks_give_the_same_spans),
        cmocka_unit_test(nonzero_background_is_clipped_to_the_data_box),
    };
    return cmocka_run_group_tests_name("hdda", tests, NULL, NULL);
}
