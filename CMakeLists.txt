cmake_minimum_required(VERSION 3.20)
# The version has one source: the TEXRES_VERSION_* macros in the public header.
file(STRINGS include/texres/texres.h TEXRES_VERSION_LINES REGEX "^#define TEXRES_VERSION_(MAJOR|MINOR|PATCH) ")
foreach(part MAJOR MINOR PATCH)
  string(REGEX REPLACE ".*#define TEXRES_VERSION_${part} ([0-9]+).*" "\\1" TEXRES_V_${part} "${TEXRES_VERSION_LINES}")
endforeach()
project(texres VERSION ${TEXRES_V_MAJOR}.${TEXRES_V_MINOR}.${TEXRES_V_PATCH} LANGUAGES C)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()
include(GNUInstallDirs)

option(TEXRES_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
# Off for users and packagers (a newer compiler's new warning must not break
# their build); the Makefile's developer and CI builds turn it on.
option(TEXRES_WERROR "Treat warnings as errors" OFF)
option(TEXRES_FUZZ "Build the libFuzzer targets (clang; fuzz/README.md)" OFF)
option(TEXRES_TESTS "Build the tests, fuzz replays and benchmarks" ON)
# Optional dependencies. Each one is an option TEXRES_WITH_<NAME>, a find,
# and a pair of sources: src/<area>/<name>.c built with it, and
# src/<area>/<name>_off.c, a stub that fails with "not built in", without it
# (texres_optional below). Readers and backends that come later (libwebp,
# Draco, meshopt; the EGL raster pre-pass) follow the same pattern.
option(TEXRES_WITH_ASSIMP "Read OBJ, FBX and the other formats assimp reads" ON)
option(TEXRES_WITH_OPENEXR "Read and write OpenEXR images and environment maps" ON)
option(TEXRES_WITH_WEBP "Read and write EXT_texture_webp images through libwebp" ON)

find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)
find_package(embree 3 REQUIRED)
pkg_check_modules(CJSON REQUIRED IMPORTED_TARGET libcjson)
find_package(PNG REQUIRED)
find_package(ZLIB REQUIRED)
find_package(JPEG REQUIRED)
# stb_image reads the renderer's .hdr environment maps.
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)
if(TEXRES_WITH_ASSIMP)
  pkg_check_modules(ASSIMP REQUIRED IMPORTED_TARGET assimp)
endif()
if(TEXRES_WITH_OPENEXR)
  # OpenEXR through its C RGBA interface (ImfCRgbaFile.h).
  find_library(TEXRES_OPENEXR NAMES OpenEXR-3_1 OpenEXR REQUIRED)
  find_path(TEXRES_OPENEXR_INCLUDE OpenEXR/ImfCRgbaFile.h REQUIRED)
endif()
if(TEXRES_WITH_WEBP)
  # EXT_texture_webp images (src/image/webp.c)
  pkg_check_modules(WEBP REQUIRED IMPORTED_TARGET libwebp)
endif()

set(TEXRES_WARNINGS -Wall -Wextra -Wshadow -Wno-missing-field-initializers)
if(TEXRES_WERROR)
  list(APPEND TEXRES_WARNINGS -Werror)
endif()
add_compile_definitions(_POSIX_C_SOURCE=200809L _DEFAULT_SOURCE)
if(TEXRES_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(TEXRES_FUZZ)
  if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "TEXRES_FUZZ needs clang (CC=clang); `make fuzz` sets it")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# ------------------------------------------------------------------ library
