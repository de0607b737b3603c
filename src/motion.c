/* Motion blur's preparation: the velocity's speed bounds and each grid's reach. See motion.h and
 * docs/motion_blur.md. */
#include "haze/motion.h"

#include "motion_blocks.h"

#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* ---- Walking a tree's stored blocks -------------------------------------------------------- */

/* fn(ctx, origin, log2 size, value) for every leaf (value its max) and every tile (its value) of
 * tree; stops, returning false, when fn does. */
typedef bool (*block_fn)(void *ctx, const int32_t origin[3], int log2, float value);

static bool walk_blocks(const haze_tree *t, block_fn fn, void *ctx)
{
    for (uint32_t i = 0; i < t->leaf_count; ++i)
        if (!fn(ctx, t->leaves[i].origin, HAZE_LEAF_LOG2, t->leaves[i].max))
            return false;
    for (uint32_t i = 0; i < t->lower_count; ++i) {
        const haze_lower *l = &t->lowers[i];
        for (uint32_t n = 0; n < HAZE_LOWER_SIZE; ++n) {
            if (haze_mask_on(l->child_mask, n))
                continue;
            const int32_t o[3] = {l->origin[0] + (int32_t)(n >> 8) * 8,
                                  l->origin[1] + (int32_t)((n >> 4) & 15u) * 8,
                                  l->origin[2] + (int32_t)(n & 15u) * 8};
            if (l->slots[n].value != t->background && !fn(ctx, o, 3, l->slots[n].value))
                return false;
        }
    }
    for (uint32_t i = 0; i < t->upper_count; ++i) {
        const haze_upper *u = &t->uppers[i];
        for (uint32_t n = 0; n < HAZE_UPPER_SIZE; ++n) {
            if (haze_mask_on(u->child_mask, n))
                continue;
            const int32_t o[3] = {u->origin[0] + (int32_t)(n >> 10) * 128,
                                  u->origin[1] + (int32_t)((n >> 5) & 31u) * 128,
                                  u->origin[2] + (int32_t)(n & 31u) * 128};
            if (u->slots[n].value != t->background && !fn(ctx, o, 7, u->slots[n].value))
                return false;
        }
    }
    for (uint32_t r = 0; r < t->root_count; ++r)
        if (t->roots[r].child == HAZE_NO_CHILD &&
            !fn(ctx, t->roots[r].origin, 12, t->roots[r].value))
            return false;
    return true;
}

/* ---- Speeds --------------------------------------------------------------------------------- */

typedef struct speeds {
    const haze_tree *const *v;
    block_map leaves;    /* per 8^3 leaf block (velocity index space): its largest |v| */
    double tiles;        /* a bound of |v| wherever no leaf is: tiles and the background */
    double tile_comp[3]; /* per component, the largest |value| of its tiles and background */
    double max;          /* over everything */
    double scale;        /* leaf speeds are as stored: times this in the render's world */
    bool finite, memory; /* every value finite; no allocation failed */
} speeds;

static bool leaf_speed(void *ctx, const int32_t o[3], int log2, float value)
{
    speeds *s = ctx;
    if (log2 != HAZE_LEAF_LOG2) {
        /* A tile of one component: it bounds that component where it lies. */
        (void)value;
        return true;
    }
    const haze_leaf *own[3];
    float tile[3];
    for (int c = 0; c < 3; ++c) {
        haze_accessor acc;
        haze_accessor_init(&acc, s->v[c]);
        const haze_probe p = haze_accessor_probe(&acc, o[0], o[1], o[2]);
        own[c] = p.level == HAZE_LEVEL_LEAF ? p.leaf : NULL;
        tile[c] = p.value;
    }
    double top = 0.0;
    for (int n = 0; n < HAZE_LEAF_SIZE; ++n) {
        double q = 0.0;
        for (int c = 0; c < 3; ++c) {
            const double x = own[c] != NULL ? (double)own[c]->values[n] : (double)tile[c];
            q += x * x;
        }
        if (!isfinite(q)) {
            s->finite = false;
            return false;
        }
        if (q > top)
            top = q;
    }
    const int32_t k[3] = {o[0] >> 3, o[1] >> 3, o[2] >> 3};
    const double speed = sqrt(top);
    if (!haze_block_map_put(&s->leaves, k, (float)speed * (1.0f + FLT_EPSILON))) {
        s->memory = false;
        return false;
    }
    if (speed > s->max)
        s->max = speed;
    return true;
}

