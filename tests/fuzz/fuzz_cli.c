/* libFuzzer target for haze render's whole validation: flags, the scene file, the values the
 * renderer checks, then a render at 8x8 (tiny_render.h). The input is the command line, one
 * argument per line, then a NUL byte and a scene file (JSON); without a NUL byte it is all flags
 * and the input is a .vdb file, rendered with the defaults. Every scene's volume.file is replaced
 * by cli_volume.vdb (grids density, extra, flame, temperature and vel), so the scene's grid names
 * and every other value still count. Nothing is written. Any error status is fine; a crash, a
 * leak, a sanitizer report, a hang, a failure without a message or a pixel that is not finite is a
 * bug. The same file builds the corpus replay (replay_main.c). */
#include "fuzz_temp.h"
#include "tiny_render.h"

#include <stdlib.h>
#include <string.h>

#include "haze/scene.h"
#include "render_flags.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#ifndef HAZE_FUZZ_CLI_VOLUME
#error "HAZE_FUZZ_CLI_VOLUME: the path of tests/fuzz/cli_volume.vdb"
#endif

#define MAX_FLAGS 48

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const uint8_t *nul = memchr(data, '\0', size);
    const size_t flags_size = nul != NULL ? (size_t)(nul - data) : size;
    const char *input = HAZE_FUZZ_CLI_VOLUME;
    if (nul != NULL) {
        input = haze_fuzz_write_temp(0, "cli", ".json", nul + 1, size - flags_size - 1);
        if (input == NULL)
            return 0;
    }
    /* argv: render INPUT -o OUT, then one argument per line of the flags. */
    char *text = malloc(flags_size + 1);
    if (text == NULL)
        return 0;
    memcpy(text, data, flags_size);
    text[flags_size] = '\0';
    char *argv[4 + MAX_FLAGS + 1];
    int argc = 0;
    argv[argc++] = "render";
    argv[argc++] = (char *)input;
    argv[argc++] = "-o";
    argv[argc++] = "/tmp/haze_fuzz_cli_never_written.exr";
    for (char *p = text; flags_size > 0 && argc < 4 + MAX_FLAGS;) {
        argv[argc++] = p;
        char *nl = strchr(p, '\n');
        if (nl == NULL)
            break;
        *nl = '\0';
        p = nl + 1;
    }
    argv[argc] = NULL;

    static haze_scene scene, scratch; /* large (paths): off the fuzzer's stack */
    haze_cli_render_args args;
    if (haze_cli_render_parse(argc, argv, &scratch, &args) < 0) {
        /* As haze_cli_load_scene, without looking for volume.file. */
        haze_error err = {0};
        haze_status s = HAZE_OK;
        if (nul != NULL)
            s = haze_scene_load(input, &scene, &err);
        else
            haze_scene_defaults(&scene);
        if (s != HAZE_OK && err.message[0] == '\0')
            abort();
        if (s == HAZE_OK) {
            haze_cli_render_apply(&args, &scene);
            haze_fuzz_tiny_render(&args, &scene, HAZE_FUZZ_CLI_VOLUME);
        }
    }
    free(text);
    return 0;
}
