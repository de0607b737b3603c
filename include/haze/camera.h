/* haze/camera.h: the pinhole and orthographic cameras that turn pixels into world-space rays.
 *
 * Frame. forward = normalize(lookat - eye), right = normalize(cross(forward, up)), true up =
 * cross(right, forward). (right, true up, -forward) is a right-handed orthonormal basis: camera
 * space has +X right, +Y up and looks down -Z, like OpenVDB's BaseCamera.
 *
 * Pixels. px, py are continuous pixel coordinates from the top-left corner of the image: pixel
 * (x, y) covers [x, x+1) x [y, y+1) and its center is (x+0.5, y+0.5). Row 0 is the TOP row, so a
 * smaller py sees more of +true up. The image center is (width/2, height/2). Pixels are square.
 *
 * Perspective: every ray starts at the eye. The ray through the image center is forward; the ray
 * through (width/2, 0) makes the angle fov_y/2 with forward, and the horizontal half-angle is
 * atan(tan(fov_y/2) * width/height). With focal_mm > 0 the lens sets the fov instead, the way
 * OpenVDB's PerspectiveCamera reads -focal and -aperture: aperture_mm is the film WIDTH, so the
 * horizontal fov is 2*atan(aperture_mm / (2*focal_mm)) and the vertical one follows from the
 * aspect.
 *
 * Orthographic: every ray has dir = forward and starts on the plane through the eye perpendicular
 * to forward. The frame is ortho_width world units across the image width and
 * ortho_width*height/width high (OpenVDB's OrthographicCamera frameWidth).
 *
 * Everything is double precision, so an eye 1e5 units from the origin still gives rays accurate to
 * about 1e-15 relative. A camera is plain data, read-only after haze_camera_init: any number of
 * threads may call the functions below on one camera at once. */
#ifndef HAZE_CAMERA_H
#define HAZE_CAMERA_H

#include <math.h>
#include <stdbool.h>

#include "haze/status.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum haze_projection {
    HAZE_PROJECTION_PERSPECTIVE = 0,
    HAZE_PROJECTION_ORTHOGRAPHIC,
} haze_projection;

/* "perspective", "orthographic": the value, or -1 when unknown (or NULL); the name, or
 * "unknown". */
int haze_projection_parse(const char *name);
const char *haze_projection_name(haze_projection p);

/* OpenVDB's default film width (Houdini's default camera), used when focal_mm > 0 and aperture_mm
 * is 0. */
#define HAZE_CAMERA_DEFAULT_APERTURE_MM 41.2136

/* The bounding sphere haze_camera_frame_bbox fits is this much larger than the box's. */
#define HAZE_CAMERA_FRAME_MARGIN 1.05

/* Marks a field of haze_camera_desc that haze_camera_frame_bbox should fill in (NaN). */
#define HAZE_CAMERA_AUTO ((double)NAN)

typedef struct haze_camera_desc {
    haze_projection projection;
    double eye[3], lookat[3], up[3]; /* world space; up need not be perpendicular to the view */
    double fov_y_deg;   /* perspective: vertical fov in (0, 180); used if focal_mm == 0 */
    double focal_mm;    /* perspective: lens focal length; 0 = use fov_y_deg */
    double aperture_mm; /* perspective: film width; 0 = HAZE_CAMERA_DEFAULT_APERTURE_MM */
    double ortho_width; /* orthographic: world units across the image width */
    int width, height;  /* image size in pixels */
    /* Clipping planes, as camera-space depths (vdb_render's -near and -far): a ray's medium is
     * what lies between them. near_depth 0 clips nothing; far_depth 0 means no far plane. */
    double near_depth, far_depth;
} haze_camera_desc;

/* A 40 degree perspective camera at (0,0,5) looking at the origin, 640x360. */
#define HAZE_CAMERA_DESC_DEFAULT                                                                   \
    {                                                                                              \
        HAZE_PROJECTION_PERSPECTIVE, {0, 0, 5}, {0, 0, 0}, {0, 1, 0}, 40.0, 0.0, 0.0, 1.0, 640,    \
            360, 0.0, 0.0,                                                                         \
    }

/* The default with eye, lookat and ortho_width left for haze_camera_frame_bbox to fill. */
#define HAZE_CAMERA_DESC_AUTO                                                                      \
    {                                                                                              \
        HAZE_PROJECTION_PERSPECTIVE, {HAZE_CAMERA_AUTO, HAZE_CAMERA_AUTO, HAZE_CAMERA_AUTO},       \
            {HAZE_CAMERA_AUTO, HAZE_CAMERA_AUTO, HAZE_CAMERA_AUTO}, {0, 1, 0}, 40.0, 0.0, 0.0,     \
            HAZE_CAMERA_AUTO, 640, 360, 0.0, 0.0                                                   \
    }

