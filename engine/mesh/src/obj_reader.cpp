// OBJ reader: the geometry of a Wavefront .obj file ('v' vertex and 'f' face records), parsed by
// tinyobjloader and fan-triangulated here.
//
// References:
//   Wavefront Technologies, "Object Files (.obj)", Appendix B1 of the Advanced Visualizer manual:
//   'v x y z [w]' records, 'f v1[/vt1][/vn1] v2 ...' records with 1-based indices, negative
//   indices counting back from the last vertex defined so far.
//   tinyobjloader 2.0.0rc10 (Debian libtinyobjloader-dev), tinyobj::LoadObjWithCallback.
//
// Why a validating scan runs before tinyobjloader. tinyobjloader is lenient where this engine must
// not be: it reads an unparseable coordinate ("nan", "inf", "1e", "abc") as 0 without a word,
// reads indices with atoi (undefined behaviour past INT_MAX), and its LoadObj() API stores each
// polygon's corner count in an unsigned char, so a face with 300 corners would silently corrupt
// the face list. Therefore:
//   1. scanObj() walks the lines exactly as tinyobjloader splits them and checks every 'v' and 'f'
//      record lexically: three decimal coordinates; corner indices that are integers in int range,
//      not 0, relative ones not reaching before the first vertex, absolute ones within the final
//      vertex count. Errors carry line numbers. It also counts vertices and triangles, so storage
//      is reserved exactly and the element limit is enforced before anything is allocated.
//   2. tinyobjloader's callback API parses the same bytes from memory (an istream over them, no
//      copy). The vertex callback stores coordinates and checks them finite (a well-formed "1e39"
//      overflows a float); the face callback receives each face whole, with any number of
//      corners, resolves and range-checks every index again and appends the fan
//      (v0, v[k], v[k+1]).
// Groups, objects, materials, normals and texture coordinates are ignored. 'mtllib' goes to a
// MaterialReader that loads nothing, so no file is ever opened whatever path the record names.
#include <tiny_obj_loader.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <exception>
#include <istream>
#include <limits>
#include <map>
#include <new>
#include <optional>
#include <streambuf>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "readers.h"

namespace coab::mesh::detail {
namespace {

bool isBlank(char c) {
  return c == ' ' || c == '\t';
}  // tinyobjloader's IS_SPACE
bool isDigit(char c) {
  return c >= '0' && c <= '9';
}

std::string atLine(std::size_t line) {
  return "line " + std::to_string(line);
}

// Splits text into lines the way tinyobjloader's safeGetline does: "\n", "\r\n" and a lone "\r"
// each end a line, and a last line without an ending still counts.
class LineCursor {
 public:
  explicit LineCursor(std::string_view text) : text_(text) {}

  // The next line without its ending; false at the end of the text.
  bool next(std::string_view* line) {
    if (pos_ >= text_.size()) return false;
    const std::size_t start = pos_;
    std::size_t end = start;
    while (end < text_.size() && text_[end] != '\n' && text_[end] != '\r')
      ++end;
    *line = text_.substr(start, end - start);
    pos_ = end;
    if (pos_ < text_.size()) {
      if (text_[pos_] == '\r' && pos_ + 1 < text_.size() && text_[pos_ + 1] == '\n') ++pos_;
      ++pos_;
    }
    ++line_number_;
    return true;
  }
  std::size_t lineNumber() const { return line_number_; }  // 1-based, of the last line returned

 private:
  std::string_view text_;
  std::size_t pos_ = 0;
  std::size_t line_number_ = 0;
};

// The record kinds the reader cares about, recognized as tinyobjloader recognizes them: after
// leading blanks, the keyword followed by a blank. A line that is just "f" is no record for
// tinyobjloader; it is reported here as an empty face.
enum class Record { kOther, kVertex, kFace, kEmptyFace, kLineOrPoint };

Record classify(std::string_view line, std::string_view* rest) {
  std::size_t i = 0;
  while (i < line.size() && isBlank(line[i]))
    ++i;
  if (i >= line.size()) return Record::kOther;
  const char c0 = line[i];
  if (i + 1 == line.size()) return c0 == 'f' ? Record::kEmptyFace : Record::kOther;
  if (!isBlank(line[i + 1])) return Record::kOther;
  *rest = line.substr(i + 2);
  switch (c0) {
    case 'v':
      return Record::kVertex;
    case 'f':
      return Record::kFace;
    case 'l':
    case 'p':
      return Record::kLineOrPoint;
    default:
      return Record::kOther;
  }
}

// Blank-separated tokens of a record's remainder.
class Tokens {
 public:
  explicit Tokens(std::string_view s) : s_(s) {}
  bool next(std::string_view* token) {
    while (pos_ < s_.size() && isBlank(s_[pos_]))
      ++pos_;
    if (pos_ >= s_.size()) return false;
    const std::size_t start = pos_;
    while (pos_ < s_.size() && !isBlank(s_[pos_]))
      ++pos_;
    *token = s_.substr(start, pos_ - start);
    return true;
  }