typedef struct tile_scan {
    double *bound;
    bool finite;
} tile_scan;

static bool tile_component(void *ctx, const int32_t o[3], int log2, float value)
{
    (void)o;
    tile_scan *t = ctx;
    if (log2 == HAZE_LEAF_LOG2)
        return true;
    if (!isfinite(value)) {
        t->finite = false;
        return false;
    }
    if (fabs((double)value) > *t->bound)
        *t->bound = fabs((double)value);
    return true;
}

static haze_status speeds_build(speeds *s, const haze_tree *const v[3], double scale,
                                haze_error *err)
{
    memset(s, 0, sizeof *s);
    s->v = v;
    s->finite = s->memory = true;
    if (!haze_block_map_init(&s->leaves, 1024))
        return haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "velocity: out of memory");
    for (int c = 0; c < 3; ++c) {
        if (!isfinite(v[c]->background))
            return haze_fail(err, HAZE_ERR_INVALID_ARG,
                             "velocity '%s': the background is not finite", v[c]->name);
        s->tile_comp[c] = fabs((double)v[c]->background);
        tile_scan t = {&s->tile_comp[c], true};
        (void)walk_blocks(v[c], tile_component, &t);
        if (!t.finite)
            return haze_fail(err, HAZE_ERR_INVALID_ARG, "velocity '%s': a tile value is not finite",
                             v[c]->name);
    }
    for (int c = 0; c < 3 && s->finite && s->memory; ++c)
        (void)walk_blocks(v[c], leaf_speed, s);
    if (!s->memory)
        return haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "velocity: out of memory");
    if (!s->finite)
        return haze_fail(err, HAZE_ERR_INVALID_ARG,
                         "velocity '%s': a voxel value is not finite (NaN or infinite)",
                         v[0]->name);
    s->tiles = sqrt(s->tile_comp[0] * s->tile_comp[0] + s->tile_comp[1] * s->tile_comp[1] +
                    s->tile_comp[2] * s->tile_comp[2]);
    if (s->tiles > s->max)
        s->max = s->tiles;
    /* In the render's world: every bound times the transform's norm. */
    s->scale = scale;
    s->tiles *= scale;
    s->max *= scale;
    return HAZE_OK;
}

/* The world box [lo, hi] as an index box of tree (the bounds of its corners). */
static void world_to_index_box(const haze_tree *t, const double lo[3], const double hi[3],
                               double ilo[3], double ihi[3])
{
    for (int a = 0; a < 3; ++a) {
        ilo[a] = HUGE_VAL;
        ihi[a] = -HUGE_VAL;
    }
    for (int c = 0; c < 8; ++c) {
        const double w[3] = {c & 1 ? hi[0] : lo[0], c & 2 ? hi[1] : lo[1], c & 4 ? hi[2] : lo[2]};
        double q[3];
        haze_affine_point((const double(*)[4])t->world_to_index, w, q);
        for (int a = 0; a < 3; ++a) {
            ilo[a] = fmin(ilo[a], q[a]);
            ihi[a] = fmax(ihi[a], q[a]);
        }
    }
}

/* A bound of |v| over the world box [lo, hi]: the largest leaf speed among the velocity's 8^3
 * blocks whose voxels a trilinear footprint in the box reads, and the tiles' bound; the global
 * largest when the box spans more than 4096 blocks. */
