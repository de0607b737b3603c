#include "haze/light.h"

#include <math.h>

double haze_phase_hg(double cos_theta, double g)
{
    const double denom = 1.0 + g * g - 2.0 * g * cos_theta;
    return (1.0 - g * g) / (4.0 * 3.14159265358979323846 * denom * sqrt(denom));
}

int haze_light_toward(const haze_light *l, const double p[3], double dir[3], double *dist)
{
    if (l->type == HAZE_LIGHT_DIRECTIONAL) {
        for (int a = 0; a < 3; ++a)
            dir[a] = -l->direction[a];
        *dist = HUGE_VAL;
        return 1;
    }
    double d2 = 0.0;
    for (int a = 0; a < 3; ++a) {
        dir[a] = l->position[a] - p[a];
        d2 += dir[a] * dir[a];
    }
    if (!(d2 > 0.0))
        return 0;
    *dist = sqrt(d2);
    for (int a = 0; a < 3; ++a)
        dir[a] /= *dist;
    return 1;
}
