/* haze render over a frame sequence: which frames, which exist, which are done, then one render
 * per frame with its paths, and the sequence's progress on a terminal. */
#define _POSIX_C_SOURCE 200809L
#include "render_sequence.h"

#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "frames.h"
#include "haze/scene.h"
#include "haze/tree.h"
#include "haze_bridge.h"
#include "render_load.h"

/* The paths of one frame, and its arguments pointing at them. */
typedef struct frame_paths {
    char input[HAZE_SCENE_PATH_SIZE], output[HAZE_SCENE_PATH_SIZE], png[HAZE_SCENE_PATH_SIZE];
    char source[HAZE_SCENE_PATH_SIZE]; /* the file that must exist: the volume or the scene */
    haze_cli_render_args args;
} frame_paths;

/* What the sequence reads: the pattern of the file each frame needs, or "" when no file varies
 * (a scene whose volume is one file, rendered at several frames). */
typedef struct sequence {
    char source[HAZE_SCENE_PATH_SIZE];
    bool scene_volume; /* source is the volume.file of the scene args->input */
    bool volumes;      /* source is a .vdb file: its grids are checked before any frame */
    char grid[HAZE_SCENE_PATH_SIZE]; /* the density grid to read ("": the loader's default) */
    double placement[4][4];          /* the scene's, on top of each file's transform */
    char velocity[128];              /* motion blur: the velocity grid every frame needs, or "" */
} sequence;

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static bool is_regular(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 && S_ISREG(st.st_mode);
}

/* The file pattern the frames read: the input when it has a token, else a scene's volume.file
 * when that has one (beside the scene unless absolute). 1 on a scene that does not load. */
static int find_source(const haze_cli_render_args *args, sequence *seq)
{
    *seq = (sequence){.placement = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}}};
    if (args->grid != NULL)
        snprintf(seq->grid, sizeof seq->grid, "%s", args->grid);
    const char *velocity = haze_cli_render_flag(args, "--velocity-grid");
    if (velocity != NULL)
        snprintf(seq->velocity, sizeof seq->velocity, "%s", velocity);
    if (haze_cli_frames_is_pattern(args->input)) {
        snprintf(seq->source, sizeof seq->source, "%s", args->input);
        seq->volumes = !haze_cli_is_scene_file(args->input);
        return 0;
    }
    if (!haze_cli_is_scene_file(args->input))
        return 0;
    haze_scene *scene = malloc(sizeof *scene);
    if (scene == NULL) {
        fprintf(stderr, "haze: out of memory\n");
        return 1;
    }
    haze_error err = {0};
    int code = 0;
    if (haze_scene_load(args->input, scene, &err) != HAZE_OK) {
        fprintf(stderr, "haze: %s\n", err.message);
        code = 1;
    } else if (haze_cli_frames_is_pattern(scene->volume.file)) {
        const char *f = scene->volume.file;
        const int n = f[0] == '/'
                          ? snprintf(seq->source, sizeof seq->source, "%s", f)
                          : snprintf(seq->source, sizeof seq->source, "%s/%s", scene->dir, f);
        if (n < 0 || (size_t)n >= sizeof seq->source) {
            fprintf(stderr, "haze: %s: volume.file: the path is too long\n", args->input);
            code = 1;
        }
        seq->scene_volume = seq->volumes = true;
        memcpy(seq->placement, scene->volume.placement, sizeof seq->placement);
        if (args->grid == NULL)
            snprintf(seq->grid, sizeof seq->grid, "%s", scene->volume.density_grid);
        if (velocity == NULL)
            snprintf(seq->velocity, sizeof seq->velocity, "%s", scene->volume.velocity_grid);
    }
    free(scene);
    return code;
}

/* The frames: --frames, else those whose source files exist. */
static int find_frames(const haze_cli_render_args *args, const sequence *seq,
                       haze_cli_frames *frames)
{
    haze_error err = {0};
    if (args->frames != NULL) {
        if (haze_cli_frames_parse(args->frames, frames, &err) == HAZE_OK)
            return 0;
        fprintf(stderr, "haze render: --frames '%s': %s\n", args->frames, err.message);
        return 2;
    }
    if (seq->source[0] == '\0') {
        fprintf(stderr,
                "haze render: %s names no frame (####, %%04d or $F4): say which frames with "
                "--frames\n",
                args->input);
        return 2;
    }
    if (haze_cli_frames_find(seq->source, frames, &err) == HAZE_OK)
        return 0;
    fprintf(stderr, "haze: %s\n", err.message);
    return 1;
}

