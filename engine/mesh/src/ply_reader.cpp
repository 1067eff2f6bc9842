// PLY reader: "format ascii 1.0", "binary_little_endian 1.0" and "binary_big_endian 1.0".
//
// Reference: G. Turk, "The PLY Polygon File Format" (Stanford, 1994), as documented at
// https://paulbourke.net/dataformats/ply/ (header grammar, the eight scalar types and their
// aliases, list properties, the three encodings).
//
// What is read: element "vertex" with scalar properties x, y, z of any numeric type, and, when
// present, element "face" with a list property "vertex_indices" (or "vertex_index") of integer
// counts and integer items. Every other element and property, scalar or list, is skipped in all
// three encodings. Polygons are fan-triangulated; faces with fewer than 3 corners are skipped and
// counted in one warning.
//
// Bounds (nothing in the file is trusted): the header must end within 64 KiB; at most 64 elements
// and 256 properties per element; before anything is reserved, the declared records of all
// elements must fit in the bytes after the header (binary: count x the smallest possible record;
// ascii: count x 2 characters per property, a one-character token and a separator); each list
// count must fit in the bytes left; every vertex index is range-checked and every coordinate must
// be finite and fit a float. Elements without properties are not iterated (they occupy no bytes).
#include <algorithm>
#include <array>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "readers.h"
#include "text_scanner.h"

