/* The hierarchical DDA over the haze tree. See hdda.h for what a span promises. */
#include "haze/hdda.h"
#include "haze/slabs.h"

#include <math.h>
#include <string.h>

/* A direction component smaller than TINY_DIR times the largest one is treated as zero: over the
 * ray's extent that axis moves by less than 1e-170 of the distance along the main axis. Relative,
 * so a direction may be scaled arbitrarily (dir need not be unit length). */
#define TINY_DIR 1e-200

static double largest_component(const double d[3])
{
    double m = fabs(d[0]);
    if (fabs(d[1]) > m)
        m = fabs(d[1]);
    if (fabs(d[2]) > m)
        m = fabs(d[2]);
    return m;
}

/* 8^3 leaves, 32^3 superblocks (no node: a lower node's super_empty mask), 128^3 lower nodes and
 * 4096^3 upper nodes. */
static const int32_t block_log2[HAZE_HDDA_LEVELS] = {3, 5, 7, 12};

/* log2 of the side of the region a probe's value covers, per haze_level (voxel, 8^3 tile, 128^3
 * tile, 4096^3 root tile). */
static const int32_t tile_log2[4] = {0, 3, 7, 12};

/* Whether a probe's value covers less than a whole block of this level (finer data inside). */
static bool finer(haze_level l, int level)
{
    return tile_log2[l] < block_log2[level];
}

static double block_size(int level)
{
    return (double)((int64_t)1 << block_log2[level]);
}

/* 1 / block_size: a power of two, so p * inv_block_size is exactly p / block_size. */
static const double inv_block_size[HAZE_HDDA_LEVELS] = {1.0 / 8.0, 1.0 / 32.0, 1.0 / 128.0,
                                                        1.0 / 4096.0};

/* The slab test both box clips share (haze/slabs.h), with an empty interval a miss. */
static bool slabs(const double o[3], const double inv[3], const double at[3], const double lo[3],
                  const double hi[3], double t0, double t1, double *t_in, double *t_out)
{
    double tin = t0, tout = t1;
    if (!haze_slabs(o, inv, at, lo, hi, &tin, &tout) || !(tout > tin))
        return false;
    *t_in = tin;
    *t_out = tout;
    return true;
}

bool haze_ray_box(const haze_iray *ray, const double lo[3], const double hi[3], double t0,
                  double t1, double *t_in, double *t_out)
{
    for (int a = 0; a < 3; ++a)
        if (!isfinite(ray->origin[a]) || !isfinite(ray->dir[a]))
            return false; /* NaN would make every comparison below false, i.e. "inside" */
    const double tiny = TINY_DIR * largest_component(ray->dir);
    double inv[3];
    for (int a = 0; a < 3; ++a) {
        const double d = ray->dir[a];
        inv[a] = !(fabs(d) > tiny) || fabs(d) == 0.0 ? 0.0 : 1.0 / d;
    }
    return slabs(ray->origin, inv, ray->origin, lo, hi, t0, t1, t_in, t_out);
}

/* Block index of coordinate p at a level, clamped to [lo, hi]. */
static int32_t block_of(double p, int level, int32_t lo, int32_t hi)
{
    const double c = floor(p * inv_block_size[level]);
    if (!(c >= (double)lo))
        return lo;
    if (c > (double)hi)
        return hi;
    return (int32_t)c;
}

/* Time the ray leaves block `cell` along axis a (recomputed from the integer state: no drift). */
static double next_boundary(const haze_hdda *it, int level, int a, int32_t cell, double t_floor)
{
    if (it->step[a] == 0)
        return HUGE_VAL;
    const double edge = ((double)cell + (it->step[a] > 0 ? 1.0 : 0.0)) * block_size(level);
    const double t = (edge - it->ray.origin[a]) * it->inv_dir[a];
    return t > t_floor ? t : t_floor; /* monotone even where rounding says otherwise */
}

static void push_frame(haze_hdda *it, int level, const int32_t lo[3], const int32_t hi[3],
                       double t_enter, double t_exit, bool constant, float value,
                       const haze_lower *lower, const haze_upper *upper)
{
    HAZE_ASSERT(it->depth < HAZE_HDDA_LEVELS);
    haze_hdda_frame *f = &it->frames[it->depth++];
    f->level = level;
    f->lower = lower;
    f->upper = upper;
    f->t = t_enter;
    f->t_exit = t_exit;
    f->pad_to = t_exit;
    f->constant = constant;
    f->value = value;
    for (int a = 0; a < 3; ++a) {
        f->lo[a] = lo[a];
        f->hi[a] = hi[a];
        const double p = it->ray.origin[a] + t_enter * it->ray.dir[a];
        f->cell[a] = block_of(p, level, lo[a], hi[a]);
        f->t_next[a] = next_boundary(it, level, a, f->cell[a], t_enter);
    }
}

