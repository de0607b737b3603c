/* The per-process temporary files of the fuzz targets: the APIs under test take paths, so each
 * input is written to /tmp/haze_fuzz_<tag>_<pid><suffix>, reused for every input and removed at
 * exit (a process killed by a crash or a timeout leaves its file behind). */
#ifndef HAZE_FUZZ_TEMP_H
#define HAZE_FUZZ_TEMP_H

#include <stddef.h>
#include <stdint.h>

#define HAZE_FUZZ_TEMP_SLOTS 4

/* Writes size bytes to temporary slot (0..HAZE_FUZZ_TEMP_SLOTS-1), named once from tag and suffix
 * (e.g. "exr", ".exr"). Returns its path, or NULL when it cannot be written (then the input is
 * skipped, which is not a finding). */
const char *haze_fuzz_write_temp(int slot, const char *tag, const char *suffix, const uint8_t *data,
                                 size_t size);

#endif
