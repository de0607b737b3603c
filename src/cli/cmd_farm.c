/* haze farm slurm INPUT -o OUT [farm flags] [-- render flags]: a sequence (or one picture) as a
 * Slurm array job, one task per frame or per region of a frame. The sequence is checked here, as
 * haze render checks it, so a bad frame fails at submission and not on every node. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <limits.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "args.h"
#include "cli.h"
#include "farm_script.h"
#include "haze/exr.h"
#include "options.h"
#include "render_flags.h"
#include "render_load.h"
#include "render_sequence.h"

extern char **environ;

static void usage(FILE *out)
{
    fputs("usage: haze farm slurm INPUT -o OUT [options] [-- render options]\n"
          "  Submits INPUT (a .vdb or scene, a pattern such as smoke.####.vdb for a sequence)\n"
          "  as a Slurm array job: one task per frame, or per region with --regions.\n"
          "  --frames LIST          the frames (default: those the input's pattern finds)\n"
          "  --regions N            split each frame into N bands of rows, merged by the last\n"
          "                         band to finish (haze merge); default 1\n"
          "  --job-name NAME        Slurm's job name (default haze)\n"
          "  --job-dir DIR          where the script and the logs go\n"
          "                         (default: OUT's folder/haze-farm.NAME)\n"
          "  --partition NAME       Slurm partition (default: the cluster's)\n"
          "  --time MINUTES         time limit per task\n"
          "  --cpus-per-task N      cores per task (default 1: haze uses what it is given)\n"
          "  --max-parallel N       at most N tasks at once (sbatch --array=...%N)\n"
          "  --wait                 wait for the job to end (sbatch --wait); its exit code\n"
          "  --dry-run              write the script, print the sbatch command, submit nothing\n"
          "  After --, flags for haze render (e.g. -- --res 1920x1080 --spp 4).\n"
          "  Every path is taken relative to this folder on the nodes: use a shared filesystem.\n",
          out);
}

enum {
    F_OUTPUT,
    F_FRAMES,
    F_REGIONS,
    F_JOB_NAME,
    F_JOB_DIR,
    F_PARTITION,
    F_TIME,
    F_CPUS,
    F_MAX_PARALLEL,
    F_WAIT,
    F_DRY_RUN,
    F_HELP
};

static const haze_cli_option farm_flags[] = {
    [F_OUTPUT] = {"--output", 'o', "an output path"},
    [F_FRAMES] = {"--frames", 0, "a frame list"},
    [F_REGIONS] = {"--regions", 0, "a number of regions"},
    [F_JOB_NAME] = {"--job-name", 0, "a job name"},
    [F_JOB_DIR] = {"--job-dir", 0, "a folder"},
    [F_PARTITION] = {"--partition", 0, "a partition"},
    [F_TIME] = {"--time", 0, "minutes"},
    [F_CPUS] = {"--cpus-per-task", 0, "a number of cores"},
    [F_MAX_PARALLEL] = {"--max-parallel", 0, "a number of tasks"},
    [F_WAIT] = {"--wait", 0, NULL},
    [F_DRY_RUN] = {"--dry-run", 0, NULL},
    [F_HELP] = {"--help", 'h', NULL},
};

typedef struct farm_args {
    const char *input, *output, *frames, *job_name, *job_dir, *partition;
    long regions, time_minutes, cpus, max_parallel;
    bool wait, dry_run;
} farm_args;

/* A whole number in [lo, hi] for flag, or a usage line. */
static bool number(const char *flag, const char *v, long lo, long hi, long *out)
{
    if (haze_cli_parse_long(v, lo, hi, out))
        return true;
    fprintf(stderr, "haze farm: %s '%s': expected a whole number from %ld to %ld\n", flag, v, lo,
            hi);
    return false;
}

