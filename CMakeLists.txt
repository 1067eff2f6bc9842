cmake_minimum_required(VERSION 3.25)
project(coabstract VERSION 0.1.0 LANGUAGES C CXX)

# Co-abstraction engine: an implementation of "Co-Abstraction of Shape Collections"
# (Yumer and Kara, SIGGRAPH Asia 2012). See README.md for the layout and docs/ for the design.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(COAB_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(COAB_BUILD_TESTS "Build the test suite" ON)
option(COAB_BUILD_BENCHMARKS "Build Google Benchmark targets" ON)
option(COAB_BUILD_FUZZERS "Build libFuzzer targets (needs clang)" OFF)
option(COAB_WERROR "Treat warnings as errors" OFF)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(Warnings)
include(Sanitizers)
include(Shaders)
if(COAB_BUILD_FUZZERS)
  # Instrument every library for coverage-guided fuzzing; fuzz targets link -fsanitize=fuzzer.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

# Dependencies: all from Debian packages (see scripts/setup.sh for the package names).
find_package(Threads REQUIRED)
find_package(glm REQUIRED)
find_package(Vulkan REQUIRED)
find_package(TinyGLTF REQUIRED)
find_package(tinyobjloader REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(embree 3 REQUIRED)
find_package(glfw3 3.3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)
# xxHash (Debian libxxhash-dev): XXH3 128-bit content keys of the spectrum cache.
pkg_check_modules(XXHASH REQUIRED IMPORTED_TARGET libxxhash)

add_subdirectory(compute_shaders)
add_subdirectory(engine)
add_subdirectory(host)

if(COAB_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(COAB_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()
