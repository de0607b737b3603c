#define _POSIX_C_SOURCE 200809L
/* bench_sample_cost CSV [FILE.vdb...]: what one density sample and one shadow ray cost.
 *
 * Per volume (a dense 256^3 box of smooth noise built here, then each file's density grid):
 *   dense ns     trilinear from a plain float array of the data box (the hardware limit)
 *   haze ns      the marcher's own sample, haze_sample_clean (the accessor, the leaf's 8 corners,
 *                the clean-up of bad values, the double trilinear), on the same points in the same
 *                order; the two must agree bit for bit
 *   batch ns     the same points through the marcher's batched kernel (haze_sample_kernels_get:
 *                AVX2 when the CPU has it), and through its scalar twin
 *   march ns     a whole absorption march at step 1 along the same rays, per sample
 *   shadow       shadow rays (tau only) from points inside the data to the data's far side:
 *                rays per second for march at step 3 (the default) from the root and from the
 *                tree position of the point each leaves (as a render's start), march at step 1
 *                and exact (both from the tree position)
 * HAZE_SAMPLE_COST_ONLY=dense|haze|avx2|scalar runs one sampling loop 50 times, =exact|march1
 * the step-1 shadow rays alone 5 times (HAZE_SAMPLE_COST_REPS=N: N times), for perf and
 * callgrind; HAZE_SAMPLE_COST_BOX=N makes the box N^3 (callgrind runs a small one).
 * Rays: a pinhole camera's, in scanline order, through the data box, step 1 voxel, samples at the
 * cell centers of the step lattice, kept where the cell's corner lies in a leaf (leaf-interior
 * sampling: the only place the marcher samples). One thread, best of REPS. Prints a markdown table
 * and writes the CSV. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "haze/hdda.h"
#include "haze/integrator.h"
#include "haze/sample_kernels.h"
#include "haze/sampler.h"
#include "haze/tree.h"
#include "haze_bridge.h"

enum { REPS = 5, MAX_POINTS = 4000000, BATCH = 64 };

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts); /* CPU time: the machine is shared */
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Smooth positive noise: a product of triangle waves of incommensurate periods, in
 * (0.05, 1.05); cheap, so that building the box takes no time. */
static double wave(double x)
{
    const double f = x - floor(x);
    return f < 0.5 ? 2.0 * f : 2.0 - 2.0 * f;
}

static float noise(int32_t i, int32_t j, int32_t k)
{
    return (float)(0.05 + wave(i / 23.0 + j / 61.0) * wave(j / 37.0 - k / 53.0) *
                              (0.5 + 0.5 * wave(k / 29.0 + i / 71.0)));
}

static haze_tree *dense_box(int n)
{
    haze_tree_builder *b = NULL;
    if (haze_tree_builder_create(0.0f, &b, NULL) != HAZE_OK)
        return NULL;
    for (int32_t x = 0; x < n; x += 8)
        for (int32_t y = 0; y < n; y += 8)
            for (int32_t z = 0; z < n; z += 8) {
                const int32_t o[3] = {x, y, z};
                uint32_t li;
                if (haze_tree_builder_add_leaf(b, o, &li, NULL) != HAZE_OK)
                    return NULL;
                haze_leaf *leaf = haze_tree_builder_leaf(b, li);
                for (int v = 0; v < HAZE_LEAF_SIZE; ++v)
                    leaf->values[v] = noise(x + (v >> 6), y + ((v >> 3) & 7), z + (v & 7));
                memset(haze_tree_builder_leaf_mask(b, leaf), 0xff, HAZE_LEAF_MASK_WORDS * 8);
            }
    haze_tree *t = NULL;
    return haze_tree_builder_finish(b, NULL, &t, NULL) == HAZE_OK ? t : NULL;
}

/* The data box grown by one voxel, as a dense array x-major like a leaf. */
typedef struct dense {
    int32_t lo[3], n[3];
    float *v;
} dense;