namespace coab::mesh::detail {
namespace {

constexpr std::size_t kMaxHeaderBytes = 64 * 1024;
constexpr std::size_t kMaxElements = 64;
constexpr std::size_t kMaxPropertiesPerElement = 256;

enum class PlyType : std::uint8_t {
  kInt8,
  kUint8,
  kInt16,
  kUint16,
  kInt32,
  kUint32,
  kFloat32,
  kFloat64
};

struct TypeName {
  std::string_view name;
  PlyType type;
};

// The type names of the 1994 specification and their sized aliases (both are in common use).
constexpr std::array<TypeName, 16> kTypeNames = {{
    {"char", PlyType::kInt8},
    {"int8", PlyType::kInt8},
    {"uchar", PlyType::kUint8},
    {"uint8", PlyType::kUint8},
    {"short", PlyType::kInt16},
    {"int16", PlyType::kInt16},
    {"ushort", PlyType::kUint16},
    {"uint16", PlyType::kUint16},
    {"int", PlyType::kInt32},
    {"int32", PlyType::kInt32},
    {"uint", PlyType::kUint32},
    {"uint32", PlyType::kUint32},
    {"float", PlyType::kFloat32},
    {"float32", PlyType::kFloat32},
    {"double", PlyType::kFloat64},
    {"float64", PlyType::kFloat64},
}};

bool typeFromName(std::string_view name, PlyType& out) {
  for (const TypeName& t : kTypeNames) {
    if (t.name == name) {
      out = t.type;
      return true;
    }
  }
  return false;
}

const char* typeName(PlyType type) {
  switch (type) {
    case PlyType::kInt8:
      return "char";
    case PlyType::kUint8:
      return "uchar";
    case PlyType::kInt16:
      return "short";
    case PlyType::kUint16:
      return "ushort";
    case PlyType::kInt32:
      return "int";
    case PlyType::kUint32:
      return "uint";
    case PlyType::kFloat32:
      return "float";
    case PlyType::kFloat64:
      return "double";
  }
  return "?";
}

std::size_t typeSize(PlyType type) {
  switch (type) {
    case PlyType::kInt8:
    case PlyType::kUint8:
      return 1;
    case PlyType::kInt16:
    case PlyType::kUint16:
      return 2;
    case PlyType::kInt32:
    case PlyType::kUint32:
    case PlyType::kFloat32:
      return 4;
    case PlyType::kFloat64:
      return 8;
  }
  return 1;
}

bool isIntegerType(PlyType type) {
  return type != PlyType::kFloat32 && type != PlyType::kFloat64;
}

// The range of an integer type, for ascii values: {lowest, highest}.
std::pair<std::int64_t, std::int64_t> integerRange(PlyType type) {
  switch (type) {
    case PlyType::kInt8:
      return {INT8_MIN, INT8_MAX};
    case PlyType::kUint8:
      return {0, UINT8_MAX};
    case PlyType::kInt16:
      return {INT16_MIN, INT16_MAX};
    case PlyType::kUint16:
      return {0, UINT16_MAX};
    case PlyType::kInt32:
      return {INT32_MIN, INT32_MAX};
    case PlyType::kUint32:
      return {0, UINT32_MAX};
    case PlyType::kFloat32:
    case PlyType::kFloat64:
      break;
  }
  return {0, 0};
}

enum class Encoding { kAscii, kBinaryLittle, kBinaryBig };

// What the reader does with a property's values.
enum class Role : std::uint8_t { kSkip, kX, kY, kZ, kFaceIndices };

struct Property {
  std::string name;
  bool is_list = false;
  PlyType type = PlyType::kFloat32;      // the scalar type, or the list's item type
  PlyType count_type = PlyType::kUint8;  // lists only
  Role role = Role::kSkip;
};

struct Element {
  std::string name;
  std::uint64_t count = 0;
  std::size_t line = 0;  // header line that declares it
  std::vector<Property> properties;
};

struct Header {
  Encoding encoding = Encoding::kAscii;
  std::vector<Element> elements;
  std::size_t vertex_element = 0;  // index into elements
  std::size_t face_element = SIZE_MAX;
  std::size_t body_offset = 0;  // first byte after the end_header line
  std::size_t body_line = 0;    // the line number of that byte
};

std::string lineAt(std::size_t line) {
  return "line " + std::to_string(line) + ": ";
}

Error parseError(std::string message) {
  return makeError(ErrorCode::kParseError, std::move(message));
}

// Shortest round-trip text of a value read from a binary file ("nan", "inf", "1e+300").
std::string formatNumber(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  std::array<char, 32> text{};
  const auto result = std::to_chars(text.data(), text.data() + text.size(), value);
  return std::string(text.data(), result.ptr);
}

// Reads the header lines up to and including end_header, then assigns roles to the properties the
// reader needs. Unknown header keywords (some exporters write a bare text line) are skipped with
// one warning.
Result<Header> parseHeader(std::string_view bytes, std::vector<std::string>& warnings) {
  Header header;
  TextScanner scan(bytes);
  std::string_view line;
  scan.nextLine(line);
  {
    LineTokens tokens(line);
    const std::string_view magic = tokens.next();
    if (magic != "ply" || !tokens.empty()) {
      return parseError("line 1: expected 'ply', found " + quoteToken(line));
    }
  }
  bool have_format = false;
  std::size_t unknown_lines = 0;
  std::size_t first_unknown_line = 0;
  for (;;) {
    const bool got = scan.nextLine(line);
    if (scan.offset() > kMaxHeaderBytes) {
      return makeError(ErrorCode::kLimitExceeded, "header is longer than " +
                                                      std::to_string(kMaxHeaderBytes) +
                                                      " bytes without 'end_header'");
    }
    if (!got) {
      return parseError("header has no 'end_header' line (the file ends at line " +
                        std::to_string(scan.line()) + ")");
    }
    const std::size_t n = scan.tokenLine();
    LineTokens tokens(line);
    const std::string_view keyword = tokens.next();
    if (keyword.empty() || keyword == "comment" || keyword == "obj_info") continue;
    if (keyword == "end_header") break;
    if (keyword == "format") {
      if (have_format) return parseError(lineAt(n) + "second 'format' line");
      const std::string_view encoding = tokens.next();
      const std::string_view version = tokens.next();
      if (encoding == "ascii") {
        header.encoding = Encoding::kAscii;
      } else if (encoding == "binary_little_endian") {
        header.encoding = Encoding::kBinaryLittle;
      } else if (encoding == "binary_big_endian") {
        header.encoding = Encoding::kBinaryBig;
      } else {
        return parseError(lineAt(n) + "unknown format " + quoteToken(encoding) +
                          " (expected ascii, binary_little_endian or binary_big_endian)");
      }
      if (version != "1.0" && version != "1") {
        return makeError(
            ErrorCode::kUnsupported,
            lineAt(n) + "format version " + quoteToken(version) + " is not supported (only 1.0)");
      }
      if (!tokens.empty())
        return parseError(lineAt(n) + "unexpected text after the format version");
      have_format = true;
      continue;
    }
    if (keyword == "element") {
      const std::string_view name = tokens.next();
      const std::string_view count_text = tokens.next();
      if (name.empty() || count_text.empty() || !tokens.empty()) {
        return parseError(lineAt(n) + "expected 'element NAME COUNT'");
      }
      if (header.elements.size() >= kMaxElements) {
        return makeError(ErrorCode::kLimitExceeded,
                         lineAt(n) + "more than " + std::to_string(kMaxElements) + " elements");
      }
      for (const Element& e : header.elements) {
        if (e.name == name) {
          return parseError(lineAt(n) + "element " + quoteToken(name) + " declared twice");
        }
      }
      Element element;
      element.name = std::string(name);
      element.line = n;
      if (parseInteger(count_text, element.count) != NumberError::kNone) {
        return parseError(lineAt(n) + "element " + quoteToken(name) + " count " +
                          quoteToken(count_text) + " is not a non-negative integer");
      }
      header.elements.push_back(std::move(element));
      continue;
    }
    if (keyword == "property") {
      if (header.elements.empty()) return parseError(lineAt(n) + "'property' before any 'element'");
      Element& element = header.elements.back();
      if (element.properties.size() >= kMaxPropertiesPerElement) {
        return makeError(ErrorCode::kLimitExceeded,
                         lineAt(n) + "element " + quoteToken(element.name) + " has more than " +
                             std::to_string(kMaxPropertiesPerElement) + " properties");
      }
      Property property;
      std::string_view type_text = tokens.next();
      if (type_text == "list") {
        property.is_list = true;
        const std::string_view count_type = tokens.next();
        if (!typeFromName(count_type, property.count_type)) {
          return parseError(lineAt(n) + "unknown property type " + quoteToken(count_type));
        }
        if (!isIntegerType(property.count_type)) {
          return parseError(lineAt(n) + "list count type " + quoteToken(count_type) +
                            " is not an integer type");
        }
        type_text = tokens.next();
      }
      if (!typeFromName(type_text, property.type)) {
        return parseError(lineAt(n) + "unknown property type " + quoteToken(type_text));
      }
      const std::string_view name = tokens.next();
      if (name.empty() || !tokens.empty()) {
        return parseError(lineAt(n) +
                          "expected 'property TYPE NAME' or 'property list COUNTTYPE TYPE NAME'");
      }
      for (const Property& p : element.properties) {
        if (p.name == name) {
          return parseError(lineAt(n) + "property " + quoteToken(name) + " of element " +
                            quoteToken(element.name) + " declared twice");
        }
      }
      property.name = std::string(name);
      element.properties.push_back(std::move(property));
      continue;
    }
    if (unknown_lines++ == 0) first_unknown_line = n;
  }
  if (unknown_lines > 0) {
    warnings.push_back(lineAt(first_unknown_line) + "ignored " + std::to_string(unknown_lines) +
                       " header line(s) with an unknown keyword");
  }
  if (!have_format) return parseError("header has no 'format' line");
  header.body_offset = scan.offset();
  header.body_line = scan.line();

  // Roles: x, y, z of "vertex"; the index list of "face".
  std::size_t vertex = SIZE_MAX;
  for (std::size_t i = 0; i < header.elements.size(); ++i) {
    if (header.elements[i].name == "vertex") vertex = i;
    if (header.elements[i].name == "face") header.face_element = i;
  }
  if (vertex == SIZE_MAX) return parseError("header has no element 'vertex'");
  header.vertex_element = vertex;
  Element& v = header.elements[vertex];
  static constexpr std::array<std::pair<std::string_view, Role>, 3> kAxes = {
      {{"x", Role::kX}, {"y", Role::kY}, {"z", Role::kZ}}};
  std::string missing;
  for (const auto& [axis, role] : kAxes) {
    bool found = false;
    for (Property& p : v.properties) {
      if (p.name != axis) continue;
      if (p.is_list) {
        return parseError(lineAt(v.line) + "property '" + std::string(axis) +
                          "' of element 'vertex' is a list; expected a scalar");
      }
      p.role = role;
      found = true;
    }
    if (!found) missing += (missing.empty() ? "" : ", ") + std::string(axis);
  }
  if (!missing.empty()) {
    return parseError(lineAt(v.line) + "element 'vertex' has no property " + missing);
  }
  if (header.face_element != SIZE_MAX) {
    Element& f = header.elements[header.face_element];
    Property* indices = nullptr;
    for (Property& p : f.properties) {
      if (p.name == "vertex_indices" || p.name == "vertex_index") {
        indices = &p;
        break;
      }
    }
    if (indices == nullptr) {
      if (f.count > 0) {
        return parseError(lineAt(f.line) +
                          "element 'face' has no list property 'vertex_indices' or 'vertex_index'");
      }
    } else if (!indices->is_list) {
      return parseError(lineAt(f.line) + "property " + quoteToken(indices->name) +
                        " of element 'face' is a scalar; expected a list");
    } else if (!isIntegerType(indices->type)) {
      return parseError(lineAt(f.line) + "list " + quoteToken(indices->name) +
                        " of element 'face' has item type " + typeName(indices->type) +
                        "; vertex indices must be integers");
    } else {
      indices->role = Role::kFaceIndices;
    }
  }
  return header;
}

// Checks the declared counts against the bytes after the header, before anything is reserved.
Status checkCounts(const Header& header, std::uint64_t body_bytes, const LoadOptions& options) {
  const bool ascii = header.encoding == Encoding::kAscii;
  std::uint64_t needed = 0;
  for (const Element& e : header.elements) {
    std::uint64_t record = 0;  // smallest possible record: bytes, or characters in ascii
    for (const Property& p : e.properties) {
      record += ascii ? 2 : typeSize(p.is_list ? p.count_type : p.type);
    }
    needed = saturatingAdd(needed, saturatingMul(e.count, record));
    // In ascii the last token of the file needs no separator after it.
    const std::uint64_t available = ascii ? body_bytes + 1 : body_bytes;
    if (needed > available) {
      return parseError(lineAt(e.line) + "element " + quoteToken(e.name) + " declares " +
                        std::to_string(e.count) + " records of at least " + std::to_string(record) +
                        (ascii ? " characters" : " bytes") +
                        "; with the elements before it the body needs at least " +
                        std::to_string(needed) + " but the file has " + std::to_string(body_bytes) +
                        " bytes after the header");
    }
  }
  const std::uint64_t vertices = header.elements[header.vertex_element].count;
  const std::uint64_t limit =
      std::min<std::uint64_t>(options.max_elements, std::numeric_limits<std::uint32_t>::max());
  if (vertices > limit) {
    return makeError(ErrorCode::kLimitExceeded,
                     "element 'vertex' declares " + std::to_string(vertices) +
                         " vertices, over the limit of " + std::to_string(limit));
  }
  return Status::Ok();
}

// Where a value is, for messages: "vertex 3, property 'y'".
struct Where {
  const Element* element;
  std::uint64_t record;
  const Property* property;
  std::string text() const {
    return element->name + " " + std::to_string(record) + ", " +
           (property->is_list ? "list " : "property ") + quoteToken(property->name);
  }
};

// Binary body: fixed-size values in the file's byte order.
class BinarySource {
 public:
  BinarySource(std::string_view bytes, std::size_t offset, bool big_endian)
      : bytes_(bytes),
        pos_(offset),
        swap_(big_endian != (std::endian::native == std::endian::big)) {}

