/* Scene files: a full file parses into the right values, and every error path names the file, the
 * JSON path and what was expected. */
#define _POSIX_C_SOURCE 200809L
#include "support/unit.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "haze/scene.h"

static char g_dir[64];

static const char *write_scene(const char *name, const char *text)
{
    static char path[256];
    snprintf(path, sizeof path, "%s/%s", g_dir, name);
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
    return path;
}

static void full_scene_parses(void **state)
{
    (void)state;
    const char *p = write_scene(
        "full.json",
        "{\"description\": \"all of it\",\n"
        " \"volume\": {\"file\": \"v/cloud.vdb\", \"grid\": \"smoke\",\n"
        "   \"placement\": {\"scale\": 2, \"rotate_deg\": [0, 0, 90], \"translate\": [1, 2, 3]}},\n"
        " \"camera\": {\"projection\": \"orthographic\", \"eye\": [0, 0, 10], \"lookat\": [0, 0, "
        "0],\n"
        "   \"up\": [0, 1, 0], \"ortho_width\": 7.5},\n"
        " \"material\": {\"model\": \"absorption\", \"sigma\": 0.25, \"absorption\": [1, 0.5, "
        "0.25],\n"
        "   \"emission\": [0, 0, 0]},\n"
        " \"render\": {\"resolution\": [320, 200], \"spp\": 8, \"step_voxels\": 0.125,\n"
        "   \"estimator\": \"march\", \"traversal\": \"dense\", \"filter\": \"nearest\", \"seed\": "
        "42,\n"
        "   \"t_min\": 0.001, \"z_alpha\": 0.25, \"half\": true}}\n");
    haze_scene s;
    haze_error err = {0};
    if (haze_scene_load(p, &s, &err) != HAZE_OK)
        fail_msg("%s", err.message);
    assert_string_equal(s.volume.file, "v/cloud.vdb");
    assert_string_equal(s.dir, g_dir);
    assert_string_equal(s.volume.density_grid, "smoke");
    /* Scale 2, then 90 degrees about z, then translate: x -> (0, 2, 0) + t. */
    const double x[3] = {1, 0, 0};
    double w[3];
    for (int r = 0; r < 3; ++r)
        w[r] = s.volume.placement[r][0] * x[0] + s.volume.placement[r][1] * x[1] +
               s.volume.placement[r][2] * x[2] + s.volume.placement[r][3];
    assert_close(w[0], 1.0, 1e-12);
    assert_close(w[1], 4.0, 1e-12);
    assert_close(w[2], 3.0, 1e-12);
    assert_int_equal(s.camera.projection, HAZE_PROJECTION_ORTHOGRAPHIC);
    assert_close(s.camera.ortho_width, 7.5, 0.0);
    assert_close(s.camera.eye[2], 10.0, 0.0);
    assert_int_equal(s.camera.width, 320);
    assert_int_equal(s.camera.height, 200);
    assert_int_equal(s.material.model, HAZE_MODEL_ABSORPTION);
    assert_close(s.material.sigma, 0.25, 0.0);
    assert_false(s.sigma_per_voxel);
    assert_close(s.material.absorption[1], 0.5, 0.0);
    assert_int_equal(s.render.spp, 8);
    assert_close(s.render.integrate.step_voxels, 0.125, 0.0);
    assert_int_equal(s.render.integrate.traversal, HAZE_TRAVERSAL_DENSE);
    assert_int_equal(s.render.integrate.filter, HAZE_FILTER_NEAREST);
    assert_int_equal(s.render.seed, 42);
    assert_close(s.render.integrate.t_min, 0.001, 0.0);
    assert_close(s.render.integrate.z_alpha, 0.25, 0.0);
    assert_true(s.half);
}

