// Vocabulary shared by the GLSL kernels and the C++ code that drives them.
//
// Headers under compute_shaders/include/coab_shaders/ are compiled by both glslang (included from
// .comp files with GL_GOOGLE_include_directive) and the C++ compiler (as
// <coab_shaders/...>). They declare push-constant blocks, storage-buffer record layouts, binding
// numbers and workgroup sizes once, so the two sides cannot drift apart:
//  - COAB_CONST declares a constant (`const` in GLSL, `inline constexpr` in C++);
//  - COAB_SHADERS_BEGIN / COAB_SHADERS_END open and close namespace coab::shaders in C++ and
//    expand to nothing in GLSL;
//  - in C++ the GLSL scalar and vector type names (uint, vec3, uvec3...) are aliases of the
//    <cstdint> and glm types with the same size, so a struct body reads the same in both languages.
//
// Layout rule: records live in std430 storage buffers (push constants are std430 too). A GLSL
// vec3 / uvec3 is 16-byte aligned while glm's is 4-byte aligned, so every shared struct must place
// each 3-vector at an offset that is a multiple of 16 and follow it by a 4-byte scalar; each C++
// struct carries static_asserts on its size and member offsets that fail the build otherwise.
#ifndef COAB_SHADERS_SHARED_H
#define COAB_SHADERS_SHARED_H

#ifdef __cplusplus

#include <cstddef>
#include <cstdint>

#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#define COAB_CONST inline constexpr
#define COAB_SHADERS_BEGIN namespace coab::shaders {
#define COAB_SHADERS_END }

COAB_SHADERS_BEGIN
using uint = std::uint32_t;
using vec3 = glm::vec3;
using vec4 = glm::vec4;
using uvec3 = glm::uvec3;
using ivec3 = glm::ivec3;
static_assert(sizeof(vec3) == 12 && sizeof(uvec3) == 12 && sizeof(vec4) == 16,
              "glm vectors must be tightly packed to mirror GLSL");
COAB_SHADERS_END

#else  // GLSL

#define COAB_CONST const
#define COAB_SHADERS_BEGIN
#define COAB_SHADERS_END

#endif  // __cplusplus

COAB_SHADERS_BEGIN

// Sentinel for "no element" in uint fields (for example the first invalid triangle).
COAB_CONST uint kNoIndex = 0xFFFFFFFFu;

COAB_SHADERS_END

#endif  // COAB_SHADERS_SHARED_H
