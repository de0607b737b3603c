/* Screen coverage. A primary ray that misses the reach of every stored value sees a field of 0
 * all along: sparse traversal would walk it to emit only EMPTY spans. Before the image, every
 * lower node's superblock field boxes (or the nodes' own boxes, when superblocks are many) and
 * the non-zero 128^3 and root tiles, grown by the filter's reach, are projected to the screen;
 * pixels no box covers (with a pixel's margin) are not traced. A superblock's box holds its own
 * values' reach within it, so grown by one voxel it holds all of their reach. A surface's pixels
 * are those its depth bound reaches, or its straddling blocks' boxes. Off for dense traversal
 * (it samples everything, as a reference), tricubic filtering (its EMPTY spans are sampled), a
 * non-zero background, a moving camera, and when a box reaches behind the eye plane. */
#include "render_coverage.h"

#include "haze/motion.h"
#include "haze/surface_index.h"

#include <math.h>
#include <stdbool.h>
#include <stdlib.h>
#include <string.h>

typedef struct coverage {
    const haze_camera *cam;
    uint8_t *mask; /* per pixel: 1 = trace */
    bool all;      /* a box reached behind the eye: trace everything */
} coverage;

/* Marks the pixels the index box [lo, hi] of tree can reach. */
static void cover_box(coverage *cv, const haze_tree *tree, const double lo[3], const double hi[3])
{
    const haze_camera *cam = cv->cam;
    double x0 = HUGE_VAL, x1 = -HUGE_VAL, y0 = HUGE_VAL, y1 = -HUGE_VAL, deepest = -HUGE_VAL;
    int behind = 0;
    for (int c = 0; c < 8; ++c) {
        const double q[3] = {c & 1 ? hi[0] : lo[0], c & 2 ? hi[1] : lo[1], c & 4 ? hi[2] : lo[2]};
        double w[3];
        haze_affine_point((const double(*)[4])tree->index_to_world, q, w);
        deepest = fmax(deepest, haze_camera_depth(cam, w));
        double px, py;
        if (!haze_camera_project(cam, w, &px, &py) || !isfinite(px) || !isfinite(py)) {
            behind++;
            continue;
        }
        x0 = fmin(x0, px);
        x1 = fmax(x1, px);
        y0 = fmin(y0, py);
        y1 = fmax(y1, py);
    }
    /* Wholly behind the eye plane: no ray reaches it, unless it touches the eye plane. */
    if (behind == 8 && cam->projection == HAZE_PROJECTION_PERSPECTIVE && deepest < 0.0)
        return;
    if (behind > 0) {
        cv->all = true;
        return;
    }
    const double W = cam->width, H = cam->height;
    if (x1 < -1.0 || y1 < -1.0 || x0 > W + 1.0 || y0 > H + 1.0)
        return;
    const int ix0 = x0 < 1.0 ? 0 : (int)x0 - 1, iy0 = y0 < 1.0 ? 0 : (int)y0 - 1;
    const int ix1 = x1 >= W - 1.0 ? cam->width - 1 : (int)x1 + 1;
    const int iy1 = y1 >= H - 1.0 ? cam->height - 1 : (int)y1 + 1;
    for (int y = iy0; y <= iy1; ++y)
        memset(cv->mask + (size_t)y * (size_t)cam->width + (size_t)ix0, 1, (size_t)(ix1 - ix0 + 1));
}