static void lights_parse(void **state)
{
    (void)state;
    const char *p = write_scene(
        "lit.json",
        "{\"volume\": {\"file\": \"a.vdb\"}, \"material\": {\"model\": \"single_scatter\", "
        "\"albedo\": [0.5, 0.6, 0.7], \"phase_g\": -0.25},\n"
        " \"lights\": [{\"type\": \"directional\", \"direction\": [0, 0, -2], \"color\": [1, 0.5, "
        "0.25],"
        " \"intensity\": 4},\n"
        "  {\"type\": \"spot\", \"position\": [1, 2, 3], \"direction\": [0, -1, 0], \"cone_deg\": "
        "60,"
        " \"inner_deg\": 30},\n"
        "  {\"type\": \"ambient\", \"intensity\": 0.1}],\n"
        " \"render\": {\"shadow_step_voxels\": 1.5, \"scatter_step_voxels\": 2.5}}");
    haze_scene s;
    haze_error err = {0};
    if (haze_scene_load(p, &s, &err) != HAZE_OK)
        fail_msg("%s", err.message);
    assert_int_equal(s.light_count, 3);
    assert_int_equal(s.lights[0].type, HAZE_LIGHT_DIRECTIONAL);
    assert_close(s.lights[0].direction[2], -1.0, 1e-15); /* normalized */
    assert_close(s.lights[0].color[1], 2.0, 1e-15);      /* color times intensity */
    assert_int_equal(s.lights[1].type, HAZE_LIGHT_SPOT);
    assert_close(s.lights[1].position[2], 3.0, 0.0);
    assert_close(s.lights[1].cos_outer, cos(30.0 * 3.14159265358979323846 / 180.0), 1e-12);
    assert_close(s.lights[1].cos_inner, cos(15.0 * 3.14159265358979323846 / 180.0), 1e-12);
    assert_close(s.lights[2].color[0], 0.1, 1e-15);
    assert_int_equal(s.material.model, HAZE_MODEL_SINGLE_SCATTER);
    assert_close(s.material.albedo[2], 0.7, 1e-7);
    assert_close(s.material.phase_g, -0.25, 0.0);
    assert_close(s.shadow_step_voxels, 1.5, 0.0);
    assert_close(s.render.integrate.scatter_step_voxels, 2.5, 0.0);
}

static void minimal_scene_gets_defaults(void **state)
{
    (void)state;
    const char *p = write_scene("min.json", "{\"volume\": {\"file\": \"/abs/a.vdb\"}}");
    haze_scene s;
    assert_int_equal(haze_scene_load(p, &s, NULL), HAZE_OK);
    assert_true(isnan(s.camera.eye[0])); /* framed automatically */
    assert_true(s.sigma_per_voxel);
    assert_close(s.material.sigma, 0.05, 0.0);
    assert_int_equal(s.render.spp, 1);
    assert_int_equal(s.camera.width, 640);
    assert_string_equal(s.volume.density_grid, "");
}

/* OpenVDB allows the empty grid name; the scene keeps it as "[0]", which the loader reads as the
 * first unnamed grid, since an empty field means "not given". */
static void empty_grid_name_is_the_unnamed_grid(void **state)
{
    (void)state;
    const char *p =
        write_scene("unnamed.json", "{\"volume\": {\"file\": \"a.vdb\", \"grid\": \"\", "
                                    "\"emission_grid\": \"\"}}");
    haze_scene s;
    haze_error err = {0};
    assert_int_equal(haze_scene_load(p, &s, &err), HAZE_OK);
    assert_string_equal(s.volume.density_grid, "[0]");
    assert_string_equal(s.volume.emission_grid, "[0]");
    assert_string_equal(s.volume.temperature_grid, "");
}

/* The error for text, which must start with the path and contain `want`. */
static void expect(const char *name, const char *text, const char *want)
{
    const char *p = write_scene(name, text);
    char path[256];
    snprintf(path, sizeof path, "%s", p);
    haze_scene s;
    haze_error err = {0};
    if (haze_scene_load(path, &s, &err) == HAZE_OK)
        fail_msg("%s loaded; expected '%s'", name, want);
    if (strncmp(err.message, path, strlen(path)) != 0 || strstr(err.message, want) == NULL)
        fail_msg("%s: message '%s' does not start with the path or say '%s'", name, err.message,
                 want);
    assert_null(strchr(err.message, '\n'));
}