/* Several frames into one file would overwrite each other: each output needs a token. */
static int check_outputs(const haze_cli_render_args *args, const sequence *seq, size_t count)
{
    if (args->has_only_frame)
        count = 1; /* one frame is written, wherever the others go */
    const char *outputs[] = {args->output, args->png};
    const char *names[] = {"-o", "--png"};
    for (int k = 0; k < 2; ++k)
        if (count > 1 && outputs[k] != NULL && !haze_cli_frames_is_pattern(outputs[k])) {
            fprintf(stderr,
                    "haze render: %s %s: no frame token (####, %%04d or $F4) for a sequence of "
                    "%zu frames\n",
                    names[k], outputs[k], count);
            return 2;
        }
    /* A .vdb without a token is one volume: rendering it at many frames gives one picture. */
    if (count > 1 && seq->source[0] == '\0' && !haze_cli_is_scene_file(args->input)) {
        fprintf(stderr,
                "haze render: %s names no frame (####, %%04d or $F4), but %zu frames were asked "
                "for\n",
                args->input, count);
        return 2;
    }
    return 0;
}

static bool put_frame(const char *pattern, int frame, char *out, const char *flag)
{
    if (pattern == NULL)
        return true;
    if (haze_cli_frames_path(pattern, frame, out, HAZE_SCENE_PATH_SIZE))
        return true;
    fprintf(stderr, "haze render: %s %s: the path of frame %d is too long\n", flag, pattern, frame);
    return false;
}

static bool make_frame(const haze_cli_render_args *args, const sequence *seq, int frame,
                       frame_paths *fp)
{
    fp->args = *args;
    fp->args.frame = frame;
    fp->args.has_frame = true;
    if (!put_frame(args->input, frame, fp->input, "input") ||
        !put_frame(args->output, frame, fp->output, "-o") ||
        !put_frame(args->png, frame, fp->png, "--png") ||
        !put_frame(seq->source[0] ? seq->source : NULL, frame, fp->source, "input"))
        return false;
    fp->args.input = fp->input;
    fp->args.output = fp->output;
    fp->args.png = args->png ? fp->png : NULL;
    return true;
}

/* "12, 15, 20" into buf, the first few of list. */
static void list_frames(const int *list, size_t n, char *buf, size_t size)
{
    size_t o = 0;
    buf[0] = '\0';
    for (size_t i = 0; i < n && o + 24 < size; ++i)
        o += (size_t)snprintf(buf + o, size - o, "%s%d", i ? ", " : "", list[i]);
    if (o + 24 >= size)
        snprintf(buf + o, size - o, ", ...");
}

/* Which frames to render: refuses a missing frame unless --skip-missing, drops those done with
 * --skip-existing. todo[] gets the frames to render; missing[] the skipped missing ones. */
static int plan(const haze_cli_render_args *args, const sequence *seq,
                const haze_cli_frames *frames, frame_paths *fp, int *todo, size_t *n_todo,
                int *missing, size_t *n_missing, size_t *n_done)
{
    *n_todo = *n_missing = *n_done = 0;
    for (size_t i = 0; i < frames->count; ++i) {
        const int f = frames->frame[i];
        if (!make_frame(args, seq, f, fp))
            return 2;
        /* --frame: the others only frame the camera (check_frames), the missing ones left out. */
        const bool other = args->has_only_frame && args->only_frame != f;
        if (seq->source[0] != '\0' && !is_regular(fp->source)) {
            if (!args->skip_missing && !other) {
                fprintf(stderr,
                        "haze: frame %d: %s: no such file (--skip-missing renders the others)\n", f,
                        fp->source);
                return 1;
            }
            missing[(*n_missing)++] = f;
            continue;
        }
        if (other)
            continue;
        if (args->skip_existing && is_regular(fp->output) &&
            (fp->args.png == NULL || is_regular(fp->png))) {
            ++*n_done;
            continue;
        }
        todo[(*n_todo)++] = f;
    }
    return 0;
}

/* --frame must name one of the sequence's frames (a missing one is an error even with
 * --skip-missing: the task was asked for it). */
static int check_only_frame(const haze_cli_render_args *args, const haze_cli_frames *frames,
                            const int *missing, size_t n_missing)
{
    if (!args->has_only_frame)
        return 0;
    for (size_t i = 0; i < n_missing; ++i)
        if (missing[i] == args->only_frame) {
            fprintf(stderr, "haze render: --frame %d: its file is missing\n", args->only_frame);
            return 1;
        }
    for (size_t i = 0; i < frames->count; ++i)
        if (frames->frame[i] == args->only_frame)
            return 0;
    fprintf(stderr, "haze render: --frame %d: not one of the sequence's %zu frames\n",
            args->only_frame, frames->count);
    return 2;
}

/* The grid a frame reads, as the loader picks it: the named one, else "density" when scalar, else
 * the first scalar grid; -1 when none. */
