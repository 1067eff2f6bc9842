// Hand-made meshes and small options for the spectrum tests, whose abstractions are known: unions
// of axis-aligned boxes (a box is its own most abstract form; an L of two boxes needs two
// subvolumes).
#pragma once

#include <cstdint>
#include <utility>

#include <gtest/gtest.h>
#include <glm/vec2.hpp>

#include "coab/abstraction/spectrum_builder.h"
#include "coab/mesh/triangle_mesh.h"

namespace coab::abstraction::testing {

// Appends the 12 triangles of the axis-aligned box [lo, hi], outward oriented.
inline void addBox(mesh::RawMesh& raw, const glm::vec3& lo, const glm::vec3& hi) {
  const std::uint32_t base = static_cast<std::uint32_t>(raw.positions.size());
  for (int i = 0; i < 8; ++i) {
    raw.positions.push_back({(i & 1) ? hi.x : lo.x, (i & 2) ? hi.y : lo.y, (i & 4) ? hi.z : lo.z});
  }
  const std::uint32_t q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                 {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : q) {
    raw.triangles.push_back({base + f[0], base + f[1], base + f[2]});
    raw.triangles.push_back({base + f[0], base + f[2], base + f[3]});
  }
}

inline mesh::TriangleMesh meshOf(mesh::RawMesh raw) {
  Result<mesh::TriangleMesh> m = mesh::buildTriangleMesh(std::move(raw));
  EXPECT_TRUE(m.ok());
  return std::move(m).value();
}

// The L of a long bar [0,2]x[0,0.4]x[0,0.4] and an upright [0,0.4]x[0.4,1.6]x[0,0.4].
inline mesh::TriangleMesh lShape() {
  mesh::RawMesh raw;
  addBox(raw, {0, 0, 0}, {2.0f, 0.4f, 0.4f});
  addBox(raw, {0, 0.4f, 0}, {0.4f, 1.6f, 0.4f});
  return meshOf(std::move(raw));
}

// A table: a top [0,1.2]x[0.7,0.8]x[0,0.8] on four legs 0.1 x 0.7 x 0.1 at its corners.
inline mesh::TriangleMesh table() {
  mesh::RawMesh raw;
  addBox(raw, {0.0f, 0.7f, 0.0f}, {1.2f, 0.8f, 0.8f});
  for (const glm::vec2 c : {glm::vec2(0.0f, 0.0f), glm::vec2(1.1f, 0.0f), glm::vec2(0.0f, 0.7f),
                            glm::vec2(1.1f, 0.7f)}) {
    addBox(raw, {c.x, 0.0f, c.y}, {c.x + 0.1f, 0.7f, c.y + 0.1f});
  }
  return meshOf(std::move(raw));
}

// Options small enough for a test case to take a fraction of a second: a few thousand points and
// candidates, a coarse grid, short beautification, coarse fidelity.
inline SpectrumOptions smallOptions() {
  SpectrumOptions o;
  o.surface_points = 3000;
  o.pool.pool_size = 3000;
  o.grid = 32;
  o.beautify.trials = 40;
  o.fidelity_samples = 3000;
  o.fidelity_resolution = 48;
  o.max_levels = 8;
  return o;
}

}  // namespace coab::abstraction::testing
