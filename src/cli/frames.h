/* Private to the haze command: frame sequences. A path names a frame number by a token in one of
 * the forms users type: `####` (padded to the count of #), `%04d` (printf, `%d` unpadded), and
 * Houdini's `$F4` (`$F` unpadded). Frame lists read as `1-240`, `1-240x2` and `1,5,9-12`.
 * Pure functions but for haze_cli_frames_find, which lists a folder. */
#ifndef HAZE_CLI_FRAMES_H
#define HAZE_CLI_FRAMES_H

#include <stdbool.h>
#include <stddef.h>

#include "haze/status.h"

/* The most frames one run takes (a list of more is refused). */
#define HAZE_CLI_FRAMES_MAX 1000000

/* A list of frame numbers, in the order given, each once; owned, freed with
 * haze_cli_frames_free. */
typedef struct haze_cli_frames {
    int *frame;
    size_t count;
} haze_cli_frames;

/* Whether path holds a frame token. */
bool haze_cli_frames_is_pattern(const char *path);

/* Writes path with every frame token replaced by frame, padded as the token says, into out.
 * False when the result does not fit in size bytes. A path without a token is copied. */
bool haze_cli_frames_path(const char *path, int frame, char *out, size_t size);

/* Reads a frame list ("1-240", "1-240x2", "1,5,9-12"; frames may be negative) into *frames.
 * Repeated frames are kept once, at their first place. On failure, err says what is wrong
 * with which part. */
haze_status haze_cli_frames_parse(const char *list, haze_cli_frames *frames, haze_error *err);

/* The frames whose files exist for pattern, ascending: the folder of pattern (which must not
 * hold a token) is listed and each name that pattern formats back exactly is a frame. No match
 * is an error naming the pattern. */
haze_status haze_cli_frames_find(const char *pattern, haze_cli_frames *frames, haze_error *err);

void haze_cli_frames_free(haze_cli_frames *frames);

#endif