static int pick_grid(const haze_vdb_grid_info *grids, int count, const char *name)
{
    if (name[0] != '\0')
        return haze_vdb_find(grids, count, name);
    const int d = haze_vdb_find(grids, count, "density");
    if (d >= 0 && grids[d].is_scalar)
        return d;
    for (int i = 0; i < count; ++i)
        if (grids[i].is_scalar)
            return i;
    return -1;
}

/* What the first frame's grid was, for the frames after it. */
typedef struct first_grid {
    int frame;
    char name[128], value_type[32];
} first_grid;

/* One frame's density grid, from its file's metadata: present, of the first frame's name and
 * type, its bounds added to lo/hi (bounded false once a frame has none). */
static int check_frame(const sequence *seq, int frame, const char *path, first_grid *first,
                       double lo[3], double hi[3], bool *bounded)
{
    haze_vdb_grid_info *grids = NULL;
    int count = 0;
    haze_error err = {0};
    if (haze_vdb_list(path, &grids, &count, &err) != HAZE_OK) {
        fprintf(stderr, "haze: frame %d: %s\n", frame, err.message);
        return 1;
    }
    const char *want = seq->grid[0] ? seq->grid : first->frame != INT_MIN ? first->name : "";
    const int g = pick_grid(grids, count, want);
    int code = 0;
    if (g < 0 && first->frame == INT_MIN) {
        if (want[0] != '\0')
            fprintf(stderr, "haze: frame %d: %s: no grid '%s'\n", frame, path, want);
        else
            fprintf(stderr, "haze: frame %d: %s: no scalar grid to render\n", frame, path);
        code = 1;
    } else if (g < 0) {
        fprintf(stderr, "haze: frame %d: %s: no grid '%s' (frame %d has it)\n", frame, path, want,
                first->frame);
        code = 1;
    } else if (first->frame == INT_MIN) {
        first->frame = frame;
        snprintf(first->name, sizeof first->name, "%s", grids[g].name);
        snprintf(first->value_type, sizeof first->value_type, "%s", grids[g].value_type);
    } else if (strcmp(grids[g].value_type, first->value_type) != 0) {
        fprintf(stderr, "haze: frame %d: %s: grid '%s' is %s, but %s in frame %d\n", frame, path,
                grids[g].name, grids[g].value_type, first->value_type, first->frame);
        code = 1;
    }
    if (code == 0)
        code = haze_cli_check_velocity_meta(frame, path, grids, count, seq->velocity);
    if (code == 0 && *bounded) {
        double m[4][4], flo[3], fhi[3];
        for (int r = 0; r < 4; ++r)
            for (int c = 0; c < 4; ++c)
                m[r][c] = seq->placement[r][0] * grids[g].index_to_world[0][c] +
                          seq->placement[r][1] * grids[g].index_to_world[1][c] +
                          seq->placement[r][2] * grids[g].index_to_world[2][c] +
                          seq->placement[r][3] * grids[g].index_to_world[3][c];
        *bounded = grids[g].has_file_bbox && grids[g].is_affine &&
                   haze_ibox_world_bounds((const double(*)[4])m, &grids[g].file_bbox, flo, fhi);
        for (int a = 0; a < 3 && *bounded; ++a) {
            lo[a] = flo[a] < lo[a] ? flo[a] : lo[a];
            hi[a] = fhi[a] > hi[a] ? fhi[a] : hi[a];
        }
    }
    free(grids);
    return code;
}