static bool dense_make(const haze_tree *t, dense *d)
{
    size_t count = 1;
    for (int a = 0; a < 3; ++a) {
        d->lo[a] = t->data_bbox.min[a] - 1;
        d->n[a] = t->data_bbox.max[a] - t->data_bbox.min[a] + 4;
        count *= (size_t)d->n[a];
    }
    if (count > ((size_t)1 << 28))
        return false;
    d->v = malloc(count * sizeof *d->v);
    if (d->v == NULL)
        return false;
    haze_accessor acc;
    haze_accessor_init(&acc, t);
    size_t at = 0;
    for (int32_t x = 0; x < d->n[0]; ++x)
        for (int32_t y = 0; y < d->n[1]; ++y)
            for (int32_t z = 0; z < d->n[2]; ++z)
                d->v[at++] = haze_accessor_value(&acc, d->lo[0] + x, d->lo[1] + y, d->lo[2] + z);
    return true;
}

static double dense_sample(const dense *d, const double p[3])
{
    int32_t ijk[3];
    double f[3];
    for (int a = 0; a < 3; ++a) {
        const int32_t t = (int32_t)p[a];
        ijk[a] = t - (p[a] < (double)t);
        f[a] = p[a] - (double)ijk[a];
    }
    const size_t sy = (size_t)d->n[2], sx = sy * (size_t)d->n[1];
    const float *v = &d->v[(size_t)(ijk[0] - d->lo[0]) * sx + (size_t)(ijk[1] - d->lo[1]) * sy +
                           (size_t)(ijk[2] - d->lo[2])];
    const float c[8] = {v[0], v[1], v[sy], v[sy + 1], v[sx], v[sx + 1], v[sx + sy], v[sx + sy + 1]};
    return haze_trilerp_d(c, f[0], f[1], f[2]);
}

/* The rays and, per ray, the range of its leaf-interior sample times in ts[]. */
typedef struct rayset {
    int count;
    haze_iray *rays;
    double *t_in, *t_out; /* the clip to the data box */
    int *first;           /* ray r's samples are ts[first[r] .. first[r + 1]) */
    double *ts;
    int points;
} rayset;

static void rays_make(const haze_tree *t, int count, rayset *rs)
{
    rs->count = 0;
    rs->rays = malloc((size_t)count * sizeof *rs->rays);
    rs->t_in = malloc((size_t)count * sizeof(double));
    rs->t_out = malloc((size_t)count * sizeof(double));
    rs->first = malloc((size_t)(count + 1) * sizeof(int));
    rs->ts = malloc((size_t)MAX_POINTS * sizeof(double));
    rs->points = 0;
    double lo[3], hi[3], c[3], r = 0.0;
    for (int a = 0; a < 3; ++a) {
        lo[a] = t->data_bbox.min[a];
        hi[a] = t->data_bbox.max[a];
        c[a] = 0.5 * (lo[a] + hi[a]);
        r += (hi[a] - lo[a]) * (hi[a] - lo[a]);
    }
    r = sqrt(r);
    haze_accessor acc;
    haze_accessor_init(&acc, t);
    /* A pinhole camera at distance r from the box's center, looking at it from a generic
     * direction; the rays of a side x side tile at its center, half a voxel apart at the box's
     * center, in scanline order (neighbouring rays share cache lines, as a render's do). */
    const int side = (int)sqrt((double)count);
    const double spacing = 0.5 / r;
    const double view[3] = {0.62, 0.48, 0.62}; /* from the center toward the eye, unit */
    const double right[3] = {0.7071067811865476, 0.0, -0.7071067811865476};
    const double up[3] = {-0.3394112549695428, 0.8768124086713189, -0.3394112549695428};
    for (int n = 0; n < side * side && rs->points < MAX_POINTS - 4096; ++n) {
        const double sx = ((n % side) - 0.5 * side) * spacing,
                     sy = ((n / side) - 0.5 * side) * spacing;
        double o[3], d[3], len = 0.0;
        for (int a = 0; a < 3; ++a) {
            o[a] = c[a] + 2.0 * r * view[a];
            d[a] = c[a] + r * (sx * right[a] + sy * up[a]) - o[a];
            len += d[a] * d[a];
        }
        len = sqrt(len);
        haze_iray ray;
        for (int a = 0; a < 3; ++a) {
            ray.origin[a] = o[a];
            ray.dir[a] = d[a] / len;
        }
        double a0, b0;
        if (!haze_hdda_clip(t, &ray, 0.0, HUGE_VAL, &a0, &b0))
            continue;
        rs->first[rs->count] = rs->points;
        for (double k = 0.0; rs->points < MAX_POINTS; k += 1.0) {
            const double ts = a0 + k + 0.5;
            if (ts >= b0)
                break;
            const double p[3] = {ray.origin[0] + ts * ray.dir[0], ray.origin[1] + ts * ray.dir[1],
                                 ray.origin[2] + ts * ray.dir[2]};
            if (haze_accessor_leaf(&acc, (int32_t)floor(p[0]), (int32_t)floor(p[1]),
                                   (int32_t)floor(p[2])) != NULL)
                rs->ts[rs->points++] = ts;
        }
        rs->rays[rs->count] = ray;
        rs->t_in[rs->count] = a0;
        rs->t_out[rs->count] = b0;
        rs->count++;
    }
    rs->first[rs->count] = rs->points;
}

