/* Reading flag values: numbers, vectors and image sizes, each from a whole string. */
#include "args.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

bool haze_cli_parse_double(const char *s, double *out)
{
    char *end = NULL;
    const double v = strtod(s, &end);
    if (end == s || *end != '\0' || !isfinite(v))
        return false;
    *out = v;
    return true;
}

bool haze_cli_parse_long(const char *s, long lo, long hi, long *out)
{
    char *end = NULL;
    const long v = strtol(s, &end, 10);
    if (end == s || *end != '\0' || v < lo || v > hi)
        return false;
    *out = v;
    return true;
}

bool haze_cli_parse_u64(const char *s, unsigned long long *out)
{
    char *end = NULL;
    const unsigned long long v = strtoull(s, &end, 10);
    if (end == s || *end != '\0')
        return false;
    *out = v;
    return true;
}

bool haze_cli_parse_vec3(const char *s, double v[3])
{
    double r[3];
    char *end = NULL;
    const char *p = s;
    for (int a = 0; a < 3; ++a) {
        r[a] = strtod(p, &end);
        if (end == p || !isfinite(r[a]))
            return false;
        if (a < 2) {
            if (*end != ',')
                return false;
            p = end + 1;
        }
    }
    if (*end != '\0')
        return false;
    memcpy(v, r, sizeof r);
    return true;
}

haze_cli_size haze_cli_parse_size(const char *s, long max, long *width, long *height)
{
    const char *x = strchr(s, 'x');
    char wbuf[32];
    if (x == NULL || (size_t)(x - s) >= sizeof wbuf)
        return HAZE_CLI_SIZE_NOT_WXH;
    memcpy(wbuf, s, (size_t)(x - s));
    wbuf[x - s] = '\0';
    long w = 0, h = 0;
    if (!haze_cli_parse_long(wbuf, 1, max, &w) || !haze_cli_parse_long(x + 1, 1, max, &h))
        return HAZE_CLI_SIZE_OUT_OF_RANGE;
    *width = w;
    *height = h;
    return HAZE_CLI_SIZE_OK;
}
