/* Private to haze render: frame sequences. A render is a sequence when --frames is given or a
 * frame token (frames.h) is in the input, an output or a scene's volume.file; each frame is then
 * one render of the same flags with the frame put into those paths. */
#ifndef HAZE_CLI_RENDER_SEQUENCE_H
#define HAZE_CLI_RENDER_SEQUENCE_H

#include "render_flags.h"

/* Renders one frame; returns its exit code (0, 1, or 128 + a signal). */
typedef int (*haze_cli_frame_fn)(const haze_cli_render_args *frame, void *ctx);

/* Returns -1 when args is not a sequence (the caller renders once), else renders the frames in
 * order with render and returns the exit code: 2 for a usage error, 1 when a frame is missing
 * (before any is rendered, unless --skip-missing) or fails (the frames before it are complete
 * files), a failed frame's own code otherwise. Messages go to stderr. */
int haze_cli_render_sequence(const haze_cli_render_args *args, haze_cli_frame_fn render, void *ctx);

#endif
