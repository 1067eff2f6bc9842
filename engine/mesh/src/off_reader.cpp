// OFF reader (Object File Format, ascii).
//
// Reference: the Geomview manual, "OFF Files" (http://www.geomview.org/docs/html/OFF.html):
//   [ST][C][N][4][n]OFF          header keyword; ST/C/N say vertex lines carry texture
//   NVertices NFaces NEdges      coordinates, colors, normals; 4 and n change the dimension
//   x y z [extra...]             one line per vertex
//   n i1 i2 ... in [color...]    one line per face, 0-based indices
// '#' starts a comment that runs to the end of the line.
//
// Accepted: the ST, C and N prefixes (their extra values on vertex lines are ignored), counts on
// the keyword line or on the next line, an NEdges that is missing or anything (it is ignored),
// colors after a face's indices. Refused as kUnsupported: 4OFF / nOFF (4-D and n-D vertices) and
// "OFF BINARY". Vertices and faces are read one per line; faces are fan-triangulated, and faces
// with fewer than 3 corners are skipped and counted in one warning. The declared counts are
// checked against the bytes after the counts line before anything is reserved (a vertex line
// needs at least 6 characters, "0 0 0\n", and a face line 2, "0\n").
#include <algorithm>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "readers.h"
#include "text_scanner.h"

