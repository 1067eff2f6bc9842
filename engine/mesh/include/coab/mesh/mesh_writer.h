// Mesh writers: Wavefront OBJ, glTF 2.0 (.gltf with the buffer embedded as a base64 data: URI)
// and GLB (binary glTF 2.0).
//
// References: Khronos glTF 2.0 specification (sections 3.6 buffers and buffer views, 3.6.2
// accessors: POSITION accessors must give min and max; 4.4 GLB file format: 12-byte header, a JSON
// chunk padded with spaces and a BIN chunk padded with zeros to 4 bytes); the Wavefront OBJ
// format ("v", "vn", "f v//vn", indices from 1).
//
// Output is deterministic (the same mesh gives the same bytes): numbers are written as the
// shortest decimal that reads back as the same float32, JSON members in a fixed order. A glTF file
// of one mesh holds one mesh with one triangle primitive (UNSIGNED_INT indices, POSITION and,
// when given, NORMAL), one node and one scene. A mesh scene (encodeMeshScene) holds one such mesh
// and one node per entry, both named, all nodes in the one scene (default scene 0) and all data in
// one buffer, mesh after mesh (indices, positions, normals). Files are written through
// coab::writeFileAtomic.
#pragma once

#include <cstddef>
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

// Longest mesh name encodeMeshScene accepts, in bytes.
inline constexpr std::size_t kMaxMeshNameBytes = 1024;

// One mesh of a mesh scene. name: 1..kMaxMeshNameBytes bytes of UTF-8 without control characters
// (U+0000..U+001F, U+007F); names need not be unique.
struct NamedMeshView {
  std::string name;
  MeshView mesh;
};

// Encodes several meshes as one file, in their order:
//  - glTF / GLB: per entry one mesh (with "name") of one triangle primitive and one node (with
//    "name", no transform) that instances it; scene 0 lists every node. Each primitive has its own
//    accessors, so indices stay per mesh. A reader that merges the scene's primitives gets the
//    sum of the vertex and triangle counts.
//  - OBJ: a header line "# coabstract mesh scene: K meshes, V vertices, T triangles", then per
//    entry "o <name>", its "v" and "vn" lines and its faces, with indices offset by the positions
//    (and normals) of the entries before it.
// Errors: kInvalidArgument (no mesh; a bad name or an invalid mesh as for encodeMesh, the message
// naming "mesh k"), kUnsupported (another format), kLimitExceeded (a glTF buffer over 2^32 - 1
// bytes in all, or out of memory).
Result<std::string> encodeMeshScene(std::span<const NamedMeshView> meshes, MeshFormat format);

// encodeMeshScene, then writeFileAtomic. Errors name the path.
Status writeMeshScene(const std::filesystem::path& path, std::span<const NamedMeshView> meshes,
                      MeshFormat format);

}  // namespace coab::mesh
