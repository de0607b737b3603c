/* Private to haze render: the default look of `haze render FILE.vdb`, a lit preview. A .vdb
 * rendered with single_scatter (the default model for a .vdb) gets
 *   - the camera on the side of the data in the file's up frame (y-up or z-up), slightly above,
 *   - a key light from the upper left of the camera and a dim sky, unless lights were given,
 *   - a density scale from the file: the optical depth along the camera's rays,
 *   - an exposure from the whole frame (auto-exposure, on a small probe render), unless
 *     --exposure was given.
 * docs/default_look.md states each rule and its constants. Another --model keeps the old look
 * (the old framing and 0.05 per voxel), unless --up-axis asks for the side framing. */
#ifndef HAZE_CLI_LOOK_H
#define HAZE_CLI_LOOK_H

#include <stdbool.h>
#include <stddef.h>

#include "haze/camera.h"
#include "haze/deep.h"
#include "haze/image.h"
#include "haze/parallel.h"
#include "haze/render.h"
#include "haze/scene.h"
#include "haze/tree.h"
#include "render_flags.h"

typedef enum haze_cli_up { HAZE_CLI_UP_AUTO = 0, HAZE_CLI_UP_Y, HAZE_CLI_UP_Z } haze_cli_up;

/* What the default look decided; haze:look in the EXR header says it. */
typedef struct haze_cli_look {
    bool lit;               /* the default look applies */
    bool framed;            /* the side framing applies (lit, or --up-axis given) */
    haze_cli_up up;         /* the up axis in effect when framed */
    char up_reason[96];     /* why: "--up-axis", "creator 'Houdini/...'", ... */
    bool default_lights;    /* key and sky were added */
    bool auto_sigma;        /* sigma came from the optical depth */
    double depth_per_sigma; /* the probe's optical depth percentile at sigma 1 per world unit */
    bool exposed;           /* an exposure was applied (--exposure, or auto when lit) */
    bool auto_exposure;     /* ... chosen from the image */
    double exposure_ev;     /* the exposure applied, in stops */
} haze_cli_look;

/* The key light's share and the sky's radiance, per unit of the key's (vdb_render) color. */
#define HAZE_CLI_LOOK_SKY 0.12
/* The optical depth the densest tenth of the camera's rays through the data reach. */
#define HAZE_CLI_LOOK_DEPTH 3.0
/* Auto-exposure maps this percentile of the covered pixels' luminance to HAZE_CLI_LOOK_WHITE. */
#define HAZE_CLI_LOOK_PERCENTILE 0.97
#define HAZE_CLI_LOOK_WHITE 0.8

/* Before the camera: decides whether the look applies and the up axis (from --up-axis, else from
 * what the file says: its creator, Blender's grid names, else the shape of the data), and fills
 * the camera's automatic eye, lookat and up for the side view (a sequence's: for the bounds of
 * all its frames, while sigma and the exposure are each frame's own, so that --frame F renders
 * frame F of the sequence exactly). volume_path is the .vdb. */
haze_status haze_cli_look_frame(const haze_cli_render_args *args, haze_scene *scene,
                                const char *volume_path, const haze_tree *density,
                                haze_cli_look *look, haze_error *err);

/* After the camera: the key light and sky (when the scene has no lights) and the density scale
 * (when no --sigma, --sigma-per-voxel, --absorb or --scatter was given). */
void haze_cli_look_light(const haze_cli_render_args *args, haze_scene *scene,
                         const haze_tree *density, const haze_camera *cam, haze_cli_look *look);

/* Auto-exposure measures the whole frame at no more than this many pixels across. */
#define HAZE_CLI_LOOK_PROBE_WIDTH 160

/* The image auto-exposure measures, so that a region and the whole frame, on any number of
 * threads, get one exposure: the whole frame rendered with opts (no region, layers or deep
 * samples) at no more than HAZE_CLI_LOOK_PROBE_WIDTH pixels across (the aspect kept). *out is
 * NULL when no probe is needed: an exposure was given, the look is not lit, or the image is that
 * frame already (a whole render at most that wide). Caller owns *out. */
haze_status haze_cli_look_probe(const haze_cli_render_args *args, const haze_cli_look *look,
                                const haze_volume *vol, const haze_camera *cam,
                                const haze_render_options *opts, const haze_executor *ex,
                                haze_image **out, haze_error *err);

/* After the render: the exposure, --exposure's or the automatic one measured on probe (NULL:
 * on img), applied to img's R, G, B and radiance AOV layers, and to deep's (NULL: none)
 * samples alike, so that the layers still add up to the beauty and the deep file flattens to
 * the flat one. */
void haze_cli_look_expose(const haze_cli_render_args *args, haze_image *img, haze_deep_image *deep,
                          const haze_image *probe, haze_cli_look *look);

/* The optical depth percentile p (in [0, 1]) over the camera's rays that cross data, for sigma 1
 * per world unit: 64x36 rays through the image, each summing density (nearest voxel, NaN and
 * negative as 0) times length in half-voxel steps. 0 when no ray meets data. */
double haze_cli_look_depth(const haze_tree *density, const haze_camera *cam, double p);

/* The exposure in stops that maps the percentile p of the luminance of the pixels with alpha >
 * 0.02 to white; 0 when there are none or they are all black. Clamped to [-30, 30]. */
double haze_cli_look_auto_ev(const haze_image *img, double p, double white);

/* One line for the haze:look header attribute. */
void haze_cli_look_describe(const haze_cli_look *look, const haze_scene *scene, char *out,
                            size_t n);

#endif