 private:
  std::string_view s_;
  std::size_t pos_ = 0;
};

// True when `t` is a decimal number that tinyobjloader's tryParseDouble reads completely:
//   [+-] ( digits [ "." digits* ] | "." digits ) [ ("e"|"E") [+-] digits ]
// with at most 9 exponent digits (tinyobjloader gives up, returning 0, on exponents past
// 214748364). Anything else ("nan", "inf", "1e", "1.5abc", "0x10") tinyobjloader would read as
// 0 or as a prefix, so it is refused here.
bool isObjDecimal(std::string_view t) {
  std::size_t i = 0;
  const std::size_t n = t.size();
  if (i < n && (t[i] == '+' || t[i] == '-')) ++i;
  std::size_t int_digits = 0;
  while (i < n && isDigit(t[i])) {
    ++i;
    ++int_digits;
  }
  std::size_t frac_digits = 0;
  if (i < n && t[i] == '.') {
    ++i;
    while (i < n && isDigit(t[i])) {
      ++i;
      ++frac_digits;
    }
  }
  if (int_digits == 0 && frac_digits == 0) return false;
  if (i < n && (t[i] == 'e' || t[i] == 'E')) {
    ++i;
    if (i < n && (t[i] == '+' || t[i] == '-')) ++i;
    std::size_t exp_digits = 0;
    while (i < n && isDigit(t[i])) {
      ++i;
      ++exp_digits;
    }
    if (exp_digits == 0 || exp_digits > 9) return false;
  }
  return i == n;
}

// Parses "[+-]digits" into *value when it fits in an int (what atoi can return without undefined
// behaviour).
enum class IntParse { kOk, kNotInteger, kTooLarge };

IntParse parseObjInt(std::string_view t, std::int64_t* value) {
  std::size_t i = 0;
  bool negative = false;
  if (i < t.size() && (t[i] == '+' || t[i] == '-')) {
    negative = t[i] == '-';
    ++i;
  }
  if (i >= t.size()) return IntParse::kNotInteger;
  std::int64_t v = 0;
  bool too_large = false;
  for (; i < t.size(); ++i) {
    if (!isDigit(t[i])) return IntParse::kNotInteger;
    if (!too_large) v = v * 10 + (t[i] - '0');
    if (v > std::numeric_limits<int>::max()) too_large = true;
  }
  if (too_large) return IntParse::kTooLarge;
  *value = negative ? -v : v;
  return IntParse::kOk;
}

struct ObjCounts {
  std::uint64_t vertices = 0;
  std::uint64_t triangles = 0;
};

Error lineError(std::size_t line, const std::string& what) {
  return makeError(ErrorCode::kParseError, atLine(line) + ": " + what);
}

// Pass 1: lexical validation and counting (see the file comment). O(n) time, O(1) memory.
Result<ObjCounts> scanObj(std::string_view bytes, const LoadOptions& options,
                          WarningTally* warnings) {
  if (const void* nul = std::memchr(bytes.data(), '\0', bytes.size())) {
    const auto offset = static_cast<const char*>(nul) - bytes.data();
    return makeError(ErrorCode::kParseError, "NUL byte at byte offset " + std::to_string(offset) +
                                                 " (an OBJ file is text; UTF-16 is not supported)");
  }
  // Indices are stored as uint32, so the vertex count is bounded by that too.
  const std::uint64_t vertex_limit =
      std::min<std::uint64_t>(options.max_elements, std::numeric_limits<std::uint32_t>::max());
  ObjCounts counts;
  std::int64_t max_index = 0;  // largest absolute (positive) index, 1-based
  std::size_t max_index_line = 0;
  LineCursor lines(bytes);
  std::string_view line;
  std::string_view rest;
  while (lines.next(&line)) {
    const std::size_t line_no = lines.lineNumber();
    switch (classify(line, &rest)) {
      case Record::kVertex: {
        Tokens tokens(rest);
        std::string_view token;
        for (int axis = 0; axis < 3; ++axis) {
          if (!tokens.next(&token)) {
            return lineError(line_no,
                             "vertex has " + std::to_string(axis) + " coordinates, expected 3");
          }
          if (!isObjDecimal(token)) {
            return lineError(line_no, "vertex coordinate '" + std::string(token.substr(0, 32)) +
                                          "' is not a finite decimal number");
          }
        }
        if (++counts.vertices > vertex_limit) {
          return makeError(
              ErrorCode::kLimitExceeded,
              atLine(line_no) + ": more than " + std::to_string(vertex_limit) + " vertices");
        }
        break;
      }
      case Record::kFace: {
        Tokens tokens(rest);
        std::string_view token;
        std::uint64_t corners = 0;
        while (tokens.next(&token)) {
          ++corners;
          // v, v/vt, v//vn, v/vt/vn; vt and vn may be empty but must be integers when present.
          std::string_view parts[3];
          std::size_t part_count = 0;
          std::size_t start = 0;
          for (std::size_t i = 0; i <= token.size(); ++i) {
            if (i == token.size() || token[i] == '/') {
              if (part_count == 3) {
                return lineError(line_no, "face corner '" + std::string(token.substr(0, 32)) +
                                              "' has more than three '/'-separated parts");
              }
              parts[part_count++] = token.substr(start, i - start);
              start = i + 1;
            }
          }
          auto corner = [&] {  // only built for a message
            return "face corner " + std::to_string(corners) + " ('" +
                   std::string(token.substr(0, 32)) + "')";
          };
          std::int64_t index = 0;
          switch (parseObjInt(parts[0], &index)) {
            case IntParse::kOk:
              break;
            case IntParse::kNotInteger:
              return lineError(line_no, corner() + ": the vertex index is not an integer");
            case IntParse::kTooLarge:
              return lineError(line_no, corner() + ": the vertex index is out of the int range");
          }
          for (std::size_t p = 1; p < part_count; ++p) {
            std::int64_t ignored = 0;
            if (!parts[p].empty() && parseObjInt(parts[p], &ignored) != IntParse::kOk) {
              return lineError(line_no, corner() + ": the " + (p == 1 ? "texture" : "normal") +
                                            " index is not an integer in int range");
            }
          }
          if (index == 0) {
            return lineError(line_no, "face corner " + std::to_string(corners) +
                                          " has vertex index 0 (OBJ indices start at 1)");
          }
          if (index < 0) {
            if (static_cast<std::uint64_t>(-index) > counts.vertices) {
              return lineError(line_no,
                               "face corner " + std::to_string(corners) + " has relative index " +
                                   std::to_string(index) + ", before the first vertex (" +
                                   std::to_string(counts.vertices) + " vertices defined so far)");
            }
          } else if (index > max_index) {
            max_index = index;
            max_index_line = line_no;
          }
        }
        if (corners < 3) {
          warnings->add("faces with fewer than 3 corners ignored", atLine(line_no));
        } else {
          counts.triangles += corners - 2;
          if (counts.triangles > options.max_elements) {
            return makeError(ErrorCode::kLimitExceeded, atLine(line_no) + ": more than " +
                                                            std::to_string(options.max_elements) +
                                                            " triangles");
          }
        }
        break;
      }
      case Record::kEmptyFace:
        warnings->add("faces with fewer than 3 corners ignored", atLine(line_no));
        break;
      case Record::kLineOrPoint:
        warnings->add("line and point elements ('l', 'p') ignored", atLine(line_no));
        break;
      case Record::kOther:
        break;
    }
  }
  if (static_cast<std::uint64_t>(max_index) > counts.vertices) {
    return lineError(max_index_line, "vertex index " + std::to_string(max_index) +
                                         " is out of range (the file has " +
                                         std::to_string(counts.vertices) + " vertices)");
  }
  return counts;
}

// The line of the `ordinal`-th (0-based) vertex record, for error messages.
std::size_t lineOfVertex(std::string_view bytes, std::uint64_t ordinal) {
  LineCursor lines(bytes);
  std::string_view line;
  std::string_view rest;
  std::uint64_t seen = 0;
  while (lines.next(&line)) {
    if (classify(line, &rest) == Record::kVertex && seen++ == ordinal) return lines.lineNumber();
  }
  return 0;
}

// An istream source over bytes already in memory (tinyobjloader reads from an istream).
class MemoryStreamBuf : public std::streambuf {
 public:
  explicit MemoryStreamBuf(std::string_view bytes) {
    // The get area is only read: std::streambuf wants char*, nothing here writes through it.
    char* begin = const_cast<char*>(bytes.data());
    setg(begin, begin, begin + bytes.size());
  }
};

// mtllib handler: loads nothing and reports success, so tinyobjloader opens no file and adds no
// "material not found" noise. Materials are not part of the geometry.
class NoMaterials final : public tinyobj::MaterialReader {
 public:
  bool operator()(const std::string& /*mat_id*/, std::vector<tinyobj::material_t>* /*materials*/,
                  std::map<std::string, int>* /*mat_map*/, std::string* /*warn*/,
                  std::string* /*err*/) override {
    return true;
  }
};

// State shared with tinyobjloader's callbacks (which cannot fail: the first error is kept and
// every later callback does nothing).
struct ObjBuild {
  RawMesh* mesh = nullptr;
  std::uint64_t total_vertices = 0;  // from the scan: the bound for absolute indices
  std::uint64_t faces = 0;
  std::vector<std::uint32_t> corners;  // scratch: the current face's resolved indices
  std::optional<std::uint64_t> nonfinite_vertex;
  std::optional<Error> error;
};

void onVertex(void* user, tinyobj::real_t x, tinyobj::real_t y, tinyobj::real_t z,
              tinyobj::real_t /*w*/) {
  auto* build = static_cast<ObjBuild*>(user);
  if (build->error || build->nonfinite_vertex) return;
  if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) {
    build->nonfinite_vertex = build->mesh->positions.size();
    return;
  }
  build->mesh->positions.emplace_back(x, y, z);
}

void onFace(void* user, tinyobj::index_t* indices, int count) {
  auto* build = static_cast<ObjBuild*>(user);
  if (build->error || build->nonfinite_vertex) return;
  const std::uint64_t face = build->faces++;
  const std::uint64_t defined = build->mesh->positions.size();
  build->corners.clear();
  for (int k = 0; k < count; ++k) {
    const std::int64_t raw = indices[k].vertex_index;
    std::int64_t resolved = -1;
    if (raw > 0 && static_cast<std::uint64_t>(raw) <= build->total_vertices) {
      resolved = raw - 1;
    } else if (raw < 0 && static_cast<std::uint64_t>(-raw) <= defined) {
      resolved = static_cast<std::int64_t>(defined) + raw;
    }
    if (resolved < 0) {
      // The scan accepted this face, so tinyobjloader read it differently: a bug, not bad input.
      build->error = makeError(ErrorCode::kInternal,
                               "face " + std::to_string(face) + ": tinyobjloader reported index " +
                                   std::to_string(raw) + " that the validating scan did not see");
      return;
    }
    build->corners.push_back(static_cast<std::uint32_t>(resolved));
  }
  appendFan(*build->mesh, build->corners.size(), [&](std::size_t k) { return build->corners[k]; });
}

Result<RawMesh> readObjUnchecked(std::string_view bytes, const ReadContext& ctx) {
  WarningTally warnings;
  Result<ObjCounts> counts = scanObj(bytes, ctx.options, &warnings);
  if (!counts.ok()) return counts.error();

  RawMesh mesh;
  mesh.positions.reserve(counts->vertices);
  mesh.triangles.reserve(counts->triangles);

  ObjBuild build;
  build.mesh = &mesh;
  build.total_vertices = counts->vertices;

  tinyobj::callback_t callbacks;
  callbacks.vertex_cb = &onVertex;
  callbacks.index_cb = &onFace;

  MemoryStreamBuf buffer(bytes);
  std::istream stream(&buffer);
  NoMaterials no_materials;
  std::string tiny_warn;
  std::string tiny_err;
  const bool parsed =
      tinyobj::LoadObjWithCallback(stream, callbacks, &build, &no_materials, &tiny_warn, &tiny_err);
  if (build.nonfinite_vertex) {
    return lineError(lineOfVertex(bytes, *build.nonfinite_vertex),
                     "vertex coordinate overflows a 32-bit float");
  }
  if (build.error) return *build.error;
  if (!parsed) {
    return makeError(ErrorCode::kParseError, "tinyobjloader: " + tiny_err.substr(0, 200));
  }
  if (mesh.positions.size() != counts->vertices || mesh.triangles.size() != counts->triangles) {
    return makeError(ErrorCode::kInternal,
                     "tinyobjloader found " + std::to_string(mesh.positions.size()) +
                         " vertices and " + std::to_string(mesh.triangles.size()) +
                         " triangles, the validating scan " + std::to_string(counts->vertices) +
                         " and " + std::to_string(counts->triangles));
  }
  warnings.appendTo(&mesh.warnings);
  return mesh;
}

}  // namespace

Result<RawMesh> readObj(std::string_view bytes, const ReadContext& ctx) {
  try {
    return readObjUnchecked(bytes, ctx);
  } catch (const std::bad_alloc&) {
    return makeError(ErrorCode::kLimitExceeded, "out of memory while reading the OBJ data");
  } catch (const std::exception& e) {
    return makeError(ErrorCode::kInternal, std::string("unexpected exception: ") + e.what());
  } catch (...) {
    return makeError(ErrorCode::kInternal, "unexpected non-standard exception");
  }
}

}  // namespace coab::mesh::detail