/* Reads the farm's own flags (argv up to "--"). -1 to go on, else the exit code. */
static int parse(int argc, char **argv, farm_args *fa)
{
    *fa = (farm_args){.job_name = "haze", .regions = 1, .cpus = 1};
    haze_cli_options p;
    haze_cli_options_begin(&p, "haze farm slurm", argc, argv, farm_flags,
                           (int)(sizeof farm_flags / sizeof farm_flags[0]));
    for (;;) {
        const char *v = "";
        const int k = haze_cli_options_next(&p, &v);
        if (k == HAZE_CLI_OPT_END)
            break;
        if (k == HAZE_CLI_OPT_ERROR)
            return 2;
        bool ok = true;
        switch (k) {
        case HAZE_CLI_OPT_OPERAND:
            if (fa->input != NULL) {
                fprintf(stderr, "haze farm: more than one input given ('%s')\n", v);
                return 2;
            }
            fa->input = v;
            break;
        case F_OUTPUT:
            fa->output = v;
            break;
        case F_FRAMES:
            fa->frames = v;
            break;
        case F_REGIONS:
            ok = number("--regions", v, 1, 4096, &fa->regions);
            break;
        case F_JOB_NAME:
            fa->job_name = v;
            break;
        case F_JOB_DIR:
            fa->job_dir = v;
            break;
        case F_PARTITION:
            fa->partition = v;
            break;
        case F_TIME:
            ok = number("--time", v, 1, 525600, &fa->time_minutes);
            break;
        case F_CPUS:
            ok = number("--cpus-per-task", v, 1, 4096, &fa->cpus);
            break;
        case F_MAX_PARALLEL:
            ok = number("--max-parallel", v, 1, 1000000, &fa->max_parallel);
            break;
        case F_WAIT:
            fa->wait = true;
            break;
        case F_DRY_RUN:
            fa->dry_run = true;
            break;
        case F_HELP:
            usage(stdout);
            return 0;
        default:
            break;
        }
        if (!ok)
            return 2;
    }
    if (fa->input == NULL || fa->output == NULL) {
        fprintf(stderr, "haze farm: %s (usage: haze farm slurm INPUT -o OUT; haze farm --help)\n",
                fa->input == NULL ? "no input given" : "no output given: -o OUT.exr");
        return 2;
    }
    /* #SBATCH lines take no quotes: names and folders there must not need them. */
    const char *plain[] = {fa->job_dir, fa->partition};
    const char *plain_flags[] = {"--job-dir", "--partition"};
    for (int i = 0; i < 2; ++i)
        if (plain[i] != NULL && (plain[i][0] == '\0' || strpbrk(plain[i], " \t\n'\"\\") != NULL)) {
            fprintf(stderr, "haze farm: %s '%s': expected no spaces or quotes (Slurm reads it)\n",
                    plain_flags[i], plain[i]);
            return 2;
        }
    if (fa->job_name[0] == '\0' || strpbrk(fa->job_name, "/ \t\n'\"\\") != NULL) {
        fprintf(stderr, "haze farm: --job-name '%s': expected a name without '/' or spaces\n",
                fa->job_name);
        return 2;
    }
    return -1;
}

/* "1-3,5,9-12" for a list of frames (runs of consecutive frames as ranges). */
static char *frame_list(const haze_cli_frames *f)
{
    const size_t cap = f->count * 24 + 1;
    char *s = malloc(cap);
    if (s == NULL)
        return NULL;
    size_t o = 0;
    for (size_t i = 0; i < f->count;) {
        size_t j = i;
        while (j + 1 < f->count && f->frame[j + 1] == f->frame[j] + 1)
            ++j;
        o += (size_t)snprintf(s + o, cap - o, i ? ",%d" : "%d", f->frame[i]);
        if (j > i)
            o += (size_t)snprintf(s + o, cap - o, "-%d", f->frame[j]);
        i = j + 1;
    }
    s[o] = '\0';
    return s;
}

static bool has_flag(char **flags, int n, const char *name)
{
    const size_t len = strlen(name);
    for (int i = 0; i < n; ++i)
        if (strncmp(flags[i], name, len) == 0 && (flags[i][len] == '\0' || flags[i][len] == '='))
            return true;
    return false;
}

static bool lossy(haze_exr_compression c)
{
    return c == HAZE_EXR_COMPRESSION_PXR24 || c == HAZE_EXR_COMPRESSION_B44 ||
           c == HAZE_EXR_COMPRESSION_B44A || c == HAZE_EXR_COMPRESSION_DWAA ||
           c == HAZE_EXR_COMPRESSION_DWAB;
}

/* The image size every frame has: the scene of the first frame with the flags on top. */
static int image_size(const haze_cli_render_args *rargs, int frame, int *width, int *height,
                      haze_exr_compression *compression)
{
    static haze_scene scene; /* large (paths) */
    static char input[HAZE_SCENE_PATH_SIZE], volume[HAZE_SCENE_PATH_SIZE];
    haze_cli_render_args fargs = *rargs;
    if (!haze_cli_frames_path(rargs->input, frame, input, sizeof input))
        return 2;
    fargs.input = input;
    fargs.frame = frame;
    fargs.has_frame = true;
    haze_error err = {0};
    if (haze_cli_load_scene(&fargs, &scene, volume, sizeof volume, &err) != HAZE_OK) {
        fprintf(stderr, "haze: %s\n", err.message);
        return 1;
    }
    *width = scene.camera.width;
    *height = scene.camera.height;
    *compression = scene.compression;
    return 0;
}

static int make_dir(const char *path)
{
    if (mkdir(path, 0777) == 0 || errno == EEXIST)
        return 0;
    fprintf(stderr, "haze farm: %s: cannot make the folder: %s\n", path, strerror(errno));
    return 1;
}

