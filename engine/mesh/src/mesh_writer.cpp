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

#include <glm/common.hpp>

#include "coab/core/file_io.h"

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

std::string encodeObj(const MeshView& m) {
  std::string out;
  out.reserve(m.positions.size() * 64 + m.triangles.size() * 32);
  out += "# coabstract mesh: " + std::to_string(m.positions.size()) + " vertices, " +
         std::to_string(m.triangles.size()) + " triangles\n";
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
      const std::string i = std::to_string(static_cast<std::uint64_t>(t[k]) + 1);
      out += " " + i;
      if (normals) out += "//" + i;
    }
    out += "\n";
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

// The buffer (indices, positions, normals) and the JSON; `embed_uri` puts the buffer in a data URI.
Result<GltfParts> encodeGltfParts(const MeshView& m, bool embed_uri) {
  const std::uint64_t index_bytes = m.triangles.size() * 12;
  const std::uint64_t position_bytes = m.positions.size() * 12;
  const std::uint64_t normal_bytes = m.normals.size() * 12;
  const std::uint64_t total = index_bytes + position_bytes + normal_bytes;
  if (total > std::numeric_limits<std::uint32_t>::max() - 1024) {
    return makeError(ErrorCode::kLimitExceeded,
                     "glTF: the buffer would be " + std::to_string(total) + " bytes (over 4 GiB)");
  }
  GltfParts parts;
  parts.bin.reserve(total);
  for (const glm::uvec3& t : m.triangles) {
    for (int k = 0; k < 3; ++k)
      appendU32(parts.bin, t[k]);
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

  auto vec = [](const glm::vec3& v) {
    return "[" + floatText(v.x) + "," + floatText(v.y) + "," + floatText(v.z) + "]";
  };
  const bool normals = !m.normals.empty();
  std::string& j = parts.json;
  j += "{\"asset\":{\"version\":\"2.0\",\"generator\":\"coabstract\"},";
  j += "\"scene\":0,\"scenes\":[{\"nodes\":[0]}],\"nodes\":[{\"mesh\":0}],";
  j += "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":1";
  if (normals) j += ",\"NORMAL\":2";
  j += "},\"indices\":0,\"mode\":4}]}],";
  j += "\"buffers\":[{\"byteLength\":" + std::to_string(total);
  if (embed_uri) j += ",\"uri\":\"data:application/octet-stream;base64," + base64(parts.bin) + "\"";
  j += "}],";
  j += "\"bufferViews\":[";
  j += "{\"buffer\":0,\"byteOffset\":0,\"byteLength\":" + std::to_string(index_bytes) +
       ",\"target\":" + std::to_string(kTargetElementArray) + "},";
  j += "{\"buffer\":0,\"byteOffset\":" + std::to_string(index_bytes) +
       ",\"byteLength\":" + std::to_string(position_bytes) +
       ",\"target\":" + std::to_string(kTargetArray) + "}";
  if (normals) {
    j += ",{\"buffer\":0,\"byteOffset\":" + std::to_string(index_bytes + position_bytes) +
         ",\"byteLength\":" + std::to_string(normal_bytes) +
         ",\"target\":" + std::to_string(kTargetArray) + "}";
  }
  j += "],\"accessors\":[";
  j += "{\"bufferView\":0,\"componentType\":" + std::to_string(kComponentUInt) +
       ",\"count\":" + std::to_string(m.triangles.size() * 3) + ",\"type\":\"SCALAR\"},";
  j += "{\"bufferView\":1,\"componentType\":" + std::to_string(kComponentFloat) +
       ",\"count\":" + std::to_string(m.positions.size()) +
       ",\"type\":\"VEC3\",\"min\":" + vec(lo) + ",\"max\":" + vec(hi) + "}";
  if (normals) {
    j += ",{\"bufferView\":2,\"componentType\":" + std::to_string(kComponentFloat) +
         ",\"count\":" + std::to_string(m.normals.size()) + ",\"type\":\"VEC3\"}";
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

}  // namespace

Result<std::string> encodeMesh(const MeshView& mesh, MeshFormat format) {
  COAB_TRY(checkMesh(mesh));
  try {
    switch (format) {
      case MeshFormat::kObj:
        return encodeObj(mesh);
      case MeshFormat::kGltf: {
        Result<GltfParts> parts = encodeGltfParts(mesh, /*embed_uri=*/true);
        if (!parts.ok()) return parts.error();
        return std::move(parts->json);
      }
      case MeshFormat::kGlb: {
        Result<GltfParts> parts = encodeGltfParts(mesh, /*embed_uri=*/false);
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

Status writeMesh(const std::filesystem::path& path, const MeshView& mesh, MeshFormat format) {
  Result<std::string> bytes = encodeMesh(mesh, format);
  if (!bytes.ok()) return bytes.error().withContext(path.string());
  return writeFileAtomic(path, *bytes);
}

}  // namespace coab::mesh
