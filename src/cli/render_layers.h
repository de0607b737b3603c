/* Private to haze render: the image's channels (R, G, B, A, Z and the AOV layers asked for) and
 * the header attributes that say what each AOV layer holds. */
#ifndef HAZE_CLI_RENDER_LAYERS_H
#define HAZE_CLI_RENDER_LAYERS_H

#include "haze/aov.h"
#include "haze/deep.h"
#include "haze/exr.h"
#include "haze/scene.h"

#define HAZE_CLI_LAYER_ATTRS (HAZE_AOV_KIND_COUNT + HAZE_AOV_MAX_GROUPS)

/* Groups the scene's lights into the AOV light layers (scene->render.aovs). One line on error. */
haze_status haze_cli_layers_prepare(haze_scene *scene, haze_error *err);

/* The render's image: R, G, B, A, Z and the AOV channels. Caller owns *out. */
haze_status haze_cli_layers_image(const haze_scene *scene, int width, int height, haze_image **out,
                                  int *aov_channels, haze_error *err);

/* The deep image when the scene asks for one (--deep, or output ends in .deep.exr), else NULL.
 * A usage problem (spp > 1, ratio, AOVs) is one line naming it. */
haze_status haze_cli_layers_deep(const haze_scene *scene, const char *output, int width, int height,
                                 haze_deep_image **out, haze_error *err);

/* One string attribute per AOV layer, "haze:aov:<layer>", saying what it holds; returns the
 * count (at most HAZE_CLI_LAYER_ATTRS). */
int haze_cli_layers_attrs(const haze_scene *scene, haze_attr *attrs);

#endif
