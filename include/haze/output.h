/* haze/output.h: files written whole. A temporary beside the file to write takes the bytes and
 * becomes that file only when everything succeeded, so a failed or interrupted write leaves
 * neither a partial file nor (after discard) a stray temporary behind.
 *
 *   haze_output_open     resolve symlinks, refuse what is not a regular file, create temporary
 *   haze_output_write_at bytes into the temporary
 *   haze_output_finish   flush and close: the temporary is complete but not yet visible
 *   haze_output_commit   finish, then rename the temporary over the target
 *   haze_output_discard  remove the temporary
 *
 * Only a regular file (or nothing) is ever replaced: a directory, device, FIFO or socket at the
 * path is refused when opening and again just before the rename. A symlink is written through,
 * as cp does: the file it points to is replaced, in its own folder, and the link stays a link.
 * Writing a set of files all or nothing is open, write and finish for each, then commit each.
 *
 * No hidden state: distinct structs may be used on any threads at once. */
#ifndef HAZE_OUTPUT_H
#define HAZE_OUTPUT_H

#include <stdbool.h>
#include <stddef.h>

#include "haze/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* One file being written. Caller owns the struct, usually on the stack; one thread at a time. */
typedef struct haze_output {
    int fd;            /* open for writing until finish or discard; -1 after */
    const char *path;  /* as the caller named it (messages use it); borrowed, must outlive use */
    char *target_path; /* owned: path with its symlinks followed, the file the rename replaces */
    char *temp_path;   /* owned: "<target_path>.tmp.<pid>.<n>"; NULL after commit or discard */
} haze_output;

/* Follows path's symlinks (relative ones from the link's folder) and refuses a target that
 * exists and is not a regular file; then creates the temporary beside the target, exclusively,
 * with mode 0666 less the umask. On failure nothing is left on disk and o needs no discard. */
haze_status haze_output_open(haze_output *o, const char *path, haze_error *err);

/* Writes size bytes at byte offset (retries short writes and EINTR). On failure reports
 * "<path>: cannot write: <reason>"; the caller should then discard. */
haze_status haze_output_write_at(haze_output *o, const void *data, size_t size, size_t offset,
                                 haze_error *err);

/* Flushes the temporary to disk, closes it and checks that the target is still a regular file
 * or absent; the temporary stays invisible until commit. On failure the temporary is removed.
 * Calling it again only repeats the check. */
haze_status haze_output_finish(haze_output *o, haze_error *err);

/* Finishes (when not yet done) and renames the temporary over the target, after checking once
 * more that the target is a regular file or absent. On failure the temporary is removed. Either
 * way o is done (a later discard only frees). */
haze_status haze_output_commit(haze_output *o, haze_error *err);

/* Closes and removes the temporary and frees the struct's strings. Safe to call twice, or after
 * commit. */
void haze_output_discard(haze_output *o);

#ifdef __cplusplus
}
#endif
#endif