static void data_box(const haze_tree *tree, double lo[3], double hi[3])
{
    /* The footprint of a voxel reaches one voxel below it: points in [min - 1, max + 1]. */
    for (int a = 0; a < 3; ++a) {
        lo[a] = (double)tree->data_bbox.min[a] - 1.0;
        hi[a] = (double)tree->data_bbox.max[a] + 1.0;
    }
}

bool haze_hdda_clip(const haze_tree *tree, const haze_iray *ray, double t0, double t1, double *t_in,
                    double *t_out)
{
    const haze_ibox *db = &tree->data_bbox;
    if (db->min[0] > db->max[0] || db->min[1] > db->max[1] || db->min[2] > db->max[2])
        return false;
    for (int a = 0; a < 3; ++a)
        if (!isfinite(ray->origin[a]) || !isfinite(ray->dir[a]))
            return false;
    if (!(largest_component(ray->dir) > 0.0) || !(t1 > t0))
        return false;
    double lo[3], hi[3], tin, tout;
    data_box(tree, lo, hi);
    if (!haze_ray_box(ray, lo, hi, t0, t1, &tin, &tout) || !isfinite(tin) || !isfinite(tout))
        return false;
    *t_in = tin;
    *t_out = tout;
    return true;
}

static bool emit(haze_hdda *it, haze_span_kind kind, double t0, double t1, float value, float bound,
                 haze_span *out);

/* Where the ray is inside the box [lo, hi] within [t0, t1]: false when nowhere (or only on its
 * boundary, where a field box's field is 0). The same products as next_boundary, so a box face
 * on a block face gives the DDA's own boundary time. */
static bool field_range(const haze_hdda *it, const double lo[3], const double hi[3], double t0,
                        double t1, double *a, double *b)
{
    const double *o = it->ray.origin, *d = it->ray.dir;
    const double at[3] = {o[0] + t0 * d[0], o[1] + t0 * d[1], o[2] + t0 * d[2]};
    return slabs(o, it->inv_dir, at, lo, hi, t0, t1, a, b);
}

/* Walks the child blocks of block `cell` at `level` over [t_start, t_leave]. */
static void descend(haze_hdda *it, int level, const int32_t cell[3], double t_start, double t_leave,
                    bool constant, float value, const haze_lower *lower, const haze_upper *upper)
{
    const int32_t ratio = 1 << (block_log2[level] - block_log2[level - 1]);
    int32_t lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
        lo[a] = cell[a] * ratio;
        hi[a] = lo[a] + ratio - 1;
    }
    push_frame(it, level - 1, lo, hi, t_start, t_leave, constant, value, lower, upper);
}

/* Enters a block (a superblock or lower node from the level above, an upper node from level 3)
 * over [t_start, t_leave], walking only where the ray is inside the field box `origin + [lo, hi]`
 * (lo > hi on an axis: empty): the rest is EMPTY, before the walk now and after it when the child
 * frame ends. Returns true when a finished span was written to *out. */
#define ENTER(it, level, cell, t_start, t_leave, origin, lo, hi, lower, upper, out)                \
    enter_block(it, level, cell, t_start, t_leave,                                                 \
                (const double[3]){(double)(origin)[0] + (lo)[0], (double)(origin)[1] + (lo)[1],    \
                                  (double)(origin)[2] + (lo)[2]},                                  \
                (const double[3]){(double)(origin)[0] + (hi)[0], (double)(origin)[1] + (hi)[1],    \
                                  (double)(origin)[2] + (hi)[2]},                                  \
                lower, upper, out)

static bool enter_block(haze_hdda *it, int level, const int32_t cell[3], double t_start,
                        double t_leave, const double lo[3], const double hi[3],
                        const haze_lower *lower, const haze_upper *upper, haze_span *out)
{
    double a, b;
    if (!field_range(it, lo, hi, t_start, t_leave, &a, &b))
        return emit(it, HAZE_SPAN_EMPTY, t_start, t_leave, 0.0f, 0.0f, out);
    const bool done = a > t_start && emit(it, HAZE_SPAN_EMPTY, t_start, a, 0.0f, 0.0f, out);
    descend(it, level, cell, a, b, false, 0.0f, lower, upper);
    it->frames[it->depth - 1].pad_to = t_leave;
    return done;
}

