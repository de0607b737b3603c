/* libFuzzer target for the scene parser: the input bytes are a scene file.
 *
 * haze_scene_load takes a path, so each input is written to one temporary file per process
 * (/tmp/haze_fuzz_scene_<pid>.json, reused and removed at exit). Any error status is fine; a
 * crash, a leak, a sanitizer report or a hang is a bug. The same file builds the corpus replay
 * (tests/fuzz/replay_main.c) without libFuzzer. */
#include "haze/scene.h"

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static char g_path[64];

static void remove_temp(void)
{
    remove(g_path);
}

/* Writes the input to the per-process temporary; false when it cannot (then the input is skipped,
 * which is not a finding). */
static int write_temp(const uint8_t *data, size_t size)
{
    if (g_path[0] == '\0') {
        snprintf(g_path, sizeof g_path, "/tmp/haze_fuzz_scene_%ld.json", (long)getpid());
        atexit(remove_temp);
    }
    FILE *f = fopen(g_path, "wb");
    if (f == NULL)
        return 0;
    const size_t wrote = size ? fwrite(data, 1, size, f) : 0;
    return fclose(f) == 0 && wrote == size;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (!write_temp(data, size))
        return 0;
    /* The scene is 20-odd KB of paths; static keeps it off the fuzzer's stack. */
    static haze_scene scene;
    haze_error err;
    const haze_status s = haze_scene_load(g_path, &scene, &err);
    if (s != HAZE_OK && err.message[0] == '\0')
        abort(); /* every failure must say what went wrong */
    return 0;
}