static double speed_over(const speeds *s, const double lo[3], const double hi[3])
{
    double ilo[3], ihi[3];
    world_to_index_box(s->v[0], lo, hi, ilo, ihi);
    int64_t b0[3], b1[3], n = 1;
    for (int a = 0; a < 3; ++a) {
        if (!(fabs(ilo[a]) < 1e9 && fabs(ihi[a]) < 1e9))
            return s->max;
        b0[a] = (int64_t)floor((floor(ilo[a]) - 1.0) / 8.0);
        b1[a] = (int64_t)floor((floor(ihi[a]) + 1.0) / 8.0);
        n *= b1[a] - b0[a] + 1;
    }
    if (n > 4096)
        return s->max;
    double top = s->tiles;
    for (int64_t x = b0[0]; x <= b1[0]; ++x)
        for (int64_t y = b0[1]; y <= b1[1]; ++y)
            for (int64_t z = b0[2]; z <= b1[2]; ++z) {
                const int32_t k[3] = {(int32_t)x, (int32_t)y, (int32_t)z};
                const double v = (double)haze_block_map_get(&s->leaves, k) * s->scale;
                if (v > top)
                    top = v;
            }
    return top;
}

/* ---- Reach ---------------------------------------------------------------------------------- */

#define REACH_MAX_BLOCKS 2000000u

typedef struct reach_job {
    const haze_tree *grid;
    const speeds *sp;
    double t_max;       /* max(|open_s|, |close_s|) */
    double row_norm[3]; /* |row a| of the grid's world-to-index linear part */
    int log2;           /* the reach's block size */
    block_map out;
    block_map dest_speed; /* per reach block: a bound of |v| on it (world units per second) */
    bool too_many, memory;
} reach_job;

static bool reach_block(void *ctx, const int32_t o[3], int log2, float value)
{
    reach_job *j = ctx;
    /* Cleaned as the samplers clean: only positive values are seen; infinite bounds as FLT_MAX. */
    if (!(value > 0.0f))
        return true;
    const float m = value <= FLT_MAX ? value : FLT_MAX;
    const double size = (double)(1 << log2);
    /* Where the block's trilinear field reaches, in index and world space. */
    double lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
        lo[a] = (double)o[a] - 1.0;
        hi[a] = (double)o[a] + size;
    }
    double wlo[3], whi[3];
    {
        const haze_ibox b = {{(int32_t)lo[0], (int32_t)lo[1], (int32_t)lo[2]},
                             {(int32_t)hi[0], (int32_t)hi[1], (int32_t)hi[2]}};
        (void)haze_ibox_world_bounds(j->grid->index_to_world, &b, wlo, whi);
    }
    /* The velocity near it: where a point that reads it can be, at most max_displacement away. */
    const double D = j->sp->max * j->t_max;
    double slo[3], shi[3];
    for (int a = 0; a < 3; ++a) {
        slo[a] = wlo[a] - D;
        shi[a] = whi[a] + D;
    }
    const double r = speed_over(j->sp, slo, shi) * j->t_max;
    const double bs = (double)(1 << j->log2);
    int64_t b0[3], b1[3], n = 1;
    for (int a = 0; a < 3; ++a) {
        /* Grown by the displacement and one voxel more (the tricubic footprint's extra reach). */
        const double grow = r * j->row_norm[a] * (1.0 + 1e-9) + 1.0;
        b0[a] = (int64_t)floor(floor(lo[a] - grow) / bs);
        b1[a] = (int64_t)floor(ceil(hi[a] + grow) / bs);
        if (b0[a] < INT32_MIN / 4096 || b1[a] > INT32_MAX / 4096) {
            j->too_many = true;
            return false;
        }
        n *= b1[a] - b0[a] + 1;
    }
    if (n > (int64_t)REACH_MAX_BLOCKS) {
        j->too_many = true;
        return false;
    }
    for (int64_t x = b0[0]; x <= b1[0]; ++x)
        for (int64_t y = b0[1]; y <= b1[1]; ++y)
            for (int64_t z = b0[2]; z <= b1[2]; ++z) {
                const int32_t k[3] = {(int32_t)x, (int32_t)y, (int32_t)z};
                /* A point of block k reads x - v(x) t, v its own velocity: it sees this block only
                 * when the block is within the displacement its velocity allows. */
                const double kb[3] = {(double)x * bs, (double)y * bs, (double)z * bs};
                float sd = 0.0f;
                if (!haze_block_map_find(&j->dest_speed, k, &sd)) {
                    double klo[3], khi[3];
                    const haze_ibox kbox = {
                        {(int32_t)kb[0], (int32_t)kb[1], (int32_t)kb[2]},
                        {(int32_t)(kb[0] + bs), (int32_t)(kb[1] + bs), (int32_t)(kb[2] + bs)}};
                    (void)haze_ibox_world_bounds(j->grid->index_to_world, &kbox, klo, khi);
                    sd = (float)(speed_over(j->sp, klo, khi) * (1.0 + 1e-6));
                    if (!haze_block_map_put(&j->dest_speed, k, sd)) {
                        j->memory = false;
                        return false;
                    }
                }
                bool sees = true;
                for (int a = 0; a < 3 && sees; ++a) {
                    const double gap = fmax(0.0, fmax(kb[a] - hi[a], lo[a] - (kb[a] + bs)));
                    sees = gap <= (double)sd * j->t_max * j->row_norm[a] * (1.0 + 1e-9) + 1.0;
                }
                if (sees && !haze_block_map_put(&j->out, k, m)) {
                    j->memory = false;
                    return false;
                }
            }
    if (j->out.count > REACH_MAX_BLOCKS) {
        j->too_many = true;
        return false;
    }
    return true;
}