/* Precomputed by haze_camera_init; read-only afterwards. Caller owns it (no heap memory). */
typedef struct haze_camera {
    haze_projection projection;
    int width, height;
    double eye[3];
    double forward[3];      /* unit, from the eye toward lookat */
    double right[3];        /* unit, normalize(cross(forward, up)) */
    double up[3];           /* unit, cross(right, forward): the true up */
    double lookat_distance; /* |lookat - eye| */
    double half_x, half_y;  /* half the image extent: perspective, on the plane 1 unit in front of
                             * the eye (tan of the half fov); orthographic, in world units */
    double fov_x_deg, fov_y_deg;  /* perspective; 0 for orthographic */
    double near_depth, far_depth; /* clipping depths; far_depth HUGE_VAL when there is none */
} haze_camera;

/* A world-space ray; dir has unit length. */
typedef struct haze_ray {
    double origin[3];
    double dir[3];
} haze_ray;

/* Validates desc and fills cam; on failure returns HAZE_ERR_INVALID_ARG with a one-line message
 * naming the field ("camera: eye equals lookat"). cam is caller-owned; desc is not kept. */
haze_status haze_camera_init(haze_camera *cam, const haze_camera_desc *desc, haze_error *err);

/* The ray through pixel position (px, py) (see the top of this file). Thread-safe; never fails. */
void haze_camera_ray(const haze_camera *cam, double px, double py, haze_ray *out);

/* The part [*t0, *t1] of ray (one of cam's) between the clipping planes: 0 and HUGE_VAL without
 * them. Thread-safe. */
void haze_camera_ray_range(const haze_camera *cam, const haze_ray *ray, double *t0, double *t1);

/* Where p_world lands in the image, as (px, py) in haze_camera_ray's convention (not clipped to
 * the image). Returns false, leaving px and py alone, when p_world is not in front of the eye
 * plane (perspective only). Thread-safe. */
bool haze_camera_project(const haze_camera *cam, const double p_world[3], double *px, double *py);

/* Camera-space depth of p_world: its distance along forward from the plane through the eye
 * (negative behind it). This is z of haze_camera_world_to_camera's result. Thread-safe. */
double haze_camera_depth(const haze_camera *cam, const double p_world[3]);

/* The world-to-camera matrix, row-major for row vectors like Imath's M44f (p_cam = p_world * M,
 * translation in the last row), in OpenEXR's camera space (StandardAttributes: +X right, +Y up,
 * +Z the viewing direction), so the eye maps to the origin and lookat to (0, 0, lookat_distance),
 * and camera z is haze_camera_depth. Caller owns m44. Thread-safe. */
void haze_camera_world_to_camera(const haze_camera *cam, float m44[16]);

/* OpenEXR's screenWindowCenter and screenWindowWidth: the image's extent on the projection plane
 * 1 unit in front of the eye (perspective: center (0, 0), width 2*tan(fov_x/2)), or in world units
 * (orthographic: width ortho_width). Caller owns the outputs. Thread-safe. */
void haze_camera_screen_window(const haze_camera *cam, float center[2], float *width);

/* The vertical fov in effect in degrees, from fov_y_deg or from the lens; 0 for orthographic. */
double haze_camera_fov_y_deg(const haze_camera *cam);

/* Auto framing for `haze render FILE.vdb`: fills in the fields of desc set to HAZE_CAMERA_AUTO (all
 * three coordinates of a vector, or ortho_width) so the box [bbox_min, bbox_max] is in view, and
 * keeps the rest (projection, size, fov or lens, up, and any eye or lookat given).
 *   lookat       the box center.
 *   eye          lookat + d * normalize(0.6, 0.45, 1.0) (right of, above and in front of the box;
 *                another fixed direction if up is within about 11 degrees of that one), at the d
 *                where the bounding sphere, enlarged by HAZE_CAMERA_FRAME_MARGIN, fits the smaller
 *                of the vertical and horizontal fov (orthographic: d is twice that radius).
 *   ortho_width  the sphere fits both the width and the height of the frame (filled for either
 *                projection, so switching to orthographic later still frames the box).
 * When lookat is not the box center, the sphere is grown to stay centered on lookat. An eye that is
 * given is not moved, so a perspective view from it may cut the box. A box of zero size is treated
 * as one of radius 1e-9 * max(1, |center|). Leaves desc unchanged on failure (bad box, or a desc
 * that haze_camera_init would reject once filled). Thread-safe. */
haze_status haze_camera_frame_bbox(haze_camera_desc *desc, const double bbox_min[3],
                                   const double bbox_max[3], haze_error *err);

#ifdef __cplusplus
}
#endif
#endif
