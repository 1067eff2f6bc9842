// Mesh loading: OBJ, glTF 2.0 / GLB, PLY (ascii, binary little and big endian), OFF, STL (ascii
// and binary, including binary files whose 80-byte header starts with "solid").
//
// Contract, for every format:
//  - Nothing in a file is trusted. Counts are checked against the bytes left in the file before
//    anything is allocated from them, indices are range-checked, every coordinate must be finite,
//    glTF URIs may only be data: URIs or relative paths that stay inside the model's folder,
//    glTF accessors are checked against their buffer views and buffers, JSON nesting is bounded.
//  - A bad file yields an Error whose message starts with the file's name and says what is wrong.
//    No input crashes, hangs, or makes the loader allocate out of proportion to the file's size.
//  - The format is chosen by content; the extension only breaks ties (an ".stl" that is really an
//    OBJ loads as OBJ, with a warning).
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "coab/core/file_io.h"
#include "coab/core/result.h"
#include "coab/mesh/triangle_mesh.h"

namespace coab::mesh {

enum class MeshFormat { kObj, kGltf, kGlb, kPly, kOff, kStl };

// "obj", "gltf", "glb", "ply", "off", "stl".
std::string_view formatName(MeshFormat format);

// Parses a format name or file extension ("OBJ", "stl", "glb"); nullopt when unknown.
std::optional<MeshFormat> formatFromName(std::string_view name);

// Guesses the format from the first bytes (magic numbers, keywords) and, for binary STL, the size
// rule 84 + 50 n. `extension_hint` (lower case, may be empty) breaks ties between text formats.
// Returns nullopt when nothing matches.
std::optional<MeshFormat> detectFormat(std::string_view bytes, std::string_view extension_hint);

struct LoadOptions {
  std::uint64_t max_file_bytes = kDefaultMaxFileBytes;  // bound on the file and on external buffers
  // Upper bound on vertices and triangles after expansion (fan triangulation, glTF instancing).
  std::uint64_t max_elements = std::uint64_t{1} << 28;
};

// What the load report says about the file (counts as defined in the `coabstract info` contract).
struct LoadReport {
  std::string file;  // the path as given
  MeshFormat format = MeshFormat::kObj;
  std::uint64_t vertices = 0;   // positions as stored, before welding or dropping
  std::uint64_t triangles = 0;  // after fan triangulation, before dropping degenerate ones
  std::uint64_t dropped_degenerate = 0;
  std::uint64_t unreferenced_vertices = 0;
  std::vector<std::string> warnings;
};

struct LoadedMesh {
  TriangleMesh mesh;
  LoadReport report;
};

// Reads and parses a file into a RawMesh without finalizing it (no triangle dropped).
// `format` forces a format; otherwise it is detected. `report` (optional) receives the format and
// raw counts. Errors name `path`.
Result<RawMesh> readRawMesh(const std::filesystem::path& path, const LoadOptions& options = {},
                            LoadReport* report = nullptr);

// The same from bytes already in memory. `name` is used in messages; `base_dir` is where relative
// glTF URIs resolve (empty: external files are refused). `format` nullopt = detect.
Result<RawMesh> parseRawMesh(std::string_view bytes, std::string_view name,
                             std::optional<MeshFormat> format,
                             const std::filesystem::path& base_dir, const LoadOptions& options = {},
                             LoadReport* report = nullptr);

// readRawMesh + buildTriangleMesh, with the report filled in.
Result<LoadedMesh> loadMesh(const std::filesystem::path& path, const LoadOptions& options = {});

}  // namespace coab::mesh
