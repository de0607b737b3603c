/* Choosing a render's configuration from an error budget (budget.h, docs/budget.md). */
#define _POSIX_C_SOURCE 200809L
#include "haze/budget.h"

#include "haze/light_cache.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

bool haze_quality_parse(const char *name, double *max_error)
{
    static const struct {
        const char *name;
        double value;
    } levels[] = {{"draft", HAZE_BUDGET_DRAFT},
                  {"preview", HAZE_BUDGET_PREVIEW},
                  {"final", HAZE_BUDGET_FINAL},
                  {"fixed", 0.0}};
    for (size_t i = 0; name != NULL && i < sizeof levels / sizeof levels[0]; ++i)
        if (strcmp(name, levels[i].name) == 0) {
            *max_error = levels[i].value;
            return true;
        }
    return false;
}

const char *haze_quality_name(double max_error)
{
    return max_error == HAZE_BUDGET_DRAFT     ? "draft"
           : max_error == HAZE_BUDGET_PREVIEW ? "preview"
           : max_error == HAZE_BUDGET_FINAL   ? "final"
           : max_error == 0.0                 ? "fixed"
                                              : NULL;
}

/* ---- Families: configurations that differ by one knob -------------------------------------- */

typedef struct family {
    haze_estimator estimator;
    haze_estimator shadow_estimator;
    haze_shadows shadows;
    bool lit_only;
    bool knob_is_scatter; /* the knob is the scatter step (exact), else the march step */
} family;

static const family families[] = {
    {HAZE_ESTIMATOR_MARCH, HAZE_ESTIMATOR_MARCH, HAZE_SHADOWS_MARCHED, false, false},
    {HAZE_ESTIMATOR_MARCH, HAZE_ESTIMATOR_EXACT, HAZE_SHADOWS_MARCHED, true, false},
    {HAZE_ESTIMATOR_MARCH, HAZE_ESTIMATOR_MARCH, HAZE_SHADOWS_CACHED, true, false},
    {HAZE_ESTIMATOR_EXACT, HAZE_ESTIMATOR_EXACT, HAZE_SHADOWS_MARCHED, false, true},
};
#define FAMILY_COUNT ((int)(sizeof families / sizeof families[0]))

/* Knob ladders from cheap to accurate, in steps of sqrt(2), from 4 voxels: a coarser step can step
 * over thin features that a probe of few pixels may not see. The scatter step ends at 0: a shadow
 * ray at every quadrature node. */
static const double march_steps[] = {4,   2.828, 2,    1.414, 1,     0.707,
                                     0.5, 0.354, 0.25, 0.177, 0.125, 0.088};
static const double scatter_steps[] = {4, 2.828, 2, 1.414, 1, 0.707, 0.5, 0};
#define RUNGS_MAX 13
#define FIT_COARSE 2.0 /* the two knobs every free family is measured at first */
#define FIT_FINE 1.0

static int ladder(const family *f, const double **knobs)
{
    if (f->knob_is_scatter) {
        *knobs = scatter_steps;
        return (int)(sizeof scatter_steps / sizeof scatter_steps[0]);
    }
    *knobs = march_steps;
    return (int)(sizeof march_steps / sizeof march_steps[0]);
}

static int resolved_shadow_estimator(const haze_integrate_options *o)
{
    return o->shadow_estimator != 0 ? o->shadow_estimator - 1 : (int)o->estimator;
}

/* Whether family f can honor the pinned options of c. */
static bool allowed(const family *f, const haze_config *c, unsigned pinned, bool lit)
{
    const haze_integrate_options *o = &c->render.integrate;
    if (f->lit_only && !lit)
        return false;
    if ((pinned & HAZE_PIN_ESTIMATOR) && o->estimator != f->estimator)
        return false;
    if (lit && (pinned & HAZE_PIN_SHADOW_ESTIMATOR) &&
        resolved_shadow_estimator(o) != (int)f->shadow_estimator)
        return false;
    if (lit && (pinned & HAZE_PIN_SHADOWS) && c->render.shadows != f->shadows)
        return false;
    return true;
}

/* Whether f's knob is fixed: the caller pinned it, or it changes nothing (exact, unlit). */
static bool knob_fixed(const family *f, unsigned pinned, bool lit)
{
    return f->knob_is_scatter ? !lit || (pinned & HAZE_PIN_SCATTER_STEP)
                              : (pinned & HAZE_PIN_STEP) != 0;
}

