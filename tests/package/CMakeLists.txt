# A project outside haze that finds the installed package (tests/package/test_install.sh).
cmake_minimum_required(VERSION 3.18)
project(haze_consumer LANGUAGES C)
find_package(haze ${HAZE_WANT_VERSION} EXACT REQUIRED)
add_executable(consumer consumer.c)
target_link_libraries(consumer PRIVATE haze::haze)