/* A leaf's block over [t0, t1]: DATA only where the ray is inside the leaf's field box (its
 * cells with a non-zero corner), EMPTY before and after. A step hands out one span, so the DATA and
 * the EMPTY after it wait in the queue. */
static bool emit_leaf(haze_hdda *it, const haze_leaf *leaf, const haze_lower *lower, double t0,
                      double t1, haze_span *out)
{
    double lo[3], hi[3], a, b;
    for (int k = 0; k < 3; ++k) {
        lo[k] = (double)leaf->origin[k] + leaf->field_lo[k];
        hi[k] = (double)leaf->origin[k] + leaf->field_hi[k];
    }
    if (leaf->field_lo[0] > leaf->field_hi[0] || !field_range(it, lo, hi, t0, t1, &a, &b))
        return emit(it, HAZE_SPAN_EMPTY, t0, t1, 0.0f, 0.0f, out);
    HAZE_ASSERT(it->queued == 0);
    haze_span *d = &it->queue[it->queued++];
    memset(d, 0, sizeof *d);
    d->t0 = a;
    d->t1 = b;
    d->kind = HAZE_SPAN_DATA;
    d->max = leaf->bound;
    d->leaf = leaf;
    d->lower = lower;
    if (b < t1) {
        haze_span *e = &it->queue[it->queued++];
        memset(e, 0, sizeof *e);
        e->t0 = b;
        e->t1 = t1;
        e->kind = HAZE_SPAN_EMPTY;
    }
    return a > t0 && emit(it, HAZE_SPAN_EMPTY, t0, a, 0.0f, 0.0f, out);
}

/* Emits the queued spans in order; true when a finished span was written to *out (the rest
 * stay queued). */
static bool drain_queue(haze_hdda *it, haze_span *out)
{
    while (it->queued > 0) {
        const haze_span q = it->queue[0];
        it->queue[0] = it->queue[1];
        it->queued--;
        it->hint_leaf = q.leaf;
        it->hint_lower = q.lower;
        if (emit(it, q.kind, q.t0, q.t1, q.value, q.max, out))
            return true;
    }
    return false;
}

bool haze_hdda_init(haze_hdda *it, const haze_tree *tree, const haze_iray *ray, double t0,
                    double t1, double *t_in, double *t_out)
{
    memset(it, 0, sizeof *it);
    it->tree = tree;
    haze_accessor_init(&it->acc, tree);
    it->ray = *ray;
    double tin, tout;
    if (!haze_hdda_clip(tree, ray, t0, t1, &tin, &tout))
        return false;
    const double tiny = TINY_DIR * largest_component(ray->dir);
    for (int a = 0; a < 3; ++a) {
        if (!(fabs(ray->dir[a]) > tiny) || ray->dir[a] == 0.0) {
            it->step[a] = 0;
            it->inv_dir[a] = 0.0;
        } else {
            it->step[a] = ray->dir[a] > 0.0 ? 1 : -1;
            it->inv_dir[a] = 1.0 / ray->dir[a];
        }
    }
    double lo[3], hi[3];
    data_box(tree, lo, hi);
    int32_t blo[3], bhi[3];
    uint64_t cells = 0;
    for (int a = 0; a < 3; ++a) {
        /* The box reaches one voxel below INT32_MIN: one block beyond int32's lowest. */
        blo[a] = block_of(lo[a], 3, INT32_MIN / 4096 - 1, INT32_MAX / 4096);
        bhi[a] = block_of(hi[a], 3, INT32_MIN / 4096 - 1, INT32_MAX / 4096);
        cells += (uint64_t)((int64_t)bhi[a] - blo[a] + 1);
    }
    /* Each level crosses at most (sum of block spans + 1) blocks per parent; a parent has 32, 4 or
     * 4 children per axis. The bound only exists to guarantee termination. */
    it->max_steps = (cells + 1) * (3 * 32 + 1) * (3 * 4 + 1) * (3 * 4 + 1) + 1024;
    it->t_end = tout;
    push_frame(it, 3, blo, bhi, tin, tout, false, 0.0f, NULL, NULL);
    *t_in = tin;
    *t_out = tout;
    return true;
}

