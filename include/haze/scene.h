/* haze/scene.h: scene files, the JSON that says what to render and how.
 *
 * The schema is documented in scenes/README.md. Every error names the file, the JSON path and
 * what was expected, e.g. "scenes/a.json: render.spp: expected a whole number >= 1, got 0".
 * Unknown keys are errors (a typo must not silently fall back to a default). Loading touches no
 * volume file: it only resolves paths; the caller loads the grids the scene names. */
#ifndef HAZE_SCENE_H
#define HAZE_SCENE_H

#include <stdbool.h>

#include "haze/aov.h"
#include "haze/budget.h"
#include "haze/camera.h"
#include "haze/exr.h"
#include "haze/keyframes.h"
#include "haze/light.h"
#include "haze/material.h"
#include "haze/render.h"
#include "haze/status.h"
#include "haze/transfer.h"

#ifdef __cplusplus
extern "C" {
#endif

#define HAZE_SCENE_PATH_SIZE 4096
#define HAZE_SCENE_MAX_LIGHTS 16

/* How a grid is drawn: auto (a level set as a surface, anything else as density), density as
 * stored, fog from a level set's interior (OpenVDB's sdfToFogVolume: 1 inside fading to 0 across
 * the narrow band, 0 outside), or the surface where the field equals an isovalue. */
typedef enum haze_grid_use {
    HAZE_GRID_USE_AUTO = 0,
    HAZE_GRID_USE_DENSITY,
    HAZE_GRID_USE_FOG,
    HAZE_GRID_USE_SURFACE,
} haze_grid_use;

/* "auto", "density", "fog", "surface": the value, or -1; the name, or "unknown". */
int haze_grid_use_parse(const char *name);
const char *haze_grid_use_name(haze_grid_use u);

/* What auto means for a grid of class c: surface for a level set, else density. */
haze_grid_use haze_grid_use_resolve(haze_grid_use u, haze_grid_class c);

/* A surface's isovalue and shading (the scene's "surface" section; flags --shader, --isovalue).
 * With a file it is a second grid drawn as a surface beside the volume's fog. */
typedef struct haze_scene_surface {
    char file[HAZE_SCENE_PATH_SIZE]; /* "" = none: only the volume can be the surface */
    char grid[128];                  /* "" = the loader's default */
    double isovalue;
    bool has_isovalue; /* given (a fog volume is drawn as a surface only at a given isovalue) */
    haze_shader shader;
    double color[3];
} haze_scene_surface;

typedef struct haze_scene_volume {
    char file[HAZE_SCENE_PATH_SIZE]; /* as written; relative paths are the caller's to resolve */
    char density_grid[128];          /* "" = the loader's default ("density", else first scalar) */
    char temperature_grid[128];      /* "" = none: fire emission reads this grid (kelvin * scale) */
    char emission_grid[128];         /* "" = none: emission strength per voxel */
    char color_grid[128];            /* "" = none: a vec3 grid tinting emission and albedo */
    char velocity_grid[128];         /* "" = none: a vec3 grid (world units per second) that
                                      * blurs the volume over the shutter */
    double placement[4][4];          /* world transform applied on top of the grid's own */
    haze_grid_use use;               /* volume.use: how the density grid is drawn */
} haze_scene_volume;

/* A light's keys: direction, position and intensity (scaling color) over frames. */
typedef struct haze_scene_light_keys {
    haze_interpolation interpolation;
    haze_curve direction, position, intensity; /* count 0: not animated */
    double color[3];                           /* the light's color before intensity */
} haze_scene_light_keys;

/* The scene's keyframes (camera.keys, lights[i].keys); haze_scene_at_frame applies them. */
typedef struct haze_scene_animation {
    haze_interpolation camera_interpolation;
    haze_curve eye, lookat, up, fov_deg; /* count 0: not animated */
    haze_scene_light_keys lights[HAZE_SCENE_MAX_LIGHTS];
} haze_scene_animation;

/* Motion blur's shutter: render.shutter [open, close] in frames from the frame's time (default
 * [0, 0], closed), and render.fps (0: the volume file's "fps" metadata, else 24). */
typedef struct haze_scene_shutter {
    double open, close;
    double fps;
    bool given; /* render.shutter or --shutter; without, a velocity grid blurs over
                 * HAZE_SCENE_DEFAULT_SHUTTER and nothing else does */
} haze_scene_shutter;

/* The shutter a velocity grid blurs over when none is given: 180 degrees, centred on the frame. */
#define HAZE_SCENE_DEFAULT_SHUTTER 0.25

/* Frames per second when neither the scene nor the file says. */
#define HAZE_SCENE_DEFAULT_FPS 24.0

typedef struct haze_scene {
    char path[HAZE_SCENE_PATH_SIZE];
    char dir[HAZE_SCENE_PATH_SIZE]; /* the scene file's folder ("." for a bare name) */
    haze_scene_volume volume;
    haze_camera_desc camera; /* eye/lookat/ortho_width may be HAZE_CAMERA_AUTO: frame the volume */
    haze_material material;
    bool sigma_per_voxel; /* material.sigma was given per voxel length ("sigma_per_voxel") */
    haze_render_options render;
    /* How the EXR stores the image: render.half, render.compression, render.tiled (0, 0:
     * scanlines). */
    haze_exr_half half;
    haze_exr_compression compression;
    int tile_width, tile_height;
    haze_light lights[HAZE_SCENE_MAX_LIGHTS];
    int light_count;
    /* Each light's AOV layer (light.<group>): its "group", else its "name", else "" (its index). */
    char light_group[HAZE_SCENE_MAX_LIGHTS][HAZE_AOV_GROUP_NAME_SIZE];
    bool deep; /* write a deep EXR (haze render --deep, or an output named *.deep.exr) */
    double shadow_step_voxels; /* render.shadow_step_voxels (default 3, vdb_render's) */
    double light_gain;         /* render.light_gain (default 0): haze_volume.light_gain */
    double max_error;          /* render.quality / render.max_error: the error budget (budget.h),
                                * 0 for the fixed defaults; HAZE_BUDGET_PREVIEW when absent */
    unsigned pinned;           /* HAZE_PIN_* of the render keys given, which the budget keeps */
    bool has_transfer;         /* material.transfer_function was given */
    haze_transfer transfer;
    haze_scene_surface surface; /* isovalue and shading of whichever grid is the surface */
    haze_scene_animation animation;
    haze_scene_shutter shutter;
} haze_scene;

/* Defaults for every field (what a scene that only names its volume gets). */
void haze_scene_defaults(haze_scene *scene);

/* Parses and validates the scene at path into *scene (caller-owned). */
haze_status haze_scene_load(const char *path, haze_scene *scene, haze_error *err);

/* Sets the camera and the lights to their keyframed values at frame (fields without keys keep
 * theirs). A scene rendered without a frame is as at its first keys. */
void haze_scene_at_frame(haze_scene *scene, double frame);

/* Camera motion blur: whether the camera's keys move it (a curve of two keys or more), the first
 * frame of its keys (0 without), and desc with the keyed fields (eye, lookat, up, fov) at frame.
 * Pure; thread-safe on a scene nobody writes. */
bool haze_scene_camera_moves(const haze_scene *scene);
double haze_scene_first_frame(const haze_scene *scene);
void haze_scene_camera_at(const haze_scene *scene, double frame, haze_camera_desc *desc);

#ifdef __cplusplus
}
#endif
#endif
