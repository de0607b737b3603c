/* The fuzz targets' bounded render: what haze render does after parsing (load the density, frame
 * the camera, load what the material reads, render), at 8x8 pixels and at most 2 rays per pixel
 * on the calling thread, without writing files. */
#ifndef HAZE_FUZZ_TINY_RENDER_H
#define HAZE_FUZZ_TINY_RENDER_H

#include "haze/scene.h"
#include "render_flags.h"

#define HAZE_FUZZ_RENDER_SIDE 8
#define HAZE_FUZZ_RENDER_MAX_SPP 2

/* Renders scene (its flags already applied) from the density volume at volume_path. Any error
 * status is fine; aborts when a failure has no message or a rendered pixel is not finite. */
void haze_fuzz_tiny_render(const haze_cli_render_args *args, haze_scene *scene,
                           const char *volume_path);

#endif