static void every_error_names_file_path_and_expectation(void **state)
{
    (void)state;
    expect("syntax.json", "{\"volume\": {\"file\": \"a.vdb\"},\n \"render\": {\"spp\": }\n}",
           ":2: malformed JSON");
    expect("array.json", "[1, 2]", "(top level): expected an object, got an array");
    expect("nokey.json", "{\"volum\": {}}",
           "volum: unknown key (expected one of: description, volume");
    expect("novol.json", "{}", "volume: missing");
    expect("nofile.json", "{\"volume\": {}}", "volume.file: expected the path of a .vdb file");
    expect("filetype.json", "{\"volume\": {\"file\": 3}}",
           "volume.file: expected the path of a .vdb file, got 3");
    expect("gridtype.json", "{\"volume\": {\"file\": \"a\", \"grid\": []}}",
           "volume.grid: expected a grid name, got an array");
    expect("place.json", "{\"volume\": {\"file\": \"a\", \"placement\": {\"scale\": 0}}}",
           "volume.placement.scale: expected a positive number or 3 of them, got 0");
    expect("place2.json", "{\"volume\": {\"file\": \"a\", \"placement\": {\"shear\": 1}}}",
           "volume.placement.shear: unknown key");
    expect("rot.json", "{\"volume\": {\"file\": \"a\", \"placement\": {\"rotate_deg\": [1, 2]}}}",
           "volume.placement.rotate_deg: expected an array of 3 numbers");
    expect("cam.json", "{\"volume\": {\"file\": \"a\"}, \"camera\": {\"fov_deg\": 180}}",
           "camera.fov_deg: expected degrees in (0, 180), got 180");
    expect("cam2.json", "{\"volume\": {\"file\": \"a\"}, \"camera\": {\"eye\": [0, \"x\", 0]}}",
           "camera.eye[1]: expected an array of 3 numbers, got \"x\"");
    expect("cam3.json",
           "{\"volume\": {\"file\": \"a\"}, \"camera\": {\"projection\": \"fisheye\"}}",
           "camera.projection: expected one of \"perspective\", \"orthographic\", got \"fisheye\"");
    expect("camobj.json", "{\"volume\": {\"file\": \"a\"}, \"camera\": 5}",
           "camera: expected an object, got 5");
    expect("model.json", "{\"volume\": {\"file\": \"a\"}, \"material\": {\"model\": \"xray\"}}",
           "material.model: expected one of \"absorption\", \"emission_absorption\", "
           "\"single_scatter\"");
    expect(
        "sigma.json", "{\"volume\": {\"file\": \"a\"}, \"material\": {\"sigma\": -1}}",
        "material.sigma: expected a positive extinction per unit density per world unit, got -1");
    expect("both.json",
           "{\"volume\": {\"file\": \"a\"}, \"material\": {\"sigma\": 1, \"sigma_per_voxel\": 1}}",
           "material: give sigma (per world unit) or sigma_per_voxel, not both");
    expect("absorb.json",
           "{\"volume\": {\"file\": \"a\"}, \"material\": {\"absorption\": [1, -1, 1]}}",
           "material.absorption[1]: expected an array of 3 non-negative numbers, got -1");
    expect("spp.json", "{\"volume\": {\"file\": \"a\"}, \"render\": {\"spp\": 0}}",
           "render.spp: expected a whole number from 1 to 1048576, got 0");
    expect("spp2.json", "{\"volume\": {\"file\": \"a\"}, \"render\": {\"spp\": 2.5}}",
           "render.spp: expected a whole number from 1 to 1048576, got 2.5");
    expect("res.json", "{\"volume\": {\"file\": \"a\"}, \"render\": {\"resolution\": [640, 0]}}",
           "render.resolution[1]: expected a whole number from 1 to 65536, got 0");
    expect("res2.json", "{\"volume\": {\"file\": \"a\"}, \"render\": {\"resolution\": 640}}",
           "render.resolution: expected [width, height], got 640");
    expect("step.json", "{\"volume\": {\"file\": \"a\"}, \"render\": {\"step_voxels\": 0}}",
           "render.step_voxels: expected a number of voxels from 0.001 to 10000, got 0");
    expect(
        "scatter.json",
        "{\"volume\": {\"file\": \"a\"}, \"render\": {\"scatter_step_voxels\": -1}}",
        "render.scatter_step_voxels: expected 0 or a number of voxels from 0.001 to 10000, got -1");
    expect("est.json", "{\"volume\": {\"file\": \"a\"}, \"render\": {\"estimator\": \"magic\"}}",
           "render.estimator: expected one of \"march\", \"exact\", \"ratio\", \"reference\", "
           "got \"magic\"");
    expect("shadows.json", "{\"volume\": {\"file\": \"a\"}, \"render\": {\"shadows\": 1}}",
           "render.shadows: expected one of \"marched\", \"cached\", got 1");
    expect("comp.json", "{\"volume\": {\"file\": \"a\"}, \"render\": {\"compositing\": \"x\"}}",
           "render.compositing: expected one of \"front_to_back\", \"back_to_front\"");
    expect("lcf.json", "{\"volume\": {\"file\": \"a\"}, \"render\": {\"light_cache_factor\": 65}}",
           "render.light_cache_factor: expected a whole number from 0 to 64, got 65");
    expect("subdiv.json",
           "{\"volume\": {\"file\": \"a\"}, \"render\": {\"reference_subdivisions\": 1.5}}",
           "render.reference_subdivisions: expected a whole number from 1 to 256, got 1.5");
    expect("filter.json", "{\"volume\": {\"file\": \"a\"}, \"render\": {\"filter\": \"sinc\"}}",
           "render.filter: expected one of \"nearest\", \"trilinear\", \"tricubic\"");
    expect("tgrid.json", "{\"volume\": {\"file\": \"a\", \"temperature_grid\": 3}}",
           "volume.temperature_grid: expected a grid name, got 3");
    expect("egrid.json", "{\"volume\": {\"file\": \"a\", \"emission_grid\": null}}",
           "volume.emission_grid: expected a grid name, got null");
    expect("egrid_unused.json",
           "{\"volume\": {\"file\": \"a\", \"emission_grid\": \"e\"}, \"material\": "
           "{\"model\": \"absorption\"}}",
           "volume.emission_grid: unused");
    expect("cgrid.json", "{\"volume\": {\"file\": \"a\", \"color_grid\": [1]}}",
           "volume.color_grid: expected a grid name, got an array");
    expect("cgrid_unused.json",
           "{\"volume\": {\"file\": \"a\", \"color_grid\": \"Cd\"}, \"material\": "
           "{\"model\": \"absorption\"}}",
           "volume.color_grid: unused");
    expect("escale.json", "{\"volume\": {\"file\": \"a\"}, \"material\": {\"emission_scale\": -1}}",
           "material.emission_scale: expected a non-negative radiance per grid unit, got -1");
    expect("tgrid_unused.json",
           "{\"volume\": {\"file\": \"a\", \"temperature_grid\": \"temperature\"}}",
           "volume.temperature_grid: unused");
    expect("fire.json",
           "{\"volume\": {\"file\": \"a\"}, \"material\": {\"fire\": {\"intensity\": -1}}}",
           "material.fire.intensity: expected a non-negative emission scale, got -1");
    expect("fire_key.json",
           "{\"volume\": {\"file\": \"a\"}, \"material\": {\"fire\": {\"kelvin\": 1}}}",
           "material.fire.kelvin: unknown key");
    expect("fire_ref.json",
           "{\"volume\": {\"file\": \"a\"}, \"material\": {\"fire\": {\"reference_kelvin\": 0}}}",
           "material.fire.reference_kelvin: expected a positive temperature in kelvin, got 0");
    expect("shading.json", "{\"volume\": {\"file\": \"a\"}, \"material\": {\"shading\": \"yes\"}}",
           "material.shading: expected true, false or an object, got \"yes\"");
    expect("shin.json",
           "{\"volume\": {\"file\": \"a\"}, \"material\": {\"shading\": {\"shininess\": 0}}}",
           "material.shading.shininess: expected a positive exponent up to 10000, got 0");
    expect("tf_missing.json",
           "{\"volume\": {\"file\": \"a\"}, \"material\": {\"model\": \"transfer_function\"}}",
           "material.transfer_function: ");
    expect("tf_empty.json",
           "{\"volume\": {\"file\": \"a\"}, \"material\": {\"transfer_function\": []}}",
           "material.transfer_function: expected an array of 1 to 64 control points");
    expect("tf_order.json",
           "{\"volume\": {\"file\": \"a\"}, \"material\": {\"transfer_function\": ["
           "{\"value\": 1, \"color\": [1, 1, 1], \"opacity\": 0.5},"
           "{\"value\": 0.5, \"color\": [1, 1, 1], \"opacity\": 0.5}]}}",
           "material.transfer_function[1].value: expected a value above the previous point's, got "
           "0.5");
    expect("tf_opacity.json",
           "{\"volume\": {\"file\": \"a\"}, \"material\": {\"transfer_function\": ["
           "{\"value\": 1, \"color\": [1, 1, 1], \"opacity\": 1.5}]}}",
           "material.transfer_function[0].opacity: expected an opacity in [0, 1], got 1.5");
    expect("tf_color.json",
           "{\"volume\": {\"file\": \"a\"}, \"material\": {\"transfer_function\": ["
           "{\"value\": 1, \"color\": [1, -1, 1], \"opacity\": 1}]}}",
           "material.transfer_function[0].color[1]: expected an array of 3 non-negative numbers");
    expect("tf_req.json",
           "{\"volume\": {\"file\": \"a\"}, \"material\": {\"transfer_function\": ["
           "{\"value\": 1, \"color\": [1, 1, 1]}]}}",
           "material.transfer_function[0].opacity: expected a value (required)");
    expect("tf_key.json",
           "{\"volume\": {\"file\": \"a\"}, \"material\": {\"transfer_function\": ["
           "{\"value\": 1, \"color\": [1, 1, 1], \"opacity\": 1, \"alpha\": 1}]}}",
           "material.transfer_function[0].alpha: unknown key");
    expect("ostep.json",
           "{\"volume\": {\"file\": \"a\"}, \"material\": {\"opacity_step_voxels\": 0}}",
           "material.opacity_step_voxels: expected a number of voxels from 0.001 to 10000, got 0");
    expect("tmin.json", "{\"volume\": {\"file\": \"a\"}, \"render\": {\"t_min\": 1}}",
           "render.t_min: expected a transmittance in [0, 1), got 1");
    expect("half.json", "{\"volume\": {\"file\": \"a\"}, \"render\": {\"half\": 1}}",
           "render.half: expected true or false, got 1");
    expect("rkey.json", "{\"volume\": {\"file\": \"a\"}, \"render\": {\"sp\": 1}}",
           "render.sp: unknown key");
    expect("lights.json", "{\"volume\": {\"file\": \"a\"}, \"lights\": {}}",
           "lights: expected an array of lights, got an object");
    expect("light1.json",
           "{\"volume\": {\"file\": \"a\"}, \"lights\": [{\"type\": \"ambient\"}, {\"type\": "
           "\"point\", \"position\": [0, 0, 0], \"intensity\": -2}]}",
           "lights[1].intensity: expected a non-negative intensity, got -2");
    expect("light2.json", "{\"volume\": {\"file\": \"a\"}, \"lights\": [{\"type\": \"laser\"}]}",
           "lights[0].type: expected one of \"directional\", \"point\", \"spot\", \"ambient\"");
    expect("light3.json",
           "{\"volume\": {\"file\": \"a\"}, \"lights\": [{\"type\": \"directional\"}]}",
           "lights[0].direction: expected an array of 3 numbers (required for this light type)");
    expect("light4.json",
           "{\"volume\": {\"file\": \"a\"}, \"lights\": [{\"type\": \"directional\", "
           "\"direction\": [0, 0, 0]}]}",
           "lights[0].direction: expected a non-zero array of 3 numbers");
    expect("light5.json",
           "{\"volume\": {\"file\": \"a\"}, \"lights\": [{\"type\": \"ambient\", \"colour\": 1}]}",
           "lights[0].colour: unknown key");
    expect("light6.json", "{\"volume\": {\"file\": \"a\"}, \"lights\": [{\"color\": [1, 1, 1]}]}",
           "lights[0].type: expected one of");
    expect("noscatter.json",
           "{\"volume\": {\"file\": \"a\"}, \"material\": {\"model\": \"single_scatter\"}}",
           "material.model: single_scatter needs at least one entry in lights");
    expect("albedo.json", "{\"volume\": {\"file\": \"a\"}, \"material\": {\"albedo\": [1, 2, 1]}}",
           "material.albedo[1]: expected an array of 3 numbers in [0, 1], got 2");
    expect("phase.json", "{\"volume\": {\"file\": \"a\"}, \"material\": {\"phase_g\": 1}}",
           "material.phase_g: expected a Henyey-Greenstein asymmetry in (-1, 1), got 1");
    expect("desc.json", "{\"description\": 1, \"volume\": {\"file\": \"a\"}}",
           "description: expected a string, got 1");
    /* Files that are not scenes. */
    haze_scene s;
    haze_error err = {0};
    char missing[128];
    snprintf(missing, sizeof missing, "%s/none.json", g_dir);
    assert_int_equal(haze_scene_load(missing, &s, &err), HAZE_ERR_IO);
    assert_non_null(strstr(err.message, "No such file or directory"));
    assert_int_not_equal(haze_scene_load(g_dir, &s, &err), HAZE_OK);
    assert_true(strncmp(err.message, g_dir, strlen(g_dir)) == 0);
}