void haze_hdda_seed(haze_hdda *it, const haze_accessor *acc)
{
    if (acc != NULL && acc->tree == it->tree)
        it->acc = *acc;
}

/* Probe at a block origin that may lie beyond int32 (then it is background). */
static haze_probe probe_at(haze_hdda *it, int64_t x, int64_t y, int64_t z)
{
    if (x > INT32_MAX || y > INT32_MAX || z > INT32_MAX || x < INT32_MIN || y < INT32_MIN ||
        z < INT32_MIN) {
        haze_probe p;
        memset(&p, 0, sizeof p);
        p.value = it->tree->background;
        p.level = HAZE_LEVEL_ROOT;
        return p;
    }
    return haze_accessor_probe(&it->acc, (int32_t)x, (int32_t)y, (int32_t)z);
}

static float max_ignoring_nan(float a, float b)
{
    return b > a ? b : a;
}

/* The 8^3 block at (x, y, z) in lower node l, for uniform_block: a leaf is not uniform (its max
 * bounds it), a tile is uniform with v when it equals v. */
static void lower_slot_neighbor(const haze_hdda *it, const haze_lower *l, int64_t x, int64_t y,
                                int64_t z, float v, bool *uniform, float *hi)
{
    const uint32_t n = haze_lower_offset((int32_t)x, (int32_t)y, (int32_t)z);
    if (haze_mask_on(l->child_mask, n)) {
        *uniform = false;
        *hi = max_ignoring_nan(*hi, it->tree->leaves[l->slots[n].child].max);
    } else {
        const float w = l->slots[n].value;
        *uniform = *uniform && w == v;
        *hi = max_ignoring_nan(*hi, w);
    }
}

/* For a constant block of value v at level L and origin q: whether the field is v over its whole
 * cell region, i.e. the seven blocks across its upper faces are constant v at level >= L too.
 * *bound gets the largest value those blocks hold; above level 0 the first differing neighbor
 * ends the check, since such a block is subdivided and its bound is not needed. */
static bool uniform_block(haze_hdda *it, int level, const int64_t q[3], float v,
                          const haze_lower *lower, const haze_upper *upper,
                          const haze_hdda_frame *constant_frame, const int32_t cell[3],
                          float *bound)
{
    const int64_t s = (int64_t)1 << block_log2[level];
    bool uniform = true;
    float hi = v;
    for (int e = 1; e < 8; ++e) {
        const int dx = e & 1, dy = (e >> 1) & 1, dz = e >> 2;
        if (constant_frame != NULL && cell[0] + dx <= constant_frame->hi[0] &&
            cell[1] + dy <= constant_frame->hi[1] && cell[2] + dz <= constant_frame->hi[2])
            continue; /* a sibling inside the same constant parent block: also v */
        const int64_t x = q[0] + s * dx, y = q[1] + s * dy, z = q[2] + s * dz;
        if (lower != NULL && (x & ~127) == lower->origin[0] && (y & ~127) == lower->origin[1] &&
            (z & ~127) == lower->origin[2]) {
            /* A sibling 8^3 block in the same lower node: its slot, without a probe. */
            lower_slot_neighbor(it, lower, x, y, z, v, &uniform, &hi);
            continue;
        }
        if (upper != NULL && (x & ~4095) == upper->origin[0] && (y & ~4095) == upper->origin[1] &&
            (z & ~4095) == upper->origin[2]) {
            /* In the same upper node (levels 1 and 2, so the first difference ends the check:
             * the block is subdivided and needs no bound): a tile of value v, or at level 1 a
             * 32^3 region its lower node's mask says is 0. */
            const uint32_t n = haze_upper_offset((int32_t)x, (int32_t)y, (int32_t)z);
            bool same;
            if (haze_mask_on(upper->child_mask, n)) {
                const haze_lower *lw = &it->tree->lowers[upper->slots[n].child];
                const uint32_t sb = haze_super_offset(x, y, z);
                same = level == 1 && v == 0.0f && ((lw->super_empty >> sb) & 1u);
            } else {
                same = upper->slots[n].value == v;
            }
            if (!same) {
                uniform = false;
                break;
            }
            continue;
        }
        const haze_lower *nl = it->nb_lower;
        if (level <= 1 && nl != NULL && (x & ~127) == nl->origin[0] &&
            (y & ~127) == nl->origin[1] && (z & ~127) == nl->origin[2]) {
            /* In the lower node the last neighbor probe found (the same face of a constant
             * parent is checked block after block): its slots, without a probe. */
            if (level == 0) {
                lower_slot_neighbor(it, nl, x, y, z, v, &uniform, &hi);
                continue;
            }
            /* A 32^3 neighbor: uniform only where the node's mask says it is all 0. */
            const uint32_t sb = haze_super_offset(x, y, z);
            if (!(v == 0.0f && ((nl->super_empty >> sb) & 1u))) {
                uniform = false;
                break;
            }
            continue;
        }
        const haze_probe p = probe_at(it, x, y, z);
        if (p.lower != NULL)
            it->nb_lower = p.lower;
        if (finer(p.level, level) || p.value != v) {
            uniform = false;
            if (level > 0)
                break; /* the block gets subdivided: its bound is not needed */
        }
        float m = p.value;
        if (p.level == HAZE_LEVEL_LEAF)
            m = p.leaf->max;
        else if (finer(p.level, level)) {
            /* Finer nodes are there; their bound is the node's. */
            m = p.lower ? p.lower->max : (p.upper ? p.upper->max : p.value);
        }
        hi = max_ignoring_nan(hi, m);
    }
    *bound = hi;
    return uniform;
}

