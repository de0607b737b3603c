/* haze/budget.h: an error budget instead of knobs.
 *
 * Given a budget, an RMSE against the `reference` estimator (of RGB, and of alpha too: the larger
 * of the two must be within it), haze_budget_choose picks the
 * estimator, march step, shadow estimator, shadow step, scatter step and light cache of a render
 * itself: it measures a few candidate configurations on a probe of the render's view (probe.h),
 * fits how each family's error scales with its knob, and takes the configuration of least
 * predicted work whose measured error is within the budget with a safety margin. Options the
 * caller fixed (flags, scene keys) are kept as given. The model is in docs/budget.md.
 *
 * Deterministic: the choice depends on counts of work, not on time, so it is the same on any
 * machine and for any number of threads. */
#ifndef HAZE_BUDGET_H
#define HAZE_BUDGET_H

#include <stdbool.h>

#include "haze/probe.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The named budgets (RGB RMSE against reference); preview is the default. */
#define HAZE_BUDGET_DRAFT 1e-2
#define HAZE_BUDGET_PREVIEW 2e-3
#define HAZE_BUDGET_FINAL 5e-4

/* The probe must measure at most this fraction of the budget (its estimate of the RMSE of the
 * full image is itself uncertain). */
#define HAZE_BUDGET_MARGIN 0.7

/* "draft", "preview", "final": the budget; "fixed": 0, no budget (the fixed defaults: march at
 * 0.5 voxels, shadow rays marched at 3). Returns false when name is unknown (or NULL). */
bool haze_quality_parse(const char *name, double *max_error);

/* The name of a budget that is one of the levels ("fixed" for 0), or NULL. */
const char *haze_quality_name(double max_error);

/* The options a caller fixed, which the budget keeps. */
enum {
    HAZE_PIN_ESTIMATOR = 1 << 0,
    HAZE_PIN_STEP = 1 << 1,
    HAZE_PIN_SHADOW_ESTIMATOR = 1 << 2,
    HAZE_PIN_SHADOWS = 1 << 3,
    HAZE_PIN_LIGHT_CACHE_FACTOR = 1 << 4,
    HAZE_PIN_SHADOW_STEP = 1 << 5,
    HAZE_PIN_SCATTER_STEP = 1 << 6,
};

typedef struct haze_budget_result {
    bool calibrated;        /* false: there was one candidate, taken without measuring */
    bool small_frame;       /* the frame was too small to calibrate on: it renders as reference */
    bool met;               /* a candidate measured within the budget (else the reference) */
    double max_error;       /* the budget */
    double predicted_error; /* the chosen configuration's error (haze_probe_result) on the probe */
    double predicted_work;  /* its work units on the full image */
    int probe_width, probe_height;
    int trials;         /* configurations measured */
    double calibrate_s; /* wall time of the probe renders, reference included */
    /* Work units (haze_work_units) of those renders as done, at the probe's size, light caches
     * built for them included: what calibrating cost, comparable with the render's own work. */
    double calibrate_work;
    double rgb_gain; /* what the RGB error was scaled by (haze_budget_choose_exposed), else 1 */
    char chosen[96]; /* e.g. "march step 1, exact shadows" */
    /* With cached shadows chosen, the light caches the probe built, which are the ones the render
     * would build (one per light, NULL for ambient ones; light_count entries): set them as the
     * volume's light_cache to skip building them again. Owned: haze_budget_result_free. */
    struct haze_light_cache **light_caches;
    int light_count;
} haze_budget_result;

/* Frees res's light caches; res may be zeroed. */
void haze_budget_result_free(haze_budget_result *res);

/* Chooses for vol seen through cam within max_error (> 0): c holds the caller's configuration
 * (the fields in pinned as given, the others anything) and receives the choice. ex may be NULL.
 * On failure c is unchanged. */
haze_status haze_budget_choose(const haze_volume *vol, const haze_camera *cam, double max_error,
                               unsigned pinned, const haze_executor *ex, haze_config *c,
                               haze_budget_result *res, haze_error *err);

/* The factor a render's R, G and B will be multiplied by after it (e.g. an auto-exposure), from
 * the probe's reference image (R, G, B, A, Z; borrowed for the call). */
typedef double (*haze_budget_gain_fn)(const haze_image *reference, void *ctx);

/* haze_budget_choose for an image whose R, G and B are scaled after the render by what gain
 * returns for the probe's reference (gain NULL: 1): the budget bounds the error of the image as
 * it is seen, so a brightening exposure tightens it. */
haze_status haze_budget_choose_exposed(const haze_volume *vol, const haze_camera *cam,
                                       double max_error, unsigned pinned, haze_budget_gain_fn gain,
                                       void *gain_ctx, const haze_executor *ex, haze_config *c,
                                       haze_budget_result *res, haze_error *err);

/* Describes a configuration in a few words ("march step 1, exact shadows"); returns buf. */
const char *haze_config_describe(const haze_config *c, bool lit, char *buf, size_t size);

#ifdef __cplusplus
}
#endif
#endif
