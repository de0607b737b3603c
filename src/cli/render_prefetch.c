/* Loading a sequence's next frame while this one renders (render_prefetch.h). */
#define _POSIX_C_SOURCE 200809L
#include "render_prefetch.h"

#include <stdlib.h>
#include <string.h>
#include <time.h>

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static bool same_grid(const char *a, const char *b)
{
    return (a == NULL && b == NULL) || (a != NULL && b != NULL && strcmp(a, b) == 0);
}

void haze_cli_prefetch_drop(haze_cli_prefetch *p)
{
    haze_vdb_prefetch_finish(p->load, NULL, NULL, NULL);
    p->load = NULL;
}

void haze_cli_prefetch_next(haze_cli_prefetch *p, const haze_cli_render_args *next,
                            const char *current_path, const char *current_grid)
{
    haze_cli_prefetch_drop(p);
    /* The next frame's scene, read as its own render will read it: its volume path and grid. */
    haze_scene *scene = malloc(sizeof *scene);
    char path[HAZE_SCENE_PATH_SIZE];
    haze_error err = {0};
    if (scene != NULL && haze_cli_load_scene(next, scene, path, sizeof path, &err) == HAZE_OK) {
        const char *grid = haze_cli_density_grid(next, scene);
        if (strcmp(path, current_path) != 0 || !same_grid(grid, current_grid))
            haze_vdb_prefetch_start(path, grid, next->threads, &p->load, &err);
    }
    free(scene);
}

haze_status haze_cli_prefetch_load_density(haze_cli_prefetch *p, const haze_cli_render_args *args,
                                           const haze_scene *scene, const char *volume_path,
                                           const haze_executor *ex, haze_cli_grids *grids,
                                           bool *overlapped, haze_error *err)
{
    const char *grid = haze_cli_density_grid(args, scene);
    *overlapped = p != NULL && haze_vdb_prefetch_is(p->load, volume_path, grid);
    if (!*overlapped) {
        if (p != NULL)
            haze_cli_prefetch_drop(p);
        return haze_cli_load_density(args, scene, volume_path, ex, grids, err);
    }
    const double t0 = now_s();
    haze_status s = haze_vdb_prefetch_finish(p->load, &grids->density, &grids->stats, err);
    p->load = NULL;
    if (s == HAZE_OK)
        s = haze_cli_place_density(args, scene, grids, err);
    if (s == HAZE_OK)
        grids->load_s += now_s() - t0;
    return s;
}
