/* The per-pixel distance before which no camera ray can meet a surface (surface_bound.h): the
 * straddling blocks of the index's grid projected to the screen with their distance from the eye,
 * kept per pixel as a minimum. Two parallel passes: each block's pixel rectangle and distance,
 * then the rectangles drawn band by band of rows (a band is one task's, so no two tasks write one
 * pixel). */
#include "haze/surface_bound.h"

#include "surface_grid.h"

#include <math.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdlib.h>

/* Rows per band of the drawing pass. */
#define BAND_ROWS 32

/* Drawn pixels per pixel of the region beyond which the bound costs more than the walks it
 * shortens (blocks near the eye cover much of the screen each): no bound then. */
#define MAX_COVER 64

typedef struct block_rect {
    int32_t x0, y0, x1, y1; /* inclusive, in region pixels; x0 > x1: nothing to draw */
    float t;                /* no ray meets the block before it */
} block_rect;

/* A block's corners relative to the eye, in world space and in the camera's frame: those of its
 * lowest corner plus, per index axis a, the block's edge along a (set up once per grid). */
typedef struct block_frame {
    double edge[3][3];               /* world edge along index axis a */
    double edge_c[3][3];             /* the same in the camera's (right, up, forward) */
    double reach_lo[3], reach_hi[3]; /* world box of the block's corners about its lowest one */
} block_frame;

typedef struct bound_ctx {
    const haze_surface_index *index;
    const haze_camera *cam;
    const block_frame *frame;
    int x0, y0, x1, y1;        /* the region */
    const int32_t *blocks;     /* grid coordinates (x, y, z) of the straddling blocks */
    block_rect *rects;         /* per block */
    atomic_bool behind;        /* a block reaches behind a perspective eye: no bound */
    const uint32_t *band_list; /* per band, the rectangles that touch it */
    const size_t *band_start;  /* band b's entries are band_list[band_start[b], band_start[b+1]) */
    float *bound;
} bound_ctx;

/* The largest float not above t (t >= 0). */
static float float_below(double t)
{
    float f = (float)t;
    if ((double)f > t)
        f = nextafterf(f, -INFINITY);
    return f;
}

