/* The fuzz targets' temporary files (fuzz_temp.h). */
#include "fuzz_temp.h"

#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

static char g_paths[HAZE_FUZZ_TEMP_SLOTS][96];

static void remove_temps(void)
{
    for (int i = 0; i < HAZE_FUZZ_TEMP_SLOTS; ++i)
        if (g_paths[i][0] != '\0')
            remove(g_paths[i]);
}

const char *haze_fuzz_write_temp(int slot, const char *tag, const char *suffix, const uint8_t *data,
                                 size_t size)
{
    static int registered;
    if (slot < 0 || slot >= HAZE_FUZZ_TEMP_SLOTS)
        abort();
    char *path = g_paths[slot];
    if (path[0] == '\0') {
        snprintf(path, sizeof g_paths[slot], "/tmp/haze_fuzz_%s_%ld%s", tag, (long)getpid(),
                 suffix);
        if (!registered) {
            atexit(remove_temps);
            registered = 1;
        }
    }
    FILE *f = fopen(path, "wb");
    if (f == NULL)
        return NULL;
    const size_t wrote = size ? fwrite(data, 1, size, f) : 0;
    return fclose(f) == 0 && wrote == size ? path : NULL;
}
