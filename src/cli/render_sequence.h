/* Private to haze render: frame sequences. A render is a sequence when --frames is given or a
 * frame token (frames.h) is in the input, an output or a scene's volume.file; each frame is then
 * one render of the same flags with the frame put into those paths. */
#ifndef HAZE_CLI_RENDER_SEQUENCE_H
#define HAZE_CLI_RENDER_SEQUENCE_H

#include "frames.h"
#include "render_flags.h"

/* What a sequence would render, when asked for the plan only. */
typedef struct haze_cli_sequence_plan {
    haze_cli_frames todo; /* after --skip-missing and --skip-existing */
    haze_cli_frames all;  /* the whole sequence, as --frames would give it */
} haze_cli_sequence_plan;

/* Renders one frame; returns its exit code (0, 1, or 128 + a signal). */
typedef int (*haze_cli_frame_fn)(const haze_cli_render_args *frame, void *ctx);

/* Returns -1 when args is not a sequence (the caller renders once), else renders the frames in
 * order with render and returns the exit code: 2 for a usage error, 1 when a frame is missing
 * (before any is rendered, unless --skip-missing) or fails (the frames before it are complete
 * files), a failed frame's own code otherwise. Messages go to stderr. With render NULL, nothing
 * is rendered: the frames that would be (after every check) go into *planned instead (owned by
 * the caller, who frees both lists). */
int haze_cli_render_sequence(const haze_cli_render_args *args, haze_cli_frame_fn render, void *ctx,
                             haze_cli_sequence_plan *planned);

#endif
