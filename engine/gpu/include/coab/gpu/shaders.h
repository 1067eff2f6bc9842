// The SPIR-V of every kernel in compute_shaders/, compiled at build time and embedded in the
// binary (see cmake/Shaders.cmake). Names are the shader file stems: "mesh_reduce" for
// compute_shaders/mesh_reduce.comp.
#pragma once

#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

namespace coab::gpu {

// The SPIR-V words of the named shader; empty when no shader has that name.
std::span<const std::uint32_t> embeddedShader(std::string_view name);

// Names of all embedded shaders, in build order.
std::vector<std::string_view> embeddedShaderNames();

}  // namespace coab::gpu
