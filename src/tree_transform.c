/* The index-to-world transform of a tree: set on the builder, or composed with a placement. */
#include "tree_build.h"

/* Inverse of an affine map (row-major, column vectors); fails when it is not affine or singular. */
static haze_status invert_affine(const double m[4][4], double inv[4][4], haze_error *err)
{
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c)
            if (!isfinite(m[r][c]))
                return haze_fail(err, HAZE_ERR_INVALID_ARG, "transform has a non-finite entry");
    if (m[3][0] != 0.0 || m[3][1] != 0.0 || m[3][2] != 0.0 || m[3][3] != 1.0)
        return haze_fail(err, HAZE_ERR_UNSUPPORTED, "transform is not affine");
    /* Inverse of the 3x3 part by cofactors; the translation follows. */
    const double a = m[0][0], bb = m[0][1], c = m[0][2];
    const double d = m[1][0], e = m[1][1], f = m[1][2];
    const double g = m[2][0], h = m[2][1], k = m[2][2];
    const double co[3][3] = {{e * k - f * h, c * h - bb * k, bb * f - c * e},
                             {f * g - d * k, a * k - c * g, c * d - a * f},
                             {d * h - e * g, bb * g - a * h, a * e - bb * d}};
    const double det = a * co[0][0] + bb * co[1][0] + c * co[2][0];
    double scale = 0.0;
    for (int r = 0; r < 3; ++r)
        for (int col = 0; col < 3; ++col)
            scale = fmax(scale, fabs(m[r][col]));
    if (!(fabs(det) > 1e-300) || fabs(det) < 1e-12 * scale * scale * scale)
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "transform is singular (determinant %g)", det);
    for (int r = 0; r < 3; ++r) {
        for (int col = 0; col < 3; ++col)
            inv[r][col] = co[r][col] / det;
        inv[r][3] = -(inv[r][0] * m[0][3] + inv[r][1] * m[1][3] + inv[r][2] * m[2][3]);
    }
    inv[3][0] = inv[3][1] = inv[3][2] = 0.0;
    inv[3][3] = 1.0;
    return HAZE_OK;
}

haze_status haze_tree_builder_set_transform(haze_tree_builder *b, const double m[4][4],
                                            haze_error *err)
{
    double inv[4][4];
    const haze_status s = invert_affine(m, inv, err);
    if (s != HAZE_OK)
        return s;
    memcpy(b->index_to_world, m, sizeof b->index_to_world);
    memcpy(b->world_to_index, inv, sizeof b->world_to_index);
    return HAZE_OK;
}

haze_status haze_tree_place(haze_tree *tree, const double placement[4][4], haze_error *err)
{
    double m[4][4], inv[4][4];
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c)
            m[r][c] = placement[r][0] * tree->index_to_world[0][c] +
                      placement[r][1] * tree->index_to_world[1][c] +
                      placement[r][2] * tree->index_to_world[2][c] +
                      placement[r][3] * tree->index_to_world[3][c];
    const haze_status s = invert_affine((const double(*)[4])m, inv, err);
    if (s != HAZE_OK)
        return s;
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) {
            tree->index_to_world[r][c] = m[r][c];
            tree->world_to_index[r][c] = inv[r][c];
        }
    return HAZE_OK;
}
