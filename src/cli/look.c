/* The default look's decisions: the up axis, the side view, the key light and sky, the density
 * scale and the exposure (the measurements are in look_measure.c). */
#define _POSIX_C_SOURCE 200809L
#include "look.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "haze/aov.h"
#include "haze_bridge.h"
#include "render_load.h"

#define PI 3.14159265358979323846
#define AZIMUTH_DEG 30.0   /* the view turns this far from the side toward the camera's right */
#define ELEVATION_DEG 15.0 /* and looks down from this far above the horizon */
#define FRAME_MARGIN 1.08  /* the box's corners stay this far inside the frame */

static bool contains(const char *s, const char *word)
{
    const size_t n = strlen(word);
    for (; *s != '\0'; ++s)
        if (strncasecmp(s, word, n) == 0)
            return true;
    return false;
}

/* Applications whose files are z-up, and those whose files are y-up, by their creator string. */
static const char *const z_up_creators[] = {"blender", "3ds max", "3dsmax", "unreal", NULL};
static const char *const y_up_creators[] = {"houdini",   "maya",   "bifrost",
                                            "cinema 4d", "katana", NULL};

/* The up axis the file says through its creator or its grids; HAZE_CLI_UP_AUTO when it does not. */
static haze_cli_up up_of_file(const haze_vdb_grid_info *g, int count, char *why, size_t n)
{
    if (count > 0 && g[0].creator[0] != '\0') {
        for (int k = 0; z_up_creators[k] != NULL; ++k)
            if (contains(g[0].creator, z_up_creators[k])) {
                snprintf(why, n, "creator '%.60s'", g[0].creator);
                return HAZE_CLI_UP_Z;
            }
        for (int k = 0; y_up_creators[k] != NULL; ++k)
            if (contains(g[0].creator, y_up_creators[k])) {
                snprintf(why, n, "creator '%.60s'", g[0].creator);
                return HAZE_CLI_UP_Y;
            }
    }
    /* Blender's fluid cache (Mantaflow) records no creator, but its int32 "flags" grid and its
     * "phi_" level sets are its own. */
    bool flags = false, phi = false;
    for (int i = 0; i < count; ++i) {
        flags = flags || (strcmp(g[i].name, "flags") == 0 && strcmp(g[i].value_type, "int32") == 0);
        phi = phi || strncmp(g[i].name, "phi_", 4) == 0;
    }
    if (flags && phi) {
        snprintf(why, n, "Blender's fluid grids (flags, phi_*)");
        return HAZE_CLI_UP_Z;
    }
    return HAZE_CLI_UP_AUTO;
}

/* World bounds of the density's active box (voxel centers), else of its data box; a sequence's
 * over all its frames. */
static bool density_bounds(const haze_cli_render_args *args, const haze_tree *t, double lo[3],
                           double hi[3])
{
    if (args->has_sequence_bounds) {
        memcpy(lo, args->sequence_lo, 3 * sizeof lo[0]);
        memcpy(hi, args->sequence_hi, 3 * sizeof hi[0]);
        return true;
    }
    return haze_ibox_world_bounds(t->index_to_world, &t->active_bbox, lo, hi) ||
           haze_ibox_world_bounds(t->index_to_world, &t->data_bbox, lo, hi);
}

static haze_status choose_up(const haze_cli_render_args *args, const char *volume_path,
                             const haze_tree *density, haze_cli_look *look, haze_error *err)
{
    if (args->up_axis != HAZE_CLI_UP_AUTO) {
        look->up = (haze_cli_up)args->up_axis;
        snprintf(look->up_reason, sizeof look->up_reason, "--up-axis");
        return HAZE_OK;
    }
    haze_vdb_grid_info *grids = NULL;
    int count = 0;
    const haze_status s = haze_vdb_list(volume_path, &grids, &count, err);
    if (s != HAZE_OK)
        return s;
    look->up = up_of_file(grids, count, look->up_reason, sizeof look->up_reason);
    free(grids);
    if (look->up != HAZE_CLI_UP_AUTO)
        return HAZE_OK;
    /* The file does not say: a simulation rises, so the taller of y and z is up (y on a tie). */
    double lo[3], hi[3];
    const bool z_taller = density_bounds(args, density, lo, hi) && hi[2] - lo[2] > hi[1] - lo[1];
    look->up = z_taller ? HAZE_CLI_UP_Z : HAZE_CLI_UP_Y;
    snprintf(look->up_reason, sizeof look->up_reason, "the data is taller in %s than in %s",
             z_taller ? "z" : "y", z_taller ? "y" : "z");
    return HAZE_OK;
}