/* The illustration block: every key reaches the material, true means defaults, false off. */
#define TF_MATERIAL                                                                                \
    "\"model\": \"transfer_function\", \"transfer_function\": [{\"value\": 0, \"color\": [1, 1, "  \
    "1], "                                                                                         \
    "\"opacity\": 0.5}]"
static void illustration_parses(void **state)
{
    (void)state;
    const char *p = write_scene(
        "illustration.json",
        "{\"volume\": {\"file\": \"a.vdb\"}, \"material\": {" TF_MATERIAL ", \"illustration\": {"
        "\"silhouette\": {\"strength\": 2.5, \"exponent\": 3},"
        "\"boundary\": {\"constant\": 0.1, \"scale\": 4, \"exponent\": 0.5},"
        "\"tone\": {\"warm\": [0.5, 0.4, 0.1], \"cool\": [0, 0.1, 0.5], \"warm_base\": 0.3, "
        "\"cool_base\": 0.1},"
        "\"distance\": {\"start\": 1, \"end\": 9, \"exponent\": 2, \"color\": [0.1, 0.2, 0.3]},"
        "\"halo\": {\"strength\": 0.4, \"exponent\": 1.5, \"radius_voxels\": 3, "
        "\"color\": [1, 1, 1]}}}}");
    haze_scene s;
    haze_error err = {0};
    assert_int_equal(haze_scene_load(p, &s, &err), HAZE_OK);
    const haze_illustration *il = &s.material.illustration;
    assert_true(il->silhouette.enabled && il->boundary.enabled && il->tone.enabled &&
                il->distance.enabled && il->halo.enabled);
    assert_close(il->silhouette.strength, 2.5, 0.0);
    assert_close(il->silhouette.exponent, 3.0, 0.0);
    assert_close(il->boundary.constant, 0.1, 0.0);
    assert_close(il->boundary.scale, 4.0, 0.0);
    assert_close(il->boundary.exponent, 0.5, 0.0);
    assert_close(il->tone.warm[1], 0.4f, 0.0);
    assert_close(il->tone.cool[2], 0.5f, 0.0);
    assert_close(il->tone.warm_base, 0.3, 0.0);
    assert_close(il->tone.cool_base, 0.1, 0.0);
    assert_close(il->distance.start, 1.0, 0.0);
    assert_close(il->distance.end, 9.0, 0.0);
    assert_close(il->distance.exponent, 2.0, 0.0);
    assert_close(il->distance.color[2], 0.3f, 0.0);
    assert_close(il->halo.strength, 0.4, 0.0);
    assert_close(il->halo.exponent, 1.5, 0.0);
    assert_close(il->halo.radius_voxels, 3.0, 0.0);
    assert_close(il->halo.color[0], 1.0f, 0.0);
    /* true: on with the defaults; false and absent: off. */
    p = write_scene("illustration_bool.json",
                    "{\"volume\": {\"file\": \"a.vdb\"}, \"material\": {" TF_MATERIAL
                    ", \"illustration\": {\"silhouette\": true, \"tone\": false}}}");
    assert_int_equal(haze_scene_load(p, &s, &err), HAZE_OK);
    const haze_illustration d = HAZE_ILLUSTRATION_DEFAULT;
    assert_true(s.material.illustration.silhouette.enabled);
    assert_close(s.material.illustration.silhouette.strength, d.silhouette.strength, 0.0);
    assert_false(s.material.illustration.tone.enabled);
    assert_false(s.material.illustration.halo.enabled);
    assert_false(haze_illustration_active(&d));
}

