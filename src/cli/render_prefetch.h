/* Private to haze render: a sequence loads frame N+1's density grid while frame N renders.
 * The load runs in the bridge (haze_vdb_prefetch), and a frame takes the tree only when it would
 * have loaded exactly that file and grid itself, so every image is the one a render without the
 * overlap makes (--no-overlap turns it off). */
#ifndef HAZE_CLI_RENDER_PREFETCH_H
#define HAZE_CLI_RENDER_PREFETCH_H

#include "render_load.h"

/* The load in flight, if any; zero-initialised is empty. Owned by the sequence's caller, one
 * frame at a time, and emptied with haze_cli_prefetch_drop. */
typedef struct haze_cli_prefetch {
    haze_vdb_prefetch *load;
} haze_cli_prefetch;

/* Starts loading the density grid of next (the sequence's next frame) unless it is the file and
 * grid this frame read (current_path, current_grid) or next does not name one. Any failure only
 * leaves the next frame to load its grid itself, and report what it finds. */
void haze_cli_prefetch_next(haze_cli_prefetch *p, const haze_cli_render_args *next,
                            const char *current_path, const char *current_grid);

/* Loads the density grid as haze_cli_load_density does, from the prefetched load when it is of
 * this file and grid (waiting for it; its error is then this load's error). *overlapped says
 * whether it was; grids->load_s is the time this frame waited. Any other prefetch is dropped. */
haze_status haze_cli_prefetch_load_density(haze_cli_prefetch *p, const haze_cli_render_args *args,
                                           const haze_scene *scene, const char *volume_path,
                                           const haze_executor *ex, haze_cli_grids *grids,
                                           bool *overlapped, haze_error *err);

/* Waits for a load in flight and frees what it made. */
void haze_cli_prefetch_drop(haze_cli_prefetch *p);

#endif
