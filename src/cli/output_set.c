/* The files of one render: refused when they would overwrite what must stay, created before the
 * work, renamed all or nothing after it. */
#define _POSIX_C_SOURCE 200809L
#include "output_set.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "signals.h"

haze_status haze_cli_outputs_check_input(const haze_cli_render_args *args, const char *input,
                                         const char *what, haze_error *err)
{
    struct stat in;
    if (stat(input, &in) != 0)
        return HAZE_OK; /* loading it will say why */
    const char *outputs[2] = {args->output, args->png};
    for (int k = 0; k < 2; ++k) {
        struct stat out;
        if (outputs[k] != NULL && stat(outputs[k], &out) == 0 && out.st_dev == in.st_dev &&
            out.st_ino == in.st_ino)
            return haze_fail(err, HAZE_ERR_INVALID_ARG, "%s: is %s (%s); refusing to overwrite it",
                             outputs[k], what, input);
    }
    return HAZE_OK;
}

/* Whether the folders of two paths (the part before the last '/', else ".") are one folder. */
static bool same_folder(const char *a, const char *b)
{
    char da[4096], db[4096];
    const char *sa = strrchr(a, '/'), *sb = strrchr(b, '/');
    snprintf(da, sizeof da, "%.*s", sa != NULL ? (int)(sa - a) + 1 : 1, sa != NULL ? a : ".");
    snprintf(db, sizeof db, "%.*s", sb != NULL ? (int)(sb - b) + 1 : 1, sb != NULL ? b : ".");
    struct stat fa, fb;
    return stat(da, &fa) == 0 && stat(db, &fb) == 0 && fa.st_dev == fb.st_dev &&
           fa.st_ino == fb.st_ino;
}

/* Whether two targets (symlinks already followed) are one file: the same inode when either
 * exists, else the same name in the same folder. */
static bool same_target(const char *a, const char *b)
{
    struct stat fa, fb;
    const bool ea = stat(a, &fa) == 0, eb = stat(b, &fb) == 0;
    if (ea || eb)
        return ea && eb && fa.st_dev == fb.st_dev && fa.st_ino == fb.st_ino;
    const char *na = strrchr(a, '/'), *nb = strrchr(b, '/');
    return strcmp(na != NULL ? na + 1 : a, nb != NULL ? nb + 1 : b) == 0 && same_folder(a, b);
}

/* Creates one temporary and registers it with the signals, with no signal in between. */
static haze_status open_one(haze_output *o, const char *path, haze_error *err)
{
    sigset_t old;
    haze_cli_signals_block(&old);
    haze_status s = haze_output_open(o, path, err);
    if (s == HAZE_OK && !haze_cli_signals_remove_on_signal(o->temp_path)) {
        haze_output_discard(o);
        s = haze_fail(err, HAZE_ERR_INVALID_ARG, "%s: too many outputs", path);
    }
    haze_cli_signals_restore(&old);
    return s;
}

haze_status haze_cli_outputs_open(haze_cli_output_set *set, const haze_cli_render_args *args,
                                  haze_error *err)
{
    memset(set, 0, sizeof *set);
    haze_status s = open_one(&set->exr, args->output, err);
    if (s != HAZE_OK)
        return s;
    set->open = true;
    if (args->png != NULL) {
        s = open_one(&set->png, args->png, err);
        if (s != HAZE_OK) {
            haze_cli_outputs_discard(set);
            return s;
        }
        set->has_png = true;
        if (same_target(set->exr.target_path, set->png.target_path)) {
            haze_cli_outputs_discard(set);
            return haze_fail(err, HAZE_ERR_INVALID_ARG,
                             "%s: --png names the same file as -o %s; refusing to write both",
                             args->png, args->output);
        }
    }
    return HAZE_OK;
}

haze_status haze_cli_outputs_commit(haze_cli_output_set *set, haze_error *err)
{
    haze_cli_signals_hold();
    haze_status s = haze_output_finish(&set->exr, err);
    if (s == HAZE_OK && set->has_png)
        s = haze_output_finish(&set->png, err);
    if (s != HAZE_OK || haze_cli_signals_caught() != 0) {
        haze_cli_outputs_discard(set);
        return s;
    }
    /* Both files are complete; each rename is atomic, but the pair is not. If the second fails
     * (the folder's permissions changed, a directory took the name), the EXR is already new. */
    s = haze_output_commit(&set->exr, err);
    if (s == HAZE_OK && set->has_png)
        s = haze_output_commit(&set->png, err);
    haze_cli_outputs_discard(set);
    return s;
}

void haze_cli_outputs_discard(haze_cli_output_set *set)
{
    if (!set->open)
        return;
    haze_cli_signals_hold();
    haze_output_discard(&set->exr);
    if (set->has_png)
        haze_output_discard(&set->png);
    set->open = false;
}
