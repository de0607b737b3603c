# Fuzz targets for the scene parser, the OpenVDB loading path, the OpenEXR reader, load-then-render
# and haze render's whole validation (tests/fuzz/README.md).
#
# Always: a replay executable per target, the target's source with replay_main.c instead of
# libFuzzer, run by CTest over the committed corpus (fuzz_*_replay).
# With -DHAZE_FUZZ=ON (clang only): the libFuzzer binaries fuzz_scene, fuzz_vdb, fuzz_exr,
# fuzz_render and fuzz_cli. Configure the
# whole project with clang and -DHAZE_SANITIZE=address,undefined so that the libraries they link
# are instrumented the same way.
option(HAZE_FUZZ "Build the libFuzzer targets fuzz_scene, fuzz_vdb, fuzz_exr, fuzz_render and fuzz_cli (clang)" OFF)

set(HAZE_FUZZ_CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus)

add_executable(fuzz_scene_replay fuzz_scene.c replay_main.c)
target_compile_options(fuzz_scene_replay PRIVATE ${HAZE_C_WARNINGS})
target_link_libraries(fuzz_scene_replay PRIVATE haze_core)
add_test(NAME fuzz_scene_replay COMMAND fuzz_scene_replay ${HAZE_FUZZ_CORPUS}/scene)

add_executable(fuzz_vdb_replay fuzz_vdb.cpp replay_main.c)
target_compile_options(fuzz_vdb_replay PRIVATE $<$<COMPILE_LANGUAGE:C>:${HAZE_C_WARNINGS}>
                                               $<$<COMPILE_LANGUAGE:CXX>:${HAZE_CXX_WARNINGS}>)
target_link_libraries(fuzz_vdb_replay PRIVATE haze_bridge haze_core)
set_target_properties(fuzz_vdb_replay PROPERTIES LINKER_LANGUAGE CXX)
add_test(NAME fuzz_vdb_replay COMMAND fuzz_vdb_replay ${HAZE_FUZZ_CORPUS}/vdb)
# The inputs that hung OpenVDB 10 (garbage metadata and root tile counts) or made it allocate
# terabytes: the bridge's bounded walk of each grid's description now rejects them at once.
add_test(NAME fuzz_vdb_crashes_replay COMMAND fuzz_vdb_replay ${CMAKE_CURRENT_SOURCE_DIR}/crashes)
set_tests_properties(fuzz_scene_replay fuzz_vdb_replay fuzz_vdb_crashes_replay PROPERTIES
                     TIMEOUT 60)
# OpenVDB's own leaks on malformed files (lsan.supp) must not fail the sanitizer pass of test.sh;
# the committed corpus holds none today, but a future merge may add one.
set_tests_properties(fuzz_vdb_replay fuzz_vdb_crashes_replay PROPERTIES
                     ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp")
# Files whose corrupt compressed-chunk sizes make OpenVDB ask for terabytes: a normal build gets
# std::bad_alloc, which the bridge reports as one line; ASan aborts on such a request whatever its
# options, so these replay only without sanitizers.
if(NOT HAZE_SANITIZE)
  add_test(NAME fuzz_vdb_oom_replay COMMAND fuzz_vdb_replay ${CMAKE_CURRENT_SOURCE_DIR}/oom)
  set_tests_properties(fuzz_vdb_oom_replay PROPERTIES TIMEOUT 60)
endif()

# The targets that go past parsing: the EXR reader, and a bounded render after the CLI's own
# loading steps (compiled in from src/cli/, which is not a library).
set(HAZE_FUZZ_CLI_DIR ${PROJECT_SOURCE_DIR}/src/cli)
set(HAZE_FUZZ_RENDER_SOURCES fuzz_temp.c tiny_render.c)
foreach(f args.c options.c frames.c render_flags.c render_load.c look.c look_measure.c
          vdb_render_flags.c camera_flags.c sampling_flags.c output_flags.c material_flags.c
          flag_values.c render_usage.c)
  list(APPEND HAZE_FUZZ_RENDER_SOURCES ${HAZE_FUZZ_CLI_DIR}/${f})
endforeach()
# name: the target (fuzz_X, corpus in corpus/X); the rest: its sources besides replay_main.c or
# libFuzzer's main.
function(haze_fuzz_target name)
  set(sources ${ARGN})
  add_executable(${name}_replay ${sources} replay_main.c)
  set(targets ${name}_replay)
  if(HAZE_FUZZ)
    add_executable(${name} ${sources})
    target_compile_options(${name} PRIVATE ${HAZE_FUZZ_FLAGS})
    target_link_options(${name} PRIVATE ${HAZE_FUZZ_FLAGS})
    list(APPEND targets ${name})
  endif()
  foreach(t ${targets})
    target_compile_options(${t} PRIVATE ${HAZE_C_WARNINGS})
    target_include_directories(${t} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${HAZE_FUZZ_CLI_DIR})
    target_compile_definitions(${t} PRIVATE
                               HAZE_FUZZ_CLI_VOLUME="${CMAKE_CURRENT_SOURCE_DIR}/cli_volume.vdb")
    target_link_libraries(${t} PRIVATE haze_bridge haze_core cjson)
    set_target_properties(${t} PROPERTIES LINKER_LANGUAGE CXX)
  endforeach()
  string(REGEX REPLACE "^fuzz_" "" corpus ${name}) # corpus/exr for fuzz_exr
  add_test(NAME ${name}_replay COMMAND ${name}_replay ${HAZE_FUZZ_CORPUS}/${corpus})
  set_tests_properties(${name}_replay PROPERTIES TIMEOUT 120 ENVIRONMENT
                       "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp")
endfunction()

if(HAZE_FUZZ)
  if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang" OR NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "HAZE_FUZZ needs clang: configure with CC=clang CXX=clang++")
  endif()
  if(NOT HAZE_SANITIZE MATCHES "address")
    message(WARNING "HAZE_FUZZ without -DHAZE_SANITIZE=address,undefined: the libraries the "
                    "fuzzers link are not instrumented")
  endif()
  # Coverage feedback from the code under test, not only from the target's own file.
  target_compile_options(haze_core PRIVATE -fsanitize=fuzzer-no-link)
  target_compile_options(haze_bridge PRIVATE -fsanitize=fuzzer-no-link)
  set(HAZE_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all
                      -fno-omit-frame-pointer)
  add_executable(fuzz_scene fuzz_scene.c)
  target_compile_options(fuzz_scene PRIVATE ${HAZE_C_WARNINGS} ${HAZE_FUZZ_FLAGS})
  target_link_options(fuzz_scene PRIVATE ${HAZE_FUZZ_FLAGS})
  target_link_libraries(fuzz_scene PRIVATE haze_core)

  add_executable(fuzz_vdb fuzz_vdb.cpp)
  target_compile_options(fuzz_vdb PRIVATE ${HAZE_CXX_WARNINGS} ${HAZE_FUZZ_FLAGS})
  target_link_options(fuzz_vdb PRIVATE ${HAZE_FUZZ_FLAGS})
  target_link_libraries(fuzz_vdb PRIVATE haze_bridge haze_core)
endif()

haze_fuzz_target(fuzz_exr fuzz_exr.c fuzz_temp.c)
haze_fuzz_target(fuzz_render fuzz_render.c ${HAZE_FUZZ_RENDER_SOURCES})
haze_fuzz_target(fuzz_cli fuzz_cli.c ${HAZE_FUZZ_RENDER_SOURCES})
# The CLI corpus is the longest replay under the sanitizers: CTest starts it early.
set_tests_properties(fuzz_cli_replay PROPERTIES COST 100)