static haze_status reach_build(const haze_tree *grid, const speeds *sp, double t_max,
                               haze_tree **out, int *log2_out, haze_error *err)
{
    *out = NULL;
    static const int sizes[3] = {3, 7, 12};
    static const haze_level levels[3] = {HAZE_LEVEL_LOWER, HAZE_LEVEL_UPPER, HAZE_LEVEL_ROOT};
    for (int level = 0; level < 3; ++level) {
        reach_job j;
        memset(&j, 0, sizeof j);
        j.grid = grid;
        j.sp = sp;
        j.t_max = t_max;
        j.log2 = sizes[level];
        j.memory = true;
        for (int a = 0; a < 3; ++a)
            j.row_norm[a] = sqrt(grid->world_to_index[a][0] * grid->world_to_index[a][0] +
                                 grid->world_to_index[a][1] * grid->world_to_index[a][1] +
                                 grid->world_to_index[a][2] * grid->world_to_index[a][2]);
        if (!haze_block_map_init(&j.out, 4096))
            return haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "motion blur: out of memory");
        if (!haze_block_map_init(&j.dest_speed, 4096)) {
            haze_block_map_free(&j.out);
            return haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "motion blur: out of memory");
        }
        (void)walk_blocks(grid, reach_block, &j);
        haze_block_map_free(&j.dest_speed);
        if (!j.memory) {
            haze_block_map_free(&j.out);
            return haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "motion blur: out of memory");
        }
        if (j.too_many && level < 2) {
            haze_block_map_free(&j.out);
            continue; /* coarser blocks */
        }
        if (j.too_many) {
            haze_block_map_free(&j.out);
            return haze_fail(err, HAZE_ERR_UNSUPPORTED,
                             "motion blur: grid '%s' moves %g world units, beyond what haze can "
                             "bound",
                             grid->name, sp->max * t_max);
        }
        haze_tree_builder *b = NULL;
        haze_status s = haze_tree_builder_create(0.0f, &b, err);
        for (size_t i = 0; i < j.out.cap && s == HAZE_OK; ++i) {
            if (!j.out.used[i])
                continue;
            const int32_t o[3] = {j.out.key[i][0] * (1 << j.log2), j.out.key[i][1] * (1 << j.log2),
                                  j.out.key[i][2] * (1 << j.log2)};
            s = haze_tree_builder_add_tile(b, levels[level], o, j.out.value[i], true, err);
        }
        haze_block_map_free(&j.out);
        if (s == HAZE_OK)
            s = haze_tree_builder_set_transform(b, (const double(*)[4])grid->index_to_world, err);
        if (s != HAZE_OK) {
            haze_tree_builder_destroy(b);
            return s;
        }
        haze_tree_builder_set_meta(b, grid->name, grid->value_type, grid->grid_class);
        *log2_out = j.log2;
        return haze_tree_builder_finish(b, NULL, out, err);
    }
    return HAZE_OK;
}