/* Queues a span, merging it with the pending one when they continue each other. Returns true
 * when a finished span was written to *out. */
static bool emit(haze_hdda *it, haze_span_kind kind, double t0, double t1, float value, float bound,
                 haze_span *out)
{
    if (it->has_pending) {
        haze_span *p = &it->pending;
        if (p->kind == kind && (kind == HAZE_SPAN_DATA || p->value == value) && p->t1 >= t0) {
            p->t1 = t1;
            p->max = max_ignoring_nan(p->max, bound);
            it->hint_leaf = NULL;
            it->hint_lower = NULL;
            return false;
        }
        *out = *p;
    }
    it->pending.t0 = t0;
    it->pending.t1 = t1;
    it->pending.kind = kind;
    it->pending.value = kind == HAZE_SPAN_DATA ? 0.0f : value;
    it->pending.max = bound;
    it->pending.leaf = kind == HAZE_SPAN_DATA ? it->hint_leaf : NULL;
    it->pending.lower = kind == HAZE_SPAN_DATA ? it->hint_lower : NULL;
    it->hint_leaf = NULL;
    it->hint_lower = NULL;
    const bool had = it->has_pending;
    it->has_pending = true;
    return had;
}

/* Whether the 4096^3 block `cell` can see a root entry: the entry's own block or one across its
 * upper faces holds it (the reach of the uniform test). */
static bool near_root_entry(const haze_hdda *it, const int32_t cell[3])
{
    for (int e = 0; e < 8; ++e) {
        int64_t o[3];
        for (int a = 0; a < 3; ++a)
            o[a] = ((int64_t)cell[a] + ((e >> a) & 1)) * 4096;
        if (o[0] > INT32_MAX || o[1] > INT32_MAX || o[2] > INT32_MAX)
            continue;
        if (haze_tree_find_root(it->tree, (int32_t)o[0], (int32_t)o[1], (int32_t)o[2]) >= 0)
            return true;
    }
    return false;
}

/* The root frame f at a block no root entry is near: every block up to the next one that is near
 * an entry reads the background and is uniform, so they are one span, emitted at once (as the
 * block-by-block walk would have merged them), and the frame moves to where the ray enters that
 * block, or to its end. An O(root entries) search instead of a step per 4096 voxels of empty root
 * space. Returns true when a finished span was written to *out. */