  // A number of any type, as double (every PLY type converts exactly).
  Status number(PlyType type, const Where& where, double& out) {
    COAB_TRY(need(typeSize(type), where));
    out = load(type);
    return Status::Ok();
  }
  Status integer(PlyType type, const Where& where, std::int64_t& out) {
    COAB_TRY(need(typeSize(type), where));
    out = static_cast<std::int64_t>(load(type));
    return Status::Ok();
  }
  Status skip(PlyType type, std::uint64_t n, const Where& where) {
    const std::uint64_t size = saturatingMul(n, typeSize(type));
    COAB_TRY(need(size, where));
    pos_ += static_cast<std::size_t>(size);
    return Status::Ok();
  }
  // A list count: non-negative, and its items must fit in the bytes left.
  Status listCount(const Property& p, const Where& where, std::uint64_t& out) {
    const std::size_t at = pos_;
    std::int64_t count = 0;
    COAB_TRY(integer(p.count_type, where, count));
    if (count < 0) {
      return parseError(offsetAt(at) + where.text() + ": count " + std::to_string(count) +
                        " is negative");
    }
    const std::uint64_t size = saturatingMul(static_cast<std::uint64_t>(count), typeSize(p.type));
    if (size > bytes_.size() - pos_) {
      return parseError(offsetAt(at) + where.text() + ": count " + std::to_string(count) +
                        " needs " + std::to_string(size) + " bytes but " +
                        std::to_string(bytes_.size() - pos_) + " remain");
    }
    out = static_cast<std::uint64_t>(count);
    return Status::Ok();
  }
  // The cursor, to be passed to positionOf() when a value read after it turns out bad.
  std::size_t mark() const { return pos_; }
  std::string positionOf(std::size_t mark) const { return offsetAt(mark); }
  std::string position() const { return offsetAt(pos_); }
  std::size_t remaining() const { return bytes_.size() - pos_; }
  bool ascii() const { return false; }