/* c with f's fields and the knob, where c's are not pinned. */
static haze_config candidate(const family *f, const haze_config *c, unsigned pinned, bool lit,
                             double knob)
{
    haze_config k = *c;
    haze_integrate_options *o = &k.render.integrate;
    o->estimator = f->estimator;
    if (!(pinned & HAZE_PIN_SHADOW_ESTIMATOR))
        o->shadow_estimator = lit ? 1 + (int)f->shadow_estimator : 0;
    if (!(pinned & HAZE_PIN_SHADOWS))
        k.render.shadows = lit ? f->shadows : HAZE_SHADOWS_MARCHED;
    if (!(pinned & HAZE_PIN_LIGHT_CACHE_FACTOR))
        k.render.light_cache_factor = 0;
    if (f->knob_is_scatter) {
        if (!(pinned & HAZE_PIN_SCATTER_STEP))
            o->scatter_step_voxels = lit ? knob : 0.0;
    } else {
        if (!(pinned & HAZE_PIN_STEP))
            o->step_voxels = knob;
        if (!(pinned & HAZE_PIN_SCATTER_STEP))
            o->scatter_step_voxels = 0.0;
        /* Shadow rays march at twice the primary step: their error weighs less in the image. A
         * light cache is built once for all steps, at the caller's shadow step. */
        if (!(pinned & HAZE_PIN_SHADOW_STEP) && k.render.shadows == HAZE_SHADOWS_MARCHED)
            k.shadow_step_voxels = 2.0 * o->step_voxels;
    }
    return k;
}

/* ---- Measuring a family along its ladder ---------------------------------------------------- */

typedef struct search {
    haze_probe_image *probe;
    int spp; /* the render's: work scales with it */
    int trials;
    double probe_work; /* the work of the probe renders done, as done */
    double error[RUNGS_MAX], work[RUNGS_MAX];
    bool measured[RUNGS_MAX];
} search;

static haze_status measure(search *s, const haze_config *k, int rung, haze_error *err)
{
    if (s->measured[rung])
        return HAZE_OK;
    haze_config probe_config = *k;
    probe_config.render.spp = 1;
    haze_probe_result r;
    const haze_status st = haze_probe_image_measure(s->probe, &probe_config, &r, err);
    if (st != HAZE_OK)
        return st;
    s->error[rung] = r.error;
    s->work[rung] = r.work * (double)s->spp;
    s->measured[rung] = true;
    s->probe_work += haze_work_units(&r.counters);
    ++s->trials;
    return HAZE_OK;
}

static int rung_of(const double *knobs, int n, double knob)
{
    for (int i = 0; i < n; ++i)
        if (knobs[i] == knob)
            return i;
    return 0;
}

/* The rung to try first: the error at FIT_COARSE and FIT_FINE fits error = a * knob^p (p within
 * [0.5, 3]), and the coarsest rung whose predicted error is within target is taken. */
static int predicted_rung(const search *s, const double *knobs, int n, double target)
{
    const int i1 = rung_of(knobs, n, FIT_COARSE), i2 = rung_of(knobs, n, FIT_FINE);
    const double e1 = s->error[i1], e2 = s->error[i2];
    if (e2 <= 0.0)
        return e1 <= target ? 0 : i2; /* exact already at the fine knob: as coarse as allowed */
    double p = e1 > e2 ? log(e1 / e2) / log(FIT_COARSE / FIT_FINE) : 0.5;
    p = fmin(fmax(p, 0.5), 3.0);
    for (int i = 0; i < n; ++i) {
        const double predicted = knobs[i] > 0.0 ? e2 * pow(knobs[i] / FIT_FINE, p) : 0.0;
        if (predicted <= target)
            return i;
    }
    return n - 1;
}

/* Measures rung i of f on the probe. */
static haze_status measure_rung(search *s, const family *f, const haze_config *c, unsigned pinned,
                                bool lit, const double *knobs, int i, haze_error *err)
{
    const haze_config k = candidate(f, c, pinned, lit, knobs[i]);
    return measure(s, &k, i, err);
}

/* The cheapest rung of f measured within target, or -1. A fixed knob is measured once. Else the
 * rung at FIT_COARSE: within target, coarser rungs follow while they stay within; over it, once
 * FIT_FINE is measured too, the fitted power law predicts the rung to try, and finer ones follow
 * until one is within. Rungs finer than one whose work is already above bound (the least work
 * within target found so far) can only cost more, so they are not measured. */
