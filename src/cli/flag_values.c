/* The value readers haze render's scene flags share (scene_flags.h): a positive number, a whole
 * number, a march step and X,Y,Z, each within haze's ranges (ranges.h). */
#include "scene_flags.h"

#include <math.h>
#include <string.h>

#include "args.h"
#include "haze/ranges.h"

/* A positive number (at most HAZE_NUMBER_MAX) through *out; NULL on success, else expected. */
const char *haze_cli_flag_positive(const char *v, double *out, const char *expected)
{
    double x = 0.0;
    if (!haze_cli_parse_double(v, &x) || !(x > 0.0))
        return expected;
    if (x > HAZE_NUMBER_MAX)
        return HAZE_NUMBER_RANGE;
    *out = x;
    return NULL;
}

/* A whole number in [lo, hi] through *out; NULL on success, else expected. */
const char *haze_cli_flag_whole(const char *v, long lo, long hi, int *out, const char *expected)
{
    long n = 0;
    if (!haze_cli_parse_long(v, lo, hi, &n))
        return expected;
    *out = (int)n;
    return NULL;
}

/* A march step in voxels within HAZE_STEP_VOXELS_MIN..MAX (or 0 when zero_ok) through *out. */
const char *haze_cli_flag_step(const char *v, bool zero_ok, double *out)
{
    double x = 0.0;
    if (!haze_cli_parse_double(v, &x) ||
        !((x >= HAZE_STEP_VOXELS_MIN && x <= HAZE_STEP_VOXELS_MAX) || (zero_ok && x == 0.0)))
        return zero_ok ? "0 or " HAZE_STEP_VOXELS_RANGE : HAZE_STEP_VOXELS_RANGE;
    *out = x;
    return NULL;
}

/* X,Y,Z, each at most HAZE_NUMBER_MAX in magnitude, through out. */
const char *haze_cli_flag_vec3(const char *v, double out[3])
{
    double x[3];
    if (!haze_cli_parse_vec3(v, x))
        return "X,Y,Z";
    for (int a = 0; a < 3; ++a)
        if (!(fabs(x[a]) <= HAZE_NUMBER_MAX))
            return "X,Y,Z of magnitude at most 1e30";
    memcpy(out, x, sizeof x);
    return NULL;
}
