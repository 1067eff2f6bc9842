// Mesh loading front end: format detection by content, dispatch to the per-format readers, and
// the load report. The readers (obj_reader.cpp, gltf_reader.cpp, ply_reader.cpp, off_reader.cpp,
// stl_reader.cpp) validate their input; this file adds the file-size bound, the element bound,
// and the "<file>: <format>: " prefix of every message.
#include "coab/mesh/mesh_io.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cstring>
#include <new>

#include "readers.h"

namespace coab::mesh {

namespace fs = std::filesystem;

std::string_view formatName(MeshFormat format) {
  switch (format) {
    case MeshFormat::kObj:
      return "obj";
    case MeshFormat::kGltf:
      return "gltf";
    case MeshFormat::kGlb:
      return "glb";
    case MeshFormat::kPly:
      return "ply";
    case MeshFormat::kOff:
      return "off";
    case MeshFormat::kStl:
      return "stl";
  }
  return "unknown";
}

std::optional<MeshFormat> formatFromName(std::string_view name) {
  std::string lower(name);
  if (!lower.empty() && lower[0] == '.') lower.erase(0, 1);
  for (char& c : lower)
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  static constexpr std::array<MeshFormat, 6> kAll = {MeshFormat::kObj, MeshFormat::kGltf,
                                                     MeshFormat::kGlb, MeshFormat::kPly,
                                                     MeshFormat::kOff, MeshFormat::kStl};
  for (MeshFormat f : kAll) {
    if (lower == formatName(f)) return f;
  }
  return std::nullopt;
}

namespace {

bool startsWith(std::string_view s, std::string_view prefix) {
  return s.size() >= prefix.size() && s.compare(0, prefix.size(), prefix) == 0;
}

// Skips leading whitespace (and a UTF-8 byte order mark).
std::string_view skipLeadingSpace(std::string_view s) {
  if (startsWith(s, "\xEF\xBB\xBF")) s.remove_prefix(3);
  std::size_t i = 0;
  while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i])))
    ++i;
  return s.substr(i);
}

bool startsWithNoCase(std::string_view s, std::string_view prefix) {
  if (s.size() < prefix.size()) return false;
  for (std::size_t i = 0; i < prefix.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(s[i])) != prefix[i]) return false;
  }
  return true;
}

// OFF files start with an optional [ST][C][N][4][n] prefix before "OFF", then whitespace.
bool looksLikeOff(std::string_view text) {
  std::size_t i = 0;
  if (startsWith(text, "ST")) i = 2;
  for (char c : {'C', 'N', '4', 'n'}) {
    if (i < text.size() && text[i] == c) ++i;
  }
  if (text.compare(i, 3, "OFF") != 0 || text.size() < i + 3) return false;
  return text.size() == i + 3 || std::isspace(static_cast<unsigned char>(text[i + 3]));
}

bool binaryStlSizeMatches(std::string_view bytes) {
  if (bytes.size() < 84) return false;
  std::uint32_t n = 0;
  for (int b = 3; b >= 0; --b)
    n = (n << 8) | static_cast<unsigned char>(bytes[80 + b]);
  return bytes.size() == 84 + 50 * static_cast<std::uint64_t>(n);
}

// True when the first bytes contain a NUL or many control characters: a binary file.
bool looksBinary(std::string_view bytes) {
  const std::size_t n = std::min<std::size_t>(bytes.size(), 512);
  for (std::size_t i = 0; i < n; ++i) {
    const unsigned char c = static_cast<unsigned char>(bytes[i]);
    if (c == 0) return true;
  }
  return false;
}

// OBJ statements that may open a file.
bool looksLikeObj(std::string_view text) {
  // Scan the first few non-empty lines: OBJ lines start with a known keyword or '#'.
  static constexpr std::array<std::string_view, 14> kKeywords = {
      "v ", "vt ", "vn ", "vp ",     "f ",      "g ",  "o ",
      "s ", "l ",  "p ",  "mtllib ", "usemtl ", "v\t", "f\t"};
  std::size_t pos = 0;
  int examined = 0;
  while (pos < text.size() && examined < 32) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = skipLeadingSpace(text.substr(pos, end - pos));
    pos = end + 1;
    if (line.empty()) continue;
    ++examined;
    if (line[0] == '#') continue;
    for (std::string_view k : kKeywords) {
      if (startsWith(line, k)) return true;
    }
    return false;
  }
  return false;
}

}  // namespace

std::optional<MeshFormat> detectFormat(std::string_view bytes, std::string_view extension_hint) {
  const std::optional<MeshFormat> hinted = formatFromName(extension_hint);
  if (startsWith(bytes, "glTF")) return MeshFormat::kGlb;
  if (startsWith(bytes, "ply\n") || startsWith(bytes, "ply\r\n")) return MeshFormat::kPly;
  // Binary STL has no magic: an 80-byte header (which may even say "solid") and a count whose size
  // rule 84 + 50 n matches the file exactly.
  if (binaryStlSizeMatches(bytes)) return MeshFormat::kStl;
  const std::string_view text = skipLeadingSpace(bytes);
  if (looksLikeOff(text)) return MeshFormat::kOff;
  if (!text.empty() && text[0] == '{') return MeshFormat::kGltf;
  if (startsWithNoCase(text, "solid") && !looksBinary(bytes)) return MeshFormat::kStl;
  if (!looksBinary(bytes) && looksLikeObj(bytes)) return MeshFormat::kObj;
  // Nothing matched by content: a binary file named .stl is a (malformed) binary STL, so the STL
  // reader can say what is wrong with it; any other hint is tried as named.
  if (hinted) return hinted;
  return std::nullopt;
}

