/* haze/ranges.h: the sane range of every knob whose size sets the work of a render. The scene
 * parser and the command line refuse values outside them with one line naming the key or flag and
 * the range (docs/ranges.md lists every knob). Past these, a render is either meaningless (a step
 * far below a voxel resolves nothing a voxel holds) or a machine-sized job that the work estimate
 * (work_estimate.h) must be asked about first. Header only: plain constants. */
#ifndef HAZE_RANGES_H
#define HAZE_RANGES_H

/* March steps in voxels: primary (step_voxels), shadow (shadow_step_voxels), opacity correction
 * (opacity_step_voxels) and the exact estimator's lighting step (scatter_step_voxels, where 0 also
 * means "at every quadrature node"). */
#define HAZE_STEP_VOXELS_MIN 1e-3
#define HAZE_STEP_VOXELS_MAX 1e4
#define HAZE_STEP_VOXELS_RANGE "a number of voxels from 0.001 to 10000"

/* Image pixels at most (a side is at most HAZE_IMAGE_MAX_SIDE): 16384 x 16384. */
#define HAZE_IMAGE_MAX_PIXELS 268435456LL

/* Any other number a scene or flag gives (positions, sizes, intensities, extinctions): finite and
 * at most this in magnitude, so products with densities and distances stay within float. */
#define HAZE_NUMBER_MAX 1e30
#define HAZE_NUMBER_RANGE "a number of magnitude at most 1e30"

#endif
