/* haze render's camera flags (scene_flags.h): the image size, the lens (fov, focal length, film,
 * orthographic frame) and the eye, target and up. */
#include "scene_flags.h"

#include "args.h"
#include "haze/image.h"
#include "haze/ranges.h"

const char *haze_cli_set_res(haze_scene *s, const char *v)
{
    long w = 0, h = 0;
    switch (haze_cli_parse_size(v, HAZE_IMAGE_MAX_SIDE, &w, &h)) {
    case HAZE_CLI_SIZE_NOT_WXH:
        return "WxH, e.g. 1280x720";
    case HAZE_CLI_SIZE_OUT_OF_RANGE:
        return "WxH with sides from 1 to 65536";
    case HAZE_CLI_SIZE_OK:
        break;
    }
    if ((long long)w * h > HAZE_IMAGE_MAX_PIXELS)
        return "WxH of at most 268435456 pixels (16384x16384)";
    s->camera.width = (int)w;
    s->camera.height = (int)h;
    return NULL;
}

const char *haze_cli_set_fov(haze_scene *s, const char *v)
{
    double x = 0.0;
    if (!haze_cli_parse_double(v, &x) || !(x > 0.0 && x < 180.0))
        return "degrees in (0, 180)";
    s->camera.fov_y_deg = x;
    s->camera.focal_mm = 0.0;
    return NULL;
}

const char *haze_cli_set_focal(haze_scene *s, const char *v)
{
    return haze_cli_flag_positive(v, &s->camera.focal_mm, "a positive focal length in mm");
}

const char *haze_cli_set_aperture(haze_scene *s, const char *v)
{
    return haze_cli_flag_positive(v, &s->camera.aperture_mm, "a positive film width in mm");
}

const char *haze_cli_set_ortho(haze_scene *s, const char *v)
{
    const char *bad =
        haze_cli_flag_positive(v, &s->camera.ortho_width, "a positive frame width in world units");
    if (bad == NULL)
        s->camera.projection = HAZE_PROJECTION_ORTHOGRAPHIC;
    return bad;
}

const char *haze_cli_set_eye(haze_scene *s, const char *v)
{
    return haze_cli_flag_vec3(v, s->camera.eye);
}

const char *haze_cli_set_lookat(haze_scene *s, const char *v)
{
    return haze_cli_flag_vec3(v, s->camera.lookat);
}

const char *haze_cli_set_up(haze_scene *s, const char *v)
{
    return haze_cli_flag_vec3(v, s->camera.up);
}
