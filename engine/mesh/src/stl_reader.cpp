// STL reader (StereoLithography), binary and ascii.
//
// Reference: 3D Systems, "StereoLithography Interface Specification" (1989/1995), as summarized
// in https://en.wikipedia.org/wiki/STL_(file_format) and by Marshall Burns, "Automated
// Fabrication" (1993), section 6.5:
//   binary: UINT8[80] header, UINT32 n (little endian), then n records of 50 bytes:
//           REAL32[3] normal, REAL32[3] x 3 vertices, UINT16 attribute byte count;
//   ascii:  solid NAME / facet normal ni nj nk / outer loop / vertex x y z (x3) / endloop /
//           endfacet / endsolid NAME.
//
// Which encoding: binary when the size is exactly 84 + 50 n with n the count at byte 80, even if
// the 80-byte header starts with "solid" (many binary exporters write that); otherwise ascii when
// the file starts with "solid" after optional whitespace. Anything else is an error that states
// the binary size rule's numbers.
//
// Positions are returned as stored, 3 per facet (no welding); triangle f is (3f, 3f+1, 3f+2).
// Facet normals are not used (normals are recomputed from the geometry), so a non-finite normal is
// only a warning; a non-finite vertex coordinate is an error. Ascii keywords are case-insensitive,
// several solids in one file are read in sequence, and a missing final "endsolid" is a warning.
#include <algorithm>
#include <array>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>

#include "readers.h"
#include "text_scanner.h"

namespace coab::mesh::detail {
namespace {

constexpr std::size_t kHeaderBytes = 80;
constexpr std::size_t kPreambleBytes = 84;  // header + triangle count
constexpr std::size_t kFacetBytes = 50;

std::string lineAt(std::size_t line) {
  return "line " + std::to_string(line) + ": ";
}

Error parseError(std::string message) {
  return makeError(ErrorCode::kParseError, std::move(message));
}

std::uint32_t loadU32Le(const char* p) {
  std::uint32_t v = 0;
  for (int b = 3; b >= 0; --b)
    v = (v << 8) | static_cast<unsigned char>(p[b]);
  return v;
}

float loadF32Le(const char* p) {
  std::array<unsigned char, 4> raw;
  std::memcpy(raw.data(), p, 4);
  if constexpr (std::endian::native == std::endian::big) std::reverse(raw.begin(), raw.end());
  float value;
  std::memcpy(&value, raw.data(), 4);
  return value;
}

std::string formatFloat(float value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  std::array<char, 32> text{};
  const auto result = std::to_chars(text.data(), text.data() + text.size(), value);
  return std::string(text.data(), result.ptr);
}

std::string notFiniteNormalsWarning(std::uint64_t count) {
  return std::to_string(count) +
         " facet normal(s) are not finite (ignored: normals are recomputed from the vertices)";
}

Status checkTriangleLimit(std::uint64_t facets, const LoadOptions& options) {
  const std::uint64_t limit =
      std::min<std::uint64_t>(options.max_elements, std::numeric_limits<std::uint32_t>::max());
  if (saturatingMul(facets, 3) > limit) {
    return makeError(ErrorCode::kLimitExceeded, std::to_string(facets) + " facets need " +
                                                    std::to_string(saturatingMul(facets, 3)) +
                                                    " vertices, over the limit of " +
                                                    std::to_string(limit));
  }
  return Status::Ok();
}

Result<RawMesh> readBinary(std::string_view bytes, std::uint32_t facets,
                           const LoadOptions& options) {
  COAB_TRY(checkTriangleLimit(facets, options));
  RawMesh mesh;
  // The size rule already tied `facets` to the file size, so these are proportional to it.
  mesh.positions.reserve(std::size_t{facets} * 3);
  mesh.triangles.reserve(facets);
  std::uint64_t bad_normals = 0;
  for (std::uint32_t f = 0; f < facets; ++f) {
    const char* record = bytes.data() + kPreambleBytes + std::size_t{f} * kFacetBytes;
    for (int k = 0; k < 3; ++k) {
      if (!std::isfinite(loadF32Le(record + 4 * k))) {
        ++bad_normals;
        break;
      }
    }
    for (int v = 0; v < 3; ++v) {
      glm::vec3 p;
      for (int axis = 0; axis < 3; ++axis) {
        const char* at = record + 12 + 12 * v + 4 * axis;
        p[axis] = loadF32Le(at);
        if (!std::isfinite(p[axis])) {
          return parseError("byte offset " + std::to_string(at - bytes.data()) + ": facet " +
                            std::to_string(f) + ", vertex " + std::to_string(v) + ": coordinate " +
                            formatFloat(p[axis]) + " is not finite");
        }
      }
      mesh.positions.push_back(p);
    }
    const std::uint32_t first = 3 * f;
    mesh.triangles.push_back({first, first + 1, first + 2});
  }
  if (bad_normals > 0) mesh.warnings.push_back(notFiniteNormalsWarning(bad_normals));
  return mesh;
}

// Ascii: a token stream; line breaks only matter for the names after "solid" and "endsolid",
// which run to the end of their line.
class AsciiParser {
 public:
  AsciiParser(std::string_view bytes, const LoadOptions& options)
      : scan_(bytes), options_(options) {}

