cmake_minimum_required(VERSION 3.18)
project(haze VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_CXX_STANDARD 17) # OpenVDB 10
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(HAZE_WERROR "Warnings are errors (CI)" OFF)
# Test volumes and real files from public projects, beside the checkout; tests that need them skip
# when the folder is absent.
set(HAZE_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Shared test volumes (skipped when absent)")
set(HAZE_SANITIZE "" CACHE STRING "Sanitizers, e.g. address,undefined or thread")

# ---- Dependencies (Debian packages) --------------------------------------------------------
# FindOpenVDB.cmake ships with libopenvdb-dev in its own cmake folder; HAZE_OPENVDB_MODULE_DIR
# points elsewhere for another install.
set(HAZE_OPENVDB_MODULE_DIR "/usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/OpenVDB" CACHE PATH
    "Folder holding FindOpenVDB.cmake")
list(APPEND CMAKE_MODULE_PATH "${HAZE_OPENVDB_MODULE_DIR}" "/usr/lib/cmake/OpenVDB"
     "/usr/local/lib/cmake/OpenVDB")
find_package(TBB CONFIG REQUIRED)
find_package(OpenVDB REQUIRED)
find_package(OpenEXR CONFIG REQUIRED)
find_package(cJSON CONFIG REQUIRED)
find_package(PNG REQUIRED)
# Tests (and cmocka) only with BUILD_TESTING (on by default; -DBUILD_TESTING=OFF to package).
include(CTest)
if(BUILD_TESTING)
  find_library(CMOCKA_LIBRARY cmocka REQUIRED)
  find_path(CMOCKA_INCLUDE_DIR cmocka.h REQUIRED)
endif()

if(HAZE_SANITIZE)
  add_compile_options(-fsanitize=${HAZE_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer)
  # oneTBB's concurrent_hash_map (inside OpenVDB's accessor registry) downcasts a sentinel pointer
  # (0x3) on purpose; UBSan's alignment check flags it. Only C++ code instantiates it, so the C core
  # keeps the full check.
  if(HAZE_SANITIZE MATCHES "undefined")
    add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-fno-sanitize=alignment>)
  endif()
  add_link_options(-fsanitize=${HAZE_SANITIZE})
  add_compile_definitions(HAZE_ASSERTS=1)
endif()

set(HAZE_C_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wstrict-prototypes -Wmissing-prototypes
    -Wdouble-promotion -Wvla $<$<BOOL:${HAZE_WERROR}>:-Werror>)
set(HAZE_CXX_WARNINGS -Wall -Wextra -Wshadow $<$<BOOL:${HAZE_WERROR}>:-Werror>)

# ---- C core ------------------------------------------------------------------------------
# Every source is listed: a deleted or renamed file breaks the build.
add_library(haze_core STATIC
  # support
  src/status.c
  src/parallel.c
  # the tree and its traversal
  src/tree.c
  src/tree_build.c
  src/tree_finish.c
  src/tree_masks.c # leaves' active masks, shared
  src/tree_neighbors.c
  src/tree_fields.c
  src/tree_uniform.c
  src/tree_transform.c
  src/sampler.c
  src/hdda.c
  src/surface.c # isosurface hits (level sets as surfaces)
  src/surface_cubic.c # level sets as surfaces: the cubic in a cell
  src/surface_index.c # level sets as surfaces: blocks classified per isovalue
  src/surface_grid.c # level sets as surfaces: the block grid's distances
  src/surface_bound.c # level sets as surfaces: per pixel, where the walks start
  src/shadow_extent.c
  src/light_cache.c
  src/light_cache_lookup.c # light cache: lookups and exact segments
  src/light_cache_sweep.c  # light cache: the sweeps along the light
  # what is seen: camera, lights, materials
  src/camera.c
  src/light.c
  src/material.c
  src/illustration.c # illustration effects: their definitions
  src/blackbody.c
  src/transfer.c
  src/keyframes.c
  # the integrator and its estimators
  src/integrator/options.c
  src/integrator/sample.c
  src/integrator/lights.c
  src/integrator/illustrate.c # illustration effects on the ray's samples
  src/integrator/medium.c
  src/integrator/composite.c
  src/integrator/spans.c
  src/integrator/march.c
  src/integrator/exact.c
  src/integrator/exact_tau.c # exact shadow optical depth, one tight cell loop
  src/integrator/reference.c
  src/integrator/ratio.c
  src/integrator/integrate.c
  src/integrator/surface_shade.c # level sets as surfaces
  # rendering, images, scenes
  src/render.c
  src/work_estimate.c # the work estimate, before a render
  src/image.c
  src/output.c
  src/exr_stream.c
  src/exr_write.c
  src/exr_read.c
  src/exr_options.c
  src/scene/json.c
  src/scene/volume.c
  src/scene/material.c
  src/scene/illustration.c # illustration effects: the scene's block
  src/scene/lights.c
  src/scene/surface.c # level sets as surfaces
  src/scene/render.c
  src/scene/output.c
  src/scene/load.c
  # error budget: probes, the budget's choice, its scene keys
  src/probe.c
  src/budget.c
  src/scene/budget.c
  src/scene/animation.c
  # AOV layers and deep output
  src/aov.c
  src/render_aov.c
  src/render_coverage.c # the pixels a render traces
  src/render_deep.c # deep output of a render, with its AOV layers
  src/deep.c
  src/deep_build.c # deep samples from a ray's stretches, with AOV values
  src/exr_deep.c
  src/exr_deep_read.c
  src/integrator/deep_record.c
  # motion blur from a velocity grid
  src/motion.c
  src/motion_blocks.c
  src/integrator/blur.c
  src/sample_kernels.c # batched density samples, AVX2 chosen at run time
)
target_include_directories(haze_core PUBLIC ${PROJECT_SOURCE_DIR}/include
                           PRIVATE ${PROJECT_SOURCE_DIR}/src) # private headers, e.g. splitmix64.h
target_compile_options(haze_core PRIVATE ${HAZE_C_WARNINGS})
target_link_libraries(haze_core PUBLIC m PRIVATE OpenEXR::OpenEXRCore PNG::PNG cjson)
# Batched density samples: the AVX2 kernel is compiled for AVX2 alone (no FMA, so that it rounds as
# the scalar kernel does) and only called on CPUs that have it, so the library runs on any x86-64.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  target_sources(haze_core PRIVATE src/sample_kernels_avx2.c)
  set_source_files_properties(src/sample_kernels_avx2.c PROPERTIES COMPILE_OPTIONS "-mavx2;-mno-fma")
  # A source property, so that libhaze.so's copy of the sources gets it too.
  set_source_files_properties(src/sample_kernels.c PROPERTIES COMPILE_DEFINITIONS HAZE_HAVE_AVX2_KERNELS)
endif()

# ---- C++ bridge: OpenVDB and TBB behind a C ABI ---------------------------------------------
add_library(haze_bridge STATIC
  bridge/parallel.cpp
  bridge/vdb_load.cpp
  bridge/vdb_grid_stream.cpp # a grid read from its file a window at a time
  bridge/vdb_names.cpp
  bridge/vdb_validate.cpp
  bridge/vdb_validate_voxels.cpp
  bridge/vdb_convert.cpp
  bridge/vdb_fog.cpp # a level set's interior as fog
  bridge/vdb_prefetch.cpp # sequences: the next frame's load beside this frame's render
)
target_include_directories(haze_bridge PUBLIC ${PROJECT_SOURCE_DIR}/bridge)
target_compile_options(haze_bridge PRIVATE ${HAZE_CXX_WARNINGS})
target_link_libraries(haze_bridge PUBLIC haze_core PRIVATE OpenVDB::openvdb TBB::tbb)

# ---- The haze command ---------------------------------------------------------------------
add_executable(haze
  src/cli/main.c
  src/cli/args.c
  src/cli/options.c
  src/cli/look.c
  src/cli/look_measure.c
  src/cli/vdb_render_flags.c
  src/cli/cmd_info.c
  src/cli/cmd_render.c
  src/cli/render_flags.c
  # render_flags.c's scene flags by concept, their shared readers, the usage text
  src/cli/camera_flags.c
  src/cli/sampling_flags.c
  src/cli/output_flags.c
  src/cli/material_flags.c
  src/cli/flag_values.c
  src/cli/render_usage.c
  src/cli/render_load.c
  src/cli/render_surface.c # level sets as surfaces
  src/cli/render_motion.c # motion blur: velocity, shutter, moving camera
  src/cli/render_output.c
  src/cli/output_set.c
  src/cli/signals.c
  src/cli/cmd_compare.c
  # error budget: the render's choice and haze error-report
  src/cli/render_budget.c
  src/cli/cmd_error_report.c
  src/cli/plot.c
  src/cli/compare_report.c
  src/cli/compare_window.c
  src/cli/frames.c
  src/cli/render_sequence.c
  src/cli/render_prefetch.c # sequences: the next frame loads while this one renders
  src/cli/parallel_time.c # --stats: the CPU time inside parallel-fors (serial phases)
  src/cli/cmd_farm.c
  src/cli/farm_script.c
  src/cli/render_layers.c # AOV layers and deep output
  src/cli/cmd_merge.c
)
target_compile_options(haze PRIVATE ${HAZE_C_WARNINGS})
target_link_libraries(haze PRIVATE haze_core haze_bridge cjson)
# The bridge is C++: link with the C++ driver so its runtime comes along.
set_target_properties(haze PROPERTIES LINKER_LANGUAGE CXX)

# ---- Install: libraries, headers, pkg-config, CMake package, man page -----------------------
include(cmake/HazeInstall.cmake)

# ---- Procedural volumes (C++, OpenVDB) ------------------------------------------------------
add_executable(haze_gen scenes/gen/gen_volumes.cpp scenes/gen/gen_loader_volumes.cpp
                        scenes/gen/gen_sequence.cpp
                        scenes/gen/gen_shapes.cpp    # the illustration scenes' volume
                        scenes/gen/gen_level_sets.cpp) # level sets as surfaces
target_compile_options(haze_gen PRIVATE ${HAZE_CXX_WARNINGS})
target_link_libraries(haze_gen PRIVATE OpenVDB::openvdb)

set(HAZE_VOLUME_DIR ${PROJECT_BINARY_DIR}/volumes)
add_custom_command(
  OUTPUT ${HAZE_VOLUME_DIR}/stamp
  COMMAND haze_gen ${HAZE_VOLUME_DIR}
  COMMAND ${CMAKE_COMMAND} -E touch ${HAZE_VOLUME_DIR}/stamp
  DEPENDS haze_gen
  COMMENT "Generating procedural volumes in ${HAZE_VOLUME_DIR}"
)
add_custom_target(volumes ALL DEPENDS ${HAZE_VOLUME_DIR}/stamp)

# ---- Benchmarks ---------------------------------------------------------------------------
add_executable(bench_tree bench/bench_tree.cpp)
target_compile_options(bench_tree PRIVATE ${HAZE_CXX_WARNINGS})
target_link_libraries(bench_tree PRIVATE haze_core haze_bridge OpenVDB::openvdb TBB::tbb)
# bench/vs_vdb_render_real: fog volumes upsampled from a real file (OpenVDB's resampling)
add_executable(bench_upsample bench/upsample_vdb.cpp)
target_compile_options(bench_upsample PRIVATE ${HAZE_CXX_WARNINGS})
target_link_libraries(bench_upsample PRIVATE OpenVDB::openvdb)
# Per-sample and per-shadow-ray cost (bench/sample_cost)
add_executable(bench_sample_cost bench/sample_cost.c)
target_compile_options(bench_sample_cost PRIVATE ${HAZE_C_WARNINGS})
target_link_libraries(bench_sample_cost PRIVATE haze_core haze_bridge)
set_target_properties(bench_sample_cost PROPERTIES LINKER_LANGUAGE CXX)

# ---- Tests --------------------------------------------------------------------------------
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
