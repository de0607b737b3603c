/* haze render's sampling flags (scene_flags.h): samples per pixel and seed, the estimator and its
 * knobs, steps, traversal, filter, early termination, shadows and the light cache. */
#include "scene_flags.h"

#include "args.h"

const char *haze_cli_set_spp(haze_scene *s, const char *v)
{
    return haze_cli_flag_whole(v, 1, 1 << 20, &s->render.spp, "a whole number from 1 to 1048576");
}

const char *haze_cli_set_seed(haze_scene *s, const char *v)
{
    unsigned long long seed = 0;
    if (!haze_cli_parse_u64(v, &seed))
        return "a whole number";
    s->render.seed = seed;
    return NULL;
}

const char *haze_cli_set_step(haze_scene *s, const char *v)
{
    return haze_cli_flag_step(v, false, &s->render.integrate.step_voxels);
}

const char *haze_cli_set_traversal(haze_scene *s, const char *v)
{
    const int t = haze_traversal_parse(v);
    if (t < 0)
        return "sparse or dense";
    s->render.integrate.traversal = (haze_traversal)t;
    return NULL;
}

const char *haze_cli_set_filter(haze_scene *s, const char *v)
{
    const int f = haze_filter_parse(v);
    if (f < 0)
        return "trilinear, nearest or tricubic";
    s->render.integrate.filter = (haze_filter)f;
    return NULL;
}

const char *haze_cli_set_t_min(haze_scene *s, const char *v)
{
    double x = 0.0;
    if (!haze_cli_parse_double(v, &x) || !(x >= 0.0 && x < 1.0))
        return "a transmittance in [0, 1)";
    s->render.integrate.t_min = x;
    return NULL;
}

const char *haze_cli_set_z_alpha(haze_scene *s, const char *v)
{
    double x = 0.0;
    if (!haze_cli_parse_double(v, &x) || !(x > 0.0 && x <= 1.0))
        return "an alpha in (0, 1]";
    s->render.integrate.z_alpha = x;
    return NULL;
}

const char *haze_cli_set_estimator(haze_scene *s, const char *v)
{
    const int e = haze_estimator_parse(v);
    if (e < 0)
        return "march, exact, ratio or reference";
    s->render.integrate.estimator = (haze_estimator)e;
    return NULL;
}

const char *haze_cli_set_subdivisions(haze_scene *s, const char *v)
{
    return haze_cli_flag_whole(v, 1, 256, &s->render.integrate.reference_subdivisions,
                               "a whole number from 1 to 256");
}

const char *haze_cli_set_shadow_estimator(haze_scene *s, const char *v)
{
    const int e = haze_estimator_parse(v);
    if (e < 0)
        return "march, exact, ratio or reference";
    s->render.integrate.shadow_estimator = e + 1;
    return NULL;
}

const char *haze_cli_set_shadows(haze_scene *s, const char *v)
{
    const int m = haze_shadows_parse(v);
    if (m < 0)
        return "marched or cached";
    s->render.shadows = (haze_shadows)m;
    return NULL;
}

const char *haze_cli_set_cache_factor(haze_scene *s, const char *v)
{
    return haze_cli_flag_whole(v, 1, 64, &s->render.light_cache_factor,
                               "a whole number from 1 to 64");
}

const char *haze_cli_set_compositing(haze_scene *s, const char *v)
{
    const int c = haze_compositing_parse(v);
    if (c < 0)
        return "front_to_back or back_to_front";
    s->render.integrate.compositing = (haze_compositing)c;
    return NULL;
}

const char *haze_cli_set_shadow_step(haze_scene *s, const char *v)
{
    return haze_cli_flag_step(v, false, &s->shadow_step_voxels);
}

const char *haze_cli_set_scatter_step(haze_scene *s, const char *v)
{
    return haze_cli_flag_step(v, true, &s->render.integrate.scatter_step_voxels);
}

const char *haze_cli_set_pixel_center(haze_scene *s, const char *v)
{
    (void)v;
    s->render.pixel_center = 1;
    return NULL;
}
