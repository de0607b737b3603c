/* Private to the haze command: reading flag values. Each reader takes the whole string, returns
 * false when it is not a valid value and then leaves *out as it was. Pure; thread-safe. */
#ifndef HAZE_CLI_ARGS_H
#define HAZE_CLI_ARGS_H

#include <stdbool.h>

/* A finite number. */
bool haze_cli_parse_double(const char *s, double *out);

/* A whole number (base 10) in [lo, hi]. */
bool haze_cli_parse_long(const char *s, long lo, long hi, long *out);

/* A whole number as strtoull reads it (base 10). */
bool haze_cli_parse_u64(const char *s, unsigned long long *out);

/* Three finite numbers separated by commas, "X,Y,Z". */
bool haze_cli_parse_vec3(const char *s, double v[3]);

/* How "WxH" read: as two sides in [1, max], or what was wrong with it. */
typedef enum haze_cli_size {
    HAZE_CLI_SIZE_OK,
    HAZE_CLI_SIZE_NOT_WXH,     /* no 'x', or a width of 32 characters or more */
    HAZE_CLI_SIZE_OUT_OF_RANGE /* a side that is not a whole number in [1, max] */
} haze_cli_size;

haze_cli_size haze_cli_parse_size(const char *s, long max, long *width, long *height);

#endif
