/* Private to haze render: its command line. Flags that change what is rendered are checked while
 * parsing and written into the scene only after the scene (or the defaults around a .vdb) is
 * loaded, so a flag always wins over the scene file. */
#ifndef HAZE_CLI_RENDER_FLAGS_H
#define HAZE_CLI_RENDER_FLAGS_H

#include <stdbool.h>
#include <stdio.h>

#include "haze/scene.h"

#define HAZE_CLI_SCENE_FLAG_COUNT 64

typedef struct haze_cli_render_args {
    const char *input, *output; /* both required */
    const char *grid;           /* --grid, or NULL: the scene's, else the loader's default */
    const char *png;            /* --png, or NULL */
    int threads;                /* --threads, or 0: all cores */
    bool stats, quiet;
    double max_work, max_memory; /* --max-work SAMPLES, --max-memory BYTES; 0: the machine's */
    /* Sequences (render_sequence.h): --frames, --skip-missing, --skip-existing; frame is the one
     * being rendered, put into a scene's volume.file pattern, when has_frame. */
    const char *frames;
    bool skip_missing, skip_existing;
    int only_frame; /* --frame: render this one of the sequence's frames, when has_only_frame */
    bool has_only_frame;
    int frame;
    bool has_frame;
    /* Load overlap (render_prefetch.h): the sequence's next frame, whose density grid loads
     * while this frame renders (NULL: the last, or not a sequence), unless --no-overlap. */
    const struct haze_cli_render_args *next_frame;
    bool no_overlap;
    bool budget_only; /* a sequence's key frame: the error budget chooses, nothing renders */
    /* The world bounds of every frame's density, to frame the camera once for all of them. */
    bool has_sequence_bounds;
    double sequence_lo[3], sequence_hi[3];
    /* The default look (look.h). */
    int up_axis;                              /* --up-axis: a haze_cli_up, 0 when not given */
    bool has_exposure;                        /* --exposure was given */
    double exposure_ev;                       /* --exposure, in stops */
    double density_scale;                     /* --density-scale, 1 when not given */
    haze_light lights[HAZE_SCENE_MAX_LIGHTS]; /* --light, --point-light, --spot-light */
    int light_count;
    bool has_rotate; /* --rotate: the camera's view direction and up */
    double rotate_forward[3], rotate_up[3];
    /* The value of each scene flag's last use ("" for a flag without a value), NULL when not
     * given; indexed like the flag table in render_flags.c. */
    const char *scene_flags[HAZE_CLI_SCENE_FLAG_COUNT];
} haze_cli_render_args;

/* haze render --help's text (render_usage.c). */
void haze_cli_render_usage(FILE *out);

/* Reads argv (argv[0] is "render") into *args, checking every scene flag's value by writing it
 * into *scratch. Returns -1 to go on, else the exit code: 0 after --help (usage on stdout), 2 on
 * a usage error (one line, or the usage, on stderr). */
int haze_cli_render_parse(int argc, char **argv, haze_scene *scratch, haze_cli_render_args *args);

/* Whether the scene flag named (e.g. "--sigma") was given. */
bool haze_cli_render_given(const haze_cli_render_args *args, const char *flag);

/* The value of scene flag name's last use ("" without a value), NULL when it was not given. */
const char *haze_cli_render_flag(const haze_cli_render_args *args, const char *name);

/* Writes the given scene flags into scene, in the table's order (--fov before --focal, which
 * wins), whatever their order on the command line. */
void haze_cli_render_apply(const haze_cli_render_args *args, haze_scene *scene);

/* Whether the scene flag name (e.g. "--step") was given. */
bool haze_cli_render_flag_given(const haze_cli_render_args *args, const char *name);

#endif