  Result<RawMesh> parse() {
    std::string_view token = scan_.nextToken();
    while (!token.empty()) {
      if (!equalsIgnoreCase(token, "solid")) {
        return parseError(lineAt(scan_.tokenLine()) + "expected 'solid'" +
                          (solids_ > 0 ? " or the end of the file after 'endsolid'" : "") +
                          ", found " + quoteToken(token));
      }
      ++solids_;
      scan_.skipToLineEnd();  // the solid's name
      bool ended = false;
      COAB_TRY(parseSolid(ended));
      if (!ended) {
        mesh_.warnings.push_back("missing final 'endsolid' (the file ends at line " +
                                 std::to_string(scan_.line()) + ")");
        break;
      }
      token = scan_.nextToken();
    }
    if (bad_normals_ > 0) mesh_.warnings.push_back(notFiniteNormalsWarning(bad_normals_));
    return std::move(mesh_);
  }

 private:
  // Facets up to "endsolid" (ended = true) or the end of the file (ended = false).
  Status parseSolid(bool& ended) {
    for (;;) {
      const std::string_view token = scan_.nextToken();
      if (token.empty()) return Status::Ok();
      if (equalsIgnoreCase(token, "endsolid")) {
        scan_.skipToLineEnd();  // the name, if any
        ended = true;
        return Status::Ok();
      }
      if (!equalsIgnoreCase(token, "facet")) {
        return parseError(lineAt(scan_.tokenLine()) + "expected 'facet' or 'endsolid', found " +
                          quoteToken(token));
      }
      COAB_TRY(parseFacet());
    }
  }

  // The rest of a facet after "facet".
  Status parseFacet() {
    COAB_TRY(expect("normal"));
    glm::vec3 normal;
    bool normal_finite = true;
    for (int axis = 0; axis < 3; ++axis) {
      const std::string_view token = scan_.nextToken();
      const NumberError error = parseReal(token, normal[axis]);
      if (error == NumberError::kNotFinite || error == NumberError::kOutOfRange) {
        normal_finite = false;
      } else if (error != NumberError::kNone) {
        return parseError(lineAt(scan_.tokenLine()) + facetName() + ": normal component " +
                          describe(token) + " is not a number");
      }
    }
    if (!normal_finite) ++bad_normals_;
    COAB_TRY(expect("outer"));
    COAB_TRY(expect("loop"));
    COAB_TRY(checkTriangleLimit(facets_ + 1, options_));
    for (int v = 0; v < 3; ++v) {
      COAB_TRY(expect("vertex"));
      glm::vec3 p;
      for (int axis = 0; axis < 3; ++axis) {
        const std::string_view token = scan_.nextToken();
        const NumberError error = parseReal(token, p[axis]);
        if (error != NumberError::kNone) {
          return parseError(lineAt(scan_.tokenLine()) + facetName() + ", vertex " +
                            std::to_string(v) + ": coordinate " + describe(token) + " " +
                            (token.empty() ? "is missing" : numberErrorText(error)));
        }
      }
      mesh_.positions.push_back(p);
    }
    COAB_TRY(expect("endloop"));
    COAB_TRY(expect("endfacet"));
    const auto first = static_cast<std::uint32_t>(3 * facets_);
    mesh_.triangles.push_back({first, first + 1, first + 2});
    ++facets_;
    return Status::Ok();
  }