static void cross(const double a[3], const double b[3], double out[3])
{
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

static double dot(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static bool normalize(double v[3])
{
    const double n = sqrt(dot(v, v));
    if (!(n > 0.0) || !isfinite(n))
        return false;
    for (int a = 0; a < 3; ++a)
        v[a] /= n;
    return true;
}

static bool is_auto(const double v[3])
{
    return isnan(v[0]) && isnan(v[1]) && isnan(v[2]);
}

/* The unit direction from the data toward the eye: the side of the data that shows its longer
 * horizontal extent (y-up: from +z, z-up: from -y, or from +x when that extent is the longer),
 * turned AZIMUTH_DEG to the right and raised ELEVATION_DEG. */
static void view_direction(haze_cli_up up, const double lo[3], const double hi[3], double d[3])
{
    const int u = up == HAZE_CLI_UP_Z ? 2 : 1, b = up == HAZE_CLI_UP_Z ? 1 : 2;
    double U[3] = {0, 0, 0}, S[3] = {0, 0, 0}, R[3], back[3];
    U[u] = 1.0;
    if (hi[0] - lo[0] >= hi[b] - lo[b])
        S[b] = up == HAZE_CLI_UP_Z ? -1.0 : 1.0;
    else
        S[0] = 1.0;
    for (int a = 0; a < 3; ++a)
        back[a] = -S[a];
    cross(back, U, R); /* the camera's right when it looks along -S */
    const double az = AZIMUTH_DEG * PI / 180.0, el = ELEVATION_DEG * PI / 180.0;
    for (int a = 0; a < 3; ++a)
        d[a] = cos(el) * (cos(az) * S[a] + sin(az) * R[a]) + sin(el) * U[a];
}

/* The distance from lookat along d at which the box's eight corners fit the frame (perspective),
 * and the frame width that holds them (orthographic). */
static void fit(const haze_camera_desc *cd, const double up[3], const double d[3],
                const double lo[3], const double hi[3], double *dist, double *width)
{
    double f[3] = {-d[0], -d[1], -d[2]}, r[3], u[3];
    cross(f, up, r);
    if (!normalize(r)) { /* up along the view: any right angle to it */
        const double x[3] = {1, 0, 0}, y[3] = {0, 1, 0};
        cross(f, fabs(f[0]) < 0.9 ? x : y, r);
        normalize(r);
    }
    cross(r, f, u);
    const double aspect = (double)cd->width / (double)cd->height;
    double tx, ty;
    if (cd->focal_mm > 0.0) {
        const double ap = cd->aperture_mm > 0.0 ? cd->aperture_mm : HAZE_CAMERA_DEFAULT_APERTURE_MM;
        tx = ap / (2.0 * cd->focal_mm);
        ty = tx / aspect;
    } else {
        ty = tan(cd->fov_y_deg * PI / 360.0);
        tx = ty * aspect;
    }
    double far = 0.0, need = 0.0, half_x = 0.0, half_y = 0.0, reach = 0.0;
    for (int c = 0; c < 8; ++c) {
        double q[3];
        for (int a = 0; a < 3; ++a)
            q[a] = ((c >> a) & 1 ? hi[a] : lo[a]) - cd->lookat[a];
        const double x = fabs(dot(q, r)), y = fabs(dot(q, u)), z = dot(q, d);
        need = fmax(need, z + FRAME_MARGIN * fmax(x / tx, y / ty));
        far = fmax(far, z);
        half_x = fmax(half_x, x);
        half_y = fmax(half_y, y);
        reach = fmax(reach, sqrt(dot(q, q)));
    }
    /* In front of every corner, by at least a hundredth of the box. */
    *dist = fmax(need, far + 0.01 * reach);
    if (!(*dist > 0.0))
        *dist = 1.0;
    *width = 2.0 * FRAME_MARGIN * fmax(half_x, half_y * aspect);
    if (!(*width > 0.0))
        *width = 1.0;
    if (cd->projection == HAZE_PROJECTION_ORTHOGRAPHIC)
        *dist = fmax(2.0 * reach, 1e-9);
}

haze_status haze_cli_look_frame(const haze_cli_render_args *args, haze_scene *scene,
                                const char *volume_path, const haze_tree *density,
                                haze_cli_look *look, haze_error *err)
{
    memset(look, 0, sizeof *look);
    const bool vdb = !haze_cli_is_scene_file(args->input);
    look->lit = vdb && scene->material.model == HAZE_MODEL_SINGLE_SCATTER;
    look->framed = vdb && (look->lit || args->up_axis != HAZE_CLI_UP_AUTO);
    if (look->lit && density->grid_class == HAZE_GRID_LEVEL_SET)
        return haze_fail(err, HAZE_ERR_INVALID_ARG,
                         "%s: grid '%s' is a level set (a distance, not a density): the lit "
                         "preview needs a fog volume (--model emission_absorption renders the "
                         "values as density)",
                         args->input, density->name);
    /* Shadows from a light cache: the preview's shadows at a sixth of the cost of marched ones.
     * A shadow estimator or step given alone asks for shadow rays, which the cache would ignore. */
    if (look->lit && !haze_cli_render_given(args, "--shadows") &&
        !haze_cli_render_given(args, "--shadow-estimator") &&
        !haze_cli_render_given(args, "--shadow-step"))
        scene->render.shadows = HAZE_SHADOWS_CACHED;
    if (!look->framed)
        return HAZE_OK;
    haze_status s = choose_up(args, volume_path, density, look, err);
    if (s != HAZE_OK)
        return s;
    double lo[3], hi[3];
    if (!density_bounds(args, density, lo, hi))
        return HAZE_OK; /* nothing to frame: the usual framing of the unit box */
    haze_camera_desc *cd = &scene->camera;
    double U[3] = {0, 0, 0};
    U[look->up == HAZE_CLI_UP_Z ? 2 : 1] = 1.0;
    if (!haze_cli_render_given(args, "--up"))
        memcpy(cd->up, U, sizeof U);
    if (is_auto(cd->lookat))
        for (int a = 0; a < 3; ++a)
            cd->lookat[a] = 0.5 * lo[a] + 0.5 * hi[a];
    if (is_auto(cd->eye)) {
        double d[3], dist = 1.0, width = 1.0;
        view_direction(look->up, lo, hi, d);
        for (int a = 0; a < 3 && args->has_rotate; ++a) /* --rotate aims the camera */
            d[a] = -args->rotate_forward[a];
        fit(cd, args->has_rotate ? args->rotate_up : cd->up, d, lo, hi, &dist, &width);
        for (int a = 0; a < 3; ++a)
            cd->eye[a] = cd->lookat[a] + dist * d[a];
        if (isnan(cd->ortho_width))
            cd->ortho_width = width;
    }
    return HAZE_OK;
}

void haze_cli_look_light(const haze_cli_render_args *args, haze_scene *scene,
                         const haze_tree *density, const haze_camera *cam, haze_cli_look *look)
{
    if (!look->lit)
        return;
    if (scene->light_count == 0) {
        /* The key: toward the light is up, to the camera's left and toward the camera. */
        double U[3] = {0, 0, 0}, toward[3];
        U[look->framed && look->up == HAZE_CLI_UP_Z ? 2 : 1] = 1.0;
        for (int a = 0; a < 3; ++a)
            toward[a] = -0.7 * cam->right[a] + 0.75 * U[a] - 0.35 * cam->forward[a];
        normalize(toward);
        haze_light *key = &scene->lights[scene->light_count++];
        memset(key, 0, sizeof *key);
        key->type = HAZE_LIGHT_DIRECTIONAL;
        static const double warm[3] = {1.0, 0.96, 0.9}, cool[3] = {0.75, 0.85, 1.0};
        for (int a = 0; a < 3; ++a) {
            key->direction[a] = -toward[a];
            key->color[a] = 4.0 * PI * warm[a]; /* vdb_render's color 1 (it has no 1 / 4 pi) */
        }
        haze_light *sky = &scene->lights[scene->light_count++];
        memset(sky, 0, sizeof *sky);
        sky->type = HAZE_LIGHT_AMBIENT;
        for (int a = 0; a < 3; ++a)
            sky->color[a] = HAZE_CLI_LOOK_SKY * cool[a];
        look->default_lights = true;
    }
    const bool given = haze_cli_render_given(args, "--sigma") ||
                       haze_cli_render_given(args, "--sigma-per-voxel") ||
                       haze_cli_render_given(args, "--absorb") ||
                       haze_cli_render_given(args, "--scatter");
    if (!given) {
        look->depth_per_sigma = haze_cli_look_depth(density, cam, 0.9);
        if (look->depth_per_sigma > 0.0) {
            scene->material.sigma = HAZE_CLI_LOOK_DEPTH / look->depth_per_sigma;
            scene->sigma_per_voxel = false;
            look->auto_sigma = true;
        }
    }
}

/* R, G, B and the radiance AOV layers' channels: what an exposure scales. */
static bool radiance(const char *channel)
{
    if (strcmp(channel, "R") == 0 || strcmp(channel, "G") == 0 || strcmp(channel, "B") == 0)
        return true;
    return strchr(channel, '.') != NULL && haze_aov_deep_rule_of(channel) == HAZE_AOV_DEEP_OVER;
}

haze_status haze_cli_look_probe(const haze_cli_render_args *args, const haze_cli_look *look,
                                const haze_volume *vol, const haze_camera *cam,
                                const haze_render_options *opts, const haze_executor *ex,
                                haze_image **out, haze_error *err)
{
    *out = NULL;
    if (args->has_exposure || !look->lit)
        return HAZE_OK;
    haze_camera probe = *cam;
    if (probe.width > HAZE_CLI_LOOK_PROBE_WIDTH) {
        probe.width = HAZE_CLI_LOOK_PROBE_WIDTH;
        const double h = (double)cam->height * HAZE_CLI_LOOK_PROBE_WIDTH / (double)cam->width;
        probe.height = h < 1.0 ? 1 : (int)lround(h);
    }
    /* The whole frame at the image's own size is the image itself: measure it. */
    if (probe.width == cam->width && probe.height == cam->height &&
        haze_pixel_region_is_whole(&opts->region))
        return HAZE_OK;
    haze_render_options o = *opts;
    memset(&o.region, 0, sizeof o.region);
    memset(&o.aovs, 0, sizeof o.aovs);
    o.deep = NULL;
    const char *names[] = {"R", "G", "B", "A", "Z"};
    haze_status s = haze_image_create(probe.width, probe.height, 5, names, out, err);
    if (s == HAZE_OK)
        s = haze_render(vol, &probe, &o, ex, *out, NULL, NULL, NULL, err);
    if (s != HAZE_OK) {
        haze_image_destroy(*out);
        *out = NULL;
    }
    return s;
}

void haze_cli_look_expose(const haze_cli_render_args *args, haze_image *img, haze_deep_image *deep,
                          const haze_image *probe, haze_cli_look *look)
{
    if (args->has_exposure) {
        look->exposure_ev = args->exposure_ev;
    } else if (look->lit) {
        look->exposure_ev = haze_cli_look_auto_ev(probe != NULL ? probe : img,
                                                  HAZE_CLI_LOOK_PERCENTILE, HAZE_CLI_LOOK_WHITE);
        look->auto_exposure = true;
    } else {
        return;
    }
    look->exposed = true;
    const float gain = (float)exp2(look->exposure_ev);
    const size_t n = (size_t)img->width * (size_t)img->height;
    for (int c = 0; c < img->channel_count; ++c) {
        float *ch = img->channels[c];
        for (size_t i = 0; radiance(img->channel_names[c]) && i < n; ++i)
            ch[i] *= gain;
    }
    /* The deep samples' radiance (R, G, B and the radiance layers) alike. */
    for (size_t i = 0; deep != NULL && i < (size_t)deep->width * (size_t)deep->height; ++i) {
        for (uint32_t k = 0; k < deep->counts[i]; ++k)
            for (int c = 0; c < 3; ++c)
                deep->pixels[i][k].rgba[c] *= gain;
        for (int a = 0; deep->aov != NULL && a < deep->aov_count; ++a)
            for (uint32_t k = 0; radiance(deep->aov_names[a]) && k < deep->counts[i]; ++k)
                deep->aov[i][(size_t)k * (size_t)deep->aov_count + (size_t)a] *= gain;
    }
}

void haze_cli_look_describe(const haze_cli_look *look, const haze_scene *scene, char *out, size_t n)
{
    int used = 0;
    used += snprintf(out, n, "%s", look->lit ? "lit preview" : "as given");
    if (look->framed && used < (int)n)
        used += snprintf(out + used, n - (size_t)used, "; up %s (%s), side view",
                         look->up == HAZE_CLI_UP_Z ? "+z" : "+y", look->up_reason);
    if (look->default_lights && used < (int)n)
        used += snprintf(out + used, n - (size_t)used, "; key light and sky");
    if (look->auto_sigma && used < (int)n)
        used += snprintf(out + used, n - (size_t)used,
                         "; sigma %g per world unit: optical depth %g at the 90th percentile "
                         "of the camera rays through the data",
                         scene->material.sigma, HAZE_CLI_LOOK_DEPTH);
    if (look->exposed && used < (int)n)
        snprintf(out + used, n - (size_t)used, "; exposure %+.3f EV (%s)", look->exposure_ev,
                 look->auto_exposure ? "auto" : "--exposure");
}
