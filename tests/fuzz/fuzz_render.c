/* libFuzzer target for load-then-render: the input is 4 control bytes, then a .vdb file. Its
 * default grid is loaded as the density and rendered at 8x8 (tiny_render.h), so the HDDA, the
 * samplers, the light caches and every estimator see fuzzed trees. The control bytes pick the
 * estimator, traversal, filter, compositing, material model, lights and shadow mode; the steps
 * stay at their defaults, so the work is bounded by the 8x8 image and the tree's own size. Any
 * error status is fine; a crash, a leak, a sanitizer report, a hang, a failure without a message
 * or a pixel that is not finite is a bug. The same file builds the corpus replay (replay_main.c).
 */
#include "fuzz_temp.h"
#include "tiny_render.h"

#include <math.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define CONTROL_BYTES 4

/* One light of each type, aimed at the origin region where generated volumes sit. */
static haze_light make_light(int type, int index)
{
    haze_light l;
    memset(&l, 0, sizeof l);
    l.type = (haze_light_type)type;
    const double s = index == 0 ? 1.0 : -1.0;
    const double dir[3] = {0.0, -0.6 * s, -0.8};
    const double pos[3] = {0.5 * s, 3.0, 2.0};
    for (int a = 0; a < 3; ++a) {
        l.direction[a] = dir[a];
        l.position[a] = pos[a];
        l.color[a] = 2.0 + a;
    }
    if (l.type == HAZE_LIGHT_SPOT) {
        /* From the position toward the origin: (-0.5s, -3, -2) / |.|. */
        const double n = sqrt(0.25 + 9.0 + 4.0);
        l.direction[0] = -0.5 * s / n;
        l.direction[1] = -3.0 / n;
        l.direction[2] = -2.0 / n;
        l.cos_inner = cos(0.3);
        l.cos_outer = cos(0.6);
    }
    return l;
}

/* A ramp from transparent black to opaque white over [0, 1]. */
static void make_transfer(haze_scene *scene)
{
    const haze_transfer_point pts[3] = {{0.0, 0.0f, 0.0f, 0.0f, 0.0f},
                                        {0.5, 1.0f, 0.5f, 0.2f, 0.3f},
                                        {1.0, 1.0f, 1.0f, 1.0f, 1.0f}};
    haze_error err;
    scene->has_transfer = haze_transfer_init(&scene->transfer, pts, 3, &err) == HAZE_OK;
}

/* Control bytes: c[0] estimator (2 bits), traversal (1), filter (2), compositing (1), shadow
 * estimator (2); c[1] model (2), light type (2), a second light (1), cached shadows (1), cache
 * factor (2); c[2] spp (1), pixel center (1), orthographic (1), scatter step (2), shading (1),
 * sigma (2); c[3] reference subdivisions (2), phase g (2), t_min (2), z_alpha (2). */
static void configure(const uint8_t c[CONTROL_BYTES], haze_scene *scene)
{
    haze_render_options *r = &scene->render;
    haze_integrate_options *o = &r->integrate;
    o->estimator = (haze_estimator)(c[0] & 3);
    o->traversal = (haze_traversal)((c[0] >> 2) & 1);
    o->filter = (haze_filter)(((c[0] >> 3) & 3) % 3);
    o->compositing = (haze_compositing)((c[0] >> 5) & 1);
    o->shadow_estimator = (c[0] >> 6) & 3; /* 0: the primary's, else 1 + march/exact/ratio */
    static const double scatter[4] = {0.0, 0.5, 2.0, 7.0};
    o->scatter_step_voxels = scatter[(c[2] >> 3) & 3];
    o->reference_subdivisions = 1 + 3 * (c[3] & 3);
    static const double t_min[4] = {1e-4, 0.0, 0.5, 0.999};
    o->t_min = t_min[(c[3] >> 4) & 3];
    static const double z_alpha[4] = {0.5, 1.0, 1e-6, 0.99};
    o->z_alpha = z_alpha[(c[3] >> 6) & 3];

    haze_material *m = &scene->material;
    m->model = (haze_model)(c[1] & 3);
    if (m->model == HAZE_MODEL_TRANSFER_FUNCTION)
        make_transfer(scene);
    m->shading.enabled = (c[2] >> 5) & 1;
    static const double sigma[4] = {1.0, 1e-3, 50.0, 1e6};
    m->sigma = sigma[(c[2] >> 6) & 3];
    static const float g[4] = {0.0f, 0.7f, -0.9f, 0.3f};
    m->phase_g = g[(c[3] >> 2) & 3];
    m->albedo[1] = 0.5f;
    m->emission[2] = 0.25f;

    scene->light_count = 1 + ((c[1] >> 4) & 1);
    for (int i = 0; i < scene->light_count; ++i)
        scene->lights[i] = make_light((c[1] >> 2) & 3, i);
    r->shadows = (c[1] >> 5) & 1 ? HAZE_SHADOWS_CACHED : HAZE_SHADOWS_MARCHED;
    r->light_cache_factor = (1 << ((c[1] >> 6) & 3)) >> 1; /* 0 (automatic), 1, 2, 4 */

    r->spp = 1 + (c[2] & 1);
    r->pixel_center = (c[2] >> 1) & 1;
    if ((c[2] >> 2) & 1)
        scene->camera.projection = HAZE_PROJECTION_ORTHOGRAPHIC;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < CONTROL_BYTES)
        return 0;
    const char *path =
        haze_fuzz_write_temp(0, "render", ".vdb", data + CONTROL_BYTES, size - CONTROL_BYTES);
    if (path == NULL)
        return 0;
    static haze_scene scene; /* large (paths): off the fuzzer's stack */
    haze_scene_defaults(&scene);
    configure(data, &scene);
    haze_cli_render_args args;
    memset(&args, 0, sizeof args);
    args.input = path;
    args.output = "/dev/null";
    haze_fuzz_tiny_render(&args, &scene, path);
    return 0;
}
