/* Private to haze compare: the figures of a comparison and their reports (JSON, table, heat
 * map). */
#ifndef HAZE_CLI_COMPARE_REPORT_H
#define HAZE_CLI_COMPARE_REPORT_H

#include <stdbool.h>
#include <stddef.h>

#include "haze/image.h"

#define MAX_COMPARED HAZE_IMAGE_MAX_CHANNELS

/* What one channel's comparison found. Errors are taken over the pixels where both samples are
 * finite; each mean over the finite samples of its own image. */
typedef struct channel_stats {
    char name[HAZE_IMAGE_NAME_SIZE];
    double sum_sq, max_abs, sum_a, sum_b;
    size_t compared, finite_a, finite_b, over_1e3, over_1e2;
    size_t nonfinite_mismatch; /* pixels where exactly one of A and B is finite */
} channel_stats;

/* One compared part: its name ("" for single-part files), the union of the data windows
 * (x0, y0, x1, y1 inclusive) and its size, the channels' figures, pooled RMSEs. */
typedef struct compare_part {
    char name[64];
    int window[4];
    int width, height;
    channel_stats stats[MAX_COMPARED];
    int count;
    double rgb_rmse, alpha_rmse; /* NAN when a channel is missing */
} compare_part;

/* The whole comparison: the largest |A-B|, the samples finite in one file only, and with
 * thresholds "ok", "warn" or "fail" (else NULL). */
typedef struct compare_verdict {
    double max_abs;
    size_t nonfinite_mismatch;
    const char *verdict;
} compare_verdict;

/* Adds n sample pairs to s. */
void haze_cli_compare_accumulate(channel_stats *s, const float *a, const float *b, size_t n);

/* Fills p's pooled RGB and alpha RMSE from its channels. */
void haze_cli_compare_finish_part(compare_part *p);

/* One JSON object on stdout: a single part's fields at the top level, multi-part files' under
 * "parts" by name; then max_abs, nonfinite_mismatch and the verdict. False when out of memory. */
bool haze_cli_compare_print_json(const char *path_a, const char *path_b, const compare_part *parts,
                                 int part_count, bool multipart, const compare_verdict *v);

/* The same as a table per part on stdout. */
void haze_cli_compare_print_table(const char *path_a, const char *path_b, const compare_part *parts,
                                  int part_count, bool multipart, const compare_verdict *v);

/* The heat map of |A-B| over the named channels of two images of one size, as a PNG. */
haze_status haze_cli_compare_write_diff(const char *path, const haze_image *a, const haze_image *b,
                                        char names[][HAZE_IMAGE_NAME_SIZE], int count,
                                        bool have_scale, double scale, haze_error *err);

#endif
