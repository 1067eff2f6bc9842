// Mesh writers: OBJ, glTF 2.0 with an embedded base64 buffer, and GLB (see mesh_writer.h for the
// references). The glTF JSON is written by hand in a fixed member order, so output bytes depend on
// the mesh alone.
#include "coab/mesh/mesh_writer.h"

#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <new>
#include <string>
#include <utility>
#include <vector>

#include <glm/common.hpp>

#include "coab/core/file_io.h"
#include "coab/core/utf8.h"

namespace coab::mesh {

namespace {

constexpr std::uint32_t kGlbMagic = 0x46546C67;   // "glTF"
constexpr std::uint32_t kChunkJson = 0x4E4F534A;  // "JSON"
constexpr std::uint32_t kChunkBin = 0x004E4942;   // "BIN\0"
constexpr std::uint32_t kComponentFloat = 5126;
constexpr std::uint32_t kComponentUInt = 5125;
constexpr std::uint32_t kTargetArray = 34962;
constexpr std::uint32_t kTargetElementArray = 34963;

std::string floatText(float v) {
  char buf[48];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

void appendU32(std::string& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i)
    out.push_back(static_cast<char>(static_cast<std::uint8_t>(v >> (8 * i))));
}

void appendVec3(std::string& out, const glm::vec3& v) {
  for (int k = 0; k < 3; ++k)
    appendU32(out, std::bit_cast<std::uint32_t>(v[k]));
}

bool finite3(const glm::vec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

Status checkMesh(const MeshView& m) {
  if (m.triangles.empty()) return makeError(ErrorCode::kInvalidArgument, "mesh has no triangles");
  if (!m.normals.empty() && m.normals.size() != m.positions.size()) {
    return makeError(ErrorCode::kInvalidArgument,
                     std::to_string(m.normals.size()) + " normals for " +
                         std::to_string(m.positions.size()) + " positions");
  }
  for (std::size_t i = 0; i < m.positions.size(); ++i) {
    if (!finite3(m.positions[i])) {
      return makeError(ErrorCode::kInvalidArgument,
                       "position " + std::to_string(i) + " is not finite");
    }
  }
  for (std::size_t i = 0; i < m.normals.size(); ++i) {
    if (!finite3(m.normals[i])) {
      return makeError(ErrorCode::kInvalidArgument,
                       "normal " + std::to_string(i) + " is not finite");
    }
  }
  for (std::size_t t = 0; t < m.triangles.size(); ++t) {
    for (int k = 0; k < 3; ++k) {
      if (m.triangles[t][k] >= m.positions.size()) {
        return makeError(ErrorCode::kInvalidArgument,
                         "triangle " + std::to_string(t) + ": index " +
                             std::to_string(m.triangles[t][k]) + " out of range (" +
                             std::to_string(m.positions.size()) + " vertices)");
      }
    }
  }
  return Status::Ok();
}

Status checkName(const std::string& name) {
  if (name.empty()) return makeError(ErrorCode::kInvalidArgument, "the name is empty");
  if (name.size() > kMaxMeshNameBytes) {
    return makeError(ErrorCode::kInvalidArgument, "the name is " + std::to_string(name.size()) +
                                                      " bytes (at most " +
                                                      std::to_string(kMaxMeshNameBytes) + ")");
  }
  for (const char c : name) {
    const auto b = static_cast<std::uint8_t>(c);
    if (b < 0x20 || b == 0x7F) {
      return makeError(ErrorCode::kInvalidArgument, "the name holds a control character");
    }
  }
  if (!isValidUtf8(name)) return makeError(ErrorCode::kInvalidArgument, "the name is not UTF-8");
  return Status::Ok();
}

// A checked name as a JSON string: only '"' and '\\' need escaping (no control characters).
std::string jsonString(const std::string& text) {
  std::string out = "\"";
  for (const char c : text) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  out += '"';
  return out;
}

// The meshes as one OBJ text. A scene (several named meshes) gets its own header line and an
// "o <name>" line before each mesh; the single-mesh form has neither name nor "o" line. OBJ
// indices are global: a mesh's "v" indices follow all earlier meshes' positions and its "vn"
// indices all earlier meshes' normals (a mesh without normals adds none).
std::string encodeObj(std::span<const NamedMeshView> meshes, bool scene) {
  std::size_t vertices = 0, triangles = 0;
  for (const NamedMeshView& e : meshes) {
    vertices += e.mesh.positions.size();
    triangles += e.mesh.triangles.size();
  }
  std::string out;
  out.reserve(vertices * 64 + triangles * 32 + meshes.size() * 64);
  if (scene) {
    out += "# coabstract mesh scene: " + std::to_string(meshes.size()) + " meshes, " +
           std::to_string(vertices) + " vertices, " + std::to_string(triangles) + " triangles\n";
  } else {
    out += "# coabstract mesh: " + std::to_string(vertices) + " vertices, " +
           std::to_string(triangles) + " triangles\n";
  }
  std::uint64_t position_base = 1;  // OBJ indices count from 1
  std::uint64_t normal_base = 1;
  for (const NamedMeshView& e : meshes) {
    const MeshView& m = e.mesh;
    if (!e.name.empty()) out += "o " + e.name + "\n";
    for (const glm::vec3& p : m.positions) {
      out += "v " + floatText(p.x) + " " + floatText(p.y) + " " + floatText(p.z) + "\n";
    }
    for (const glm::vec3& n : m.normals) {
      out += "vn " + floatText(n.x) + " " + floatText(n.y) + " " + floatText(n.z) + "\n";
    }
    const bool normals = !m.normals.empty();
    for (const glm::uvec3& t : m.triangles) {
      out += "f";
      for (int k = 0; k < 3; ++k) {
        out += " " + std::to_string(position_base + t[k]);
        if (normals) out += "//" + std::to_string(normal_base + t[k]);
      }
      out += "\n";
    }
    position_base += m.positions.size();
    normal_base += m.normals.size();
  }
  return out;
}

std::string base64(std::string_view bytes) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const std::uint32_t v = (static_cast<std::uint8_t>(bytes[i]) << 16) |
                            (static_cast<std::uint8_t>(bytes[i + 1]) << 8) |
                            static_cast<std::uint8_t>(bytes[i + 2]);
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += kAlphabet[v & 63];
  }
  const std::size_t rest = bytes.size() - i;
  if (rest > 0) {
    std::uint32_t v = static_cast<std::uint8_t>(bytes[i]) << 16;
    if (rest == 2) v |= static_cast<std::uint8_t>(bytes[i + 1]) << 8;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += rest == 2 ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

struct GltfParts {
  std::string json;
  std::string bin;
};

// Where one mesh's data lies in the shared buffer, and its first accessor (and buffer view):
// indices at `first`, positions at first + 1, normals (when given) at first + 2.
struct MeshLayout {
  std::uint64_t index_offset = 0;
  std::uint64_t index_bytes = 0;
  std::uint64_t position_bytes = 0;
  std::uint64_t normal_bytes = 0;
  std::size_t first = 0;
};

// The buffer and the JSON for one or more meshes: one buffer holding, mesh after mesh, its
// indices, positions and normals; per mesh one buffer view and one accessor for each of those,
// one mesh with one triangle primitive and one node (with the mesh's name when it has one); one
// scene listing every node. `embed_uri` puts the buffer in a data URI.
Result<GltfParts> encodeGltfParts(std::span<const NamedMeshView> meshes, bool embed_uri) {
  std::vector<MeshLayout> layout(meshes.size());
  std::uint64_t total = 0;
  std::size_t accessors = 0;
  for (std::size_t k = 0; k < meshes.size(); ++k) {
    const MeshView& m = meshes[k].mesh;
    MeshLayout& l = layout[k];
    l.index_offset = total;
    l.index_bytes = m.triangles.size() * std::uint64_t{12};
    l.position_bytes = m.positions.size() * std::uint64_t{12};
    l.normal_bytes = m.normals.size() * std::uint64_t{12};
    l.first = accessors;
    accessors += m.normals.empty() ? 2 : 3;
    total += l.index_bytes + l.position_bytes + l.normal_bytes;
    if (total > std::numeric_limits<std::uint32_t>::max() - 1024) {
      return makeError(
          ErrorCode::kLimitExceeded,
          "glTF: the buffer would be over " + std::to_string(total) + " bytes (over 4 GiB)");
    }
  }

  GltfParts parts;
  parts.bin.reserve(total);
  std::vector<std::pair<glm::vec3, glm::vec3>> bounds(meshes.size());
  for (std::size_t k = 0; k < meshes.size(); ++k) {
    const MeshView& m = meshes[k].mesh;
    for (const glm::uvec3& t : m.triangles) {
      for (int c = 0; c < 3; ++c)
        appendU32(parts.bin, t[c]);
    }
    glm::vec3 lo(std::numeric_limits<float>::infinity());
    glm::vec3 hi(-std::numeric_limits<float>::infinity());
    for (const glm::vec3& p : m.positions) {
      appendVec3(parts.bin, p);
      lo = glm::min(lo, p);
      hi = glm::max(hi, p);
    }
    for (const glm::vec3& n : m.normals)
      appendVec3(parts.bin, n);
    if (m.positions.empty()) lo = hi = glm::vec3(0.0f);
    bounds[k] = {lo, hi};
  }

  auto vec = [](const glm::vec3& v) {
    return "[" + floatText(v.x) + "," + floatText(v.y) + "," + floatText(v.z) + "]";
  };
  auto index = [](std::size_t i) { return std::to_string(i); };
  auto named = [](const NamedMeshView& e) {
    return e.name.empty() ? std::string() : ",\"name\":" + jsonString(e.name);
  };
  std::string& j = parts.json;
  j += "{\"asset\":{\"version\":\"2.0\",\"generator\":\"coabstract\"},";
  j += "\"scene\":0,\"scenes\":[{\"nodes\":[";
  for (std::size_t k = 0; k < meshes.size(); ++k)
    j += (k ? "," : "") + index(k);
  j += "]}],\"nodes\":[";
  for (std::size_t k = 0; k < meshes.size(); ++k)
    j += (k ? ",{\"mesh\":" : "{\"mesh\":") + index(k) + named(meshes[k]) + "}";
  j += "],\"meshes\":[";
  for (std::size_t k = 0; k < meshes.size(); ++k) {
    const std::size_t a = layout[k].first;
    if (k) j += ",";
    j += "{\"primitives\":[{\"attributes\":{\"POSITION\":" + index(a + 1);
    if (!meshes[k].mesh.normals.empty()) j += ",\"NORMAL\":" + index(a + 2);
    j += "},\"indices\":" + index(a) + ",\"mode\":4}]" + named(meshes[k]) + "}";
  }
  j += "],";
  j += "\"buffers\":[{\"byteLength\":" + std::to_string(total);
  if (embed_uri) j += ",\"uri\":\"data:application/octet-stream;base64," + base64(parts.bin) + "\"";
  j += "}],";
  auto view = [](std::uint64_t offset, std::uint64_t bytes, std::uint32_t target) {
    return "{\"buffer\":0,\"byteOffset\":" + std::to_string(offset) +
           ",\"byteLength\":" + std::to_string(bytes) + ",\"target\":" + std::to_string(target) +
           "}";
  };
  j += "\"bufferViews\":[";
  for (std::size_t k = 0; k < meshes.size(); ++k) {
    const MeshLayout& l = layout[k];
    if (k) j += ",";
    j += view(l.index_offset, l.index_bytes, kTargetElementArray) + ",";
    j += view(l.index_offset + l.index_bytes, l.position_bytes, kTargetArray);
    if (!meshes[k].mesh.normals.empty()) {
      j += "," +
           view(l.index_offset + l.index_bytes + l.position_bytes, l.normal_bytes, kTargetArray);
    }
  }
  j += "],\"accessors\":[";
  for (std::size_t k = 0; k < meshes.size(); ++k) {
    const MeshView& m = meshes[k].mesh;
    const std::size_t a = layout[k].first;
    if (k) j += ",";
    j += "{\"bufferView\":" + index(a) + ",\"componentType\":" + std::to_string(kComponentUInt) +
         ",\"count\":" + std::to_string(m.triangles.size() * 3) + ",\"type\":\"SCALAR\"},";
    j += "{\"bufferView\":" + index(a + 1) +
         ",\"componentType\":" + std::to_string(kComponentFloat) +
         ",\"count\":" + std::to_string(m.positions.size()) +
         ",\"type\":\"VEC3\",\"min\":" + vec(bounds[k].first) +
         ",\"max\":" + vec(bounds[k].second) + "}";
    if (!m.normals.empty()) {
      j += ",{\"bufferView\":" + index(a + 2) +
           ",\"componentType\":" + std::to_string(kComponentFloat) +
           ",\"count\":" + std::to_string(m.normals.size()) + ",\"type\":\"VEC3\"}";
    }
  }
  j += "]}";
  return parts;
}

std::string encodeGlb(GltfParts parts) {
  while (parts.json.size() % 4 != 0)
    parts.json.push_back(' ');
  while (parts.bin.size() % 4 != 0)
    parts.bin.push_back('\0');
  const std::uint32_t length =
      static_cast<std::uint32_t>(12 + 8 + parts.json.size() + 8 + parts.bin.size());
  std::string out;
  out.reserve(length);
  appendU32(out, kGlbMagic);
  appendU32(out, 2);
  appendU32(out, length);
  appendU32(out, static_cast<std::uint32_t>(parts.json.size()));
  appendU32(out, kChunkJson);
  out += parts.json;
  appendU32(out, static_cast<std::uint32_t>(parts.bin.size()));
  appendU32(out, kChunkBin);
  out += parts.bin;
  return out;
}

// Encodes checked meshes; `scene` selects the scene form of the OBJ header.
Result<std::string> encodeChecked(std::span<const NamedMeshView> meshes, MeshFormat format,
                                  bool scene) {
  try {
    switch (format) {
      case MeshFormat::kObj:
        return encodeObj(meshes, scene);
      case MeshFormat::kGltf: {
        Result<GltfParts> parts = encodeGltfParts(meshes, /*embed_uri=*/true);
        if (!parts.ok()) return parts.error();
        return std::move(parts->json);
      }
      case MeshFormat::kGlb: {
        Result<GltfParts> parts = encodeGltfParts(meshes, /*embed_uri=*/false);
        if (!parts.ok()) return parts.error();
        return encodeGlb(std::move(parts).value());
      }
      default:
        return makeError(ErrorCode::kUnsupported, "cannot write " +
                                                      std::string(formatName(format)) +
                                                      " (obj, gltf and glb are supported)");
    }
  } catch (const std::bad_alloc&) {
    return makeError(ErrorCode::kLimitExceeded, "mesh encoding: out of memory");
  }
}

}  // namespace

Result<std::string> encodeMesh(const MeshView& mesh, MeshFormat format) {
  COAB_TRY(checkMesh(mesh));
  const NamedMeshView one[1] = {{std::string(), mesh}};
  return encodeChecked(one, format, /*scene=*/false);
}

Status writeMesh(const std::filesystem::path& path, const MeshView& mesh, MeshFormat format) {
  Result<std::string> bytes = encodeMesh(mesh, format);
  if (!bytes.ok()) return bytes.error().withContext(path.string());
  return writeFileAtomic(path, *bytes);
}

Result<std::string> encodeMeshScene(std::span<const NamedMeshView> meshes, MeshFormat format) {
  if (meshes.empty()) return makeError(ErrorCode::kInvalidArgument, "mesh scene: no mesh");
  for (std::size_t k = 0; k < meshes.size(); ++k) {
    const std::string what = "mesh scene: mesh " + std::to_string(k);
    Status name_ok = checkName(meshes[k].name);
    if (!name_ok.ok()) return name_ok.error().withContext(what);
    Status mesh_ok = checkMesh(meshes[k].mesh);
    if (!mesh_ok.ok()) return mesh_ok.error().withContext(what + " (" + meshes[k].name + ")");
  }
  return encodeChecked(meshes, format, /*scene=*/true);
}

Status writeMeshScene(const std::filesystem::path& path, std::span<const NamedMeshView> meshes,
                      MeshFormat format) {
  Result<std::string> bytes = encodeMeshScene(meshes, format);
  if (!bytes.ok()) return bytes.error().withContext(path.string());
  return writeFileAtomic(path, *bytes);
}

}  // namespace coab::mesh
