/* The Slurm array script of a sequence: its #SBATCH header, the two task kinds as bash
 * functions, and one line per task naming its frame, region and files. */
#define _POSIX_C_SOURCE 200809L
#include "farm_script.h"

#include <string.h>

#include "frames.h"

size_t haze_cli_farm_task_count(const haze_cli_farm_job *job)
{
    return job->frame_count * (size_t)job->regions;
}

void haze_cli_farm_band(int height, int n, int k, int *y0, int *y1)
{
    *y0 = (int)((long long)height * k / n);
    *y1 = (int)((long long)height * (k + 1) / n);
}

int haze_cli_farm_part_path(const char *final, int k, int n, char *out, size_t size)
{
    const size_t len = strlen(final);
    const size_t stem = len >= 4 && strcmp(final + len - 4, ".exr") == 0 ? len - 4 : len;
    const int w = snprintf(out, size, "%.*s.part%dof%d.exr", (int)stem, final, k + 1, n);
    return w >= 0 && (size_t)w < size;
}

/* s in single quotes for bash: each ' becomes '\'' . */
static void quoted(FILE *out, const char *s)
{
    fputc('\'', out);
    for (; *s != '\0'; ++s) {
        if (*s == '\'')
            fputs("'\\''", out);
        else
            fputc(*s, out);
    }
    fputc('\'', out);
}

static void header(const haze_cli_farm_job *job, FILE *out)
{
    fprintf(out,
            "#!/bin/bash\n"
            "# haze farm: %zu tasks, %zu frames x %d region%s of ",
            haze_cli_farm_task_count(job), job->frame_count, job->regions,
            job->regions == 1 ? "" : "s");
    quoted(out, job->input);
    fputs(".\n# Written by `haze farm slurm`. Running the array again renders only what is "
          "missing:\n# a task whose frame (or part) exists does nothing.\n",
          out);
    /* sbatch reads these lines itself, without a shell: no quotes (cmd_farm.c refuses names
     * that would need them). */
    fprintf(out, "#SBATCH --job-name=%s\n#SBATCH --output=%s/%%A_%%a.log\n", job->job_name,
            job->log_dir);
    if (job->cpus_per_task > 0)
        fprintf(out, "#SBATCH --cpus-per-task=%d\n", job->cpus_per_task);
    if (job->partition != NULL)
        fprintf(out, "#SBATCH --partition=%s\n", job->partition);
    if (job->time_minutes > 0)
        fprintf(out, "#SBATCH --time=%d\n", job->time_minutes);
}

/* The two kinds of task. A region's task renders its band, then, holding the frame's lock, merges
 * the frame if every band is there: the last band to finish does it, once. */
static void functions(const haze_cli_farm_job *job, FILE *out)
{
    fputs("set -euo pipefail\nhaze=", out);
    quoted(out, job->haze);
    fputs("\ncd ", out);
    quoted(out, job->cwd);
    fputs("\nrender() {\n  \"$haze\" render ", out);
    quoted(out, job->input);
    fputs(" --quiet --frames ", out);
    quoted(out, job->frame_list);
    for (int i = 0; i < job->render_flag_count; ++i) {
        fputc(' ', out);
        quoted(out, job->render_flags[i]);
    }
    fputs(" \"$@\"\n}\n", out);
    if (job->merge_compression != NULL)
        fprintf(out, "part_flags='--compression zip'\nmerge_flags='--compression %s'\n",
                job->merge_compression);
    else
        fputs("part_flags=''\nmerge_flags=''\n", out);
    fputs("# whole FRAME OUTPUT\n"
          "whole() {\n"
          "  if [ -f \"$2\" ]; then echo \"frame $1: $2 exists\"; return 0; fi\n"
          "  render --frame \"$1\" -o \"$2\"\n"
          "}\n"
          "# region FRAME OUTPUT X0,Y0,X1,Y1 PART ALL_PARTS...\n"
          "region() {\n"
          "  local frame=$1 final=$2 box=$3 part=$4\n"
          "  shift 4\n"
          "  if [ -f \"$final\" ]; then echo \"frame $frame: $final exists\"; return 0; fi\n"
          "  [ -f \"$part\" ] || render --frame \"$frame\" --region \"$box\" -o \"$part\" "
          "$part_flags\n"
          "  exec 9>>\"$final.lock\"\n"
          "  flock 9\n"
          "  [ ! -f \"$final\" ] || return 0\n"
          "  for p in \"$@\"; do [ -f \"$p\" ] || return 0; done\n"
          "  \"$haze\" merge \"$@\" -o \"$final\" $merge_flags\n"
          "  rm -f \"$@\" \"$final.lock\"\n"
          "}\n",
          out);
}

static haze_status task_line(const haze_cli_farm_job *job, size_t task, FILE *out, haze_error *err)
{
    const int frame = job->frames[task / (size_t)job->regions];
    const int k = (int)(task % (size_t)job->regions);
    char final[4096], part[4200];
    if (!haze_cli_frames_path(job->output, frame, final, sizeof final))
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "-o %s: the path of frame %d is too long",
                         job->output, frame);
    fprintf(out, "%zu) ", task);
    if (job->regions == 1) {
        fprintf(out, "whole %d ", frame);
        quoted(out, final);
        fputs(" ;;\n", out);
        return HAZE_OK;
    }
    int y0, y1;
    haze_cli_farm_band(job->height, job->regions, k, &y0, &y1);
    fprintf(out, "region %d ", frame);
    quoted(out, final);
    fprintf(out, " 0,%d,%d,%d ", y0, job->width, y1);
    /* Its own part, then every part of the frame. */
    for (int p = -1; p < job->regions; ++p) {
        if (!haze_cli_farm_part_path(final, p < 0 ? k : p, job->regions, part, sizeof part))
            return haze_fail(err, HAZE_ERR_INVALID_ARG, "-o %s: the path is too long", job->output);
        if (p >= 0)
            fputc(' ', out);
        quoted(out, part);
    }
    fputs(" ;;\n", out);
    return HAZE_OK;
}

haze_status haze_cli_farm_write_script(const haze_cli_farm_job *job, FILE *out, haze_error *err)
{
    header(job, out);
    functions(job, out);
    fputs("case \"${SLURM_ARRAY_TASK_ID:?run this script as a Slurm array job}\" in\n", out);
    const size_t n = haze_cli_farm_task_count(job);
    for (size_t t = 0; t < n; ++t) {
        const haze_status s = task_line(job, t, out, err);
        if (s != HAZE_OK)
            return s;
    }
    fputs("*) echo \"task $SLURM_ARRAY_TASK_ID: no such task\" >&2; exit 1 ;;\nesac\n", out);
    return ferror(out) ? haze_fail(err, HAZE_ERR_IO, "cannot write the job script") : HAZE_OK;
}