static bool jump_root_gap(haze_hdda *it, haze_hdda_frame *f, haze_span *out)
{
    const haze_tree *tree = it->tree;
    it->visited++; /* the gap, classified as one block */
    double t_best = f->t_exit, lo_best[3] = {0, 0, 0}, hi_best[3] = {0, 0, 0};
    for (uint32_t r = 0; r < tree->root_count; ++r) {
        double lo[3], hi[3], a, b;
        for (int k = 0; k < 3; ++k) {
            lo[k] = (double)tree->roots[r].origin[k] - 4096.0;
            hi[k] = (double)tree->roots[r].origin[k] + 4096.0;
        }
        if (field_range(it, lo, hi, f->t, f->t_exit, &a, &b) && a < t_best) {
            t_best = a;
            memcpy(lo_best, lo, sizeof lo);
            memcpy(hi_best, hi, sizeof hi);
        }
    }
    const float bg = tree->background;
    const bool done = t_best > f->t && emit(it, bg == 0.0f ? HAZE_SPAN_EMPTY : HAZE_SPAN_TILE, f->t,
                                            t_best, bg, bg, out);
    f->t = t_best;
    if (t_best < f->t_exit)
        for (int a = 0; a < 3; ++a) {
            /* The block the ray enters at t_best, inside the entry's reach and the frame. */
            const double p = it->ray.origin[a] + t_best * it->ray.dir[a];
            int32_t c = block_of(p, 3, f->lo[a], f->hi[a]);
            const int32_t c0 = (int32_t)floor(lo_best[a] / 4096.0),
                          c1 = (int32_t)floor(hi_best[a] / 4096.0) - 1;
            c = c < c0 ? c0 : (c > c1 ? c1 : c);
            f->cell[a] = c < f->lo[a] ? f->lo[a] : (c > f->hi[a] ? f->hi[a] : c);
            f->t_next[a] = next_boundary(it, 3, a, f->cell[a], t_best);
        }
    return done;
}