/* The boxes of one tree, grown by `reach` voxels. */
static void cover_tree(coverage *cv, const haze_tree *tree, double reach)
{
    if (tree == NULL)
        return;
    if (tree->background != 0.0f) {
        cv->all = true;
        return;
    }
    const uint64_t pixels = (uint64_t)cv->cam->width * (uint64_t)cv->cam->height;
    const bool super = (uint64_t)tree->lower_count * 64u <= pixels / 4u + 64u;
    for (uint32_t i = 0; i < tree->lower_count && !cv->all; ++i) {
        const haze_lower *l = &tree->lowers[i];
        for (uint32_t sb = 0; sb < (super ? 64u : 1u); ++sb) {
            const int8_t *slo = l->super_lo[sb], *shi = l->super_hi[sb];
            double lo[3], hi[3];
            bool empty = false;
            for (int a = 0; a < 3; ++a) {
                const double o = (double)l->origin[a];
                if (super) {
                    const uint32_t b =
                        a == 0 ? (sb >> 4) & 3u : (a == 1 ? (sb >> 2) & 3u : sb & 3u);
                    lo[a] = o + 32.0 * b + slo[a] - reach;
                    hi[a] = o + 32.0 * b + shi[a] + reach;
                    empty = empty || slo[a] > shi[a];
                } else {
                    lo[a] = o + l->field_lo[a] - reach;
                    hi[a] = o + l->field_hi[a] + reach;
                    empty = empty || l->field_lo[a] > l->field_hi[a];
                }
            }
            if (!empty)
                cover_box(cv, tree, lo, hi);
        }
    }
    for (uint32_t i = 0; i < tree->upper_count && !cv->all; ++i) {
        const haze_upper *u = &tree->uppers[i];
        for (uint32_t n = 0; n < HAZE_UPPER_SIZE && !cv->all; ++n) {
            if (haze_mask_on(u->child_mask, n) || u->slots[n].value == 0.0f)
                continue;
            const uint32_t b[3] = {n >> 10, (n >> 5) & 31u, n & 31u};
            double lo[3], hi[3];
            for (int a = 0; a < 3; ++a) {
                lo[a] = (double)u->origin[a] + 128.0 * b[a] - 1.0 - reach;
                hi[a] = (double)u->origin[a] + 128.0 * b[a] + 128.0 + reach;
            }
            cover_box(cv, tree, lo, hi);
        }
    }
    for (uint32_t r = 0; r < tree->root_count && !cv->all; ++r) {
        const haze_root_entry *e = &tree->roots[r];
        if (e->child != HAZE_NO_CHILD || e->value == 0.0f)
            continue;
        double lo[3], hi[3];
        for (int a = 0; a < 3; ++a) {
            lo[a] = (double)e->origin[a] - 1.0 - reach;
            hi[a] = (double)e->origin[a] + 4096.0 + reach;
        }
        cover_box(cv, tree, lo, hi);
    }
}

/* The boxes a surface can be hit in (its index's straddling 32^3 superblocks, or per lower node
 * their union when there are many; straddling tiles), grown by `reach` voxels. */
