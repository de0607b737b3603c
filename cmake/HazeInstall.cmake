# Installing haze (cmake --install): the haze command and its man page, the static library
# libhaze.a (haze_core and haze_bridge in one archive), the shared library libhaze.so (the same
# sources, compiled position-independent), the public headers with haze/version.h, a pkg-config
# file and a CMake package (find_package(haze): target haze::haze). Included from the top
# CMakeLists.txt after the targets it packages.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# ---- The version header, from project(VERSION) ----------------------------------------------
configure_file(${PROJECT_SOURCE_DIR}/include/haze/version.h.in
               ${PROJECT_BINARY_DIR}/include/haze/version.h @ONLY)
target_include_directories(haze_core PUBLIC ${PROJECT_BINARY_DIR}/include)

# ---- libhaze.so: the core's sources compiled again, position-independent, so the static core
# and the haze command keep their code (and speed) as they are; the bridge's objects (OpenVDB
# template code, slow to compile, only reading files) are shared, compiled position-independent
# once. SONAME libhaze.so.MAJOR.MINOR: before 1.0 a minor release may change the ABI.
get_target_property(HAZE_CORE_SOURCES haze_core SOURCES)
set_target_properties(haze_bridge PROPERTIES POSITION_INDEPENDENT_CODE ON)
add_library(haze_shared SHARED ${HAZE_CORE_SOURCES} $<TARGET_OBJECTS:haze_bridge>)
set_target_properties(haze_shared PROPERTIES
  OUTPUT_NAME haze EXPORT_NAME haze
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
target_include_directories(haze_shared
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
         $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
         $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/bridge>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_compile_options(haze_shared PRIVATE $<$<COMPILE_LANGUAGE:C>:${HAZE_C_WARNINGS}>
                                           $<$<COMPILE_LANGUAGE:CXX>:${HAZE_CXX_WARNINGS}>)
target_link_libraries(haze_shared PUBLIC m PRIVATE OpenEXR::OpenEXRCore PNG::PNG cjson
                                                   OpenVDB::openvdb TBB::tbb)

# ---- libhaze.a: both static libraries in one archive (an ar MRI script) ----------------------
set(HAZE_STATIC_ARCHIVE ${PROJECT_BINARY_DIR}/libhaze.a)
file(GENERATE OUTPUT ${PROJECT_BINARY_DIR}/libhaze.mri
     CONTENT "create ${HAZE_STATIC_ARCHIVE}\naddlib $<TARGET_FILE:haze_core>\naddlib $<TARGET_FILE:haze_bridge>\nsave\nend\n")
add_custom_command(OUTPUT ${HAZE_STATIC_ARCHIVE}
                   COMMAND ${CMAKE_COMMAND} -E rm -f ${HAZE_STATIC_ARCHIVE}
                   COMMAND ${CMAKE_AR} -M < ${PROJECT_BINARY_DIR}/libhaze.mri
                   DEPENDS haze_core haze_bridge ${PROJECT_BINARY_DIR}/libhaze.mri
                   COMMENT "Combining haze_core and haze_bridge into libhaze.a")
add_custom_target(haze_static ALL DEPENDS ${HAZE_STATIC_ARCHIVE})

# ---- The man page, from haze --help and --version (help2man) plus man/haze.h2m --------------
find_program(HAZE_HELP2MAN help2man)
set(HAZE_MAN_PAGE ${PROJECT_BINARY_DIR}/man/haze.1)
if(HAZE_HELP2MAN)
  add_custom_command(
    OUTPUT ${HAZE_MAN_PAGE}
    COMMAND ${CMAKE_COMMAND} -DHAZE=$<TARGET_FILE:haze> -DHELP2MAN=${HAZE_HELP2MAN}
            -DINCLUDE=${PROJECT_SOURCE_DIR}/man/haze.h2m -DOUT=${HAZE_MAN_PAGE}
            -P ${PROJECT_SOURCE_DIR}/cmake/haze_man.cmake
    DEPENDS haze ${PROJECT_SOURCE_DIR}/man/haze.h2m ${PROJECT_SOURCE_DIR}/cmake/haze_man.cmake
    COMMENT "Generating the man page haze.1 with help2man")
  add_custom_target(haze_man ALL DEPENDS ${HAZE_MAN_PAGE})
else()
  message(WARNING "help2man not found (Debian: help2man): no man page is built or installed")
endif()

# ---- Install rules ---------------------------------------------------------------------------
set(HAZE_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/haze)
install(TARGETS haze RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS haze_shared EXPORT hazeTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${HAZE_STATIC_ARCHIVE} DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/haze DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        FILES_MATCHING PATTERN "*.h")
install(FILES ${PROJECT_BINARY_DIR}/include/haze/version.h
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/haze)
install(FILES ${PROJECT_SOURCE_DIR}/bridge/haze_bridge.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
if(HAZE_HELP2MAN)
  install(FILES ${HAZE_MAN_PAGE} DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
endif()

# pkg-config: relocatable, the prefix found from the .pc file's own folder (${pcfiledir}), so
# `cmake --install --prefix` anywhere gives a working file.
if(IS_ABSOLUTE "${CMAKE_INSTALL_LIBDIR}")
  set(HAZE_PC_PREFIX "${CMAKE_INSTALL_PREFIX}")
  set(HAZE_PC_LIBDIR "${CMAKE_INSTALL_LIBDIR}")
else()
  file(RELATIVE_PATH HAZE_PC_UP "/p/${CMAKE_INSTALL_LIBDIR}/pkgconfig" "/p")
  string(REGEX REPLACE "/$" "" HAZE_PC_UP "${HAZE_PC_UP}")
  set(HAZE_PC_PREFIX "\${pcfiledir}/${HAZE_PC_UP}")
  set(HAZE_PC_LIBDIR "\${prefix}/${CMAKE_INSTALL_LIBDIR}")
endif()
if(IS_ABSOLUTE "${CMAKE_INSTALL_INCLUDEDIR}")
  set(HAZE_PC_INCLUDEDIR "${CMAKE_INSTALL_INCLUDEDIR}")
else()
  set(HAZE_PC_INCLUDEDIR "\${prefix}/${CMAKE_INSTALL_INCLUDEDIR}")
endif()
configure_file(${PROJECT_SOURCE_DIR}/cmake/haze.pc.in ${PROJECT_BINARY_DIR}/haze.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/haze.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

# CMake package: relocatable (paths relative to the config file).
install(EXPORT hazeTargets NAMESPACE haze:: DESTINATION ${HAZE_CMAKE_DIR})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/hazeConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/hazeConfig.cmake
                              INSTALL_DESTINATION ${HAZE_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/hazeConfigVersion.cmake
                                 VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/hazeConfig.cmake ${PROJECT_BINARY_DIR}/hazeConfigVersion.cmake
        DESTINATION ${HAZE_CMAKE_DIR})
