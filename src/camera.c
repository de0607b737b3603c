/* Cameras: validating a description, making rays, and framing a bounding box. */
#include "haze/camera.h"
#include "enum_names.h"

#include <math.h>
#include <stddef.h>
#include <string.h>

#define PI 3.14159265358979323846

/* Below this sine of the angle between up and the view direction the roll is set by rounding
 * noise; the basis error grows like DBL_EPSILON / sine, so 1e-6 still leaves 1e-10 accuracy. */
#define MIN_UP_SINE 1e-6

/* ---- Small vector helpers ---------------------------------------------------------------- */

static double dot3(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static void sub3(const double a[3], const double b[3], double out[3])
{
    out[0] = a[0] - b[0];
    out[1] = a[1] - b[1];
    out[2] = a[2] - b[2];
}

static void cross3(const double a[3], const double b[3], double out[3])
{
    const double x = a[1] * b[2] - a[2] * b[1];
    const double y = a[2] * b[0] - a[0] * b[2];
    const double z = a[0] * b[1] - a[1] * b[0];
    out[0] = x;
    out[1] = y;
    out[2] = z;
}

static bool finite3(const double v[3])
{
    return isfinite(v[0]) && isfinite(v[1]) && isfinite(v[2]);
}

/* Largest |component| of v. */
static double max_abs3(const double v[3])
{
    return fmax(fabs(v[0]), fmax(fabs(v[1]), fabs(v[2])));
}

/* Length of v; the squares are taken after scaling by the largest component, so they neither
 * overflow nor underflow. */
static double length3(const double v[3])
{
    const double m = max_abs3(v);
    if (!(m > 0.0) || !isfinite(m))
        return m;
    const double x = v[0] / m, y = v[1] / m, z = v[2] / m;
    return m * sqrt(x * x + y * y + z * z);
}

/* out = v / |v| and returns |v|, for any finite nonzero v (even when |v| itself overflows). A zero
 * or non-finite v returns 0 or non-finite and leaves out untouched. */
static double normalize3(const double v[3], double out[3])
{
    const double m = max_abs3(v);
    if (!(m > 0.0) || !isfinite(m))
        return m;
    const double x = v[0] / m, y = v[1] / m, z = v[2] / m;
    const double s = sqrt(x * x + y * y + z * z); /* in [1, sqrt(3)] */
    out[0] = x / s;
    out[1] = y / s;
    out[2] = z / s;
    return m * s;
}

/* ---- Validation shared by init and frame_bbox ---------------------------------------------- */

static haze_status check_size(const haze_camera_desc *desc, haze_error *err)
{
    if (desc->width <= 0 || desc->height <= 0)
        return haze_fail(err, HAZE_ERR_INVALID_ARG,
                         "camera: width and height must be positive (got %dx%d)", desc->width,
                         desc->height);
    return HAZE_OK;
}

/* Half extents of the image on the plane 1 unit in front of the eye, from the fov or the lens. */
static haze_status perspective_extent(const haze_camera_desc *desc, double *half_x, double *half_y,
                                      haze_error *err)
{
    const double aspect = (double)desc->width / (double)desc->height;
    const double focal = desc->focal_mm, aperture = desc->aperture_mm;
    if (!isfinite(focal) || focal < 0.0)
        return haze_fail(err, HAZE_ERR_INVALID_ARG,
                         "camera: focal length %g mm must be positive (or 0 to use the fov)",
                         focal);
    if (focal > 0.0) {
        /* OpenVDB's PerspectiveCamera: aperture is the film width, tan(fov_x/2) = a / 2f. */
        if (!isfinite(aperture) || aperture < 0.0)
            return haze_fail(err, HAZE_ERR_INVALID_ARG,
                             "camera: aperture %g mm must be positive (or 0 for the default %g)",
                             aperture, HAZE_CAMERA_DEFAULT_APERTURE_MM);
        const double a = aperture > 0.0 ? aperture : HAZE_CAMERA_DEFAULT_APERTURE_MM;
        *half_x = a / (2.0 * focal);
        *half_y = *half_x / aspect;
    } else {
        const double fov = desc->fov_y_deg;
        if (!(fov > 0.0 && fov < 180.0)) /* also rejects NaN */
            return haze_fail(err, HAZE_ERR_INVALID_ARG,
                             "camera: fov %g is outside (0, 180) degrees", fov);
        *half_y = tan(fov * (PI / 360.0));
        *half_x = *half_y * aspect;
    }
    if (!(*half_x > 0.0 && *half_y > 0.0 && isfinite(*half_x) && isfinite(*half_y)))
        return haze_fail(err, HAZE_ERR_INVALID_ARG,
                         "camera: focal length %g mm and aperture %g mm give no usable fov", focal,
                         aperture);
    return HAZE_OK;
}

static haze_status check_up(const double up[3], double up_unit[3], haze_error *err)
{
    if (!finite3(up))
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "camera: up has a non-finite coordinate");
    if (normalize3(up, up_unit) == 0.0)
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "camera: up is a zero vector");
    return HAZE_OK;
}