static void illustration_errors(void **state)
{
    (void)state;
    static const struct {
        const char *block, *want;
    } cases[] = {
        {"\"sparkle\": true",
         "material.illustration.sparkle: unknown key (expected one of: silhouette"},
        {"\"silhouette\": 1",
         "material.illustration.silhouette: expected true, false or an object"},
        {"\"silhouette\": {\"strength\": -1}",
         "material.illustration.silhouette.strength: expected a finite non-negative number"},
        {"\"silhouette\": {\"exponent\": 0}",
         "material.illustration.silhouette.exponent: expected a positive exponent up to 1000"},
        {"\"silhouette\": {\"width\": 1}", "material.illustration.silhouette.width: unknown key"},
        {"\"boundary\": {\"constant\": -0.5}", "material.illustration.boundary.constant: expected"},
        {"\"boundary\": {\"scale\": 1e400}", "material.illustration.boundary.scale: expected"},
        {"\"boundary\": {\"exponent\": 2000}", "material.illustration.boundary.exponent: expected"},
        {"\"tone\": {\"warm\": [1, 1]}",
         "material.illustration.tone.warm: expected an array of 3 finite non-negative numbers"},
        {"\"tone\": {\"cool\": [0, -1, 0]}", "material.illustration.tone.cool[1]: expected"},
        {"\"tone\": {\"cool\": [0, 0, 1e39]}", "material.illustration.tone.cool[2]: expected"},
        {"\"tone\": {\"warm_base\": -1}", "material.illustration.tone.warm_base: expected"},
        {"\"tone\": {\"cool_base\": \"x\"}", "material.illustration.tone.cool_base: expected"},
        {"\"distance\": {\"start\": 1}", "material.illustration.distance.end: expected"},
        {"\"distance\": true", "material.illustration.distance.end: expected"},
        {"\"distance\": {\"start\": 5, \"end\": 5}",
         "material.illustration.distance.end: expected a finite distance beyond start, got 5"},
        {"\"distance\": {\"start\": -1, \"end\": 5}", "material.illustration.distance.start"},
        {"\"distance\": {\"end\": 5, \"exponent\": -2}", "material.illustration.distance.exponent"},
        {"\"distance\": {\"end\": 5, \"color\": [0, 0]}", "material.illustration.distance.color"},
        {"\"halo\": {\"strength\": -1}", "material.illustration.halo.strength: expected"},
        {"\"halo\": {\"exponent\": 0}", "material.illustration.halo.exponent: expected"},
        {"\"halo\": {\"radius_voxels\": 0}",
         "material.illustration.halo.radius_voxels: expected a radius in voxels in (0, 64]"},
        {"\"halo\": {\"radius_voxels\": 65}", "material.illustration.halo.radius_voxels"},
        {"\"halo\": {\"color\": [1, 1, -1]}", "material.illustration.halo.color[2]: expected"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; ++i) {
        char text[512], name[64];
        snprintf(text, sizeof text,
                 "{\"volume\": {\"file\": \"a.vdb\"}, \"material\": {" TF_MATERIAL
                 ", \"illustration\": {%s}}}",
                 cases[i].block);
        snprintf(name, sizeof name, "illustration_%zu.json", i);
        expect(name, text, cases[i].want);
    }
    expect("illustration_not_object.json",
           "{\"volume\": {\"file\": \"a.vdb\"}, \"material\": {" TF_MATERIAL
           ", \"illustration\": []}}",
           "material.illustration: expected an object");
    /* The effects classify: another model is an error, and tone shading replaces Blinn-Phong. */
    expect("illustration_model.json",
           "{\"volume\": {\"file\": \"a.vdb\"}, \"material\": {\"model\": \"emission_absorption\", "
           "\"illustration\": {\"halo\": true}}}",
           "material.illustration: needs the transfer_function model, not emission_absorption");
    expect("illustration_shading.json",
           "{\"volume\": {\"file\": \"a.vdb\"}, \"material\": {" TF_MATERIAL
           ", \"shading\": true, \"illustration\": {\"tone\": true}}}",
           "material.illustration.tone: takes the place of material.shading");
}

/* Knobs that set the work of a render have sane ranges (haze/ranges.h), refused at load time with
 * the key and the range; other numbers are at most 1e30 in magnitude. */
static void knobs_outside_their_ranges_are_refused(void **state)
{
    (void)state;
    expect("step.json", "{\"volume\": {\"file\": \"a\"}, \"render\": {\"step_voxels\": 1e-300}}",
           "render.step_voxels: expected a number of voxels from 0.001 to 10000, got 1e-300");
    expect("step2.json", "{\"volume\": {\"file\": \"a\"}, \"render\": {\"step_voxels\": 1e5}}",
           "render.step_voxels: expected a number of voxels from 0.001 to 10000, got 100000");
    expect("shadow.json",
           "{\"volume\": {\"file\": \"a\"}, \"render\": {\"shadow_step_voxels\": 1e-9}}",
           "render.shadow_step_voxels: expected a number of voxels from 0.001 to 10000, got 1e-09");
    expect("scatter.json",
           "{\"volume\": {\"file\": \"a\"}, \"render\": {\"scatter_step_voxels\": 1e-6}}",
           "render.scatter_step_voxels: expected 0 or a number of voxels from 0.001 to 10000");
    expect("opacity.json",
           "{\"volume\": {\"file\": \"a\"}, \"material\": {\"opacity_step_voxels\": 1e-5}}",
           "material.opacity_step_voxels: expected a number of voxels from 0.001 to 10000");
    expect("pixels.json",
           "{\"volume\": {\"file\": \"a\"}, \"render\": {\"resolution\": [65536, 65536]}}",
           "render.resolution: 65536x65536 is more than 268435456 pixels");
    expect("emission.json",
           "{\"volume\": {\"file\": \"a\"}, \"material\": {\"emission\": [1e39, 1, 1]}}",
           "material.emission[0]: expected a number of magnitude at most 1e30, got 1e+39");
    expect("sigma2.json", "{\"volume\": {\"file\": \"a\"}, \"material\": {\"sigma\": 1e31}}",
           "material.sigma: expected a number of magnitude at most 1e30, got 1e+31");
    expect("eye.json", "{\"volume\": {\"file\": \"a\"}, \"camera\": {\"eye\": [0, -1e300, 0]}}",
           "camera.eye[1]: expected a number of magnitude at most 1e30, got -1e+300");
    /* The edges themselves are inside. */
    const char *p = write_scene("edges.json", "{\"volume\": {\"file\": \"a\"}, \"render\": "
                                              "{\"step_voxels\": 0.001, \"shadow_step_voxels\": "
                                              "10000, \"resolution\": [16384, 16384]}}");
    haze_scene s;
    haze_error err = {0};
    assert_int_equal(haze_scene_load(p, &s, &err), HAZE_OK);
    assert_true(s.render.integrate.step_voxels == 0.001 && s.shadow_step_voxels == 10000.0);
}

/* Every enum a scene names reads back through its one parse/name pair: parse(name(v)) == v for
 * each value, -1 for an unknown name or NULL, and "unknown" past the last value (which ends the
 * choices a parse error lists). */
static void enum_names_round_trip(void **state)
{
    (void)state;
    for (int v = 0; v < 3; ++v)
        assert_int_equal(haze_filter_parse(haze_filter_name((haze_filter)v)), v);
    assert_string_equal(haze_filter_name((haze_filter)3), "unknown");
    for (int v = 0; v < 2; ++v)
        assert_int_equal(haze_projection_parse(haze_projection_name((haze_projection)v)), v);
    assert_string_equal(haze_projection_name((haze_projection)2), "unknown");
    for (int v = 0; v < 4; ++v)
        assert_int_equal(haze_model_parse(haze_model_name((haze_model)v)), v);
    assert_string_equal(haze_model_name((haze_model)4), "unknown");
    for (int v = 0; v < 4; ++v)
        assert_int_equal(haze_estimator_parse(haze_estimator_name((haze_estimator)v)), v);
    for (int v = 0; v < 2; ++v) {
        assert_int_equal(haze_traversal_parse(haze_traversal_name((haze_traversal)v)), v);
        assert_int_equal(haze_shadows_parse(haze_shadows_name((haze_shadows)v)), v);
        assert_int_equal(haze_compositing_parse(haze_compositing_name((haze_compositing)v)), v);
    }
    assert_int_equal(haze_filter_parse("sinc"), -1);
    assert_int_equal(haze_filter_parse(NULL), -1);
    assert_int_equal(haze_projection_parse("fisheye"), -1);
    /* The grids that only light-emitting models read: emission, temperature, color. */
    assert_true(haze_model_emits(HAZE_MODEL_EMISSION_ABSORPTION));
    assert_true(haze_model_emits(HAZE_MODEL_SINGLE_SCATTER));
    assert_false(haze_model_emits(HAZE_MODEL_ABSORPTION));
    assert_false(haze_model_emits(HAZE_MODEL_TRANSFER_FUNCTION));
}

int main(void)
{
    snprintf(g_dir, sizeof g_dir, "/tmp/haze_scene_XXXXXX");
    if (mkdtemp(g_dir) == NULL)
        return 1;
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(full_scene_parses),
        cmocka_unit_test(minimal_scene_gets_defaults),
        cmocka_unit_test(empty_grid_name_is_the_unnamed_grid),
        cmocka_unit_test(lights_parse),
        cmocka_unit_test(every_error_names_file_path_and_expectation),
        cmocka_unit_test(knobs_outside_their_ranges_are_refused),
        cmocka_unit_test(enum_names_round_trip),
        cmocka_unit_test(illustration_parses),
        cmocka_unit_test(illustration_errors),
    };
    const int failed = cmocka_run_group_tests_name("scene", tests, NULL, NULL);
    char cmd[128];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", g_dir);
    if (system(cmd) != 0)
        return 1;
    return failed;
}
