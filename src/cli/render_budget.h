/* Private to haze render: the error budget's choice of the configuration (budget.h), from the
 * scene's budget and what the flags and the scene fixed. */
#ifndef HAZE_CLI_RENDER_BUDGET_H
#define HAZE_CLI_RENDER_BUDGET_H

#include <stdio.h>

#include "haze/budget.h"
#include "haze/scene.h"
#include "render_flags.h"

/* Refuses --quality with --max-error: returns 2 after one line on stderr, else -1. */
int haze_cli_budget_check_flags(const haze_cli_render_args *args);

/* Chooses the scene's unpinned render options within its budget for vol seen through cam, and
 * writes them into scene (scene->max_error 0: leaves it, res says "fixed"). */
haze_status haze_cli_budget_apply(const haze_cli_render_args *args, haze_scene *scene,
                                  const haze_volume *vol, const haze_camera *cam,
                                  const haze_executor *ex, haze_budget_result *res,
                                  haze_error *err);

/* The budget as a JSON member of --stats ("budget":{...}), without a leading comma. */
void haze_cli_budget_json(FILE *out, const haze_budget_result *res);

/* The budget in a line for the EXR header's haze:budget. */
void haze_cli_budget_text(const haze_budget_result *res, char *buf, size_t size);

#endif