  Status expect(std::string_view keyword) {
    const std::string_view token = scan_.nextToken();
    if (equalsIgnoreCase(token, keyword)) return Status::Ok();
    return parseError(lineAt(scan_.tokenLine()) + facetName() + ": expected '" +
                      std::string(keyword) + "', found " + describe(token));
  }

  std::string facetName() const { return "facet " + std::to_string(facets_); }

  static std::string describe(std::string_view token) {
    return token.empty() ? std::string("the end of the file") : quoteToken(token);
  }

  TextScanner scan_;
  const LoadOptions& options_;
  RawMesh mesh_;
  std::uint64_t facets_ = 0;
  std::uint64_t solids_ = 0;
  std::uint64_t bad_normals_ = 0;
};

// "solid" after optional whitespace (and an optional UTF-8 byte order mark), in any case.
bool startsWithSolid(std::string_view bytes) {
  if (bytes.substr(0, 3) == "\xEF\xBB\xBF") bytes.remove_prefix(3);
  std::size_t i = 0;
  while (i < bytes.size() && isTextSpace(bytes[i]))
    ++i;
  return equalsIgnoreCase(bytes.substr(i, 5), "solid");
}

std::string sizeRule(std::uint32_t facets, std::size_t size) {
  return "it declares " + std::to_string(facets) + " triangles, which needs 84 + 50 * " +
         std::to_string(facets) + " = " +
         std::to_string(kPreambleBytes + std::uint64_t{facets} * kFacetBytes) +
         " bytes, but the file has " + std::to_string(size) + " bytes";
}

}  // namespace

Result<RawMesh> readStl(std::string_view bytes, const ReadContext& ctx) {
  if (bytes.empty()) return makeError(ErrorCode::kEmpty, "file is empty");
  const bool has_count = bytes.size() >= kPreambleBytes;
  const std::uint32_t facets = has_count ? loadU32Le(bytes.data() + kHeaderBytes) : 0;
  if (has_count && bytes.size() == kPreambleBytes + std::uint64_t{facets} * kFacetBytes) {
    return readBinary(bytes, facets, ctx.options);
  }
  if (startsWithSolid(bytes)) {
    // Text never holds NUL bytes; a binary file whose header says "solid" but whose size breaks
    // the rule lands here, and the size rule's numbers are what explain it.
    if (std::memchr(bytes.data(), 0, bytes.size()) != nullptr) {
      return parseError(
          "starts with 'solid' but has NUL bytes, so it is not an ascii STL; as a "
          "binary STL " +
          (has_count ? sizeRule(facets, bytes.size())
                     : "it is too small: " + std::to_string(bytes.size()) +
                           " bytes, a binary STL has at least 84"));
    }
    const std::string_view text = bytes.substr(0, 3) == "\xEF\xBB\xBF" ? bytes.substr(3) : bytes;
    return AsciiParser(text, ctx.options).parse();
  }
  if (!has_count) {
    return parseError(
        "not an ascii STL (no 'solid' at the start) and too small for a binary STL: " +
        std::to_string(bytes.size()) + " bytes, a binary STL has at least 84");
  }
  return parseError("binary STL size mismatch: " + sizeRule(facets, bytes.size()));
}

}  // namespace coab::mesh::detail
