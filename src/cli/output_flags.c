/* haze render's output flags (scene_flags.h): AOV layers, deep output, and how the EXR stores
 * the image (half, compression, tiles, a region). */
#include "scene_flags.h"

#include <string.h>

#include "args.h"
#include "haze/image.h"

/* AOV layers: the list replaces the scene's render.aovs. */
const char *haze_cli_set_aov(haze_scene *s, const char *v)
{
    haze_aovs a = s->render.aovs;
    a.kinds = 0;
    if (haze_aovs_add_list(&a, v, NULL) != HAZE_OK)
        return "a list of emission, scatter, light, transmittance, tau, depth_front, "
               "depth_back, normal, position";
    s->render.aovs = a;
    return NULL;
}

const char *haze_cli_set_deep(haze_scene *s, const char *v)
{
    (void)v;
    s->deep = true;
    return NULL;
}

const char *haze_cli_set_deep_alpha_step(haze_scene *s, const char *v)
{
    double x = 0.0;
    if (!haze_cli_parse_double(v, &x) || !(x > 0.0 && x <= 1.0))
        return "an opacity in (0, 1]";
    s->render.deep_alpha_step = x;
    return NULL;
}

const char *haze_cli_set_half(haze_scene *s, const char *v)
{
    const int h = v[0] == '\0' ? HAZE_EXR_HALF_COLOR : haze_exr_half_parse(v);
    if (h < 0)
        return "color, all or none";
    s->half = (haze_exr_half)h;
    return NULL;
}

const char *haze_cli_set_compression(haze_scene *s, const char *v)
{
    const int c = haze_exr_compression_parse(v);
    if (c < 0)
        return "none, rle, zips, zip, piz, pxr24, b44, b44a, dwaa or dwab";
    s->compression = (haze_exr_compression)c;
    return NULL;
}

const char *haze_cli_set_tiled(haze_scene *s, const char *v)
{
    long w = 0, h = 0;
    if (strchr(v, 'x') == NULL) {
        if (!haze_cli_parse_long(v, 1, HAZE_IMAGE_MAX_SIDE, &w))
            return "a tile side N or WxH, from 1 to 65536";
        h = w;
    } else if (haze_cli_parse_size(v, HAZE_IMAGE_MAX_SIDE, &w, &h) != HAZE_CLI_SIZE_OK) {
        return "a tile side N or WxH, from 1 to 65536";
    }
    s->tile_width = (int)w;
    s->tile_height = (int)h;
    return NULL;
}

const char *haze_cli_set_region(haze_scene *s, const char *v)
{
    static const char *const expected =
        "X0,Y0,X1,Y1 with 0 <= X0 < X1 and 0 <= Y0 < Y1 (pixel corners, X1 and Y1 exclusive)";
    long c[4] = {0, 0, 0, 0};
    const char *p = v;
    for (int i = 0; i < 4; ++i) {
        const char *end = i < 3 ? strchr(p, ',') : p + strlen(p);
        char buf[16];
        if (end == NULL || (size_t)(end - p) >= sizeof buf)
            return expected;
        memcpy(buf, p, (size_t)(end - p));
        buf[end - p] = '\0';
        if (!haze_cli_parse_long(buf, 0, HAZE_IMAGE_MAX_SIDE, &c[i]))
            return expected;
        p = end + 1;
    }
    if (c[0] >= c[2] || c[1] >= c[3])
        return expected;
    const haze_pixel_region r = {(int)c[0], (int)c[1], (int)c[2], (int)c[3]};
    s->render.region = r;
    return NULL;
}
