/* haze render's material, budget, surface and motion flags (scene_flags.h): the model and sigma,
 * the error budget's level, how a grid is drawn and shaded, and motion blur. */
#include "scene_flags.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "args.h"
#include "haze/budget.h"

const char *haze_cli_set_model(haze_scene *s, const char *v)
{
    const int m = haze_model_parse(v);
    if (m < 0)
        return "absorption, emission_absorption or single_scatter";
    s->material.model = (haze_model)m;
    return NULL;
}

const char *haze_cli_set_sigma(haze_scene *s, const char *v)
{
    const char *bad = haze_cli_flag_positive(v, &s->material.sigma, "a positive extinction");
    if (bad == NULL)
        s->sigma_per_voxel = false; /* a flag's sigma is per world unit */
    return bad;
}

/* Error budget: --quality and --max-error (budget.h). */
const char *haze_cli_set_quality(haze_scene *s, const char *v)
{
    return haze_quality_parse(v, &s->max_error) ? NULL : "draft, preview, final or fixed";
}

const char *haze_cli_set_max_error(haze_scene *s, const char *v)
{
    return haze_cli_flag_positive(v, &s->max_error, "a positive RMSE");
}

/* Surfaces. */
const char *haze_cli_set_use(haze_scene *s, const char *v)
{
    const int u = haze_grid_use_parse(v);
    if (u < 0)
        return "auto, density, fog or surface";
    s->volume.use = (haze_grid_use)u;
    return NULL;
}

const char *haze_cli_set_shader(haze_scene *s, const char *v)
{
    const int k = haze_shader_parse(v);
    if (k < 0)
        return "diffuse, matte, normal or position";
    s->surface.shader = (haze_shader)k;
    return NULL;
}

const char *haze_cli_set_isovalue(haze_scene *s, const char *v)
{
    double x = 0.0;
    if (!haze_cli_parse_double(v, &x) || !isfinite(x))
        return "a finite number";
    s->surface.isovalue = x;
    s->surface.has_isovalue = true;
    return NULL;
}

const char *haze_cli_set_surface_color(haze_scene *s, const char *v)
{
    double c[3];
    if (!haze_cli_parse_vec3(v, c) || !(c[0] >= 0.0 && c[1] >= 0.0 && c[2] >= 0.0))
        return "R,G,B, each >= 0";
    memcpy(s->surface.color, c, sizeof c);
    return NULL;
}

/* Motion blur: the velocity grid, the shutter in frames, frames per second. */
const char *haze_cli_set_velocity_grid(haze_scene *s, const char *v)
{
    if (v[0] == '\0' || strlen(v) >= sizeof s->volume.velocity_grid)
        return "a grid name (Houdini writes 'vel', Blender 'velocity')";
    snprintf(s->volume.velocity_grid, sizeof s->volume.velocity_grid, "%s", v);
    return NULL;
}

const char *haze_cli_set_shutter(haze_scene *s, const char *v)
{
    const char *expected = "OPEN,CLOSE in frames with OPEN <= CLOSE, each within 1000 (e.g. "
                           "-0.25,0.25)";
    char *end = NULL;
    const double a = strtod(v, &end);
    if (end == v || *end != ',')
        return expected;
    const char *rest = end + 1;
    const double b = strtod(rest, &end);
    if (end == rest || *end != '\0' || !(fabs(a) <= 1000.0) || !(fabs(b) <= 1000.0) || a > b)
        return expected;
    s->shutter.open = a;
    s->shutter.close = b;
    s->shutter.given = true;
    return NULL;
}

const char *haze_cli_set_fps(haze_scene *s, const char *v)
{
    double x = 0.0;
    if (!haze_cli_parse_double(v, &x) || !(x > 0.0) || !(x <= 1e6))
        return "frames per second, > 0";
    s->shutter.fps = x;
    return NULL;
}