static void rays_free(rayset *rs)
{
    free(rs->rays);
    free(rs->t_in);
    free(rs->t_out);
    free(rs->first);
    free(rs->ts);
}

static double sink;

static double run_dense(const dense *d, const rayset *rs)
{
    double sum = 0.0;
    for (int r = 0; r < rs->count; ++r) {
        const haze_iray *ray = &rs->rays[r];
        for (int i = rs->first[r]; i < rs->first[r + 1]; ++i) {
            const double t = rs->ts[i];
            const double p[3] = {ray->origin[0] + t * ray->dir[0], ray->origin[1] + t * ray->dir[1],
                                 ray->origin[2] + t * ray->dir[2]};
            sum += dense_sample(d, p);
        }
    }
    return sum;
}

static double run_haze(const haze_tree *tree, const rayset *rs)
{
    double sum = 0.0;
    for (int r = 0; r < rs->count; ++r) {
        const haze_iray *ray = &rs->rays[r];
        haze_accessor acc;
        haze_accessor_init(&acc, tree);
        bool bad = false;
        for (int i = rs->first[r]; i < rs->first[r + 1]; ++i) {
            const double t = rs->ts[i];
            const double p[3] = {ray->origin[0] + t * ray->dir[0], ray->origin[1] + t * ray->dir[1],
                                 ray->origin[2] + t * ray->dir[2]};
            sum += haze_sample_trilinear_clean(&acc, p, &bad);
        }
    }
    return sum;
}

static double run_batch(const haze_tree *tree, const rayset *rs, const haze_sample_kernels *k)
{
    double sum = 0.0, out[BATCH];
    for (int r = 0; r < rs->count; ++r) {
        haze_accessor acc;
        haze_accessor_init(&acc, tree);
        for (int i = rs->first[r]; i < rs->first[r + 1]; i += BATCH) {
            const int n = rs->first[r + 1] - i < BATCH ? rs->first[r + 1] - i : BATCH;
            uint64_t bad = 0;
            k->trilinear(&acc, &rs->rays[r], &rs->ts[i], n, out, &bad);
            for (int j = 0; j < n; ++j)
                sum += out[j];
        }
    }
    return sum;
}

/* Whether the three samplers agree bit for bit on every point. */
static bool agree(const haze_tree *tree, const dense *d, const rayset *rs,
                  const haze_sample_kernels *k)
{
    haze_accessor acc;
    double out[1];
    for (int r = 0; r < rs->count; ++r) {
        const haze_iray *ray = &rs->rays[r];
        haze_accessor_init(&acc, tree);
        for (int i = rs->first[r]; i < rs->first[r + 1]; ++i) {
            const double t = rs->ts[i];
            const double p[3] = {ray->origin[0] + t * ray->dir[0], ray->origin[1] + t * ray->dir[1],
                                 ray->origin[2] + t * ray->dir[2]};
            bool bad = false;
            uint64_t kb = 0;
            const double h = haze_sample_trilinear_clean(&acc, p, &bad);
            k->trilinear(&acc, ray, &rs->ts[i], 1, out, &kb);
            if (h != out[0] || (d != NULL && h != dense_sample(d, p)))
                return false;
        }
    }
    return true;
}

static haze_volume volume_of(const haze_tree *t)
{
    haze_volume v;
    memset(&v, 0, sizeof v);
    v.density = t;
    haze_material m = HAZE_MATERIAL_DEFAULT;
    m.model = HAZE_MODEL_ABSORPTION;
    m.sigma = 0.05;
    v.material = m;
    return v;
}