static haze_status search_family(search *s, const family *f, const haze_config *c, unsigned pinned,
                                 bool lit, double target, double bound, int *best,
                                 haze_config *chosen, haze_error *err)
{
    const double *knobs;
    const int n = ladder(f, &knobs);
    *best = -1;
    haze_status st = HAZE_OK;
    int i = 0;
    if (knob_fixed(f, pinned, lit)) {
        if ((st = measure_rung(s, f, c, pinned, lit, knobs, 0, err)) != HAZE_OK)
            return st;
    } else {
        i = rung_of(knobs, n, FIT_COARSE);
        if ((st = measure_rung(s, f, c, pinned, lit, knobs, i, err)) != HAZE_OK)
            return st;
        if (s->error[i] <= target) {
            while (i > 0) {
                if ((st = measure_rung(s, f, c, pinned, lit, knobs, i - 1, err)) != HAZE_OK)
                    return st;
                if (s->error[i - 1] > target)
                    break;
                --i;
            }
        } else if (s->work[i] < bound) {
            const int fine = rung_of(knobs, n, FIT_FINE);
            if ((st = measure_rung(s, f, c, pinned, lit, knobs, fine, err)) != HAZE_OK)
                return st;
            i = predicted_rung(s, knobs, n, target);
            for (int tries = 0; i < n && tries < 5; ++i, ++tries) {
                if (i > 0 && s->measured[i - 1] && s->work[i - 1] >= bound)
                    return HAZE_OK;
                if ((st = measure_rung(s, f, c, pinned, lit, knobs, i, err)) != HAZE_OK)
                    return st;
                if (s->error[i] <= target)
                    break;
            }
            /* Past the ladder, or past the tries: rung i was never measured. */
            if (i >= n || !s->measured[i])
                return HAZE_OK;
            /* Far within: the rung above, if never measured, may be within too. */
            if (s->error[i] <= target && i > 0 && !s->measured[i - 1] &&
                s->error[i] < 0.5 * target) {
                if ((st = measure_rung(s, f, c, pinned, lit, knobs, i - 1, err)) != HAZE_OK)
                    return st;
                if (s->error[i - 1] <= target)
                    --i;
            }
        }
    }
    if (!s->measured[i] || s->error[i] > target)
        return HAZE_OK;
    *best = i;
    *chosen = candidate(f, c, pinned, lit, knobs[i]);
    return HAZE_OK;
}

/* ---- Choosing ------------------------------------------------------------------------------- */

const char *haze_config_describe(const haze_config *c, bool lit, char *buf, size_t size)
{
    const haze_integrate_options *o = &c->render.integrate;
    const double shadow_step =
        c->shadow_step_voxels > 0.0 ? c->shadow_step_voxels : HAZE_SHADOW_STEP_VOXELS;
    int n = 0;
    if (o->estimator == HAZE_ESTIMATOR_MARCH)
        n = snprintf(buf, size, "march step %g", o->step_voxels);
    else if (o->estimator == HAZE_ESTIMATOR_EXACT && lit && o->scatter_step_voxels > 0.0)
        n = snprintf(buf, size, "exact, lights every %g voxels", o->scatter_step_voxels);
    else
        n = snprintf(buf, size, "%s", haze_estimator_name(o->estimator));
    if (!lit || n < 0 || (size_t)n >= size)
        return buf;
    const int se = resolved_shadow_estimator(o);
    if (c->render.shadows == HAZE_SHADOWS_CACHED)
        snprintf(buf + n, size - (size_t)n, ", cached shadows (factor %s)",
                 c->render.light_cache_factor > 0 ? "given" : "auto");
    else if (se == HAZE_ESTIMATOR_MARCH)
        snprintf(buf + n, size - (size_t)n, ", march shadows step %g", shadow_step);
    else if (o->estimator == HAZE_ESTIMATOR_MARCH)
        snprintf(buf + n, size - (size_t)n, ", %s shadows",
                 haze_estimator_name((haze_estimator)se));
    return buf;
}

/* The reference in c where c's options are not pinned: error 0 by definition. Lit, one quadrature
 * piece per cell unless c asks for more (the probe's reference, within about 1e-5 of finer). */
static void take_reference(haze_config *c, unsigned pinned, bool lit)
{
    c->render.integrate.estimator = HAZE_ESTIMATOR_REFERENCE;
    if (!(pinned & HAZE_PIN_SHADOWS))
        c->render.shadows = HAZE_SHADOWS_MARCHED;
    if (!(pinned & HAZE_PIN_SHADOW_ESTIMATOR))
        c->render.integrate.shadow_estimator = 0;
    if (!(pinned & HAZE_PIN_SCATTER_STEP))
        c->render.integrate.scatter_step_voxels = 0.0;
    if (lit && c->render.integrate.reference_subdivisions == 0)
        c->render.integrate.reference_subdivisions = 1;
}

haze_status haze_budget_choose(const haze_volume *vol, const haze_camera *cam, double max_error,
                               unsigned pinned, const haze_executor *ex, haze_config *c,
                               haze_budget_result *res, haze_error *err)
{
    return haze_budget_choose_exposed(vol, cam, max_error, pinned, NULL, NULL, ex, c, res, err);
}