/* ---- Init ---------------------------------------------------------------------------------- */

haze_status haze_camera_init(haze_camera *cam, const haze_camera_desc *desc, haze_error *err)
{
    if (cam == NULL || desc == NULL)
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "camera: NULL camera or description");
    haze_camera c = {0};
    haze_status s;

    /* Image size and projection. */
    if ((s = check_size(desc, err)) != HAZE_OK)
        return s;
    c.projection = desc->projection;
    c.width = desc->width;
    c.height = desc->height;
    if (desc->projection == HAZE_PROJECTION_PERSPECTIVE) {
        if ((s = perspective_extent(desc, &c.half_x, &c.half_y, err)) != HAZE_OK)
            return s;
        c.fov_x_deg = atan(c.half_x) * (360.0 / PI);
        /* Keep a given fov exactly rather than round-tripping it through tan and atan. */
        c.fov_y_deg = desc->focal_mm > 0.0 ? atan(c.half_y) * (360.0 / PI) : desc->fov_y_deg;
    } else if (desc->projection == HAZE_PROJECTION_ORTHOGRAPHIC) {
        const double w = desc->ortho_width;
        if (!(w > 0.0 && isfinite(w)))
            return haze_fail(err, HAZE_ERR_INVALID_ARG,
                             "camera: ortho width must be positive (got %g)", w);
        c.half_x = 0.5 * w;
        c.half_y = 0.5 * w * ((double)desc->height / (double)desc->width);
    } else {
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "camera: unknown projection %d",
                         (int)desc->projection);
    }

    /* View frame. */
    if (!finite3(desc->eye))
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "camera: eye has a non-finite coordinate");
    if (!finite3(desc->lookat))
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "camera: lookat has a non-finite coordinate");
    double up_unit[3] = {0.0, 0.0, 0.0};
    if ((s = check_up(desc->up, up_unit, err)) != HAZE_OK)
        return s;
    double view[3];
    sub3(desc->lookat, desc->eye, view);
    if (view[0] == 0.0 && view[1] == 0.0 && view[2] == 0.0)
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "camera: eye equals lookat");
    if (!finite3(view))
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "camera: eye and lookat are too far apart");
    c.lookat_distance = normalize3(view, c.forward);
    if (!isfinite(c.lookat_distance))
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "camera: eye and lookat are too far apart");
    double side[3];
    cross3(c.forward, up_unit, side);
    if (normalize3(side, c.right) < MIN_UP_SINE)
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "camera: up is parallel to the view direction");
    cross3(c.right, c.forward, c.up);
    for (int a = 0; a < 3; ++a)
        c.eye[a] = desc->eye[a];

    /* Clipping planes. */
    const double near = desc->near_depth, far = desc->far_depth;
    if (!(near >= 0.0 && isfinite(near)))
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "camera: near depth %g must be >= 0", near);
    if (!(far >= 0.0) || (far > 0.0 && !(far > near)))
        return haze_fail(err, HAZE_ERR_INVALID_ARG,
                         "camera: far depth %g must be beyond the near depth %g (or 0: none)", far,
                         near);
    c.near_depth = near;
    c.far_depth = far > 0.0 ? far : HUGE_VAL;

    *cam = c;
    return HAZE_OK;
}

/* ---- Rays and projection ------------------------------------------------------------------- */