static haze_ray world_ray(const haze_tree *t, const haze_iray *ir)
{
    haze_ray w;
    haze_affine_point((const double(*)[4])t->index_to_world, ir->origin, w.origin);
    double e[3] = {ir->origin[0] + ir->dir[0], ir->origin[1] + ir->dir[1],
                   ir->origin[2] + ir->dir[2]},
           we[3], len = 0.0;
    haze_affine_point((const double(*)[4])t->index_to_world, e, we);
    for (int a = 0; a < 3; ++a) {
        w.dir[a] = we[a] - w.origin[a];
        len += w.dir[a] * w.dir[a];
    }
    for (int a = 0; a < 3; ++a)
        w.dir[a] /= sqrt(len);
    return w;
}

/* A whole march at step 1 along every ray: seconds and samples. */
static double run_march(const haze_tree *t, const rayset *rs, uint64_t *samples)
{
    const haze_volume v = volume_of(t);
    haze_integrate_options o = HAZE_INTEGRATE_OPTIONS_DEFAULT;
    o.step_voxels = 1.0;
    o.t_min = 0.0;
    haze_integrator in;
    haze_integrator_init(&in, &v, &o);
    haze_counters c;
    memset(&c, 0, sizeof c);
    const double t0 = now_s();
    for (int r = 0; r < rs->count; ++r) {
        const haze_ray w = world_ray(t, &rs->rays[r]);
        haze_ray_result res;
        haze_integrator_ray(&in, &w, 0.0, HUGE_VAL, 0.5, &res, &c);
        sink += res.optical_depth[0];
    }
    *samples = c.samples;
    return now_s() - t0;
}

/* Shadow rays from the middle of each ray's clip toward its exit: seconds and samples. With
 * `from`, each starts from the tree position of the point it leaves (an accessor that looked
 * there, as the primary ray's has when it asks for the light), else from the root. */
static double run_shadow(const haze_tree *t, const rayset *rs, haze_estimator e, double step,
                         bool from, uint64_t *samples, double *mean_T)
{
    haze_volume v = volume_of(t);
    haze_integrate_options o = HAZE_INTEGRATE_OPTIONS_DEFAULT;
    o.estimator = e;
    o.step_voxels = step;
    o.t_min = 1e-9;
    haze_counters c;
    memset(&c, 0, sizeof c);
    haze_medium m;
    haze_medium_init(&m, &v, &o, true);
    double sum_T = 0.0;
    haze_ray *ws = malloc((size_t)rs->count * sizeof *ws);
    haze_accessor *at = malloc((size_t)rs->count * sizeof *at);
    for (int r = 0; r < rs->count; ++r) {
        haze_iray start = rs->rays[r];
        const double mid = 0.5 * (rs->t_in[r] + rs->t_out[r]);
        for (int a = 0; a < 3; ++a)
            start.origin[a] += mid * start.dir[a];
        ws[r] = world_ray(t, &start);
        haze_accessor_init(&at[r], t);
        haze_accessor_leaf(&at[r], (int32_t)floor(start.origin[0]), (int32_t)floor(start.origin[1]),
                           (int32_t)floor(start.origin[2]));
    }
    const double t0 = now_s();
    for (int r = 0; r < rs->count; ++r) {
        haze_ray_result res;
        haze_medium_shadow_ray_from(&m, &ws[r], 0.0, HUGE_VAL, HUGE_VAL, 0.5, from ? &at[r] : NULL,
                                    &res, &c);
        sum_T += exp(-res.optical_depth[0]);
    }
    const double s = now_s() - t0;
    free(ws);
    free(at);
    *samples = c.samples;
    *mean_T = sum_T / rs->count;
    return s;
}

typedef struct row {
    char name[64];
    int rays;
    int points;
    double dense_ns, haze_ns, batch_ns, scalar_ns, march_ns;
    double shadow3_rps, shadow1_rps, exact_rps;
    double shadow3_from_rps; /* step 3, each ray from its start's tree position */
    double shadow3_spr, shadow1_spr, exact_cpr; /* samples (cells) per shadow ray */
    bool identical;
    const char *kernel;
} row;

static double best(double (*fn)(const void *), const void *ctx, double *keep)
{
    double b = HUGE_VAL;
    for (int i = 0; i < REPS; ++i) {
        const double t0 = now_s();
        *keep += fn(ctx);
        const double s = now_s() - t0;
        b = s < b ? s : b;
    }
    return b;
}

typedef struct job {
    const haze_tree *tree;
    const dense *d;
    const rayset *rs;
    const haze_sample_kernels *k;
} job;

