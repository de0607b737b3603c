# The suites' shared helpers, compiled once (not once per suite: that was a third of the build).
add_library(haze_test_support STATIC support/trees.c support/fields.c support/scratch.c)
target_include_directories(haze_test_support PUBLIC ${CMOCKA_INCLUDE_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
# Tests compare float results with double expectations on purpose; the core keeps the check.
target_compile_options(haze_test_support PRIVATE ${HAZE_C_WARNINGS} -Wno-double-promotion)
target_link_libraries(haze_test_support PUBLIC haze_core ${CMOCKA_LIBRARY})

# One cmocka group and one CTest per concept: `ctest -R tree` runs the tree suite.
function(haze_c_test name)
  cmake_parse_arguments(T "" "" "ARGS" ${ARGN})
  add_executable(test_${name} test_${name}.c)
  target_compile_options(test_${name} PRIVATE ${HAZE_C_WARNINGS} -Wno-double-promotion)
  target_link_libraries(test_${name} PRIVATE haze_test_support)
  add_test(NAME ${name} COMMAND test_${name} ${T_ARGS})
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "CMOCKA_MESSAGE_OUTPUT=stdout")
endfunction()

haze_c_test(tree)
haze_c_test(sampler)
haze_c_test(blackbody)
haze_c_test(shading)
haze_c_test(estimators)
haze_c_test(stability)
haze_c_test(camera)
haze_c_test(image)
haze_c_test(output)
haze_c_test(hdda)
haze_c_test(render)
# Regions and EXR windows, tiles, compressions and half modes (haze's own reader).
haze_c_test(region)
haze_c_test(scene)
haze_c_test(shadow_extent)
haze_c_test(light_cache) # light caches against exact integrals
target_include_directories(test_light_cache PRIVATE ${PROJECT_SOURCE_DIR}/src) # segment rules
haze_c_test(light_gain) # vdb_render's light gain in shadow rays and caches: closed form
# error budget: probes rank configurations, the budget meets its error, pins stay
haze_c_test(budget)
haze_c_test(illustration) # illustration effects: definitions and through the integrator
# AOV layers and deep output
haze_c_test(deep)
haze_c_test(aovs)
haze_c_test(surface) # isosurface hits against the trilinear field
haze_c_test(surface_grid) # level sets: the surface index's block grid and its walk
# Grids near index +-2e9 render as at the origin, in milliseconds (a walk over empty root space
# block by block took minutes: the timeout is the test; 1 s in Release, 6 s of CPU under ASan).
haze_c_test(far)
set_tests_properties(far PROPERTIES TIMEOUT 60)
# The core, the bridge and the CLI depend on each other one way, with no cycle (nm on the objects).
add_test(NAME layering COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/layering.py
                               "$<TARGET_OBJECTS:haze_core>" "$<TARGET_OBJECTS:haze_bridge>"
                               "$<TARGET_OBJECTS:haze>")
# haze/haze.h includes every public header, and alone is enough to call the API.
haze_c_test(api ARGS ${PROJECT_SOURCE_DIR}/include)
# The EXR writer's parallel chunk encoding is tested with real threads.
find_package(Threads REQUIRED)
target_link_libraries(test_image PRIVATE Threads::Threads)

# The bridge against OpenVDB itself (C++: it reads the same grids with OpenVDB to compare).
add_executable(test_vdb test_vdb.cpp)
target_include_directories(test_vdb PRIVATE ${CMOCKA_INCLUDE_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(test_vdb PRIVATE ${HAZE_CXX_WARNINGS})
target_link_libraries(test_vdb PRIVATE haze_bridge haze_core OpenVDB::openvdb TBB::tbb
                      ${CMOCKA_LIBRARY})
add_dependencies(test_vdb volumes)
add_test(NAME vdb COMMAND test_vdb ${HAZE_VOLUME_DIR} ${HAZE_SHARED_DATA})

# Level sets drawn as surfaces through the CLI, read back with OpenImageIO; bad input.
add_test(NAME surface_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_surface_cli.sh
                                  $<TARGET_FILE:haze> ${HAZE_VOLUME_DIR})

# The command line contract.
haze_c_test(cli ARGS $<TARGET_FILE:haze> ${HAZE_VOLUME_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/crashes)
target_link_libraries(test_cli PRIVATE haze_bridge cjson)
set_target_properties(test_cli PROPERTIES LINKER_LANGUAGE CXX)
add_dependencies(test_cli haze volumes)
set_tests_properties(cli PROPERTIES ENVIRONMENT "CMOCKA_MESSAGE_OUTPUT=stdout")

# Keyframed cameras and lights: exact at keys, continuous between them.
haze_c_test(keyframes)
# Motion blur: velocity grids and moving cameras
haze_c_test(motion)

# Frame sequences: tokens, frame lists, the frames a folder holds (the CLI's own file, compiled in).
haze_c_test(frames)
target_sources(test_frames PRIVATE ${PROJECT_SOURCE_DIR}/src/cli/frames.c)
target_include_directories(test_frames PRIVATE ${PROJECT_SOURCE_DIR}/src)

# What haze render writes and never overwrites, and what a signal leaves (runs the binary).
haze_c_test(outputs ARGS $<TARGET_FILE:haze> ${HAZE_VOLUME_DIR})
add_dependencies(test_outputs haze volumes)

# The work estimate bounds real renders' counters; --max-work/--max-memory refuse before rendering.
haze_c_test(work ARGS $<TARGET_FILE:haze> ${HAZE_VOLUME_DIR})
add_dependencies(test_work haze volumes)

# Each render flag reaches what it sets, read back from the EXR the binary writes.
haze_c_test(render_flags ARGS $<TARGET_FILE:haze> ${HAZE_VOLUME_DIR})
add_dependencies(test_render_flags haze volumes)

# `haze compare` on renders and on hand-written EXRs with known values (a bash script; perl packs
# the EXR bytes).
add_test(NAME compare COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_compare.sh $<TARGET_FILE:haze>
                              ${HAZE_VOLUME_DIR})

# error budget: haze render --quality/--max-error and haze error-report end to end (bash).
add_test(NAME error_budget COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_error_budget.sh
                                   $<TARGET_FILE:haze> ${HAZE_VOLUME_DIR})
# Regions, output types, compressions, half modes, tiles and header names of haze render, read by
# OpenImageIO (Debian's /usr/bin/python3 has python3-openimageio; the first python3 on PATH may not).
add_test(NAME exr_outputs COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_exr_outputs.py
                                  $<TARGET_FILE:haze> ${HAZE_VOLUME_DIR} ${PROJECT_SOURCE_DIR}/scenes)

# `haze compare` on data windows, multi-part and tiled files and its --warn/--fail exit codes,
# against oiiotool --diff on the same pairs.
add_test(NAME compare_windows COMMAND /usr/bin/python3
                              ${CMAKE_CURRENT_SOURCE_DIR}/test_compare_windows.py
                              $<TARGET_FILE:haze> ${HAZE_VOLUME_DIR})

# Frame sequences end to end: patterns, --frames, missing and existing frames, one camera (bash;
# oiiotool reads the camera from the headers).
add_test(NAME sequence COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_sequence.sh
                               $<TARGET_FILE:haze> ${HAZE_VOLUME_DIR})

# Load overlap: frame N+1 loads while frame N renders, every frame byte for byte the render
# without it (--no-overlap), on 1 and 2 threads; a corrupt frame fails as it would without (bash).
add_test(NAME sequence_overlap COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_sequence_overlap.sh
                                       $<TARGET_FILE:haze> ${HAZE_VOLUME_DIR})
# Motion blur end to end: a blurred puff, a closed shutter, each bad input (bash; OpenImageIO).
add_test(NAME motion_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_motion_cli.sh
                                 $<TARGET_FILE:haze> ${HAZE_VOLUME_DIR})

# haze merge: regions back into the whole render, byte for byte, for every storage (bash).
add_test(NAME merge COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_merge.sh $<TARGET_FILE:haze>
                            ${HAZE_VOLUME_DIR})

# haze farm slurm on a single-node Slurm cluster the test starts and stops (root; skipped, 77,
# without it): 3 frames x 2 regions, byte for byte the local render; reruns; no Slurm.
add_test(NAME farm_slurm COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_farm_slurm.sh
                                 $<TARGET_FILE:haze> ${HAZE_VOLUME_DIR})
set_tests_properties(farm_slurm PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 400 RUN_SERIAL TRUE)

# Every bundled scene renders (bash; the volumes come from the build's volumes/ folder).
add_test(NAME scenes COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_scenes.sh $<TARGET_FILE:haze>
                             ${PROJECT_SOURCE_DIR}/scenes)
# AOV layers and deep output of every bundled scene, read by OpenImageIO (its Python module is
# Debian's, for /usr/bin/python3).
add_test(NAME layers COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_layers.py
                             $<TARGET_FILE:haze> ${PROJECT_SOURCE_DIR}/scenes)

# Every tool answers -h and --help with usage on stdout and exit 0, writing nothing (haze_gen once
# took -h for its output folder), and refuses an unknown option with exit 2.
add_test(NAME tools_help COMMAND bash -c [=[
d=$(mktemp -d) && cd "$d" || exit 1
for tool in "$@"; do
  for flag in -h --help; do
    out=$("$tool" $flag) && [[ $out == usage:* ]] || { echo "$tool $flag: no usage, exit 0"; exit 1; }
  done
  "$tool" -x 2>/dev/null; rc=$?
  [ $rc -eq 2 ] || { echo "$tool -x: exit $rc, not 2"; exit 1; }
done
[ -z "$(ls -A)" ] || { echo "tools wrote into $d:"; ls -A; exit 1; }
rm -rf "$d"
]=] tools_help $<TARGET_FILE:haze_gen> $<TARGET_FILE:bench_tree> $<TARGET_FILE:fuzz_vdb_replay>
  $<TARGET_FILE:fuzz_scene_replay>)

# Corpus replays of the fuzz targets; the libFuzzer binaries themselves with -DHAZE_FUZZ=ON.
add_subdirectory(fuzz)

# The default look: `haze render FILE.vdb` is a lit, exposed preview on every shared and real
# file (OpenImageIO reads the EXRs; /usr/bin/python3 has its module).
add_test(NAME default_look COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_default_look.py
                                   $<TARGET_FILE:haze> ${HAZE_SHARED_DATA})

# vdb_render's light gain: haze's --gain brightens as vdb_render's -gain does (skipped, 77,
# without vdb_render).
add_test(NAME gain_vs_vdb_render COMMAND /usr/bin/python3
                                 ${CMAKE_CURRENT_SOURCE_DIR}/test_gain_vs_vdb_render.py
                                 $<TARGET_FILE:haze> ${HAZE_VOLUME_DIR})
set_tests_properties(gain_vs_vdb_render PROPERTIES SKIP_RETURN_CODE 77)

# The progress bar: drawn on a terminal (a pseudo-terminal), silent otherwise.
add_test(NAME progress COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_progress.py
                               $<TARGET_FILE:haze> ${HAZE_VOLUME_DIR})
# Packaging: cmake --install into a temporary prefix, then a C program built against it with
# pkg-config and with find_package(haze), the installed haze --version and man page.
add_test(NAME install
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/package/test_install.sh ${PROJECT_BINARY_DIR}
                 ${CMAKE_COMMAND} ${CMAKE_C_COMPILER} ${PROJECT_VERSION}
                 ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/vdb/float_small.vdb "${HAZE_SANITIZE}")
set_tests_properties(install PROPERTIES TIMEOUT 120)

# A clean build has no CTest cost data, so -j would start the longest suites last and wait on
# them alone at the end: these start first.
set_tests_properties(layers cli aovs render merge render_flags sequence region PROPERTIES COST 100)