 private:
  static std::string offsetAt(std::size_t at) { return "byte offset " + std::to_string(at) + ": "; }

  Status need(std::uint64_t size, const Where& where) const {
    if (size > bytes_.size() - pos_) {
      return parseError(offsetAt(pos_) + where.text() + ": file ends (needs " +
                        std::to_string(size) + " bytes, " + std::to_string(bytes_.size() - pos_) +
                        " left)");
    }
    return Status::Ok();
  }

  template <typename T>
  T loadAs() {
    std::array<unsigned char, sizeof(T)> raw;
    std::memcpy(raw.data(), bytes_.data() + pos_, sizeof(T));
    if (swap_) std::reverse(raw.begin(), raw.end());
    T value;
    std::memcpy(&value, raw.data(), sizeof(T));
    pos_ += sizeof(T);
    return value;
  }

  double load(PlyType type) {
    switch (type) {
      case PlyType::kInt8:
        return loadAs<std::int8_t>();
      case PlyType::kUint8:
        return loadAs<std::uint8_t>();
      case PlyType::kInt16:
        return loadAs<std::int16_t>();
      case PlyType::kUint16:
        return loadAs<std::uint16_t>();
      case PlyType::kInt32:
        return loadAs<std::int32_t>();
      case PlyType::kUint32:
        return loadAs<std::uint32_t>();
      case PlyType::kFloat32:
        return static_cast<double>(loadAs<float>());
      case PlyType::kFloat64:
        return loadAs<double>();
    }
    return 0.0;
  }

