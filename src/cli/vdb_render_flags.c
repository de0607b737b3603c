/* vdb_render's options as haze render flags, with vdb_render's meanings (OpenVDB's
 * tools::VolumeRender and vdb_render's main.cc): per-voxel absorption and scattering
 * coefficients, lights by the direction toward them, a cutoff that ends rays early, clipping
 * planes and a camera rotation. */
#include "vdb_render_flags.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "args.h"

#define PI 3.14159265358979323846
#define VDB_RENDER_ABSORB 0.1  /* vdb_render's -absorb default, per voxel */
#define VDB_RENDER_SCATTER 1.5 /* -scatter */
#define VDB_RENDER_LIGHT 0.7   /* -light's color default */

/* Up to max finite numbers separated by commas; how many, or -1 when malformed. */
static int parse_numbers(const char *s, double *out, int max)
{
    int n = 0;
    const char *p = s;
    for (;;) {
        char *end = NULL;
        const double v = strtod(p, &end);
        if (end == p || !isfinite(v) || n == max)
            return -1;
        out[n++] = v;
        if (*end == '\0')
            return n;
        if (*end != ',')
            return -1;
        p = end + 1;
    }
}

static bool non_negative3(const char *v, double out[3])
{
    return parse_numbers(v, out, 3) == 3 && out[0] >= 0.0 && out[1] >= 0.0 && out[2] >= 0.0;
}

const char *haze_cli_set_fov_axis(haze_scene *s, const char *v)
{
    (void)s;
    return strcmp(v, "x") == 0 || strcmp(v, "y") == 0 ? NULL : "x or y";
}

const char *haze_cli_set_sigma_per_voxel(haze_scene *s, const char *v)
{
    double x = 0.0;
    if (!haze_cli_parse_double(v, &x) || !(x > 0.0))
        return "a positive extinction per voxel length";
    s->material.sigma = x;
    s->sigma_per_voxel = true;
    return NULL;
}

const char *haze_cli_set_absorb(haze_scene *s, const char *v)
{
    (void)s;
    double c[3];
    return non_negative3(v, c) ? NULL : "R,G,B, each >= 0 (per voxel length)";
}

const char *haze_cli_set_scatter(haze_scene *s, const char *v)
{
    return haze_cli_set_absorb(s, v);
}

const char *haze_cli_set_cutoff(haze_scene *s, const char *v)
{
    double x = 0.0;
    if (!haze_cli_parse_double(v, &x) || !(x >= 0.0 && x < 3.0))
        return "a number in [0, 3)";
    /* vdb_render stops a ray when |T|^2 (T per channel, RGB) falls below the cutoff: for grey
     * media that is T < sqrt(cutoff / 3). Its density threshold is not reproduced: haze
     * integrates thin media. */
    s->render.integrate.t_min = sqrt(x / 3.0);
    return NULL;
}

const char *haze_cli_set_gain(haze_scene *s, const char *v)
{
    double x = 0.0;
    if (!haze_cli_parse_double(v, &x) || !(x >= 0.0 && x <= 1e6))
        return "a light gain from 0 to 1e6 (0: none)";
    s->light_gain = x;
    return NULL;
}

static const char *depth(const char *v, double *out)
{
    double x = 0.0;
    if (!haze_cli_parse_double(v, &x) || !(x > 0.0 && isfinite(x)))
        return "a positive camera-space depth";
    *out = x;
    return NULL;
}

const char *haze_cli_set_near(haze_scene *s, const char *v)
{
    return depth(v, &s->camera.near_depth);
}

const char *haze_cli_set_far(haze_scene *s, const char *v)
{
    return depth(v, &s->camera.far_depth);
}

/* v rotated by angle (radians) about coordinate axis a, right-handed. */
static void rotate_about(int a, double angle, double v[3])
{
    const int i = (a + 1) % 3, j = (a + 2) % 3;
    const double c = cos(angle), s = sin(angle), x = v[i], y = v[j];
    v[i] = c * x - s * y;
    v[j] = s * x + c * y;
}

const char *haze_cli_parse_rotate(const char *v, double forward[3], double up[3])
{
    double deg[3];
    if (parse_numbers(v, deg, 3) != 3)
        return "X,Y,Z: degrees about the world axes, applied in x, y, z order";
    const double f0[3] = {0.0, 0.0, -1.0}, u0[3] = {0.0, 1.0, 0.0};
    memcpy(forward, f0, sizeof f0);
    memcpy(up, u0, sizeof u0);
    for (int a = 0; a < 3; ++a) {
        rotate_about(a, deg[a] * PI / 180.0, forward);
        rotate_about(a, deg[a] * PI / 180.0, up);
    }
    return NULL;
}