/* Every frame's grid before any frame renders, and the bounds of them all into args. */
static int check_frames(const sequence *seq, const haze_cli_frames *frames, const int *missing,
                        size_t n_missing, frame_paths *fp, haze_cli_render_args *args)
{
    if (!seq->volumes)
        return 0;
    first_grid first = {.frame = INT_MIN};
    double lo[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
    bool bounded = true;
    for (size_t i = 0, m = 0; i < frames->count; ++i) {
        const int f = frames->frame[i];
        if (m < n_missing && missing[m] == f) {
            ++m;
            continue;
        }
        if (!make_frame(args, seq, f, fp))
            return 2;
        const int code = check_frame(seq, f, fp->source, &first, lo, hi, &bounded);
        if (code != 0)
            return code;
    }
    args->has_sequence_bounds = bounded && first.frame != INT_MIN;
    memcpy(args->sequence_lo, lo, sizeof lo);
    memcpy(args->sequence_hi, hi, sizeof hi);
    return 0;
}

static void show_progress(size_t done, size_t total, int frame, double t0)
{
    const double elapsed = now_s() - t0;
    const double eta = done > 0 ? elapsed / (double)done * (double)(total - done) : 0.0;
    fprintf(stderr, "frame %d  [%zu/%zu]  elapsed %.1fs  sequence ETA %.1fs\n", frame, done + 1,
            total, elapsed, eta);
}

/* The error budget's key frame: the middle one of the frames present, whichever are to render
 * (so every farm task and every resumed run chooses on the same one); render chooses there,
 * rendering nothing, for all the frames. */
static int choose_on_key_frame(const haze_cli_render_args *args, const sequence *seq,
                               const haze_cli_frames *frames, const int *missing, size_t n_missing,
                               frame_paths *fp, haze_cli_frame_fn render, void *ctx)
{
    const size_t present = frames->count - n_missing;
    if (present == 0)
        return 0;
    for (size_t i = 0, m = 0, k = 0; i < frames->count; ++i) {
        if (m < n_missing && missing[m] == frames->frame[i]) {
            ++m;
            continue;
        }
        if (k++ == present / 2) {
            if (!make_frame(args, seq, frames->frame[i], fp))
                return 2;
            fp->args.budget_only = true;
            return render(&fp->args, ctx);
        }
    }
    return 0;
}

static int render_frames(const haze_cli_render_args *args, const sequence *seq, const int *todo,
                         size_t n_todo, frame_paths *fp, haze_cli_frame_fn render, void *ctx)
{
    const bool show = !args->quiet && isatty(STDERR_FILENO);
    const double t0 = now_s();
    frame_paths *next = malloc(sizeof *next); /* load overlap: the frame after this one */
    for (size_t i = 0; i < n_todo; ++i) {
        if (show)
            show_progress(i, n_todo, todo[i], t0);
        if (!make_frame(args, seq, todo[i], fp)) {
            free(next);
            return 2;
        }
        if (next != NULL && i + 1 < n_todo && make_frame(args, seq, todo[i + 1], next))
            fp->args.next_frame = &next->args;
        const int code = render(&fp->args, ctx);
        if (code != 0) {
            if (code < 128 && i > 0)
                fprintf(stderr, "haze: stopped at frame %d; the %zu frames before it are written\n",
                        todo[i], i);
            free(next);
            return code;
        }
    }
    free(next);
    return 0;
}

int haze_cli_render_sequence(const haze_cli_render_args *args, haze_cli_frame_fn render, void *ctx,
                             haze_cli_sequence_plan *planned)
{
    sequence seq;
    int code = find_source(args, &seq);
    if (code != 0)
        return code;
    const bool outputs_vary = haze_cli_frames_is_pattern(args->output) ||
                              (args->png != NULL && haze_cli_frames_is_pattern(args->png));
    if (args->frames == NULL && seq.source[0] == '\0' && !outputs_vary && !args->has_only_frame)
        return -1;
    haze_cli_frames frames = {0};
    code = find_frames(args, &seq, &frames);
    if (code == 0)
        code = check_outputs(args, &seq, frames.count);
    frame_paths *fp = malloc(sizeof *fp);
    int *todo = malloc(frames.count * sizeof *todo);
    int *missing = malloc(frames.count * sizeof *missing);
    if (code == 0 && (fp == NULL || todo == NULL || missing == NULL)) {
        fprintf(stderr, "haze: out of memory for %zu frames\n", frames.count);
        code = 1;
    }
    size_t n_todo = 0, n_missing = 0, n_done = 0;
    if (code == 0)
        code = plan(args, &seq, &frames, fp, todo, &n_todo, missing, &n_missing, &n_done);
    if (code == 0)
        code = check_only_frame(args, &frames, missing, n_missing);
    haze_cli_render_args frame_args = *args;
    if (code == 0)
        code = check_frames(&seq, &frames, missing, n_missing, fp, &frame_args);
    if (code == 0 && render == NULL) { /* the plan only: hand the frames over */
        planned->todo = (haze_cli_frames){todo, n_todo};
        planned->all = frames;
        frames = (haze_cli_frames){0};
        todo = NULL;
    } else if (code == 0) {
        if (n_todo > 0) /* one configuration for the whole sequence (the error budget's) */
            code = choose_on_key_frame(&frame_args, &seq, &frames, missing, n_missing, fp, render,
                                       ctx);
        if (code == 0)
            code = render_frames(&frame_args, &seq, todo, n_todo, fp, render, ctx);
    }
    if (code == 0 && n_done > 0 && !args->has_only_frame)
        fprintf(stderr, "haze: %zu of %zu frames were already written (--skip-existing)\n", n_done,
                frames.count);
    if (code == 0 && n_missing > 0 && !args->has_only_frame) {
        char list[256];
        list_frames(missing, n_missing, list, sizeof list);
        fprintf(stderr, "haze: skipped %zu missing frame%s (--skip-missing): %s\n", n_missing,
                n_missing == 1 ? "" : "s", list);
    }
    free(missing);
    free(todo);
    free(fp);
    haze_cli_frames_free(&frames);
    return code;
}
