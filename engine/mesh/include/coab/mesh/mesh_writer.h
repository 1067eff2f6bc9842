// Mesh writers: Wavefront OBJ, glTF 2.0 (.gltf with the buffer embedded as a base64 data: URI)
// and GLB (binary glTF 2.0).
//
// References: Khronos glTF 2.0 specification (sections 3.6 buffers and buffer views, 3.6.2
// accessors: POSITION accessors must give min and max; 4.4 GLB file format: 12-byte header, a JSON
// chunk padded with spaces and a BIN chunk padded with zeros to 4 bytes); the Wavefront OBJ
// format ("v", "vn", "f v//vn", indices from 1).
//
// Output is deterministic (the same mesh gives the same bytes): numbers are written as the
// shortest decimal that reads back as the same float32, JSON members in a fixed order. glTF files
// hold one mesh with one triangle primitive (UNSIGNED_INT indices, POSITION and, when given,
// NORMAL), one node and one scene. Files are written through coab::writeFileAtomic.
#pragma once

#include <filesystem>
#include <span>
#include <string>

#include <glm/vec3.hpp>

#include "coab/core/result.h"
#include "coab/mesh/mesh_io.h"

namespace coab::mesh {

struct MeshView {
  std::span<const glm::vec3> positions;
  std::span<const glm::uvec3> triangles;  // counter-clockwise seen from outside
  std::span<const glm::vec3> normals;     // empty, or one per position
};

// Encodes the mesh in `format` (kObj, kGltf or kGlb). Errors: kInvalidArgument (an index out of
// range, a non-finite coordinate, normals of the wrong count, no triangles), kUnsupported (another
// format), kLimitExceeded (a glTF buffer over 2^32 - 1 bytes, or out of memory).
Result<std::string> encodeMesh(const MeshView& mesh, MeshFormat format);

// encodeMesh, then writeFileAtomic. Errors name the path.
Status writeMesh(const std::filesystem::path& path, const MeshView& mesh, MeshFormat format);

}  // namespace coab::mesh
