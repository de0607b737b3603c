/* Private to haze render: the files it writes (the EXR and the optional PNG), as one set.
 *
 * Before any work the set refuses what must never be overwritten (an input of the render, a
 * file named twice, anything but a regular file) and creates every temporary, so an unwritable
 * place fails at once; the signals then remove the temporaries. After the render the files are
 * written into the temporaries and renamed only when all of them are complete. */
#ifndef HAZE_CLI_OUTPUT_SET_H
#define HAZE_CLI_OUTPUT_SET_H

#include "haze/output.h"
#include "render_flags.h"

/* Caller owns it, usually on the stack; zero-initialize, then open. */
typedef struct haze_cli_output_set {
    haze_output exr;
    haze_output png; /* used only when has_png */
    bool has_png;
    bool open;
} haze_cli_output_set;

/* Refuses, as "<output>: is <what> (<input>); refusing to overwrite it", an output that is the
 * file input already (same device and inode, whatever the names or links). */
haze_status haze_cli_outputs_check_input(const haze_cli_render_args *args, const char *input,
                                         const char *what, haze_error *err);

/* Creates the temporaries of -o and --png, refuses two outputs that are one file, and has the
 * signals remove the temporaries. On failure nothing is left on disk. */
haze_status haze_cli_outputs_open(haze_cli_output_set *set, const haze_cli_render_args *args,
                                  haze_error *err);

/* Holds the signals, completes every temporary, then renames each over its target. If one fails
 * to complete, or a signal came before the first rename, nothing is renamed and all are removed
 * (a signal leaves it to the caller, through haze_cli_signals_caught). */
haze_status haze_cli_outputs_commit(haze_cli_output_set *set, haze_error *err);

/* Holds the signals and removes the temporaries. A no-op on a set never opened, or committed. */
void haze_cli_outputs_discard(haze_cli_output_set *set);

#endif