static double dot3(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static void frame_init(const haze_surface_index *ix, const haze_camera *cam, block_frame *fr)
{
    const double size = (double)((int64_t)1 << ix->grid_lg);
    for (int a = 0; a < 3; ++a) {
        for (int r = 0; r < 3; ++r)
            fr->edge[a][r] = ix->tree->index_to_world[r][a] * size;
        fr->edge_c[a][0] = dot3(fr->edge[a], cam->right);
        fr->edge_c[a][1] = dot3(fr->edge[a], cam->up);
        fr->edge_c[a][2] = dot3(fr->edge[a], cam->forward);
    }
    for (int r = 0; r < 3; ++r) {
        fr->reach_lo[r] = fr->reach_hi[r] = 0.0;
        for (int a = 0; a < 3; ++a) {
            fr->reach_lo[r] += fr->edge[a][r] < 0.0 ? fr->edge[a][r] : 0.0;
            fr->reach_hi[r] += fr->edge[a][r] > 0.0 ? fr->edge[a][r] : 0.0;
        }
    }
}

/* The block's closed index box, its corners in the camera's frame, their hull on the screen and
 * the least distance of the box's world bounding box from the eye (perspective) or of its
 * corners' depths (orthographic). A relative 1e-6 off the distance and a pixel around the hull
 * absorb rounding. */
static void block_rect_of(bound_ctx *bc, const int32_t *blk, block_rect *r)
{
    const haze_surface_index *ix = bc->index;
    const haze_camera *cam = bc->cam;
    const block_frame *fr = bc->frame;
    const double(*m)[4] = (const double(*)[4])ix->tree->index_to_world;
    const double size = (double)((int64_t)1 << ix->grid_lg);
    const double q[3] = {(double)blk[0] * size, (double)blk[1] * size, (double)blk[2] * size};
    double rel[3];
    for (int a = 0; a < 3; ++a)
        rel[a] = m[a][0] * q[0] + m[a][1] * q[1] + m[a][2] * q[2] + m[a][3] - cam->eye[a];
    const double c0[3] = {dot3(rel, cam->right), dot3(rel, cam->up), dot3(rel, cam->forward)};
    const bool perspective = cam->projection == HAZE_PROJECTION_PERSPECTIVE;
    double px0 = HUGE_VAL, px1 = -HUGE_VAL, py0 = HUGE_VAL, py1 = -HUGE_VAL;
    double depth_min = HUGE_VAL, depth_max = -HUGE_VAL;
    int behind = 0;
    r->x0 = 1;
    r->x1 = 0;
    r->y0 = r->y1 = 0;
    r->t = INFINITY;
    for (int c = 0; c < 8; ++c) {
        double p[3];
        for (int k = 0; k < 3; ++k)
            p[k] = c0[k] + ((c & 1) ? fr->edge_c[0][k] : 0.0) + ((c & 2) ? fr->edge_c[1][k] : 0.0) +
                   ((c & 4) ? fr->edge_c[2][k] : 0.0);
        depth_min = p[2] < depth_min ? p[2] : depth_min;
        depth_max = p[2] > depth_max ? p[2] : depth_max;
        double u = p[0] / cam->half_x, v = p[1] / cam->half_y; /* screen, [-1, 1] */
        if (perspective) {
            if (!(p[2] > 0.0)) {
                behind++;
                continue;
            }
            u /= p[2];
            v /= p[2];
        }
        const double px = 0.5 * (u + 1.0) * (double)cam->width;
        const double py = 0.5 * (1.0 - v) * (double)cam->height;
        px0 = px < px0 ? px : px0;
        px1 = px > px1 ? px : px1;
        py0 = py < py0 ? py : py0;
        py1 = py > py1 ? py : py1;
    }
    if (behind == 8 && depth_max < 0.0)
        return; /* wholly behind the eye: no ray reaches it */
    if (behind > 0 || !(px0 > -HUGE_VAL && px1 < HUGE_VAL && py0 > -HUGE_VAL && py1 < HUGE_VAL)) {
        atomic_store(&bc->behind, true);
        return;
    }
    double t;
    if (perspective) {
        double d2 = 0.0; /* from the eye to the corners' world box */
        for (int a = 0; a < 3; ++a) {
            const double lo = rel[a] + fr->reach_lo[a], hi = rel[a] + fr->reach_hi[a];
            const double gap = lo > 0.0 ? lo : (hi < 0.0 ? -hi : 0.0);
            d2 += gap * gap;
        }
        t = sqrt(d2);
    } else {
        t = depth_min > 0.0 ? depth_min : 0.0;
    }
    /* Pixel (x, y) holds the rays through [x, x+1) x [y, y+1). */
    const double X0 = px0 - 1.0, X1 = px1 + 1.0, Y0 = py0 - 1.0, Y1 = py1 + 1.0;
    if (!(X1 >= bc->x0 && Y1 >= bc->y0 && X0 < bc->x1 && Y0 < bc->y1))
        return;
    r->x0 = X0 <= bc->x0 ? 0 : (int32_t)floor(X0) - bc->x0;
    r->y0 = Y0 <= bc->y0 ? 0 : (int32_t)floor(Y0) - bc->y0;
    r->x1 = X1 >= bc->x1 - 1 ? bc->x1 - 1 - bc->x0 : (int32_t)floor(X1) - bc->x0;
    r->y1 = Y1 >= bc->y1 - 1 ? bc->y1 - 1 - bc->y0 : (int32_t)floor(Y1) - bc->y0;
    r->t = float_below(t * (1.0 - 1e-6));
}

static void rect_range(void *ctx, int64_t begin, int64_t end)
{
    bound_ctx *bc = ctx;
    for (int64_t i = begin; i < end; ++i)
        block_rect_of(bc, bc->blocks + 3 * i, &bc->rects[i]);
}

/* Draws the rectangles touching bands [begin, end) into their rows. */
static void draw_bands(void *ctx, int64_t begin, int64_t end)
{
    bound_ctx *bc = ctx;
    const int w = bc->x1 - bc->x0, h = bc->y1 - bc->y0;
    for (int64_t b = begin; b < end; ++b) {
        const int ya = (int)b * BAND_ROWS, yb = ya + BAND_ROWS < h ? ya + BAND_ROWS : h;
        for (size_t k = bc->band_start[b]; k < bc->band_start[b + 1]; ++k) {
            const block_rect *r = &bc->rects[bc->band_list[k]];
            const int y0 = r->y0 > ya ? r->y0 : ya, y1 = r->y1 < yb - 1 ? r->y1 : yb - 1;
            for (int y = y0; y <= y1; ++y) {
                float *row = bc->bound + (size_t)y * (size_t)w;
                for (int x = r->x0; x <= r->x1; ++x)
                    row[x] = r->t < row[x] ? r->t : row[x];
            }
        }
    }
}

/* Whether every straddling block of the index is in its grid (tiles whose footprints straddle can
 * widen the index's box past it). */
static bool grid_holds_surface(const haze_surface_index *ix)
{
    if (ix->box_min[0] > ix->box_max[0])
        return false;
    for (int a = 0; a < 3; ++a)
        if (ix->box_min[a] < ix->grid_box_min[a] || ix->box_max[a] > ix->grid_box_max[a])
            return false;
    return true;
}

/* The grid coordinates of the straddling blocks, 3 per block; *count of them. */
static int32_t *straddling_blocks(const haze_surface_index *ix, size_t *count)
{
    const int64_t *n = ix->grid_n;
    const size_t cells = (size_t)(n[0] * n[1] * n[2]);
    size_t k = 0;
    for (size_t i = 0; i < cells; ++i)
        k += (ix->grid[i] & HAZE_SURFACE_GRID_DIST) == 0;
    int32_t *blocks = malloc(3 * k * sizeof *blocks + 1);
    if (blocks == NULL)
        return NULL;
    k = 0;
    for (int64_t x = 0; x < n[0]; ++x)
        for (int64_t y = 0; y < n[1]; ++y)
            for (int64_t z = 0; z < n[2]; ++z)
                if ((ix->grid[(x * n[1] + y) * n[2] + z] & HAZE_SURFACE_GRID_DIST) == 0) {
                    blocks[3 * k] = (int32_t)(ix->grid_lo[0] + x);
                    blocks[3 * k + 1] = (int32_t)(ix->grid_lo[1] + y);
                    blocks[3 * k + 2] = (int32_t)(ix->grid_lo[2] + z);
                    k++;
                }
    *count = k;
    return blocks;
}

float *haze_surface_depth_bound(const haze_surface_index *index, const haze_camera *cam, int x0,
                                int y0, int x1, int y1, const haze_executor *ex, bool *whole)
{
    *whole = false;
    if (index == NULL || cam == NULL || x0 < 0 || y0 < 0 || x0 >= x1 || y0 >= y1 ||
        x1 > cam->width || y1 > cam->height || index->grid == NULL)
        return NULL;
    const int w = x1 - x0, h = y1 - y0;
    const size_t pixels = (size_t)w * (size_t)h;
    const int64_t bands = (h + BAND_ROWS - 1) / BAND_ROWS;
    size_t count = 0;
    int32_t *blocks = straddling_blocks(index, &count);
    block_rect *rects = malloc(count * sizeof *rects + 1);
    size_t *band_start = calloc((size_t)bands + 1, sizeof *band_start);
    float *bound = malloc(pixels * sizeof *bound);
    uint32_t *band_list = NULL;
    bool ok = blocks != NULL && rects != NULL && band_start != NULL && bound != NULL &&
              count <= UINT32_MAX;
    block_frame frame;
    frame_init(index, cam, &frame);
    bound_ctx bc = {index, cam, &frame, x0, y0, x1, y1, blocks, rects, false, NULL, NULL, bound};
    if (ok) {
        haze_executor_run(ex, (int64_t)count, 256, rect_range, &bc);
        ok = !atomic_load(&bc.behind);
    }
    /* Each band's rectangles, by a counting sort; and the area they cover. */
    size_t area = 0, entries = 0;
    for (size_t i = 0; ok && i < count; ++i) {
        const block_rect *r = &rects[i];
        if (r->x0 > r->x1)
            continue;
        area += (size_t)(r->x1 - r->x0 + 1) * (size_t)(r->y1 - r->y0 + 1);
        for (int b = r->y0 / BAND_ROWS; b <= r->y1 / BAND_ROWS; ++b)
            band_start[b + 1]++;
    }
    ok = ok && area <= MAX_COVER * pixels;
    for (int64_t b = 0; ok && b < bands; ++b)
        band_start[b + 1] += band_start[b];
    if (ok) {
        entries = band_start[bands];
        band_list = malloc(entries * sizeof *band_list + 1);
        ok = band_list != NULL;
    }
    if (ok) {
        size_t *fill = malloc((size_t)bands * sizeof *fill + 1);
        ok = fill != NULL;
        for (int64_t b = 0; ok && b < bands; ++b)
            fill[b] = band_start[b];
        for (size_t i = 0; ok && i < count; ++i) {
            const block_rect *r = &rects[i];
            if (r->x0 > r->x1)
                continue;
            for (int b = r->y0 / BAND_ROWS; b <= r->y1 / BAND_ROWS; ++b)
                band_list[fill[b]++] = (uint32_t)i;
        }
        free(fill);
    }
    if (ok) {
        for (size_t i = 0; i < pixels; ++i)
            bound[i] = INFINITY;
        bc.band_list = band_list;
        bc.band_start = band_start;
        haze_executor_run(ex, bands, 1, draw_bands, &bc);
    }
    free(blocks);
    free(rects);
    free(band_start);
    free(band_list);
    if (!ok) {
        free(bound);
        return NULL;
    }
    *whole = grid_holds_surface(index);
    return bound;
}
