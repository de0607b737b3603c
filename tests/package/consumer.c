/* A program built against an installed haze (tests/package/test_install.sh): it includes only the
 * installed headers, builds an 8^3 leaf of density 1, renders it orthographically with the exact
 * estimator and checks every pixel's alpha against the closed form, then loads a .vdb file through
 * the bridge. Prints the header version; exits non-zero on any mismatch. */
#include <haze/haze.h>
#include <haze_bridge.h>

#include <math.h>
#include <stdio.h>
#include <string.h>

static int fail(const char *what, const haze_error *err)
{
    fprintf(stderr, "consumer: %s: %s\n", what, err != NULL ? err->message : "");
    return 1;
}

static haze_tree *unit_leaf(haze_error *err)
{
    haze_tree_builder *b = NULL;
    if (haze_tree_builder_create(0.0f, &b, err) != HAZE_OK)
        return NULL;
    const int32_t origin[3] = {0, 0, 0};
    uint32_t index = 0;
    haze_tree *tree = NULL;
    if (haze_tree_builder_add_leaf(b, origin, &index, err) != HAZE_OK) {
        haze_tree_builder_destroy(b);
        return NULL;
    }
    haze_leaf *leaf = haze_tree_builder_leaf(b, index);
    for (int i = 0; i < HAZE_LEAF_SIZE; ++i)
        leaf->values[i] = 1.0f;
    memset(haze_tree_builder_leaf_mask(b, leaf), 0xff, HAZE_LEAF_MASK_WORDS * 8);
    const double identity[4][4] = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}};
    if (haze_tree_builder_set_transform(b, identity, err) != HAZE_OK) {
        haze_tree_builder_destroy(b);
        return NULL;
    }
    return haze_tree_builder_finish(b, NULL, &tree, err) == HAZE_OK ? tree : NULL;
}

int main(int argc, char **argv)
{
    printf("haze %s (%d.%d.%d)\n", HAZE_VERSION_STRING, HAZE_VERSION_MAJOR, HAZE_VERSION_MINOR,
           HAZE_VERSION_PATCH);
    haze_error err = {0};
    haze_tree *tree = unit_leaf(&err);
    if (tree == NULL)
        return fail("tree", &err);

    /* Looking down -z through the middle of the leaf: the trilinear field is 1 over the voxel
     * centers 0..7 and falls to 0 over one voxel on each side, so every ray's optical depth is
     * sigma * (7 + 1/2 + 1/2). */
    const double sigma = 0.1;
    haze_camera_desc cd = HAZE_CAMERA_DESC_DEFAULT;
    cd.projection = HAZE_PROJECTION_ORTHOGRAPHIC;
    const double eye[3] = {3.5, 3.5, 20.0}, at[3] = {3.5, 3.5, 0.0};
    memcpy(cd.eye, eye, sizeof eye);
    memcpy(cd.lookat, at, sizeof at);
    cd.ortho_width = 4.0;
    cd.width = cd.height = 4;
    haze_camera cam;
    if (haze_camera_init(&cam, &cd, &err) != HAZE_OK)
        return fail("camera", &err);
    haze_volume vol;
    memset(&vol, 0, sizeof vol);
    vol.density = tree;
    const haze_material mat = HAZE_MATERIAL_DEFAULT;
    vol.material = mat;
    vol.material.sigma = sigma;
    haze_render_options opts = HAZE_RENDER_OPTIONS_DEFAULT;
    opts.integrate.estimator = HAZE_ESTIMATOR_EXACT;
    const char *names[] = {"R", "G", "B", "A", "Z"};
    haze_image *img = NULL;
    haze_counters counters;
    if (haze_image_create(4, 4, 5, names, &img, &err) != HAZE_OK ||
        haze_render(&vol, &cam, &opts, NULL, img, &counters, NULL, NULL, &err) != HAZE_OK)
        return fail("render", &err);
    const double want = 1.0 - exp(-sigma * 8.0);
    for (int i = 0; i < 16; ++i)
        if (!(fabs((double)img->channels[3][i] - want) < 1e-4)) {
            fprintf(stderr, "consumer: pixel %d: alpha %.6f, want %.6f\n", i,
                    (double)img->channels[3][i], want);
            return 1;
        }
    printf("alpha %.6f (want %.6f)\n", (double)img->channels[3][0], want);
    haze_image_destroy(img);
    haze_tree_destroy(tree);

    if (argc > 1) { /* the bridge: OpenVDB behind the C API */
        haze_tree *loaded = NULL;
        if (haze_vdb_load(argv[1], NULL, NULL, &loaded, NULL, &err) != HAZE_OK)
            return fail("load", &err);
        printf("%s: %llu active voxels\n", argv[1], (unsigned long long)loaded->active_voxel_count);
        if (loaded->active_voxel_count == 0)
            return 1;
        haze_tree_destroy(loaded);
    }
    return 0;
}