haze_status haze_budget_choose_exposed(const haze_volume *vol, const haze_camera *cam,
                                       double max_error, unsigned pinned, haze_budget_gain_fn gain,
                                       void *gain_ctx, const haze_executor *ex, haze_config *c,
                                       haze_budget_result *res, haze_error *err)
{
    memset(res, 0, sizeof *res);
    res->max_error = max_error;
    res->rgb_gain = 1.0;
    if (!(max_error > 0.0) || !isfinite(max_error))
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "budget: the error must be positive");
    const bool lit = haze_volume_scatters(vol);
    int allowed_count = 0, free_count = 0, only = -1;
    for (int f = 0; f < FAMILY_COUNT; ++f)
        if (allowed(&families[f], c, pinned, lit)) {
            ++allowed_count;
            free_count += !knob_fixed(&families[f], pinned, lit);
            only = f;
        }
    /* Nothing to choose between: take it without measuring. */
    if (allowed_count == 0 || (allowed_count == 1 && free_count == 0)) {
        if (allowed_count == 1)
            *c = candidate(&families[only], c, pinned, lit, 0.0);
        res->met = true;
        haze_config_describe(c, lit, res->chosen, sizeof res->chosen);
        return HAZE_OK;
    }

    /* A frame that would be its own probe: calibrating would render this very frame's reference
     * first, then trials and the frame, so the reference alone is the least work that meets the
     * budget (error 0), and the frame is rendered as it without calibrating. */
    const int64_t frame = (int64_t)cam->width * cam->height;
    if (!(pinned & HAZE_PIN_ESTIMATOR) && haze_probe_pixels(cam->width, cam->height) >= frame) {
        take_reference(c, pinned, lit);
        res->met = true;
        res->small_frame = true;
        haze_config_describe(c, lit, res->chosen, sizeof res->chosen);
        return HAZE_OK;
    }

    const double t0 = now_s();
    haze_probe_image probe;
    haze_status st = haze_probe_image_init(&probe, vol, cam,
                                           haze_probe_pixels(cam->width, cam->height), c, ex, err);
    if (st == HAZE_OK && gain != NULL) {
        const double g = gain(probe.reference, gain_ctx);
        probe.rgb_gain = isfinite(g) && g > 0.0 ? g : 1.0;
        res->rgb_gain = probe.rgb_gain;
    }
    const double target = HAZE_BUDGET_MARGIN * max_error;
    haze_config best = *c, closest = *c;
    double best_work = HUGE_VAL, best_error = 0.0, closest_error = HUGE_VAL;
    for (int f = 0; f < FAMILY_COUNT && st == HAZE_OK; ++f) {
        if (!allowed(&families[f], c, pinned, lit))
            continue;
        search s;
        memset(&s, 0, sizeof s);
        s.probe = &probe;
        s.spp = c->render.spp;
        int rung = -1;
        haze_config k;
        st = search_family(&s, &families[f], c, pinned, lit, target, best_work, &rung, &k, err);
        res->trials += s.trials;
        res->calibrate_work += s.probe_work;
        for (int i = 0; i < RUNGS_MAX; ++i)
            if (s.measured[i] && s.error[i] < closest_error) {
                const double *knobs;
                ladder(&families[f], &knobs);
                closest_error = s.error[i];
                closest = candidate(&families[f], c, pinned, lit, knobs[i]);
            }
        if (st == HAZE_OK && rung >= 0 && s.work[rung] < best_work) {
            best_work = s.work[rung];
            best_error = s.error[rung];
            best = k;
        }
    }
    if (st == HAZE_OK && best_work < HUGE_VAL) {
        res->light_caches = haze_probe_image_take_caches(&probe, &best);
        res->light_count = res->light_caches != NULL ? vol->light_count : 0;
    }
    res->calibrated = true;
    res->calibrate_work += probe.reference_work;
    res->probe_width = probe.cam.width;
    res->probe_height = probe.cam.height;
    haze_probe_image_destroy(&probe);
    res->calibrate_s = now_s() - t0;
    if (st != HAZE_OK)
        return st;
    if (best_work < HUGE_VAL) {
        res->met = true;
        res->predicted_error = best_error;
        res->predicted_work = best_work;
        *c = best;
    } else if (!(pinned & HAZE_PIN_ESTIMATOR)) {
        /* Nothing faster is within the budget: the reference itself (error 0 by definition). */
        res->met = true;
        take_reference(c, pinned, lit);
    } else {
        res->predicted_error = closest_error;
        *c = closest;
    }
    haze_config_describe(c, lit, res->chosen, sizeof res->chosen);
    return HAZE_OK;
}

void haze_budget_result_free(haze_budget_result *res)
{
    for (int i = 0; i < res->light_count; ++i)
        haze_light_cache_destroy(res->light_caches[i]);
    free(res->light_caches);
    res->light_caches = NULL;
    res->light_count = 0;
}