namespace coab::mesh::detail {
namespace {

constexpr std::uint64_t kMinVertexLineBytes = 6;    // "0 0 0\n"
constexpr std::uint64_t kMinFaceLineBytes = 2;      // "0\n"
constexpr std::uint64_t kMinTriangleLineBytes = 8;  // "3 0 1 2\n"

std::string lineAt(std::size_t line) {
  return "line " + std::to_string(line) + ": ";
}

Error parseError(std::string message) {
  return makeError(ErrorCode::kParseError, std::move(message));
}

// Splits "[ST][C][N][4][n]OFF" into its flags; false when the token is not such a keyword.
struct Keyword {
  bool four = false;   // 4OFF: homogeneous 4-D vertices
  bool n_dim = false;  // nOFF: the dimension follows the keyword
};

bool parseKeyword(std::string_view token, Keyword& out) {
  std::size_t i = 0;
  if (token.substr(0, 2) == "ST") i = 2;
  if (i < token.size() && token[i] == 'C') ++i;
  if (i < token.size() && token[i] == 'N') ++i;
  if (i < token.size() && token[i] == '4') {
    out.four = true;
    ++i;
  }
  if (i < token.size() && token[i] == 'n') {
    out.n_dim = true;
    ++i;
  }
  return token.substr(i) == "OFF";
}

}  // namespace

Result<RawMesh> readOff(std::string_view bytes, const ReadContext& ctx) {
  if (bytes.empty()) return makeError(ErrorCode::kEmpty, "file is empty");
  if (bytes.substr(0, 3) == "\xEF\xBB\xBF") bytes.remove_prefix(3);  // UTF-8 byte order mark
  TextScanner scan(bytes, '#');
  RawMesh mesh;

  std::string_view line;
  if (!scan.nextContentLine(line)) {
    return parseError("no OFF keyword: the file holds only whitespace and comments");
  }
  LineTokens header(line);
  const std::string_view keyword_text = header.next();
  Keyword keyword;
  if (!parseKeyword(keyword_text, keyword)) {
    return parseError(lineAt(scan.tokenLine()) +
                      "expected the keyword [ST][C][N][4][n]OFF, found " +
                      quoteToken(keyword_text));
  }
  if (keyword.four) {
    return makeError(ErrorCode::kUnsupported,
                     lineAt(scan.tokenLine()) + quoteToken(keyword_text) +
                         ": 4-D vertices (the '4' prefix) are not supported");
  }
  if (keyword.n_dim) {
    return makeError(ErrorCode::kUnsupported,
                     lineAt(scan.tokenLine()) + quoteToken(keyword_text) +
                         ": n-dimensional vertices (the 'n' prefix) are not supported");
  }
  std::string_view counts_line = header.rest();
  std::size_t counts_line_number = scan.tokenLine();
  if (LineTokens(counts_line).next() == "BINARY") {
    return makeError(ErrorCode::kUnsupported,
                     lineAt(counts_line_number) + "binary OFF ('OFF BINARY') is not supported");
  }
  if (counts_line.empty()) {
    if (!scan.nextContentLine(counts_line)) {
      return parseError("file ends after the OFF keyword (expected 'NVertices NFaces NEdges')");
    }
    counts_line_number = scan.tokenLine();
  }

  // NVertices NFaces [NEdges]: NEdges is ignored (it is often 0 or wrong).
  LineTokens counts(counts_line);
  const std::string_view vertex_text = counts.next();
  const std::string_view face_text = counts.next();
  counts.next();  // NEdges
  std::uint64_t vertex_count = 0;
  std::uint64_t face_count = 0;
  if (face_text.empty() || !counts.empty()) {
    return parseError(lineAt(counts_line_number) + "expected 'NVertices NFaces NEdges', found " +
                      quoteToken(counts_line));
  }
  if (parseInteger(vertex_text, vertex_count) != NumberError::kNone) {
    return parseError(lineAt(counts_line_number) + "vertex count " + quoteToken(vertex_text) +
                      " is not a non-negative integer");
  }
  if (parseInteger(face_text, face_count) != NumberError::kNone) {
    return parseError(lineAt(counts_line_number) + "face count " + quoteToken(face_text) +
                      " is not a non-negative integer");
  }
  const std::uint64_t needed = saturatingAdd(saturatingMul(vertex_count, kMinVertexLineBytes),
                                             saturatingMul(face_count, kMinFaceLineBytes));
  // The last line of the file needs no line feed.
  if (needed > static_cast<std::uint64_t>(scan.remaining()) + 1) {
    return parseError(lineAt(counts_line_number) + "declares " + std::to_string(vertex_count) +
                      " vertices and " + std::to_string(face_count) +
                      " faces, which need at least " + std::to_string(needed) +
                      " bytes, but only " + std::to_string(scan.remaining()) + " bytes follow");
  }
  const std::uint64_t limit =
      std::min<std::uint64_t>(ctx.options.max_elements, std::numeric_limits<std::uint32_t>::max());
  if (vertex_count > limit) {
    return makeError(ErrorCode::kLimitExceeded,
                     lineAt(counts_line_number) + "declares " + std::to_string(vertex_count) +
                         " vertices, over the limit of " + std::to_string(limit));
  }

  mesh.positions.reserve(static_cast<std::size_t>(vertex_count));
  for (std::uint64_t i = 0; i < vertex_count; ++i) {
    if (!scan.nextContentLine(line)) {
      return parseError("file ends after " + std::to_string(i) + " of " +
                        std::to_string(vertex_count) + " vertices (line " +
                        std::to_string(scan.line()) + ")");
    }
    const std::size_t n = scan.tokenLine();
    LineTokens tokens(line);
    glm::vec3 p(0.0f);
    for (int axis = 0; axis < 3; ++axis) {
      const std::string_view token = tokens.next();
      if (token.empty()) {
        return parseError(lineAt(n) + "vertex " + std::to_string(i) +
                          ": expected 3 coordinates, found " + std::to_string(axis));
      }
      const NumberError error = parseReal(token, p[axis]);
      if (error != NumberError::kNone) {
        return parseError(lineAt(n) + "vertex " + std::to_string(i) + ": coordinate " +
                          quoteToken(token) + " " + numberErrorText(error));
      }
    }
    mesh.positions.push_back(p);  // further values (colors, normals, texture coordinates) ignored
  }

  mesh.triangles.reserve(static_cast<std::size_t>(
      std::min<std::uint64_t>(face_count, scan.remaining() / kMinTriangleLineBytes)));
  std::vector<std::uint32_t> corners;
  std::uint64_t short_faces = 0;
  for (std::uint64_t f = 0; f < face_count; ++f) {
    if (!scan.nextContentLine(line)) {
      return parseError("file ends after " + std::to_string(f) + " of " +
                        std::to_string(face_count) + " faces (line " + std::to_string(scan.line()) +
                        ")");
    }
    const std::size_t n = scan.tokenLine();
    const auto face = [&] { return lineAt(n) + "face " + std::to_string(f); };
    LineTokens tokens(line);
    const std::string_view count_text = tokens.next();
    std::int64_t count = 0;
    const NumberError count_error = parseInteger(count_text, count);
    if (count_error != NumberError::kNone || count < 0) {
      return parseError(face() + ": corner count " + quoteToken(count_text) +
                        " is not a non-negative integer");
    }
    corners.clear();
    // Each index is a token on this line, so the loop ends by the line's length at the latest.
    for (std::int64_t k = 0; k < count; ++k) {
      const std::string_view token = tokens.next();
      if (token.empty()) {
        return parseError(face() + ": expected " + std::to_string(count) + " indices, found " +
                          std::to_string(k));
      }
      std::int64_t index = 0;
      const NumberError error = parseInteger(token, index);
      if (error != NumberError::kNone) {
        return parseError(face() + ", corner " + std::to_string(k) + ": index " +
                          quoteToken(token) + " is not an integer");
      }
      if (index < 0) {
        return parseError(face() + ", corner " + std::to_string(k) + ": negative index " +
                          std::to_string(index));
      }
      if (static_cast<std::uint64_t>(index) >= vertex_count) {
        return parseError(face() + ", corner " + std::to_string(k) + ": index " +
                          std::to_string(index) + " is out of range (" +
                          std::to_string(vertex_count) + " vertices)");
      }
      corners.push_back(static_cast<std::uint32_t>(index));
    }
    // Anything after the indices is a color; it is ignored.
    if (count < 3) {
      ++short_faces;
      continue;
    }
    if (mesh.triangles.size() + static_cast<std::uint64_t>(count - 2) > ctx.options.max_elements) {
      return makeError(ErrorCode::kLimitExceeded, face() + ": more than " +
                                                      std::to_string(ctx.options.max_elements) +
                                                      " triangles after fan triangulation");
    }
    appendFan(mesh, corners.size(), [&](std::size_t k) { return corners[k]; });
  }
  if (short_faces > 0) {
    mesh.warnings.push_back("skipped " + std::to_string(short_faces) +
                            " face(s) with fewer than 3 corners");
  }
  if (scan.nextContentLine(line)) {
    mesh.warnings.push_back(lineAt(scan.tokenLine()) + "text after the last face ignored");
  }
  return mesh;
}

}  // namespace coab::mesh::detail