void haze_camera_ray(const haze_camera *cam, double px, double py, haze_ray *out)
{
    /* Screen coordinates in [-1, 1], +y up. Written as 2p/n - 1 (not p * (2/n) - 1) so the image
     * center gives exactly 0 and the center ray is exactly forward. */
    const double u = (2.0 * px / (double)cam->width - 1.0) * cam->half_x;
    const double v = (1.0 - 2.0 * py / (double)cam->height) * cam->half_y;
    if (cam->projection == HAZE_PROJECTION_ORTHOGRAPHIC) {
        for (int a = 0; a < 3; ++a) {
            out->origin[a] = cam->eye[a] + u * cam->right[a] + v * cam->up[a];
            out->dir[a] = cam->forward[a];
        }
        return;
    }
    double d[3];
    for (int a = 0; a < 3; ++a) {
        out->origin[a] = cam->eye[a];
        d[a] = cam->forward[a] + u * cam->right[a] + v * cam->up[a];
    }
    normalize3(d, out->dir);
}

void haze_camera_ray_range(const haze_camera *cam, const haze_ray *ray, double *t0, double *t1)
{
    /* Depth grows along a ray by the cosine of its angle to forward (1 when orthographic). */
    const double cos_fwd =
        cam->projection == HAZE_PROJECTION_ORTHOGRAPHIC ? 1.0 : dot3(ray->dir, cam->forward);
    *t0 = cam->near_depth > 0.0 ? cam->near_depth / cos_fwd : 0.0;
    *t1 = cam->far_depth < HUGE_VAL ? cam->far_depth / cos_fwd : HUGE_VAL;
}

bool haze_camera_project(const haze_camera *cam, const double p_world[3], double *px, double *py)
{
    double rel[3];
    sub3(p_world, cam->eye, rel);
    const double x = dot3(rel, cam->right), y = dot3(rel, cam->up);
    double u, v; /* screen coordinates in [-1, 1] over the image */
    if (cam->projection == HAZE_PROJECTION_ORTHOGRAPHIC) {
        u = x / cam->half_x;
        v = y / cam->half_y;
    } else {
        const double z = dot3(rel, cam->forward);
        if (!(z > 0.0))
            return false;
        u = x / (z * cam->half_x);
        v = y / (z * cam->half_y);
    }
    *px = 0.5 * (u + 1.0) * (double)cam->width;
    *py = 0.5 * (1.0 - v) * (double)cam->height;
    return true;
}

double haze_camera_depth(const haze_camera *cam, const double p_world[3])
{
    double rel[3];
    sub3(p_world, cam->eye, rel);
    return dot3(rel, cam->forward);
}

/* ---- OpenEXR header values ----------------------------------------------------------------- */

void haze_camera_world_to_camera(const haze_camera *cam, float m44[16])
{
    /* Column j of the 3x3 part is camera axis j in world space (x right, y up, z = -forward);
     * the last row moves the eye to the origin. Computed in double, rounded once to float. */
    const double *axis[2] = {cam->right, cam->up};
    for (int i = 0; i < 3; ++i) {
        m44[i * 4 + 0] = (float)axis[0][i];
        m44[i * 4 + 1] = (float)axis[1][i];
        m44[i * 4 + 2] = (float)cam->forward[i];
        m44[i * 4 + 3] = 0.0f;
    }
    m44[12] = (float)-dot3(cam->eye, cam->right);
    m44[13] = (float)-dot3(cam->eye, cam->up);
    m44[14] = (float)-dot3(cam->eye, cam->forward);
    m44[15] = 1.0f;
}

void haze_camera_screen_window(const haze_camera *cam, float center[2], float *width)
{
    /* Perspective: half_x is tan(fov_x/2) on the z = 1 plane. Orthographic: screen space is
     * camera x, y, so the window is the frame itself (half_x = ortho_width/2). */
    center[0] = 0.0f;
    center[1] = 0.0f;
    *width = (float)(2.0 * cam->half_x);
}

double haze_camera_fov_y_deg(const haze_camera *cam)
{
    return cam->fov_y_deg;
}

/* ---- Framing a bounding box ---------------------------------------------------------------- */

/* 0 when every coordinate is set, 1 when all three are HAZE_CAMERA_AUTO, -1 when only some are. */
static int auto3(const double v[3])
{
    const int n = isnan(v[0]) + isnan(v[1]) + isnan(v[2]);
    return n == 0 ? 0 : (n == 3 ? 1 : -1);
}