namespace {

Result<RawMesh> dispatch(std::string_view bytes, MeshFormat format,
                         const detail::ReadContext& ctx) {
  switch (format) {
    case MeshFormat::kObj:
      return detail::readObj(bytes, ctx);
    case MeshFormat::kGltf:
      return detail::readGltf(bytes, ctx, /*binary=*/false);
    case MeshFormat::kGlb:
      return detail::readGltf(bytes, ctx, /*binary=*/true);
    case MeshFormat::kPly:
      return detail::readPly(bytes, ctx);
    case MeshFormat::kOff:
      return detail::readOff(bytes, ctx);
    case MeshFormat::kStl:
      return detail::readStl(bytes, ctx);
  }
  return makeError(ErrorCode::kInternal, "unknown format");
}

}  // namespace

Result<RawMesh> parseRawMesh(std::string_view bytes, std::string_view name,
                             std::optional<MeshFormat> format, const fs::path& base_dir,
                             const LoadOptions& options, LoadReport* report) {
  const std::string file(name);
  if (bytes.size() > options.max_file_bytes) {
    return makeError(ErrorCode::kLimitExceeded, file + ": " + std::to_string(bytes.size()) +
                                                    " bytes, over the limit of " +
                                                    std::to_string(options.max_file_bytes));
  }
  const std::string ext = lowerExtension(fs::path(file));
  std::vector<std::string> warnings;
  if (!format) {
    format = detectFormat(bytes, ext);
    if (!format) {
      if (bytes.empty()) return makeError(ErrorCode::kEmpty, file + ": file is empty");
      return makeError(ErrorCode::kParseError,
                       file +
                           ": not a mesh file this program can read (no OBJ, glTF, GLB, PLY, "
                           "OFF or STL signature found)");
    }
    const std::optional<MeshFormat> hinted = formatFromName(ext);
    const bool gltf_pair = hinted &&
                           (*hinted == MeshFormat::kGltf || *hinted == MeshFormat::kGlb) &&
                           (*format == MeshFormat::kGltf || *format == MeshFormat::kGlb);
    if (hinted && *hinted != *format && !gltf_pair) {
      warnings.push_back("extension says " + std::string(formatName(*hinted)) +
                         " but the content is " + std::string(formatName(*format)) +
                         "; reading it as " + std::string(formatName(*format)));
    }
  }
  const std::string prefix = file + ": " + std::string(formatName(*format));
  detail::ReadContext ctx{base_dir, options};
  Result<RawMesh> raw = [&]() -> Result<RawMesh> {
    try {
      return dispatch(bytes, *format, ctx);
    } catch (const std::bad_alloc&) {
      return makeError(ErrorCode::kLimitExceeded, "out of memory while reading");
    } catch (const std::exception& e) {
      return makeError(ErrorCode::kInternal, std::string("unexpected exception: ") + e.what());
    }
  }();
  if (!raw.ok()) return raw.error().withContext(prefix);
  RawMesh& mesh = raw.value();
  if (mesh.positions.size() > options.max_elements ||
      mesh.triangles.size() > options.max_elements) {
    return makeError(ErrorCode::kLimitExceeded,
                     prefix + ": " + std::to_string(mesh.positions.size()) + " vertices and " +
                         std::to_string(mesh.triangles.size()) + " triangles exceed the limit of " +
                         std::to_string(options.max_elements));
  }
  mesh.warnings.insert(mesh.warnings.begin(), warnings.begin(), warnings.end());
  if (report) {
    report->file = file;
    report->format = *format;
    report->vertices = mesh.positions.size();
    report->triangles = mesh.triangles.size();
    report->warnings = mesh.warnings;
  }
  return raw;
}

Result<RawMesh> readRawMesh(const fs::path& path, const LoadOptions& options, LoadReport* report) {
  Result<std::string> bytes = readFile(path, options.max_file_bytes);
  if (!bytes.ok()) return bytes.error();
  // Relative glTF URIs resolve against the model's own folder ("." for a bare file name).
  const fs::path base_dir = path.has_parent_path() ? path.parent_path() : fs::path(".");
  return parseRawMesh(bytes.value(), path.string(), std::nullopt, base_dir, options, report);
}

Result<LoadedMesh> loadMesh(const fs::path& path, const LoadOptions& options) {
  LoadedMesh loaded;
  Result<RawMesh> raw = readRawMesh(path, options, &loaded.report);
  if (!raw.ok()) return raw.error();
  BuildStats stats;
  Result<TriangleMesh> mesh = buildTriangleMesh(std::move(raw).value(), &stats);
  if (!mesh.ok()) {
    return mesh.error().withContext(path.string() + ": " +
                                    std::string(formatName(loaded.report.format)));
  }
  loaded.mesh = std::move(mesh).value();
  loaded.report.dropped_degenerate = stats.dropped_degenerate;
  loaded.report.unreferenced_vertices = stats.unreferenced_vertices;
  return loaded;
}

}  // namespace coab::mesh