  std::string_view bytes_;
  std::size_t pos_;
  bool swap_;
};

// Ascii body: whitespace-separated tokens; records may span or share lines.
class AsciiSource {
 public:
  AsciiSource(std::string_view bytes, std::size_t offset, std::size_t line)
      : scan_(bytes.substr(offset)), first_line_(line) {}

  // A number of any type. Integer types must be written as integers within the type's range;
  // coordinates must be finite and fit a float (checked by the caller through `out`).
  Status number(PlyType type, const Where& where, double& out) {
    std::string_view token;
    COAB_TRY(next(where, token));
    if (isIntegerType(type)) {
      std::int64_t value = 0;
      COAB_TRY(checkInteger(type, token, where, value));
      out = static_cast<double>(value);
      return Status::Ok();
    }
    const NumberError error = parseReal(token, out);
    if (error != NumberError::kNone) {
      return parseError(position() + where.text() + ": " + quoteToken(token) + " " +
                        numberErrorText(error));
    }
    return Status::Ok();
  }
  Status integer(PlyType type, const Where& where, std::int64_t& out) {
    std::string_view token;
    COAB_TRY(next(where, token));
    return checkInteger(type, token, where, out);
  }
  // Skipped values are not validated: only their presence is.
  Status skip(PlyType, std::uint64_t n, const Where& where) {
    std::string_view token;
    for (std::uint64_t i = 0; i < n; ++i)
      COAB_TRY(next(where, token));
    return Status::Ok();
  }
  Status listCount(const Property& p, const Where& where, std::uint64_t& out) {
    std::int64_t count = 0;
    COAB_TRY(integer(p.count_type, where, count));
    if (count < 0) {
      return parseError(position() + where.text() + ": count " + std::to_string(count) +
                        " is negative");
    }
    // Each item needs a token of at least one character and a separator before it.
    const std::uint64_t size = saturatingMul(static_cast<std::uint64_t>(count), 2);
    if (size > scan_.remaining()) {
      return parseError(position() + where.text() + ": count " + std::to_string(count) +
                        " needs at least " + std::to_string(size) + " characters but " +
                        std::to_string(scan_.remaining()) + " remain");
    }
    out = static_cast<std::uint64_t>(count);
    return Status::Ok();
  }
  // Messages about the value just read name its line, so no mark is needed.
  std::size_t mark() const { return 0; }
  std::string positionOf(std::size_t) const { return position(); }
  std::string position() const { return lineAt(first_line_ + scan_.tokenLine() - 1); }
  std::size_t remaining() const { return scan_.remaining(); }
  bool ascii() const { return true; }
  // Whether anything but whitespace follows; `line` receives its line number.
  bool trailing(std::size_t& line) {
    scan_.skipSpace();
    line = first_line_ + scan_.line() - 1;
    return !scan_.atEnd();
  }

