/* Private to haze farm: the Slurm array job of a sequence, as a bash script. One task is one
 * frame, or one region (a band of rows) of a frame; the last region of a frame to finish merges
 * the frame with `haze merge`. Every task first looks for its frame's output and its own part, so
 * running the array again does only what is missing. */
#ifndef HAZE_CLI_FARM_SCRIPT_H
#define HAZE_CLI_FARM_SCRIPT_H

#include <stddef.h>
#include <stdio.h>

#include "haze/status.h"

typedef struct haze_cli_farm_job {
    const char *haze;    /* absolute path of the haze the tasks run */
    const char *cwd;     /* the folder the tasks run in: relative paths are relative to it */
    const char *input;   /* as haze render takes it */
    const char *output;  /* the output pattern (a token when there are several frames) */
    char **render_flags; /* passed to every haze render */
    int render_flag_count;
    const int *frames; /* the frames to render, in order */
    size_t frame_count;
    const char *frame_list; /* --frames for every task: the whole sequence, for its camera */
    int regions;            /* bands of rows per frame, 1 for whole frames */
    int width, height;      /* the image, to cut the bands */
    const char *job_name, *partition, *log_dir; /* partition may be NULL */
    int time_minutes, cpus_per_task;            /* 0: Slurm's default */
    /* With regions: a lossy compression the parts are not written with (they are zip) and the
     * merge applies, so it is applied once, as in a whole render; NULL for lossless ones. */
    const char *merge_compression;
} haze_cli_farm_job;

/* The task count: frames times regions. */
size_t haze_cli_farm_task_count(const haze_cli_farm_job *job);

/* Rows [y0, y1) of region k of n bands over height rows. */
void haze_cli_farm_band(int height, int n, int k, int *y0, int *y1);

/* The path of region k (from 0) of n of a frame's output path: "out.0001.exr" becomes
 * "out.0001.part1of4.exr". False when it does not fit in size. */
int haze_cli_farm_part_path(const char *final, int k, int n, char *out, size_t size);

/* Writes the job's script to out. */
haze_status haze_cli_farm_write_script(const haze_cli_farm_job *job, FILE *out, haze_error *err);

#endif
