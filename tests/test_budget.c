/* The error budget and its probes on a constant box, where the reference is the closed form:
 * configurations rank by error as the mathematics says, the budget's choice meets its error on a
 * larger image than it probed, and what the caller fixed stays fixed. */
#include "support/unit.h"

#include <math.h>
#include <string.h>

#include "haze/budget.h"
#include "support/fields.h"

#define BOX 32
#define SIGMA 0.05

/* A box [0, BOX)^3 of density 1 stored as leaves, so its faces are trilinear ramps. */
static haze_tree *box_tree(void)
{
    return fields_box_tree((int32_t[3]){0, 0, 0}, (int32_t[3]){BOX, BOX, BOX}, 1.0f, 0, NULL);
}

/* An orthographic view along -z of the whole box and some space around it. */
static haze_camera box_camera(int width, int height)
{
    haze_camera_desc d = HAZE_CAMERA_DESC_DEFAULT;
    d.projection = HAZE_PROJECTION_ORTHOGRAPHIC;
    d.eye[0] = d.lookat[0] = 15.5;
    d.eye[1] = d.lookat[1] = 15.5;
    d.eye[2] = 200.0;
    d.lookat[2] = 0.0;
    d.ortho_width = 48.0;
    d.width = width;
    d.height = height;
    haze_camera cam;
    assert_int_equal(haze_camera_init(&cam, &d, NULL), HAZE_OK);
    return cam;
}

static haze_config config(haze_estimator e, double step)
{
    haze_config c = {HAZE_RENDER_OPTIONS_DEFAULT, 0.0};
    c.render.integrate.estimator = e;
    c.render.integrate.step_voxels = step;
    c.render.integrate.t_min = 0.0;
    return c;
}

/* The reference through the box's middle is the closed form, 1 - exp(-sigma * BOX) (the ramps at
 * the two faces add up to one voxel of density 1); exact matches it, march's error falls with its
 * step and its work rises. */
static void box_ranks_by_error(void **state)
{
    (void)state;
    haze_tree *t = box_tree();
    const haze_volume vol = fields_volume(t, HAZE_MODEL_EMISSION_ABSORPTION, SIGMA);
    const haze_camera cam = box_camera(48, 32);
    const haze_config base = config(HAZE_ESTIMATOR_MARCH, 1.0);
    haze_probe_image p;
    assert_int_equal(haze_probe_image_init(&p, &vol, &cam, 48 * 32, &base, NULL, NULL), HAZE_OK);
    assert_int_equal(p.cam.width, 48);
    const float alpha = haze_image_channel(p.reference, "A")[16 * 48 + 24];
    assert_close(alpha, 1.0 - exp(-SIGMA * BOX), 1e-6);

    haze_probe_result exact, march[3];
    const haze_config ce = config(HAZE_ESTIMATOR_EXACT, 1.0);
    assert_int_equal(haze_probe_image_measure(&p, &ce, &exact, NULL), HAZE_OK);
    assert_true(exact.error < 1e-6);
    const double steps[3] = {4.0, 2.0, 1.5};
    for (int i = 0; i < 3; ++i) {
        const haze_config cm = config(HAZE_ESTIMATOR_MARCH, steps[i]);
        assert_int_equal(haze_probe_image_measure(&p, &cm, &march[i], NULL), HAZE_OK);
        assert_true(march[i].error > 1e-5);
        assert_true(march[i].error >= march[i].rgb_rmse);
        assert_true(march[i].error >= march[i].alpha_rmse);
    }
    assert_true(march[0].error > march[1].error && march[1].error > march[2].error);
    assert_true(march[0].work < march[1].work && march[1].work < march[2].work);
    assert_true(exact.work > march[0].work);
    /* At step 1 each sample is the midpoint of a voxel of the linear ramps: exact. */
    haze_probe_result unit;
    const haze_config c1 = config(HAZE_ESTIMATOR_MARCH, 1.0);
    assert_int_equal(haze_probe_image_measure(&p, &c1, &unit, NULL), HAZE_OK);
    assert_true(unit.error < 1e-6);
    haze_probe_image_destroy(&p);
    haze_tree_destroy(t);
}

/* The budget's choice, probed at a 64th of an image, meets the budget on the whole image; it is
 * no dearer than exact, which meets every budget here. */