 private:
  Status next(const Where& where, std::string_view& token) {
    token = scan_.nextToken();
    if (token.empty()) {
      return parseError(lineAt(first_line_ + scan_.line() - 1) + where.text() +
                        ": file ends (expected a value)");
    }
    return Status::Ok();
  }
  Status checkInteger(PlyType type, std::string_view token, const Where& where, std::int64_t& out) {
    const auto [lo, hi] = integerRange(type);
    NumberError error = parseInteger(token, out);
    if (error == NumberError::kNone && (out < lo || out > hi)) error = NumberError::kOutOfRange;
    if (error != NumberError::kNone) {
      return parseError(position() + where.text() + ": " + quoteToken(token) + " " +
                        numberErrorText(error) +
                        (error == NumberError::kOutOfRange ? " for " : "") +
                        (error == NumberError::kOutOfRange ? typeName(type) : ""));
    }
    return Status::Ok();
  }

  TextScanner scan_;
  std::size_t first_line_;
};

// Reads every element's records from `src` into `mesh`.
template <typename Source>
Status readBody(Source& src, const Header& header, const LoadOptions& options, RawMesh& mesh) {
  const std::uint64_t vertex_count = header.elements[header.vertex_element].count;
  std::vector<std::uint32_t> corners;
  std::uint64_t short_faces = 0;
  for (std::size_t e = 0; e < header.elements.size(); ++e) {
    const Element& element = header.elements[e];
    // A record with no properties occupies no bytes: there is nothing to read, however many.
    if (element.properties.empty()) continue;
    const bool is_vertex = e == header.vertex_element;
    const bool is_face = e == header.face_element;
    if (is_vertex) mesh.positions.reserve(static_cast<std::size_t>(element.count));
    if (is_face) {
      // A face that yields a triangle takes at least 4 values; reserve no more than could fit.
      const std::uint64_t per_triangle = src.ascii() ? 8 : 4;
      mesh.triangles.reserve(static_cast<std::size_t>(
          std::min<std::uint64_t>(element.count, src.remaining() / per_triangle)));
    }
    for (std::uint64_t r = 0; r < element.count; ++r) {
      glm::vec3 position(0.0f);
      for (const Property& p : element.properties) {
        const Where where{&element, r, &p};
        if (!p.is_list) {
          if (p.role == Role::kSkip) {
            COAB_TRY(src.skip(p.type, 1, where));
            continue;
          }
          const std::size_t at = src.mark();
          double value = 0.0;
          COAB_TRY(src.number(p.type, where, value));
          if (!std::isfinite(value) ||
              std::fabs(value) > static_cast<double>(std::numeric_limits<float>::max())) {
            return parseError(
                src.positionOf(at) + where.text() + ": value " + formatNumber(value) +
                (std::isfinite(value) ? " is out of range for float" : " is not finite"));
          }
          position[static_cast<int>(p.role) - static_cast<int>(Role::kX)] =
              static_cast<float>(value);
          continue;
        }
        std::uint64_t count = 0;
        COAB_TRY(src.listCount(p, where, count));
        if (p.role != Role::kFaceIndices) {
          COAB_TRY(src.skip(p.type, count, where));
          continue;
        }
        corners.clear();
        for (std::uint64_t k = 0; k < count; ++k) {
          const std::size_t at = src.mark();
          std::int64_t index = 0;
          COAB_TRY(src.integer(p.type, where, index));
          if (index < 0 || static_cast<std::uint64_t>(index) >= vertex_count) {
            return parseError(src.positionOf(at) + where.element->name + " " + std::to_string(r) +
                              ", corner " + std::to_string(k) + ": " +
                              (index < 0 ? "negative index " + std::to_string(index)
                                         : "index " + std::to_string(index) + " is out of range (" +
                                               std::to_string(vertex_count) + " vertices)"));
          }
          corners.push_back(static_cast<std::uint32_t>(index));
        }
        if (count < 3) {
          ++short_faces;
          continue;
        }
        if (mesh.triangles.size() + (count - 2) > options.max_elements) {
          return makeError(ErrorCode::kLimitExceeded, src.position() + "more than " +
                                                          std::to_string(options.max_elements) +
                                                          " triangles after fan triangulation");
        }
        appendFan(mesh, corners.size(), [&](std::size_t k) { return corners[k]; });
      }
      if (is_vertex) mesh.positions.push_back(position);
    }
  }
  if (short_faces > 0) {
    mesh.warnings.push_back("skipped " + std::to_string(short_faces) +
                            " face(s) with fewer than 3 corners");
  }
  return Status::Ok();
}

}  // namespace

Result<RawMesh> readPly(std::string_view bytes, const ReadContext& ctx) {
  if (bytes.empty()) return makeError(ErrorCode::kEmpty, "file is empty");
  RawMesh mesh;
  Result<Header> parsed = parseHeader(bytes, mesh.warnings);
  if (!parsed.ok()) return parsed.error();
  const Header& header = parsed.value();
  COAB_TRY(checkCounts(header, bytes.size() - header.body_offset, ctx.options));
  if (header.encoding == Encoding::kAscii) {
    AsciiSource src(bytes, header.body_offset, header.body_line);
    COAB_TRY(readBody(src, header, ctx.options, mesh));
    std::size_t line = 0;
    if (src.trailing(line)) {
      mesh.warnings.push_back(lineAt(line) + "text after the last element ignored");
    }
  } else {
    BinarySource src(bytes, header.body_offset, header.encoding == Encoding::kBinaryBig);
    COAB_TRY(readBody(src, header, ctx.options, mesh));
    if (src.remaining() > 0) {
      mesh.warnings.push_back(src.position() + std::to_string(src.remaining()) +
                              " byte(s) after the last element ignored");
    }
  }
  return mesh;
}

}  // namespace coab::mesh::detail