void haze_cli_vdb_render_combine(haze_scene *s, const char *fov_axis, const char *absorb,
                                 const char *scatter)
{
    if (fov_axis != NULL && strcmp(fov_axis, "x") == 0 && s->camera.focal_mm == 0.0) {
        const double half_x = s->camera.fov_y_deg * PI / 360.0;
        const double aspect = (double)s->camera.height / (double)s->camera.width;
        s->camera.fov_y_deg = 2.0 * atan(tan(half_x) * aspect) * 180.0 / PI;
    }
    if (absorb == NULL && scatter == NULL)
        return;
    double a[3] = {VDB_RENDER_ABSORB, VDB_RENDER_ABSORB, VDB_RENDER_ABSORB};
    double sc[3] = {VDB_RENDER_SCATTER, VDB_RENDER_SCATTER, VDB_RENDER_SCATTER};
    if (absorb != NULL)
        parse_numbers(absorb, a, 3);
    if (scatter != NULL)
        parse_numbers(scatter, sc, 3);
    /* sigma_t = absorb + scatter per channel; haze's sigma is the largest, absorption the
     * channels' share of it, albedo scatter / sigma_t. */
    double t[3], top = 0.0;
    for (int c = 0; c < 3; ++c) {
        t[c] = a[c] + sc[c];
        top = fmax(top, t[c]);
    }
    if (!(top > 0.0))
        top = 1e-30; /* nothing absorbs or scatters: a transparent medium */
    s->material.sigma = top;
    s->sigma_per_voxel = true;
    for (int c = 0; c < 3; ++c) {
        s->material.absorption[c] = (float)(t[c] / top);
        s->material.albedo[c] = t[c] > 0.0 ? (float)(sc[c] / t[c]) : 0.0f;
    }
}

const char *haze_cli_parse_light(haze_cli_light_flag kind, const char *v, haze_light *out)
{
    double n[9];
    const int got = parse_numbers(v, n, 9);
    memset(out, 0, sizeof *out);
    const int base = kind == HAZE_CLI_LIGHT_SPOT ? 6 : 3;
    const char *expected = kind == HAZE_CLI_LIGHT_DIRECTIONAL
                               ? "X,Y,Z[,R,G,B]: the direction toward the light, a color"
                           : kind == HAZE_CLI_LIGHT_POINT
                               ? "X,Y,Z[,R,G,B]: a position, a color"
                               : "X,Y,Z,DX,DY,DZ[,R,G,B]: a position, a direction, a color";
    if (got != base && got != base + 3)
        return expected;
    const double grey = kind == HAZE_CLI_LIGHT_DIRECTIONAL ? VDB_RENDER_LIGHT : 1.0;
    for (int c = 0; c < 3; ++c) {
        const double col = got == base + 3 ? n[base + c] : grey;
        if (!(col >= 0.0))
            return expected;
        out->color[c] = 4.0 * PI * col; /* vdb_render has no phase function: haze's is 1/4pi */
    }
    const double *d = kind == HAZE_CLI_LIGHT_SPOT ? n + 3 : n;
    const double len = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    if (kind != HAZE_CLI_LIGHT_POINT && !(len > 0.0 && isfinite(len)))
        return expected;
    if (kind == HAZE_CLI_LIGHT_DIRECTIONAL) {
        out->type = HAZE_LIGHT_DIRECTIONAL;
        for (int a = 0; a < 3; ++a)
            out->direction[a] = -d[a] / len; /* haze's light travels away from it */
        return NULL;
    }
    out->type = kind == HAZE_CLI_LIGHT_POINT ? HAZE_LIGHT_POINT : HAZE_LIGHT_SPOT;
    memcpy(out->position, n, 3 * sizeof n[0]);
    if (kind == HAZE_CLI_LIGHT_SPOT) {
        for (int a = 0; a < 3; ++a)
            out->direction[a] = d[a] / len;
        out->cos_outer = cos(15.0 * PI / 180.0); /* a 30 degree cone, full inside 24 */
        out->cos_inner = cos(12.0 * PI / 180.0);
    }
    return NULL;
}