bool haze_hdda_step(haze_hdda *it, haze_span *out)
{
    for (;;) {
        if (drain_queue(it, out))
            return true;
        if (it->depth == 0)
            break;
        haze_hdda_frame *f = &it->frames[it->depth - 1];
        const bool inside = f->cell[0] >= f->lo[0] && f->cell[0] <= f->hi[0] &&
                            f->cell[1] >= f->lo[1] && f->cell[1] <= f->hi[1] &&
                            f->cell[2] >= f->lo[2] && f->cell[2] <= f->hi[2];
        if (!inside || f->t >= f->t_exit || ++it->steps > it->max_steps) {
            const double a = f->t < f->t_exit ? f->t : f->t_exit, b = f->pad_to;
            it->depth--;
            if (b > a && it->steps <= it->max_steps &&
                emit(it, HAZE_SPAN_EMPTY, a, b, 0.0f, 0.0f, out))
                return true;
            continue;
        }
        if (f->level == 3 && !f->constant && isfinite(it->tree->background) &&
            !near_root_entry(it, f->cell)) {
            const double before = f->t;
            if (jump_root_gap(it, f, out))
                return true;
            if (f->t > before || f->t >= f->t_exit)
                continue;
            /* No progress (the ray only grazes the entry's reach): step this block as usual. */
        }
        /* The current block's extent along the ray, then advance the frame past it. */
        int axis = 0;
        if (f->t_next[1] < f->t_next[axis])
            axis = 1;
        if (f->t_next[2] < f->t_next[axis])
            axis = 2;
        const double t_start = f->t;
        const double t_leave = f->t_next[axis] < f->t_exit ? f->t_next[axis] : f->t_exit;
        const int level = f->level;
        const int32_t cell[3] = {f->cell[0], f->cell[1], f->cell[2]};
        const bool constant = f->constant;
        float value = f->value;
        f->t = t_leave;
        f->cell[axis] += it->step[axis];
        f->t_next[axis] = next_boundary(it, level, axis, f->cell[axis], t_leave);
        if (!(t_leave > t_start))
            continue; /* the ray only touches this block (an edge or a corner) */

        it->visited++;
        const int64_t size = (int64_t)1 << block_log2[level];
        const int64_t q[3] = {(int64_t)cell[0] * size, (int64_t)cell[1] * size,
                              (int64_t)cell[2] * size};
        if (!constant && f->lower != NULL && level == 0) {
            /* An 8^3 block inside a known lower node: its slot says leaf or tile. */
            const haze_lower *l = f->lower;
            const uint32_t n = haze_lower_offset((int32_t)q[0], (int32_t)q[1], (int32_t)q[2]);
            if (haze_mask_on(l->child_mask, n)) {
                if (emit_leaf(it, &it->tree->leaves[l->slots[n].child], l, t_start, t_leave, out))
                    return true;
                continue;
            }
            value = l->slots[n].value;
            if (haze_mask_on(l->uniform_mask, n)) {
                /* Constant over its cells (precomputed): EMPTY or TILE without neighbor probes. */
                if (emit(it, value == 0.0f ? HAZE_SPAN_EMPTY : HAZE_SPAN_TILE, t_start, t_leave,
                         value, value, out))
                    return true;
                continue;
            }
        } else if (!constant && f->lower != NULL && level == 1) {
            /* A 32^3 superblock inside a known lower node: skipped whole when its mask says the
             * field is 0 there, else walked block by block. */
            const haze_lower *l = f->lower;
            const uint32_t sb = haze_super_offset(q[0], q[1], q[2]);
            if ((l->super_empty >> sb) & 1u) {
                if (emit(it, HAZE_SPAN_EMPTY, t_start, t_leave, 0.0f, 0.0f, out))
                    return true;
                continue;
            }
            if (ENTER(it, level, cell, t_start, t_leave, q, l->super_lo[sb], l->super_hi[sb], l,
                      NULL, out))
                return true;
            continue;
        } else if (!constant && f->upper != NULL && level == 2) {
            /* A 128^3 block inside a known upper node: its slot says lower node or tile. */
            const haze_upper *u = f->upper;
            const uint32_t n = haze_upper_offset((int32_t)q[0], (int32_t)q[1], (int32_t)q[2]);
            if (haze_mask_on(u->child_mask, n)) {
                const haze_lower *lw = &it->tree->lowers[u->slots[n].child];
                if (lw->bound < INFINITY) {
                    if (emit(it, HAZE_SPAN_DATA, t_start, t_leave, 0.0f, lw->bound, out))
                        return true;
                    continue;
                }
                if (ENTER(it, level, cell, t_start, t_leave, lw->origin, lw->field_lo, lw->field_hi,
                          lw, NULL, out))
                    return true;
                continue;
            }
            value = u->slots[n].value;
            if (haze_mask_on(u->uniform_mask, n)) {
                if (emit(it, value == 0.0f ? HAZE_SPAN_EMPTY : HAZE_SPAN_TILE, t_start, t_leave,
                         value, value, out))
                    return true;
                continue;
            }
        } else if (!constant) {
            const haze_probe p = probe_at(it, q[0], q[1], q[2]);
            if (finer(p.level, level)) {
                /* Finer nodes inside this block. */
                if (level == 0) {
                    if (emit_leaf(it, p.leaf, p.lower, t_start, t_leave, out))
                        return true;
                    continue;
                }
                if (level == 2 && p.lower != NULL && p.lower->bound < INFINITY) {
                    /* A lower node made only of leaves is all DATA: no need to step its leaves. */
                    if (emit(it, HAZE_SPAN_DATA, t_start, t_leave, 0.0f, p.lower->bound, out))
                        return true;
                    continue;
                }
                if (level == 2 && p.lower != NULL) {
                    if (ENTER(it, level, cell, t_start, t_leave, p.lower->origin, p.lower->field_lo,
                              p.lower->field_hi, p.lower, NULL, out))
                        return true;
                    continue;
                }
                if (level == 3 && p.upper != NULL) {
                    if (ENTER(it, level, cell, t_start, t_leave, p.upper->origin, p.upper->field_lo,
                              p.upper->field_hi, NULL, p.upper, out))
                        return true;
                    continue;
                }
                descend(it, level, cell, t_start, t_leave, false, 0.0f, level <= 2 ? p.lower : NULL,
                        level == 3 ? p.upper : NULL);
                continue;
            }
            value = p.value;
        }
        /* A constant block: uniform across its upper faces, or not. */
        float bound;
        if (uniform_block(it, level, q, value, level == 0 ? f->lower : NULL,
                          level == 2 || level == 1 ? f->upper : NULL, constant ? f : NULL, cell,
                          &bound)) {
            const haze_span_kind kind = value == 0.0f ? HAZE_SPAN_EMPTY : HAZE_SPAN_TILE;
            if (emit(it, kind, t_start, t_leave, value, value, out))
                return true;
            continue;
        }
        if (level == 0) {
            if (emit(it, HAZE_SPAN_DATA, t_start, t_leave, 0.0f, bound, out))
                return true;
            continue;
        }
        /* A constant 128^3 block's children keep the upper node for their neighbor checks. */
        descend(it, level, cell, t_start, t_leave, true, value, NULL, level == 2 ? f->upper : NULL);
    }
    if (it->has_pending) {
        *out = it->pending;
        it->has_pending = false;
        return true;
    }
    return false;
}