static double job_dense(const void *p)
{
    const job *j = p;
    return run_dense(j->d, j->rs);
}
static double job_haze(const void *p)
{
    const job *j = p;
    return run_haze(j->tree, j->rs);
}
static double job_batch(const void *p)
{
    const job *j = p;
    return run_batch(j->tree, j->rs, j->k);
}

static void measure(const char *name, const haze_tree *t, int ray_count, row *out)
{
    memset(out, 0, sizeof *out);
    snprintf(out->name, sizeof out->name, "%s", name);
    rayset rs;
    rays_make(t, ray_count, &rs);
    const char *only = getenv("HAZE_SAMPLE_COST_ONLY"); /* for perf and callgrind: one loop */
    if (only != NULL && (strcmp(only, "exact") == 0 || strcmp(only, "march1") == 0)) {
        /* Shadow rays alone (exact, or march at step 1), 5 times over. */
        const haze_estimator e =
            strcmp(only, "exact") == 0 ? HAZE_ESTIMATOR_EXACT : HAZE_ESTIMATOR_MARCH;
        uint64_t s = 0;
        double mT = 0.0;
        const char *reps = getenv("HAZE_SAMPLE_COST_REPS"); /* longer runs, for timing them */
        const int times = reps != NULL && atoi(reps) > 0 ? atoi(reps) : 5;
        for (int i = 0; i < times; ++i)
            sink += run_shadow(t, &rs, e, 1.0, true, &s, &mT);
        rays_free(&rs);
        return;
    }
    dense d;
    const bool have_dense = dense_make(t, &d);
    const haze_sample_kernels *k = haze_sample_kernels_get();
    const haze_sample_kernels *ks = haze_sample_kernels_scalar();
    out->kernel = k->name;
    out->rays = rs.count;
    out->points = rs.points;
    out->identical = agree(t, have_dense ? &d : NULL, &rs, k) && agree(t, NULL, &rs, ks);
    const double n = rs.points > 0 ? (double)rs.points : 1.0;
    job j = {t, &d, &rs, k}, js = {t, &d, &rs, ks};
    if (only != NULL) { /* one sampling loop, 50 times */
        if (strcmp(only, "none") == 0)
            exit(0);
        double (*fn)(const void *) = strcmp(only, "dense") == 0  ? job_dense
                                     : strcmp(only, "haze") == 0 ? job_haze
                                                                 : job_batch;
        const job *jj = strcmp(only, "scalar") == 0 ? &js : &j;
        for (int i = 0; i < 50; ++i)
            sink += fn(jj);
        exit(0);
    }
    double keep = 0.0;
    out->dense_ns = have_dense ? 1e9 * best(job_dense, &j, &keep) / n : -1.0;
    out->haze_ns = 1e9 * best(job_haze, &j, &keep) / n;
    out->batch_ns = 1e9 * best(job_batch, &j, &keep) / n;
    out->scalar_ns = 1e9 * best(job_batch, &js, &keep) / n;
    sink += keep;
    double bm = HUGE_VAL, b3 = HUGE_VAL, b3f = HUGE_VAL, b1 = HUGE_VAL, be = HUGE_VAL, mT;
    uint64_t sm = 0, s3 = 0, s1 = 0, se = 0;
    for (int i = 0; i < 3; ++i) {
        bm = fmin(bm, run_march(t, &rs, &sm));
        b3 = fmin(b3, run_shadow(t, &rs, HAZE_ESTIMATOR_MARCH, 3.0, false, &s3, &mT));
        b3f = fmin(b3f, run_shadow(t, &rs, HAZE_ESTIMATOR_MARCH, 3.0, true, &s3, &mT));
        b1 = fmin(b1, run_shadow(t, &rs, HAZE_ESTIMATOR_MARCH, 1.0, true, &s1, &mT));
        be = fmin(be, run_shadow(t, &rs, HAZE_ESTIMATOR_EXACT, 1.0, true, &se, &mT));
    }
    out->march_ns = 1e9 * bm / (sm > 0 ? (double)sm : 1.0);
    out->shadow3_rps = rs.count / b3;
    out->shadow3_from_rps = rs.count / b3f;
    out->shadow1_rps = rs.count / b1;
    out->exact_rps = rs.count / be;
    out->shadow3_spr = (double)s3 / rs.count;
    out->shadow1_spr = (double)s1 / rs.count;
    out->exact_cpr = (double)se / rs.count;
    if (have_dense)
        free(d.v);
    rays_free(&rs);
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: bench_sample_cost CSV [FILE.vdb...] [--quick]\n");
        return 2;
    }
    bool quick = false;
    for (int i = 2; i < argc; ++i)
        quick = quick || strcmp(argv[i], "--quick") == 0;
    const int ray_count = quick ? 1024 : 4096;
    row rows[8];
    int nrows = 0;
    const char *side = getenv("HAZE_SAMPLE_COST_BOX"); /* a smaller box, for callgrind */
    haze_tree *box = dense_box(side != NULL && atoi(side) >= 16 ? atoi(side) & ~7 : 256);
    if (box == NULL) {
        fprintf(stderr, "bench_sample_cost: cannot build the 256^3 box\n");
        return 1;
    }
    measure("dense box 256^3", box, ray_count, &rows[nrows++]);
    haze_tree_destroy(box);
    for (int i = 2; i < argc && nrows < 8; ++i) {
        if (strcmp(argv[i], "--quick") == 0)
            continue;
        haze_tree *t = NULL;
        haze_error err;
        if (haze_vdb_load(argv[i], "density", NULL, &t, NULL, &err) != HAZE_OK) {
            fprintf(stderr, "%s\n", err.message);
            return 1;
        }
        const char *base = strrchr(argv[i], '/');
        measure(base ? base + 1 : argv[i], t, ray_count, &rows[nrows++]);
        haze_tree_destroy(t);
    }
    FILE *csv = fopen(argv[1], "w");
    if (csv == NULL) {
        fprintf(stderr, "%s: cannot write\n", argv[1]);
        return 1;
    }
    fprintf(csv, "volume,rays,points,dense_ns,haze_ns,batch_ns,scalar_ns,kernel,march_ns,"
                 "haze_over_dense,shadow3_rays_per_s,shadow3_from_rays_per_s,shadow1_rays_per_s,"
                 "exact_rays_per_s,"
                 "shadow3_samples_per_ray,shadow1_samples_per_ray,exact_cells_per_ray,"
                 "exact_over_march1_cost,identical\n");
    printf("| volume | points | dense ns | haze ns | batch ns (%s) | scalar batch ns | march ns | "
           "batch/dense | shadow rays/s step 3 from root | from tree position | step 1 | exact | "
           "exact/step-1 cost | bit-identical |\n",
           rows[0].kernel);
    printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    double worst = 0.0;
    for (int i = 0; i < nrows; ++i) {
        const row *r = &rows[i];
        const double ratio = r->dense_ns > 0.0 ? r->batch_ns / r->dense_ns : -1.0;
        const double cost = r->shadow1_rps / r->exact_rps;
        worst = ratio > worst ? ratio : worst;
        printf("| %s | %d | %.1f | %.1f | %.1f | %.1f | %.1f | %.2f | %.0f | %.0f | %.0f | %.0f | "
               "%.2f | %s |\n",
               r->name, r->points, r->dense_ns, r->haze_ns, r->batch_ns, r->scalar_ns, r->march_ns,
               ratio, r->shadow3_rps, r->shadow3_from_rps, r->shadow1_rps, r->exact_rps, cost,
               r->identical ? "yes" : "NO");
        fprintf(csv,
                "%s,%d,%d,%.2f,%.2f,%.2f,%.2f,%s,%.2f,%.3f,%.0f,%.0f,%.0f,%.0f,%.1f,%.1f,%.1f,%.3f,"
                "%d\n",
                r->name, r->rays, r->points, r->dense_ns, r->haze_ns, r->batch_ns, r->scalar_ns,
                r->kernel, r->march_ns, ratio, r->shadow3_rps, r->shadow3_from_rps, r->shadow1_rps,
                r->exact_rps, r->shadow3_spr, r->shadow1_spr, r->exact_cpr, cost,
                r->identical ? 1 : 0);
    }
    fclose(csv);
    if (sink == 1.2345)
        printf("\n");
    for (int i = 0; i < nrows; ++i)
        if (!rows[i].identical) {
            fprintf(stderr, "bench_sample_cost: %s: the samplers disagree\n", rows[i].name);
            return 1;
        }
    printf("\nresult: leaf_sample_vs_dense %.2f\n", worst);
    return 0;
}