/* Writes the script beside its final name, then renames it there. */
static int write_script(const haze_cli_farm_job *job, const char path[PATH_MAX + 16])
{
    char temp[PATH_MAX + 32];
    if (snprintf(temp, sizeof temp, "%s.tmp", path) >= (int)sizeof temp) {
        fprintf(stderr, "haze farm: %s: the path is too long\n", path);
        return 1;
    }
    FILE *f = fopen(temp, "w");
    if (f == NULL) {
        fprintf(stderr, "haze farm: %s: %s\n", temp, strerror(errno));
        return 1;
    }
    haze_error err = {0};
    const haze_status s = haze_cli_farm_write_script(job, f, &err);
    if (fclose(f) != 0 || s != HAZE_OK || chmod(temp, 0755) != 0 || rename(temp, path) != 0) {
        fprintf(stderr, "haze farm: %s: %s\n", path, s != HAZE_OK ? err.message : strerror(errno));
        unlink(temp);
        return 1;
    }
    return 0;
}

/* Runs sbatch; its job id (one line, --parsable) goes to stdout as it prints it. */
static int submit(const farm_args *fa, const char *script, size_t tasks)
{
    char array[64];
    if (fa->max_parallel > 0)
        snprintf(array, sizeof array, "--array=0-%zu%%%ld", tasks - 1, fa->max_parallel);
    else
        snprintf(array, sizeof array, "--array=0-%zu", tasks - 1);
    char sbatch[] = "sbatch", parsable[] = "--parsable", wait[] = "--wait";
    char *argv[] = {
        sbatch, parsable, array, fa->wait ? wait : (char *)script, fa->wait ? (char *)script : NULL,
        NULL};
    if (fa->dry_run) {
        printf("haze farm: wrote %s; to submit: sbatch %s %s%s %s\n", script, argv[1], argv[2],
               fa->wait ? " --wait" : "", script);
        return 0;
    }
    pid_t pid;
    const int e = posix_spawnp(&pid, "sbatch", NULL, NULL, argv, environ);
    if (e != 0) {
        fprintf(stderr,
                "haze farm: cannot run sbatch: %s (is Slurm installed? Debian: slurm-client)\n",
                strerror(e));
        return 1;
    }
    int status = 0;
    while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
        fprintf(stderr, "haze farm: sbatch failed (%s %d) for %s: see its message above\n",
                WIFEXITED(status) ? "exit" : "signal",
                WIFEXITED(status) ? WEXITSTATUS(status) : WTERMSIG(status), script);
        return 1;
    }
    return 0;
}

/* The folder of path ("." for a bare name) into out. */
static void folder_of(const char *path, char *out, size_t size)
{
    const char *slash = strrchr(path, '/');
    if (slash == NULL)
        snprintf(out, size, ".");
    else
        snprintf(out, size, "%.*s", slash == path ? 1 : (int)(slash - path), path);
}

