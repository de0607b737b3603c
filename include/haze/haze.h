/* haze/haze.h: the whole public C API in one include (umbrella only: no declarations here).
 * Every header in include/haze/ is public and listed here (the api test checks it); private
 * headers live beside their sources in src/. */
#ifndef HAZE_HAZE_H
#define HAZE_HAZE_H

#include "haze/aov.h"
#include "haze/blackbody.h"
#include "haze/budget.h"
#include "haze/camera.h"
#include "haze/deep.h"
#include "haze/exr.h"
#include "haze/exr_deep.h"
#include "haze/hdda.h"
#include "haze/illustration.h"
#include "haze/image.h"
#include "haze/integrator.h"
#include "haze/keyframes.h"
#include "haze/light.h"
#include "haze/light_cache.h"
#include "haze/material.h"
#include "haze/motion.h"
#include "haze/output.h"
#include "haze/parallel.h"
#include "haze/probe.h"
#include "haze/ranges.h"
#include "haze/render.h"
#include "haze/sample_kernels.h"
#include "haze/sampler.h"
#include "haze/scene.h"
#include "haze/shadow_extent.h"
#include "haze/slabs.h"
#include "haze/status.h"
#include "haze/surface.h"
#include "haze/surface_bound.h"
#include "haze/surface_index.h"
#include "haze/transfer.h"
#include "haze/tree.h"
#include "haze/version.h" /* generated from version.h.in */
#include "haze/work_estimate.h"

#endif