haze_status haze_camera_frame_bbox(haze_camera_desc *desc, const double bbox_min[3],
                                   const double bbox_max[3], haze_error *err)
{
    if (desc == NULL || bbox_min == NULL || bbox_max == NULL)
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "camera: NULL description or box");
    haze_camera_desc d = *desc;
    haze_status s;
    static const char axis_name[3] = {'x', 'y', 'z'};

    /* The box: center and bounding-sphere radius, halved before subtracting so huge boxes do not
     * overflow. */
    if (!finite3(bbox_min) || !finite3(bbox_max))
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "camera: bbox has a non-finite coordinate");
    double center[3], half[3];
    for (int a = 0; a < 3; ++a) {
        if (bbox_min[a] > bbox_max[a])
            return haze_fail(err, HAZE_ERR_INVALID_ARG,
                             "camera: bbox is empty (min %g > max %g in %c)", bbox_min[a],
                             bbox_max[a], axis_name[a]);
        center[a] = 0.5 * bbox_min[a] + 0.5 * bbox_max[a];
        half[a] = 0.5 * bbox_max[a] - 0.5 * bbox_min[a];
    }
    double radius = length3(half);
    /* A point box: pick a radius the eye offset can still resolve next to the center. */
    const double floor_radius = 1e-9 * fmax(1.0, length3(center));
    radius = fmax(radius, floor_radius);

    /* What to fill. */
    const int eye_auto = auto3(d.eye), lookat_auto = auto3(d.lookat);
    if (eye_auto < 0)
        return haze_fail(err, HAZE_ERR_INVALID_ARG,
                         "camera: eye has a NaN coordinate (set all three to auto to place it)");
    if (lookat_auto < 0)
        return haze_fail(err, HAZE_ERR_INVALID_ARG,
                         "camera: lookat has a NaN coordinate (set all three to auto to place it)");
    if ((s = check_size(&d, err)) != HAZE_OK)
        return s;
    double up_unit[3] = {0.0, 0.0, 0.0};
    if ((s = check_up(d.up, up_unit, err)) != HAZE_OK)
        return s;

    /* Lookat: the box center. A lookat given elsewhere grows the sphere to stay centered on it. */
    if (lookat_auto) {
        for (int a = 0; a < 3; ++a)
            d.lookat[a] = center[a];
    } else {
        double off[3];
        sub3(center, d.lookat, off);
        radius += length3(off);
    }
    radius *= HAZE_CAMERA_FRAME_MARGIN;
    if (!isfinite(radius))
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "camera: bbox is too large to frame");

    /* Orthographic frame width: the sphere's disc must fit the height as well as the width. */
    if (isnan(d.ortho_width)) {
        d.ortho_width = 2.0 * radius * fmax(1.0, (double)d.width / (double)d.height);
        if (!isfinite(d.ortho_width))
            return haze_fail(err, HAZE_ERR_INVALID_ARG, "camera: bbox is too large to frame");
    }

    /* Eye: along a fixed direction, far enough for the sphere to fit the narrower fov. */
    if (eye_auto) {
        static const double dirs[3][3] = {{0.6, 0.45, 1.0}, {1.0, 0.6, 0.45}, {0.45, 1.0, 0.6}};
        double dir[3] = {0.0, 0.0, 0.0};
        for (int k = 0; k < 3; ++k) {
            double side[3];
            normalize3(dirs[k], dir);
            cross3(dir, up_unit, side);
            if (length3(side) > 0.2) /* more than ~11.5 degrees from up */
                break;
        }
        double dist = 2.0 * radius;
        if (d.projection == HAZE_PROJECTION_PERSPECTIVE) {
            double half_x = 0.0, half_y = 0.0;
            if ((s = perspective_extent(&d, &half_x, &half_y, err)) != HAZE_OK)
                return s;
            dist = radius / sin(atan(fmin(half_x, half_y)));
        }
        for (int a = 0; a < 3; ++a)
            d.eye[a] = d.lookat[a] + dist * dir[a];
        if (!finite3(d.eye))
            return haze_fail(err, HAZE_ERR_INVALID_ARG, "camera: bbox is too large to frame");
    }

    /* The filled description must make a camera; report its error if not. */
    haze_camera cam;
    if ((s = haze_camera_init(&cam, &d, err)) != HAZE_OK)
        return s;
    *desc = d;
    return HAZE_OK;
}

static const char *const projection_names[] = {"perspective", "orthographic"};

int haze_projection_parse(const char *name)
{
    return haze_enum_parse(projection_names, HAZE_ENUM_COUNT(projection_names), name);
}

const char *haze_projection_name(haze_projection v)
{
    return haze_enum_name(projection_names, HAZE_ENUM_COUNT(projection_names), (int)v);
}