/* ---- The motion ----------------------------------------------------------------------------- */

haze_status haze_motion_create(const haze_tree *const velocity[3], const double to_world[3][3],
                               double open_s, double close_s, const haze_tree *const grids[3],
                               haze_motion **out, haze_error *err)
{
    *out = NULL;
    if (!(isfinite(open_s) && isfinite(close_s)) || open_s > close_s)
        return haze_fail(err, HAZE_ERR_INVALID_ARG,
                         "motion blur: the shutter opens at %g s and closes at %g s; it must "
                         "open before it closes",
                         open_s, close_s);
    for (int c = 0; c < 3; ++c) {
        if (velocity[c] == NULL)
            return haze_fail(err, HAZE_ERR_INVALID_ARG,
                             "motion blur: a velocity component is "
                             "missing");
        if (memcmp(velocity[c]->index_to_world, velocity[0]->index_to_world,
                   sizeof velocity[0]->index_to_world) != 0)
            return haze_fail(err, HAZE_ERR_INVALID_ARG,
                             "motion blur: the velocity's components have different transforms");
    }
    haze_motion *m = calloc(1, sizeof *m);
    if (m == NULL)
        return haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "motion blur: out of memory");
    memcpy(m->velocity, velocity, sizeof m->velocity);
    /* |to_world v| <= |to_world|_2 |v|, the 2-norm bounded by Gershgorin on M^T M (exact for a
     * rotation times a uniform scale): the speeds below are of the vectors as stored. */
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c)
            m->to_world[r][c] = to_world != NULL ? to_world[r][c] : (double)(r == c);
    double norm = 0.0;
    for (int i = 0; i < 3; ++i) {
        double row = 0.0;
        for (int j = 0; j < 3; ++j) {
            double a = 0.0;
            for (int k = 0; k < 3; ++k)
                a += m->to_world[k][i] * m->to_world[k][j];
            row += fabs(a);
        }
        norm = fmax(norm, row);
    }
    norm = sqrt(norm) * (1.0 + 1e-12);
    if (!isfinite(norm)) {
        free(m);
        return haze_fail(err, HAZE_ERR_INVALID_ARG,
                         "motion blur: the velocity's transform is not "
                         "finite");
    }
    m->open_s = open_s;
    m->close_s = close_s;
    m->reach_log2 = 0;
    speeds sp;
    haze_status s = speeds_build(&sp, velocity, norm, err);
    const double t_max = fmax(fabs(open_s), fabs(close_s));
    if (s == HAZE_OK) {
        m->max_speed = sp.max;
        m->max_displacement = sp.max * t_max;
    }
    for (int g = 0; g < 3 && s == HAZE_OK && m->max_displacement > 0.0; ++g)
        if (grids[g] != NULL)
            s = reach_build(grids[g], &sp, t_max, &m->reach[g], &m->reach_log2, err);
    haze_block_map_free(&sp.leaves);
    if (s != HAZE_OK) {
        haze_motion_destroy(m);
        return s;
    }
    *out = m;
    return HAZE_OK;
}

void haze_motion_destroy(haze_motion *m)
{
    if (m == NULL)
        return;
    for (int g = 0; g < 3; ++g)
        haze_tree_destroy(m->reach[g]);
    free(m);
}

bool haze_motion_moves(const haze_motion *m)
{
    return m != NULL && m->max_displacement > 0.0 && m->reach[0] != NULL;
}
