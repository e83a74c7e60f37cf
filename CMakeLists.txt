cmake_minimum_required(VERSION 3.20)
project(texres VERSION 0.1.0 LANGUAGES C)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

option(TEXRES_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(TEXRES_WERROR "Treat warnings as errors" ON)
option(TEXRES_FUZZ "Build the libFuzzer targets (clang; fuzz/README.md)" OFF)

find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)
find_package(embree 3 REQUIRED)
pkg_check_modules(CJSON REQUIRED IMPORTED_TARGET libcjson)
pkg_check_modules(ASSIMP REQUIRED IMPORTED_TARGET assimp)
find_package(PNG REQUIRED)
find_package(ZLIB REQUIRED)
find_package(JPEG REQUIRED)
# The renderer's environment maps: OpenEXR (through its C RGBA interface,
# ImfCRgbaFile.h) and stb_image (.hdr).
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)
find_library(TEXRES_OPENEXR NAMES OpenEXR-3_1 OpenEXR REQUIRED)
find_path(TEXRES_OPENEXR_INCLUDE OpenEXR/ImfCRgbaFile.h REQUIRED)
# EXT_texture_webp images (src/image/webp.c)
pkg_check_modules(WEBP REQUIRED IMPORTED_TARGET libwebp)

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

file(GLOB TEXRES_LIB_SOURCES CONFIGURE_DEPENDS
  src/core/*.c src/scene/*.c src/prepass/*.c src/estimate/*.c
  src/image/*.c src/texture/*.c src/bake/*.c src/render/*.c)
list(FILTER TEXRES_LIB_SOURCES EXCLUDE REGEX "src/prepass/raster\\.c$")
add_library(texres STATIC ${TEXRES_LIB_SOURCES})
target_include_directories(texres PUBLIC include PRIVATE src)
target_compile_options(texres PRIVATE ${TEXRES_WARNINGS})
target_include_directories(texres PRIVATE ${TEXRES_OPENEXR_INCLUDE})
target_link_libraries(texres PRIVATE embree PkgConfig::CJSON PkgConfig::ASSIMP PNG::PNG ZLIB::ZLIB JPEG::JPEG
  ${TEXRES_OPENEXR} PkgConfig::STB PkgConfig::WEBP
  PUBLIC Threads::Threads m)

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
    target_sources(texres PRIVATE src/prepass/raster.c)
    target_compile_definitions(texres PRIVATE TEXRES_HAVE_RASTER=1)
    target_link_libraries(texres PRIVATE PkgConfig::EPOXY ${CMAKE_DL_LIBS})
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
  target_sources(texres PRIVATE src/scene/draco_shim.cc)
  target_compile_definitions(texres PRIVATE TEXRES_HAVE_DRACO=1)
  target_link_libraries(texres PRIVATE PkgConfig::DRACO)
endif()
find_package(meshoptimizer QUIET)
option(TEXRES_MESHOPT "Read EXT_meshopt_compression (libmeshoptimizer-dev)" ${meshoptimizer_FOUND})
if(TEXRES_MESHOPT)
  find_package(meshoptimizer REQUIRED)
  target_compile_definitions(texres PRIVATE TEXRES_HAVE_MESHOPT=1)
  target_link_libraries(texres PRIVATE meshoptimizer::meshoptimizer)
endif()

file(GLOB TEXRES_CLI_SOURCES CONFIGURE_DEPENDS tools/texres/*.c)
add_executable(texres_cli ${TEXRES_CLI_SOURCES})
set_target_properties(texres_cli PROPERTIES OUTPUT_NAME texres RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
target_compile_options(texres_cli PRIVATE ${TEXRES_WARNINGS})
target_link_libraries(texres_cli PRIVATE texres)

enable_testing()
add_subdirectory(tests)
add_subdirectory(fuzz)
add_subdirectory(bench)