static int farm(const farm_args *fa, char **render_flags, int render_flag_count)
{
    /* haze render's own parse and sequence checks, on the flags every task gets. */
    char *rargv[HAZE_CLI_MAX_OPTIONS * 2 + 8];
    int rargc = 0;
    if (render_flag_count > HAZE_CLI_MAX_OPTIONS * 2) {
        fprintf(stderr, "haze farm: too many render flags\n");
        return 2;
    }
    rargv[rargc++] = "render";
    rargv[rargc++] = (char *)fa->input;
    rargv[rargc++] = "-o";
    rargv[rargc++] = (char *)fa->output;
    if (fa->frames != NULL) {
        rargv[rargc++] = "--frames";
        rargv[rargc++] = (char *)fa->frames;
    }
    for (int i = 0; i < render_flag_count; ++i)
        rargv[rargc++] = render_flags[i];
    rargv[rargc] = NULL;
    if (has_flag(render_flags, render_flag_count, "--frame") ||
        has_flag(render_flags, render_flag_count, "--region")) {
        fprintf(stderr, "haze farm: --frame and --region are the farm's to give each task\n");
        return 2;
    }
    if (fa->regions > 1 && has_flag(render_flags, render_flag_count, "--png")) {
        fprintf(stderr, "haze farm: --png with --regions: a preview of each region is not merged; "
                        "make PNGs from the merged EXRs\n");
        return 2;
    }
    static haze_scene scratch;
    haze_cli_render_args rargs;
    int code = haze_cli_render_parse(rargc, rargv, &scratch, &rargs);
    if (code >= 0)
        return code == 0 ? 2 : code; /* --help among the render flags is not a farm */
    if (fa->frames == NULL && !haze_cli_frames_is_pattern(rargs.input) &&
        !haze_cli_frames_is_pattern(rargs.output))
        rargs.frames = "1"; /* one picture: frame 1 of a sequence of one */
    haze_cli_sequence_plan plan = {{0}, {0}};
    code = haze_cli_render_sequence(&rargs, NULL, NULL, &plan);
    if (code < 0) {
        fprintf(stderr, "haze farm: %s is not a sequence\n", rargs.input);
        code = 2;
    }
    char *list = code == 0 ? frame_list(&plan.all) : NULL;
    int width = 0, height = 0;
    haze_exr_compression compression = HAZE_EXR_COMPRESSION_ZIP;
    if (code == 0 && plan.todo.count == 0) {
        printf("haze farm: nothing to render: every frame's output exists\n");
    } else if (code == 0) {
        code = list == NULL ? 1
                            : image_size(&rargs, plan.todo.frame[0], &width, &height, &compression);
        if (code == 0 && fa->regions > height) {
            fprintf(stderr, "haze farm: --regions %ld: more than the image's %d rows\n",
                    fa->regions, height);
            code = 2;
        }
    }
    if (code == 0 && plan.todo.count > 0) {
        char exe[PATH_MAX], cwd[PATH_MAX], dir[PATH_MAX], logs[PATH_MAX + 8], script[PATH_MAX + 16];
        const ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
        if (n <= 0 || getcwd(cwd, sizeof cwd) == NULL) {
            fprintf(stderr, "haze farm: cannot find haze's own path or this folder\n");
            code = 1;
        } else {
            exe[n] = '\0';
            if (fa->job_dir != NULL) {
                snprintf(dir, sizeof dir, "%s", fa->job_dir);
            } else {
                char out_dir[PATH_MAX];
                folder_of(fa->output, out_dir, sizeof out_dir);
                snprintf(dir, sizeof dir, "%.2000s/haze-farm.%.200s", out_dir, fa->job_name);
            }
            if (dir[0] != '/') { /* the logs' folder as Slurm sees it: absolute */
                char rel[PATH_MAX];
                snprintf(rel, sizeof rel, "%s", dir);
                snprintf(dir, sizeof dir, "%.2000s/%.2000s", cwd, rel);
            }
            if (strpbrk(dir, " \t\n'\"\\") != NULL) {
                fprintf(stderr,
                        "haze farm: %s: a job folder with spaces or quotes (Slurm reads "
                        "it): give --job-dir\n",
                        dir);
                code = 2;
            }
            snprintf(logs, sizeof logs, "%s/logs", dir);
            snprintf(script, sizeof script, "%s/job.sh", dir);
            haze_cli_farm_job job = {.haze = exe,
                                     .cwd = cwd,
                                     .input = fa->input,
                                     .output = fa->output,
                                     .render_flags = render_flags,
                                     .render_flag_count = render_flag_count,
                                     .frames = plan.todo.frame,
                                     .frame_count = plan.todo.count,
                                     .frame_list = list,
                                     .regions = (int)fa->regions,
                                     .width = width,
                                     .height = height,
                                     .job_name = fa->job_name,
                                     .partition = fa->partition,
                                     .log_dir = logs,
                                     .time_minutes = (int)fa->time_minutes,
                                     .cpus_per_task = (int)fa->cpus,
                                     .merge_compression = NULL};
            /* Lossy compression applied twice would differ from a whole render: the parts are
             * written losslessly (zip) and the merge applies it, once. */
            if (fa->regions > 1 && lossy(compression))
                job.merge_compression = haze_exr_compression_name(compression);
            if (code == 0)
                code = make_dir(dir);
            if (code == 0)
                code = make_dir(logs);
            if (code == 0)
                code = write_script(&job, script);
            if (code == 0)
                code = submit(fa, script, haze_cli_farm_task_count(&job));
        }
    }
    free(list);
    haze_cli_frames_free(&plan.todo);
    haze_cli_frames_free(&plan.all);
    return code;
}

int haze_cmd_farm(int argc, char **argv)
{
    if (argc >= 2 && (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0)) {
        usage(stdout);
        return 0;
    }
    if (argc < 2 || strcmp(argv[1], "slurm") != 0) {
        fprintf(stderr, "haze farm: %s%s%s (haze farm slurm INPUT -o OUT; haze farm --help)\n",
                argc < 2 ? "which farm? only slurm is known" : "unknown farm '",
                argc < 2 ? "" : argv[1], argc < 2 ? "" : "': only slurm is known");
        return 2;
    }
    /* The farm's flags, then after "--" haze render's. */
    int split = argc;
    for (int i = 2; i < argc; ++i)
        if (strcmp(argv[i], "--") == 0) {
            split = i;
            break;
        }
    farm_args fa;
    const int code = parse(split - 1, argv + 1, &fa);
    if (code >= 0)
        return code;
    return farm(&fa, argv + split + (split < argc), argc - split - (split < argc));
}
