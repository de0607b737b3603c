/* haze/haze.h: the whole public C API in one include (umbrella only: no declarations here). */
#ifndef HAZE_HAZE_H
#define HAZE_HAZE_H

#include "haze/blackbody.h"
#include "haze/camera.h"
#include "haze/hdda.h"
#include "haze/image.h"
#include "haze/integrator.h"
#include "haze/material.h"
#include "haze/parallel.h"
#include "haze/render.h"
#include "haze/sampler.h"
#include "haze/scene.h"
#include "haze/status.h"
#include "haze/transfer.h"
#include "haze/tree.h"

#endif