# The sources are compiled once (texres_objects) into both libraries:
#  - texres (static, libtexres.a): what the tests, fuzz replays and benchmarks
#    link, since they reach internal texres__ functions;
#  - texres_shared (libtexres.so.SOVERSION): exports only the public API
#    (TEXRES_API in texres.h, everything else hidden); the CLI links it.
# Dependencies go on texres_objects; both libraries get them from there.
file(GLOB TEXRES_LIB_SOURCES CONFIGURE_DEPENDS
  src/core/*.c src/scene/*.c src/prepass/*.c src/estimate/*.c
  src/image/*.c src/texture/*.c src/bake/*.c src/render/*.c)
# texres_optional(NAME SOURCE): SOURCE when TEXRES_WITH_NAME, else its _off stub.
macro(texres_optional name src)
  string(REGEX REPLACE "\\.c$" "_off.c" _off "${src}")
  if(TEXRES_WITH_${name})
    list(REMOVE_ITEM TEXRES_LIB_SOURCES ${PROJECT_SOURCE_DIR}/${_off})
  else()
    list(REMOVE_ITEM TEXRES_LIB_SOURCES ${PROJECT_SOURCE_DIR}/${src})
  endif()
endmacro()
texres_optional(ASSIMP src/scene/assimp.c)
texres_optional(OPENEXR src/image/exr.c)
texres_optional(WEBP src/image/webp.c)
list(FILTER TEXRES_LIB_SOURCES EXCLUDE REGEX "src/prepass/raster\\.c$")

add_library(texres_objects OBJECT ${TEXRES_LIB_SOURCES})
set_target_properties(texres_objects PROPERTIES POSITION_INDEPENDENT_CODE ON C_VISIBILITY_PRESET hidden)
target_include_directories(texres_objects PUBLIC include PRIVATE src)
target_compile_options(texres_objects PRIVATE ${TEXRES_WARNINGS})
target_link_libraries(texres_objects PRIVATE embree PkgConfig::CJSON PNG::PNG ZLIB::ZLIB JPEG::JPEG PkgConfig::STB
  PUBLIC Threads::Threads m)
if(TEXRES_WITH_WEBP)
  target_link_libraries(texres_objects PRIVATE PkgConfig::WEBP)
endif()
if(TEXRES_WITH_ASSIMP)
  target_link_libraries(texres_objects PRIVATE PkgConfig::ASSIMP)
endif()
if(TEXRES_WITH_OPENEXR)
  target_include_directories(texres_objects PRIVATE ${TEXRES_OPENEXR_INCLUDE})
  target_link_libraries(texres_objects PRIVATE ${TEXRES_OPENEXR})
endif()

# The raster pre-pass (src/prepass/raster.c): OpenGL 3.3 through headless
# EGL, entry points through libepoxy. AUTO builds it when libepoxy is there,
# ON requires it, OFF leaves it out (--method raster then says so).
set(TEXRES_RASTER AUTO CACHE STRING "Build the raster pre-pass backend (AUTO, ON, OFF)")
set_property(CACHE TEXRES_RASTER PROPERTY STRINGS AUTO ON OFF)
set(TEXRES_HAVE_RASTER OFF)
if(NOT TEXRES_RASTER STREQUAL "OFF")
  if(TEXRES_RASTER STREQUAL "ON")
    pkg_check_modules(EPOXY REQUIRED IMPORTED_TARGET epoxy)
  else()
    pkg_check_modules(EPOXY IMPORTED_TARGET epoxy)
  endif()
  if(EPOXY_FOUND)
    set(TEXRES_HAVE_RASTER ON)
    target_sources(texres_objects PRIVATE src/prepass/raster.c)
    target_compile_definitions(texres_objects PRIVATE TEXRES_HAVE_RASTER=1)
    target_link_libraries(texres_objects PRIVATE PkgConfig::EPOXY ${CMAKE_DL_LIBS})
  endif()
endif()
message(STATUS "texres: raster pre-pass ${TEXRES_HAVE_RASTER} (TEXRES_RASTER=${TEXRES_RASTER})")

# Compressed meshes (src/scene/draco_shim.cc, src/scene/meshopt.c), each on
# when its Debian package is found: KHR_draco_mesh_compression through
# libdraco (C++, behind a C interface), EXT_meshopt_compression through
# libmeshoptimizer. Without them such files read as before (fallback data,
# or "required extension ... is not supported").
pkg_check_modules(DRACO QUIET IMPORTED_TARGET draco)
option(TEXRES_DRACO "Read KHR_draco_mesh_compression (libdraco-dev)" ${DRACO_FOUND})
if(TEXRES_DRACO)
  enable_language(CXX)
  set(CMAKE_CXX_STANDARD 17)
  pkg_check_modules(DRACO REQUIRED IMPORTED_TARGET draco)
  target_sources(texres_objects PRIVATE src/scene/draco_shim.cc)
  target_compile_definitions(texres_objects PRIVATE TEXRES_HAVE_DRACO=1)
  # a C++ library: the C++ runtime for every consumer, static or shared
  target_link_libraries(texres_objects PRIVATE PkgConfig::DRACO PUBLIC stdc++)
endif()
find_package(meshoptimizer QUIET)
option(TEXRES_MESHOPT "Read EXT_meshopt_compression (libmeshoptimizer-dev)" ${meshoptimizer_FOUND})
if(TEXRES_MESHOPT)
  find_package(meshoptimizer REQUIRED)
  target_compile_definitions(texres_objects PRIVATE TEXRES_HAVE_MESHOPT=1)
  target_link_libraries(texres_objects PRIVATE meshoptimizer::meshoptimizer)
endif()

add_library(texres STATIC)
target_link_libraries(texres PUBLIC texres_objects)
set_target_properties(texres PROPERTIES OUTPUT_NAME texres)

# 0.x: every minor version may break the ABI, so it is part of the SOVERSION.
if(PROJECT_VERSION_MAJOR EQUAL 0)
  set(TEXRES_SOVERSION 0.${PROJECT_VERSION_MINOR})
else()
  set(TEXRES_SOVERSION ${PROJECT_VERSION_MAJOR})
endif()
add_library(texres_shared SHARED)
target_link_libraries(texres_shared PRIVATE texres_objects)
target_include_directories(texres_shared PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
set_target_properties(texres_shared PROPERTIES OUTPUT_NAME texres EXPORT_NAME texres
  VERSION ${PROJECT_VERSION} SOVERSION ${TEXRES_SOVERSION})
if(NOT TEXRES_SANITIZE AND NOT TEXRES_FUZZ)
  # a dependency missing from texres_objects fails here, not in a user's link
  target_link_options(texres_shared PRIVATE LINKER:--no-undefined)
endif()
add_library(texres::texres ALIAS texres_shared)

# ---------------------------------------------------------------------- CLI
file(GLOB TEXRES_CLI_SOURCES CONFIGURE_DEPENDS tools/texres/*.c)
add_executable(texres_cli ${TEXRES_CLI_SOURCES})
file(RELATIVE_PATH TEXRES_BIN_TO_LIB ${CMAKE_INSTALL_FULL_BINDIR} ${CMAKE_INSTALL_FULL_LIBDIR})
set_target_properties(texres_cli PROPERTIES OUTPUT_NAME texres RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}
  INSTALL_RPATH "$ORIGIN/${TEXRES_BIN_TO_LIB}")
target_compile_options(texres_cli PRIVATE ${TEXRES_WARNINGS})
target_link_libraries(texres_cli PRIVATE texres_shared m)

# ------------------------------------------------------------------ install
# The library (shared and static), the public header, the CLI, a pkg-config
# file and a CMake package exporting texres::texres (the shared library).
include(CMakePackageConfigHelpers)
install(TARGETS texres_shared EXPORT texresTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS texres ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS texres_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES include/texres/texres.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/texres)
install(EXPORT texresTargets NAMESPACE texres:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/texres)
configure_package_config_file(cmake/texresConfig.cmake.in ${CMAKE_BINARY_DIR}/texresConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/texres)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/texresConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/texresConfig.cmake ${CMAKE_BINARY_DIR}/texresConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/texres)
# pkg-config: Requires.private/Libs.private serve `pkg-config --static`.
set(TEXRES_PC_REQUIRES_PRIVATE "libcjson libpng libjpeg zlib stb")
set(TEXRES_PC_LIBS_PRIVATE "-lembree3 -lpthread -lm")
if(TEXRES_WITH_ASSIMP)
  string(APPEND TEXRES_PC_REQUIRES_PRIVATE " assimp")
endif()
if(TEXRES_WITH_OPENEXR)
  string(APPEND TEXRES_PC_REQUIRES_PRIVATE " OpenEXR")
endif()
if(TEXRES_WITH_WEBP)
  string(APPEND TEXRES_PC_REQUIRES_PRIVATE " libwebp")
endif()
if(TEXRES_HAVE_RASTER)
  string(APPEND TEXRES_PC_REQUIRES_PRIVATE " epoxy")
endif()
if(TEXRES_DRACO)
  string(APPEND TEXRES_PC_REQUIRES_PRIVATE " draco")
  string(APPEND TEXRES_PC_LIBS_PRIVATE " -lstdc++")
endif()
if(TEXRES_MESHOPT)
  string(APPEND TEXRES_PC_LIBS_PRIVATE " -lmeshoptimizer")
endif()
# relocatable: the prefix is found from the .pc file's own folder, so
# `cmake --install build --prefix P` gives a file right for P
file(RELATIVE_PATH TEXRES_PC_TO_PREFIX ${CMAKE_INSTALL_FULL_LIBDIR}/pkgconfig ${CMAKE_INSTALL_PREFIX})
string(REGEX REPLACE "/$" "" TEXRES_PC_TO_PREFIX "${TEXRES_PC_TO_PREFIX}")
configure_file(cmake/texres.pc.in ${CMAKE_BINARY_DIR}/texres.pc @ONLY)
install(FILES ${CMAKE_BINARY_DIR}/texres.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

if(TEXRES_TESTS)
  enable_testing()
  add_subdirectory(tests)
  add_subdirectory(fuzz)
  add_subdirectory(bench)
endif()
