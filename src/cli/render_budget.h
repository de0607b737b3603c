/* Private to haze render: the error budget's choice of the configuration (budget.h), from the
 * scene's budget and what the flags and the scene fixed. */
#ifndef HAZE_CLI_RENDER_BUDGET_H
#define HAZE_CLI_RENDER_BUDGET_H

#include <stdio.h>

#include "haze/budget.h"
#include "haze/scene.h"
#include "look.h"
#include "render_flags.h"

/* Refuses --quality with --max-error: returns 2 after one line on stderr, else -1. */
int haze_cli_budget_check_flags(const haze_cli_render_args *args);

/* The exposure haze render applies after the render (--exposure, else the default look's
 * auto-exposure), which the budget's RGB error is measured after. */
typedef struct haze_cli_budget_exposure {
    const haze_cli_render_args *args;
    const haze_cli_look *look; /* NULL: no look (a scene's own light) */
} haze_cli_budget_exposure;

/* A haze_budget_gain_fn (ctx: a haze_cli_budget_exposure): the factor the image's radiance will
 * be multiplied by, its auto-exposure taken from reference as haze_cli_look_expose takes it. */
double haze_cli_budget_gain(const haze_image *reference, void *ctx);

/* Chooses the scene's unpinned render options within its budget for vol seen through cam, as
 * exposed after the render by look (NULL: none) or --exposure, and writes them into scene
 * (scene->max_error 0: leaves it, res says "fixed"). */
haze_status haze_cli_budget_apply(const haze_cli_render_args *args, haze_scene *scene,
                                  const haze_volume *vol, const haze_camera *cam,
                                  const haze_cli_look *look, const haze_executor *ex,
                                  haze_budget_result *res, haze_error *err);

/* A sequence's one configuration: what the budget chose on its key frame (render_sequence.h),
 * which every frame then renders with, so that the sequence does not flicker between estimators
 * and each farm task renders its frames as the others do. */
typedef struct haze_cli_budget_choice {
    bool chosen;
    haze_config config;
    haze_budget_result result; /* without its light caches (each frame builds its own) */
} haze_cli_budget_choice;

/* Keeps the options res chose for scene in choice (nothing when no budget chose). */
void haze_cli_budget_keep(haze_cli_budget_choice *choice, const haze_scene *scene,
                          const haze_budget_result *res);

/* Writes the kept choice into scene's options that a budget chooses, and a copy of its result
 * into res. */
void haze_cli_budget_reuse(const haze_cli_budget_choice *choice, haze_scene *scene,
                           haze_budget_result *res);

/* The budget as a JSON member of --stats ("budget":{...}), without a leading comma. */
void haze_cli_budget_json(FILE *out, const haze_budget_result *res);

/* The budget in a line for the EXR header's haze:budget. */
void haze_cli_budget_text(const haze_budget_result *res, char *buf, size_t size);

#endif
