// Internal interface between the format dispatcher (mesh_io.cpp) and the per-format readers.
//
// Each reader parses bytes already in memory and returns a RawMesh whose indices are all in range
// and whose coordinates are all finite. Error messages do not repeat the file name (the dispatcher
// prefixes "<file>: <format>: "); they say what is wrong and where (line number, element index,
// byte offset) so a person can find it.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "coab/core/result.h"
#include "coab/mesh/mesh_io.h"
#include "coab/mesh/triangle_mesh.h"

namespace coab::mesh::detail {

struct ReadContext {
  std::filesystem::path base_dir;  // folder for relative glTF URIs; empty = no external files
  LoadOptions options;
};

Result<RawMesh> readObj(std::string_view bytes, const ReadContext& ctx);
Result<RawMesh> readGltf(std::string_view bytes, const ReadContext& ctx, bool binary);
Result<RawMesh> readPly(std::string_view bytes, const ReadContext& ctx);
Result<RawMesh> readOff(std::string_view bytes, const ReadContext& ctx);
Result<RawMesh> readStl(std::string_view bytes, const ReadContext& ctx);

// Appends the fan triangulation (v0, v[k], v[k+1]) of a polygon with `count` >= 3 corners whose
// indices are already range-checked. Polygons with fewer than 3 corners add nothing.
template <typename IndexAt>
inline void appendFan(RawMesh& mesh, std::size_t count, IndexAt index_at) {
  for (std::size_t k = 1; k + 1 < count; ++k) {
    mesh.triangles.push_back({index_at(0), index_at(k), index_at(k + 1)});
  }
}

// Collects non-fatal oddities by kind, so a file with a million bad faces gives one line, not a
// million: appendTo writes one warning per kind, "<kind>: <count> (first at <where>)".
class WarningTally {
 public:
  void add(const std::string& kind, const std::string& where) {
    for (Entry& e : entries_) {
      if (e.kind == kind) {
        ++e.count;
        return;
      }
    }
    entries_.push_back({kind, where, 1});
  }
  void appendTo(std::vector<std::string>* out) const {
    for (const Entry& e : entries_) {
      out->push_back(e.kind + ": " + std::to_string(e.count) + " (first at " + e.where + ")");
    }
  }

 private:
  struct Entry {
    std::string kind;
    std::string where;
    std::uint64_t count;
  };
  std::vector<Entry> entries_;
};

}  // namespace coab::mesh::detail
