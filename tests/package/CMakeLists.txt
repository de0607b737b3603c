# A project outside haze that finds the installed package (tests/package/test_install.sh).
cmake_minimum_required(VERSION 3.18)
project(haze_consumer LANGUAGES C)
find_package(haze ${HAZE_WANT_VERSION} EXACT REQUIRED)
add_executable(consumer consumer.c)
# With an instrumented haze (tests/package/test_install.sh): the sanitizers' C++ runtime too.
target_link_options(consumer PRIVATE ${HAZE_CONSUMER_LINK_OPTIONS})
target_link_libraries(consumer PRIVATE haze::haze ${HAZE_CONSUMER_LIBS})