static void cover_surface(coverage *cv, const haze_surface_index *ix, double reach)
{
    const haze_tree *tree = ix->tree;
    const uint64_t pixels = (uint64_t)cv->cam->width * (uint64_t)cv->cam->height;
    const bool super = (uint64_t)tree->lower_count * 64u <= pixels / 4u + 64u;
    for (uint32_t i = 0; i < tree->lower_count && !cv->all; ++i) {
        const haze_lower *l = &tree->lowers[i];
        const uint64_t straddle = ix->lowers[i].super_straddle;
        double ulo[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, uhi[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
        for (uint32_t sb = 0; sb < 64; ++sb) {
            if (!(straddle >> sb & 1u))
                continue;
            const uint32_t b[3] = {sb >> 4, (sb >> 2) & 3u, sb & 3u};
            double lo[3], hi[3];
            for (int a = 0; a < 3; ++a) {
                lo[a] = (double)l->origin[a] + 32.0 * b[a] - reach;
                hi[a] = (double)l->origin[a] + 32.0 * b[a] + 32.0 + reach;
                ulo[a] = fmin(ulo[a], lo[a]);
                uhi[a] = fmax(uhi[a], hi[a]);
            }
            if (super)
                cover_box(cv, tree, lo, hi);
        }
        if (!super && straddle != 0)
            cover_box(cv, tree, ulo, uhi);
    }
    for (uint32_t i = 0; i < tree->upper_count && !cv->all; ++i) {
        const haze_upper *u = &tree->uppers[i];
        for (uint32_t n = 0; n < HAZE_UPPER_SIZE && !cv->all; ++n) {
            if (haze_mask_on(u->child_mask, n) || !haze_mask_on(ix->uppers[i].straddle, n))
                continue;
            const uint32_t b[3] = {n >> 10, (n >> 5) & 31u, n & 31u};
            double lo[3], hi[3];
            for (int a = 0; a < 3; ++a) {
                lo[a] = (double)u->origin[a] + 128.0 * b[a] - reach;
                hi[a] = (double)u->origin[a] + 128.0 * b[a] + 128.0 + reach;
            }
            cover_box(cv, tree, lo, hi);
        }
    }
    for (uint32_t r = 0; r < ix->root_count && !cv->all; ++r) {
        const haze_surface_root_block *rb = &ix->roots[r];
        if (!rb->straddle || (rb->entry >= 0 && tree->roots[rb->entry].child != HAZE_NO_CHILD))
            continue;
        double lo[3], hi[3];
        for (int a = 0; a < 3; ++a) {
            lo[a] = (double)rb->origin[a] - reach;
            hi[a] = (double)rb->origin[a] + 4096.0 + reach;
        }
        cover_box(cv, tree, lo, hi);
    }
    if (ix->outside_side == 0) /* the background is on the surface: no bound */
        cv->all = true;
}

/* The pixels to trace, or NULL for all of them (coverage off, or out of memory). bound is the
 * surface's depth bound over the region rg when it holds the whole surface, or NULL. */
uint8_t *haze_render_coverage_mask(const haze_volume *vol, const haze_camera *cam,
                                   const haze_render_options *opts, const float *bound,
                                   const haze_pixel_region *rg)
{
    const bool surface = vol->surface != NULL && vol->surface->index != NULL;
    if (vol->density == NULL && !surface)
        return NULL;
    if (vol->density != NULL && (opts->integrate.traversal == HAZE_TRAVERSAL_DENSE ||
                                 opts->integrate.filter == HAZE_FILTER_TRICUBIC))
        return NULL;
    if (opts->camera_at != NULL && opts->shutter_open_s < opts->shutter_close_s)
        return NULL; /* a moving camera sees what its first position does not */
    coverage cv = {cam, calloc((size_t)cam->width * (size_t)cam->height, 1), false};
    if (cv.mask == NULL)
        return NULL;
    /* A value reaches one voxel (trilinear, nearest); one more voxel for rounding. Blurred, the
     * grids reach as far as their motion's reach trees. */
    const double reach = 1.0;
    const haze_motion *m = haze_motion_moves(vol->motion) ? vol->motion : NULL;
    cover_tree(&cv, m != NULL ? m->reach[0] : vol->density, reach);
    cover_tree(&cv, m != NULL && m->reach[1] != NULL ? m->reach[1] : vol->temperature, reach);
    cover_tree(&cv, m != NULL && m->reach[2] != NULL ? m->reach[2] : vol->emission, reach);
    if (surface && bound != NULL) { /* the surface's pixels: those its bound reaches */
        const int w = rg->x1 - rg->x0;
        for (int y = rg->y0; y < rg->y1; ++y)
            for (int x = rg->x0; x < rg->x1; ++x)
                if (isfinite(bound[(size_t)(y - rg->y0) * (size_t)w + (size_t)(x - rg->x0)]))
                    cv.mask[(size_t)y * (size_t)cam->width + (size_t)x] = 1;
    } else if (surface) { /* rays that meet no straddling block see no surface */
        cover_surface(&cv, vol->surface->index, reach);
    }
    if (cv.all) {
        free(cv.mask);
        return NULL;
    }
    return cv.mask;
}