static void budget_meets_its_error(void **state)
{
    (void)state;
    haze_tree *t = box_tree();
    const haze_volume vol = fields_volume(t, HAZE_MODEL_EMISSION_ABSORPTION, SIGMA);
    const haze_camera cam = box_camera(640, 426);
    const double levels[2] = {HAZE_BUDGET_PREVIEW, HAZE_BUDGET_FINAL};
    for (int l = 0; l < 2; ++l) {
        haze_config c = config(HAZE_ESTIMATOR_MARCH, 0.5);
        haze_budget_result res;
        assert_int_equal(haze_budget_choose(&vol, &cam, levels[l], 0, NULL, &c, &res, NULL),
                         HAZE_OK);
        assert_true(res.calibrated && res.met && res.trials >= 3);
        assert_int_equal(haze_probe_pixels(640, 426), 640 * 426 / 64);
        assert_true(res.probe_width * res.probe_height <= 640 * 426 / 64);
        assert_true(res.predicted_error <= HAZE_BUDGET_MARGIN * levels[l]);
        haze_budget_result_free(&res);
        /* Measured on the whole image (a probe of all its pixels). */
        const haze_camera full = box_camera(240, 160);
        haze_probe_image p;
        assert_int_equal(haze_probe_image_init(&p, &vol, &full, 240 * 160, &c, NULL, NULL),
                         HAZE_OK);
        haze_probe_result chosen, exact;
        assert_int_equal(haze_probe_image_measure(&p, &c, &chosen, NULL), HAZE_OK);
        const haze_config ce = config(HAZE_ESTIMATOR_EXACT, 1.0);
        assert_int_equal(haze_probe_image_measure(&p, &ce, &exact, NULL), HAZE_OK);
        if (!(chosen.error <= levels[l]))
            fail_msg("%s: error %g over the budget %g", res.chosen, chosen.error, levels[l]);
        assert_true(chosen.work <= exact.work);
        haze_probe_image_destroy(&p);
    }
    haze_tree_destroy(t);
}

/* Pinned options stay: a pinned estimator and step leave nothing to choose (no probe), a pinned
 * estimator alone leaves the step to the budget. */
static void pins_are_kept(void **state)
{
    (void)state;
    haze_tree *t = box_tree();
    const haze_volume vol = fields_volume(t, HAZE_MODEL_EMISSION_ABSORPTION, SIGMA);
    const haze_camera cam = box_camera(96, 64);
    haze_config c = config(HAZE_ESTIMATOR_MARCH, 0.3);
    haze_budget_result res;
    assert_int_equal(haze_budget_choose(&vol, &cam, HAZE_BUDGET_DRAFT,
                                        HAZE_PIN_ESTIMATOR | HAZE_PIN_STEP, NULL, &c, &res, NULL),
                     HAZE_OK);
    assert_false(res.calibrated);
    assert_true(c.render.integrate.estimator == HAZE_ESTIMATOR_MARCH);
    assert_close(c.render.integrate.step_voxels, 0.3, 0.0);
    assert_string_equal(res.chosen, "march step 0.3");
    c = config(HAZE_ESTIMATOR_MARCH, 0.3);
    assert_int_equal(
        haze_budget_choose(&vol, &cam, HAZE_BUDGET_DRAFT, HAZE_PIN_ESTIMATOR, NULL, &c, &res, NULL),
        HAZE_OK);
    assert_true(res.calibrated);
    assert_true(c.render.integrate.estimator == HAZE_ESTIMATOR_MARCH);
    assert_true(c.render.integrate.step_voxels > 0.3); /* draft: coarser than asked */
    c = config(HAZE_ESTIMATOR_EXACT, 0.3);
    assert_int_equal(
        haze_budget_choose(&vol, &cam, HAZE_BUDGET_FINAL, HAZE_PIN_ESTIMATOR, NULL, &c, &res, NULL),
        HAZE_OK);
    assert_true(c.render.integrate.estimator == HAZE_ESTIMATOR_EXACT);
    assert_false(res.calibrated); /* exact unlit has no knob */
    haze_tree_destroy(t);
}

static void quality_names(void **state)
{
    (void)state;
    double e = -1.0;
    assert_true(haze_quality_parse("draft", &e) && e == HAZE_BUDGET_DRAFT);
    assert_true(haze_quality_parse("preview", &e) && e == HAZE_BUDGET_PREVIEW);
    assert_true(haze_quality_parse("final", &e) && e == HAZE_BUDGET_FINAL);
    assert_true(haze_quality_parse("fixed", &e) && e == 0.0);
    assert_false(haze_quality_parse("best", &e));
    assert_false(haze_quality_parse(NULL, &e));
    assert_string_equal(haze_quality_name(HAZE_BUDGET_FINAL), "final");
    assert_null(haze_quality_name(1e-3));
    haze_tree *t = box_tree();
    const haze_volume vol = fields_volume(t, HAZE_MODEL_EMISSION_ABSORPTION, SIGMA);
    const haze_camera cam = box_camera(8, 8);
    haze_config c = config(HAZE_ESTIMATOR_MARCH, 0.5);
    haze_budget_result res;
    haze_error err;
    assert_int_equal(haze_budget_choose(&vol, &cam, 0.0, 0, NULL, &c, &res, &err),
                     HAZE_ERR_INVALID_ARG);
    assert_non_null(strstr(err.message, "budget"));
    haze_tree_destroy(t);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(box_ranks_by_error),
        cmocka_unit_test(budget_meets_its_error),
        cmocka_unit_test(pins_are_kept),
        cmocka_unit_test(quality_names),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
