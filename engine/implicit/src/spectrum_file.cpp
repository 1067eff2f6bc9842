// Spectrum (.coab) and scene (.coabscene) files: the binary encoding, the JSON encoding, and
// their validating decoders (DESIGN.md section 7). The layouts are in docs/FORMAT.md; the
// contract in spectrum_file.h.
//
// Binary decoding reads through a cursor that checks every read against the bytes left; every
// count is checked against the bytes left before anything is allocated from it, with the smallest
// possible record sizes, so a file can never make the decoder allocate more than a small multiple
// of its own size. JSON is parsed by nlohmann::json with a callback that bounds the nesting and
// rejects duplicate keys, then walked with the path of every value for the messages.
#include "coab/implicit/spectrum_file.h"

#include <bit>
#include <cfloat>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <new>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "coab/core/byte_io.h"
#include "coab/core/file_io.h"
#include "coab/core/strict_json.h"

namespace coab::implicit {

namespace {

using json = nlohmann::json;

constexpr char kMagic[4] = {'C', 'O', 'A', 'B'};
constexpr std::size_t kSpectrumHeaderBytes = 72;
// The smallest element: a cylinder (2 params) with degree-1 faces: 56 + 8 + (4 + 8) + 2 (4 + 12).
constexpr std::size_t kMinElementBytes = 108;
constexpr std::size_t kSceneHeaderBytes = 32;
constexpr std::size_t kInstanceBytes = 64;
constexpr std::uint16_t kSceneMaxVersion = kSceneViewsVersion;
constexpr std::size_t kViewSectionHeaderBytes = 8;
// A view: name length, the name padded to 4 bytes (at least 4: names are not empty), 10 float32.
constexpr std::size_t kViewFixedBytes = 4 + 40;
constexpr std::size_t kMinViewBytes = kViewFixedBytes + 4;
// The smallest spectrum blob: header, one level count, one element.
constexpr std::size_t kMinSpectrumBytes = kSpectrumHeaderBytes + 4 + kMinElementBytes;

constexpr const char* kSpectrumFormatName = "coab-spectrum";
constexpr const char* kSceneFormatName = "coab-scene";

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

Error parseError(const std::string& message) {
  return makeError(ErrorCode::kParseError, message);
}

Error atByte(std::size_t offset, ErrorCode code, const std::string& message) {
  return errorAtByte(offset, code, message);
}

// ---------------------------------------------------------------------------------------------
// Binary writing

// The byte writer with the formats' 3-vectors (three float32).
class Writer : public ByteWriter {
 public:
  void vec3(const glm::dvec3& v) {
    f32(v.x);
    f32(v.y);
    f32(v.z);
  }
};

void writeElement(Writer& w, const Element& e) {
  const Primitive& p = e.subvolume.primitive;
  w.u8(static_cast<std::uint8_t>(p.type));
  w.u8(static_cast<std::uint8_t>(e.sign));
  w.u8(e.mirrored ? 1 : 0);
  w.u8(static_cast<std::uint8_t>(faceCount(p.type)));
  w.f32(e.blend_radius);
  w.vec3(p.frame.origin);
  for (int c = 0; c < 3; ++c)
    w.vec3(p.frame.axes[c]);
  for (int i = 0; i < paramCount(p.type); ++i)
    w.f32(p.params[i]);
  if (e.mirrored) {
    w.vec3(e.mirror.normal);
    w.f32(e.mirror.offset);
  }
  for (int f = 0; f < faceCount(p.type); ++f) {
    const FacePolynomial& poly = e.subvolume.faces[f];
    w.u8(static_cast<std::uint8_t>(poly.degree));
    w.u8(0);
    w.u8(0);
    w.u8(0);
    const int n = coefficientCount(faceKind(p.type, f), poly.degree);
    for (int k = 0; k < n; ++k)
      w.f32(poly.coefficients[k]);
  }
}

// `s` is quantized and valid.
void writeSpectrumBinary(Writer& w, const Spectrum& s) {
  const std::size_t start = w.size();
  w.bytes(std::string_view(kMagic, 4));
  w.u16(kFormatVersion);
  w.u16(kKindSpectrum);
  w.u64(0);  // file_bytes, patched below
  w.u32(static_cast<std::uint32_t>(s.levels.size()));
  w.u32(static_cast<std::uint32_t>(s.elementCount()));
  w.u32(static_cast<std::uint32_t>(s.source.size()));
  w.u32(0);
  w.f32(s.transform.scale);
  w.vec3(s.transform.offset);
  w.vec3(s.bbox.min);
  w.vec3(s.bbox.max);
  w.bytes(s.source);
  w.padTo4();
  for (const Level& l : s.levels)
    w.u32(static_cast<std::uint32_t>(l.elements.size()));
  for (const Level& l : s.levels) {
    for (const Element& e : l.elements)
      writeElement(w, e);
  }
  w.patchU64(start + 8, w.size() - start);
}

// ---------------------------------------------------------------------------------------------
// Binary reading

// The checked byte cursor with the formats' 3-vectors (three finite float32).
class Cursor : public ByteCursor {
 public:
  using ByteCursor::ByteCursor;
  Result<glm::dvec3> vec3(const char* what) {
    glm::dvec3 v(0.0);
    for (int k = 0; k < 3; ++k) {
      auto c = f32(what);
      if (!c.ok()) return c.error();
      v[k] = *c;
    }
    return v;
  }
};

#define COAB_READ(var, expr)                             \
  auto var##_result_ = (expr);                           \
  if (!var##_result_.ok()) return var##_result_.error(); \
  const auto var = *var##_result_

Result<Element> readElement(Cursor& c) {
  const std::size_t start = c.offset();
  COAB_READ(type_byte, c.u8("element type"));
  if (type_byte >= kPrimitiveTypeCount) {
    return atByte(start, ErrorCode::kParseError,
                  "primitive type " + std::to_string(type_byte) + " is unknown (0..3)");
  }
  const auto type = static_cast<PrimitiveType>(type_byte);
  COAB_READ(sign_byte, c.u8("element sign"));
  if (sign_byte > 1) {
    return atByte(start + 1, ErrorCode::kParseError,
                  "sign " + std::to_string(sign_byte) + " is unknown (0 positive, 1 negative)");
  }
  COAB_READ(flags, c.u8("element flags"));
  if ((flags & ~1u) != 0) {
    return atByte(start + 2, ErrorCode::kParseError,
                  "flags " + std::to_string(flags) + " set unknown bits (only bit 0, mirrored)");
  }
  COAB_READ(face_count, c.u8("element face count"));
  if (face_count != faceCount(type)) {
    return atByte(start + 3, ErrorCode::kParseError,
                  "face count " + std::to_string(face_count) + " (a " +
                      std::string(primitiveTypeName(type)) + " has " +
                      std::to_string(faceCount(type)) + ")");
  }
  Element e;
  e.subvolume.primitive.type = type;
  e.sign = static_cast<Sign>(sign_byte);
  e.mirrored = (flags & 1u) != 0;
  COAB_READ(blend, c.f32("blend radius"));
  e.blend_radius = blend;
  COAB_READ(origin, c.vec3("frame origin"));
  e.subvolume.primitive.frame.origin = origin;
  for (int k = 0; k < 3; ++k) {
    COAB_READ(axis, c.vec3("frame axis"));
    e.subvolume.primitive.frame.axes[k] = axis;
  }
  for (int i = 0; i < paramCount(type); ++i) {
    COAB_READ(param, c.f32("primitive parameter"));
    e.subvolume.primitive.params[i] = param;
  }
  if (e.mirrored) {
    COAB_READ(normal, c.vec3("mirror normal"));
    COAB_READ(offset, c.f32("mirror offset"));
    e.mirror.normal = normal;
    e.mirror.offset = offset;
  }
  for (int f = 0; f < face_count; ++f) {
    const std::size_t face_at = c.offset();
    const std::string face_label =
        "face " + std::to_string(f) + " (" + std::string(faceName(type, f)) + "): ";
    COAB_READ(degree, c.u8("face degree"));
    const FaceKind kind = faceKind(type, f);
    const int n = coefficientCount(kind, degree);
    if (n == 0) {
      return atByte(face_at, ErrorCode::kParseError,
                    face_label + "degree " + std::to_string(degree) + " (must be 1..4)");
    }
    for (int k = 0; k < 3; ++k) {
      COAB_READ(pad, c.u8("face reserved bytes"));
      if (pad != 0) {
        return atByte(face_at + 1 + k, ErrorCode::kParseError,
                      face_label + "reserved byte is " + std::to_string(pad) + " (must be 0)");
      }
    }
    FacePolynomial& poly = e.subvolume.faces[f];
    poly.degree = degree;
    for (int k = 0; k < n; ++k) {
      COAB_READ(coefficient, c.f32("face coefficient"));
      poly.coefficients[k] = coefficient;
    }
  }
  if (Status s = validateElement(e); !s.ok()) {
    return atByte(start, ErrorCode::kParseError, s.error().message);
  }
  return e;
}

// Reads one spectrum that occupies all of `c`'s bytes.
Result<Spectrum> readSpectrumBinary(Cursor& c) {
  const std::size_t size = c.left();
  if (size < kSpectrumHeaderBytes) {
    return atByte(c.offset(), ErrorCode::kParseError,
                  "file is " + std::to_string(size) + " bytes, shorter than the " +
                      std::to_string(kSpectrumHeaderBytes) + "-byte header");
  }
  const std::size_t base = c.offset();
  COAB_READ(magic, c.take(4, "magic"));
  if (std::memcmp(magic.data(), kMagic, 4) != 0) {
    return atByte(base, ErrorCode::kParseError, "bad magic (not a .coab file)");
  }
  COAB_READ(version, c.u16("version"));
  if (version == 0) return atByte(base + 4, ErrorCode::kParseError, "version 0 is invalid");
  if (version > kFormatVersion) {
    return atByte(base + 4, ErrorCode::kUnsupported,
                  "version " + std::to_string(version) + " is newer than this reader (" +
                      std::to_string(kFormatVersion) + ")");
  }
  COAB_READ(kind, c.u16("kind"));
  if (kind != kKindSpectrum) {
    return atByte(
        base + 6, ErrorCode::kParseError,
        "kind " + std::to_string(kind) +
            (kind == kKindScene ? " is a scene, not a spectrum" : " is not a spectrum (1)"));
  }
  COAB_READ(file_bytes, c.u64("size field"));
  if (file_bytes != size) {
    return atByte(base + 8, ErrorCode::kParseError,
                  "size field says " + std::to_string(file_bytes) + " bytes, the data has " +
                      std::to_string(size));
  }
  COAB_READ(level_count, c.u32("level count"));
  COAB_READ(element_count, c.u32("element count"));
  COAB_READ(source_bytes, c.u32("source length"));
  COAB_READ(reserved, c.u32("reserved field"));
  if (level_count == 0) return atByte(base + 16, ErrorCode::kParseError, "level count is 0");
  if (level_count > kMaxLevels) {
    return atByte(
        base + 16, ErrorCode::kLimitExceeded,
        std::to_string(level_count) + " levels (at most " + std::to_string(kMaxLevels) + ")");
  }
  if (element_count < level_count) {
    return atByte(base + 20, ErrorCode::kParseError,
                  std::to_string(element_count) + " elements for " + std::to_string(level_count) +
                      " levels (each level has at least one)");
  }
  if (element_count > kMaxElements) {
    return atByte(
        base + 20, ErrorCode::kLimitExceeded,
        std::to_string(element_count) + " elements (at most " + std::to_string(kMaxElements) + ")");
  }
  if (source_bytes > kMaxSourceBytes) {
    return atByte(base + 24, ErrorCode::kLimitExceeded,
                  "source name of " + std::to_string(source_bytes) + " bytes (at most " +
                      std::to_string(kMaxSourceBytes) + ")");
  }
  if (reserved != 0) return atByte(base + 28, ErrorCode::kParseError, "reserved field is not 0");
  // Every count against the bytes left, before anything is allocated from them.
  const std::uint64_t padded_source = (std::uint64_t{source_bytes} + 3) / 4 * 4;
  const std::uint64_t needed = 40 + padded_source + 4 * std::uint64_t{level_count} +
                               kMinElementBytes * std::uint64_t{element_count};
  if (needed > c.left()) {
    return atByte(base + 16, ErrorCode::kParseError,
                  std::to_string(level_count) + " levels and " + std::to_string(element_count) +
                      " elements need at least " + std::to_string(needed) + " more bytes, " +
                      std::to_string(c.left()) + " left");
  }
  Spectrum s;
  COAB_READ(scale, c.f32("transform scale"));
  if (!(scale > 0.0) || scale > kMaxModelScale) {
    return atByte(base + 32, ErrorCode::kParseError,
                  "transform scale " + num(scale) + " (must be in (0, 1e9])");
  }
  s.transform.scale = scale;
  COAB_READ(offset, c.vec3("transform offset"));
  s.transform.offset = offset;
  COAB_READ(bmin, c.vec3("bbox min"));
  COAB_READ(bmax, c.vec3("bbox max"));
  if (bmin.x > bmax.x || bmin.y > bmax.y || bmin.z > bmax.z) {
    return atByte(base + 48, ErrorCode::kParseError, "bbox min exceeds max");
  }
  s.bbox.min = bmin;
  s.bbox.max = bmax;
  COAB_READ(source, c.take(source_bytes, "source name"));
  if (source.find('\0') != std::string_view::npos || !isValidUtf8(source)) {
    return atByte(base + kSpectrumHeaderBytes, ErrorCode::kParseError,
                  "source name is not valid UTF-8 text");
  }
  s.source = std::string(source);
  const std::size_t pad_at = c.offset();
  COAB_READ(padding, c.take(padded_source - source_bytes, "source padding"));
  for (char ch : padding) {
    if (ch != 0) return atByte(pad_at, ErrorCode::kParseError, "source padding is not zero");
  }
  std::vector<std::uint32_t> counts(level_count);
  std::uint64_t sum = 0;
  for (std::uint32_t l = 0; l < level_count; ++l) {
    const std::size_t at = c.offset();
    COAB_READ(n, c.u32("level table"));
    const std::string where = "level " + std::to_string(l + 1) + ": ";
    if (n == 0) return atByte(at, ErrorCode::kParseError, where + "has no element");
    if (l == 0 && n > kMaxLevelOneElements) {
      return atByte(at, ErrorCode::kLimitExceeded,
                    where + std::to_string(n) + " elements (at most " +
                        std::to_string(kMaxLevelOneElements) + ")");
    }
    if (l > 0 && n != 1) {
      return atByte(
          at, ErrorCode::kParseError,
          where + std::to_string(n) + " elements (every level after the first adds exactly one)");
    }
    counts[l] = n;
    sum += n;
  }
  if (sum != element_count) {
    return atByte(base + 20, ErrorCode::kParseError,
                  "element count " + std::to_string(element_count) +
                      " differs from the level table's sum " + std::to_string(sum));
  }
  s.levels.resize(level_count);
  for (std::uint32_t l = 0; l < level_count; ++l) {
    s.levels[l].elements.reserve(counts[l]);
    for (std::uint32_t e = 0; e < counts[l]; ++e) {
      const std::size_t at = c.offset();
      Result<Element> el = readElement(c);
      if (!el.ok()) {
        // Insert the level/element after the "byte N: " prefix.
        std::string msg = el.error().message;
        const std::size_t colon = msg.find(": ");
        const std::string where =
            "level " + std::to_string(l + 1) + ", element " + std::to_string(e) + ": ";
        msg.insert(colon == std::string::npos ? 0 : colon + 2, where);
        return makeError(el.error().code, msg);
      }
      if (l == 0 && e == 0 && el->sign != Sign::kPositive) {
        return atByte(at + 1, ErrorCode::kParseError,
                      "level 1, element 0: the first element must be positive");
      }
      s.levels[l].elements.push_back(std::move(el).value());
    }
  }
  if (c.left() != 0) {
    return atByte(c.offset(), ErrorCode::kParseError,
                  std::to_string(c.left()) + " bytes after the last element");
  }
  if (Status st = validateSpectrum(s); !st.ok()) return parseError(st.error().message);
  return s;
}

// ---------------------------------------------------------------------------------------------
// JSON writing (canonical form: fixed member order, numbers as shortest float32 text)

// The shortest decimal that reads back as the same float32. Negative zero is written "-0.0":
// a JSON reader takes "-0" for the integer 0 and would drop the sign.
std::string floatText(double v) {
  if (v == 0.0 && std::signbit(v)) return "-0.0";
  char buf[48];
  const auto r = std::to_chars(buf, buf + sizeof buf, static_cast<float>(v));
  return std::string(buf, r.ptr);
}

void appendJsonString(std::string& out, std::string_view s) {
  out.push_back('"');
  for (char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    if (c == '"') {
      out += "\\\"";
    } else if (c == '\\') {
      out += "\\\\";
    } else if (c < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else {
      out.push_back(ch);
    }
  }
  out.push_back('"');
}

class JsonEmitter {
 public:
  explicit JsonEmitter(std::string& out) : out_(out) {}
  void line(int indent, const std::string& text) {
    out_.append(static_cast<std::size_t>(indent) * 2, ' ');
    out_ += text;
    out_ += '\n';
  }
  static std::string key(std::string_view k) {
    std::string s;
    appendJsonString(s, k);
    return s + ": ";
  }
  static std::string vec(const glm::dvec3& v) {
    return "[" + floatText(v.x) + ", " + floatText(v.y) + ", " + floatText(v.z) + "]";
  }

 private:
  std::string& out_;
};

void emitElement(JsonEmitter& j, int ind, const Element& e, bool last) {
  const Primitive& p = e.subvolume.primitive;
  j.line(ind, "{");
  j.line(ind + 1, JsonEmitter::key("type") + "\"" + std::string(primitiveTypeName(p.type)) + "\",");
  j.line(ind + 1, JsonEmitter::key("sign") +
                      (e.sign == Sign::kPositive ? "\"positive\"," : "\"negative\","));
  j.line(ind + 1, JsonEmitter::key("blend") + floatText(e.blend_radius) + ",");
  j.line(ind + 1, JsonEmitter::key("origin") + JsonEmitter::vec(p.frame.origin) + ",");
  j.line(ind + 1, JsonEmitter::key("axes") + "[" + JsonEmitter::vec(p.frame.axes[0]) + ", " +
                      JsonEmitter::vec(p.frame.axes[1]) + ", " + JsonEmitter::vec(p.frame.axes[2]) +
                      "],");
  switch (p.type) {
    case PrimitiveType::kBox:
      j.line(ind + 1, JsonEmitter::key("half_extents") + JsonEmitter::vec(p.halfExtents()) + ",");
      break;
    case PrimitiveType::kTriangularPrism: {
      std::string corners = "[";
      for (int i = 0; i < 3; ++i) {
        corners += "[" + floatText(p.corner(i).x) + ", " + floatText(p.corner(i).y) + "]";
        corners += i < 2 ? ", " : "]";
      }
      j.line(ind + 1, JsonEmitter::key("corners") + corners + ",");
      j.line(ind + 1, JsonEmitter::key("half_height") + floatText(p.halfHeight()) + ",");
      break;
    }
    case PrimitiveType::kCylinder:
      j.line(ind + 1, JsonEmitter::key("radius") + floatText(p.radiusBottom()) + ",");
      j.line(ind + 1, JsonEmitter::key("half_height") + floatText(p.halfHeight()) + ",");
      break;
    case PrimitiveType::kTruncatedCone:
      j.line(ind + 1, JsonEmitter::key("radius_bottom") + floatText(p.radiusBottom()) + ",");
      j.line(ind + 1, JsonEmitter::key("radius_top") + floatText(p.radiusTop()) + ",");
      j.line(ind + 1, JsonEmitter::key("half_height") + floatText(p.halfHeight()) + ",");
      break;
  }
  if (e.mirrored) {
    j.line(ind + 1, JsonEmitter::key("mirror") + "{" + JsonEmitter::key("normal") +
                        JsonEmitter::vec(e.mirror.normal) + ", " + JsonEmitter::key("offset") +
                        floatText(e.mirror.offset) + "},");
  }
  j.line(ind + 1, JsonEmitter::key("faces") + "[");
  const int faces = faceCount(p.type);
  for (int f = 0; f < faces; ++f) {
    const FacePolynomial& poly = e.subvolume.faces[f];
    const int n = coefficientCount(faceKind(p.type, f), poly.degree);
    std::string coeffs = "[";
    for (int k = 0; k < n; ++k)
      coeffs += floatText(poly.coefficients[k]) + (k + 1 < n ? ", " : "");
    coeffs += "]";
    j.line(ind + 2, "{" + JsonEmitter::key("degree") + std::to_string(poly.degree) + ", " +
                        JsonEmitter::key("coefficients") + coeffs + "}" +
                        (f + 1 < faces ? "," : ""));
  }
  j.line(ind + 1, "]");
  j.line(ind, last ? "}" : "},");
}

void emitSpectrum(JsonEmitter& j, int ind, const Spectrum& s, bool last) {
  std::string source;
  appendJsonString(source, s.source);
  j.line(ind, "{");
  j.line(ind + 1, JsonEmitter::key("format") + "\"" + kSpectrumFormatName + "\",");
  j.line(ind + 1, JsonEmitter::key("version") + std::to_string(kFormatVersion) + ",");
  j.line(ind + 1, JsonEmitter::key("source") + source + ",");
  j.line(ind + 1, JsonEmitter::key("transform") + "{" + JsonEmitter::key("scale") +
                      floatText(s.transform.scale) + ", " + JsonEmitter::key("offset") +
                      JsonEmitter::vec(s.transform.offset) + "},");
  j.line(ind + 1, JsonEmitter::key("bbox") + "{" + JsonEmitter::key("min") +
                      JsonEmitter::vec(s.bbox.min) + ", " + JsonEmitter::key("max") +
                      JsonEmitter::vec(s.bbox.max) + "},");
  j.line(ind + 1, JsonEmitter::key("levels") + "[");
  for (std::size_t l = 0; l < s.levels.size(); ++l) {
    j.line(ind + 2, "{");
    j.line(ind + 3, JsonEmitter::key("elements") + "[");
    const std::vector<Element>& els = s.levels[l].elements;
    for (std::size_t e = 0; e < els.size(); ++e)
      emitElement(j, ind + 4, els[e], e + 1 == els.size());
    j.line(ind + 3, "]");
    j.line(ind + 2, l + 1 == s.levels.size() ? "}" : "},");
  }
  j.line(ind + 1, "]");
  j.line(ind, last ? "}" : "},");
}

// ---------------------------------------------------------------------------------------------
// JSON reading

Result<json> parseJson(std::string_view text) {
  return parseStrictJson(text, kMaxImplicitFileBytes, kMaxImplicitJsonDepth);
}

Error at(const std::string& path, const std::string& message) {
  return parseError(path + ": " + message);
}

std::string typeName(const json& v) {
  return v.type_name();
}

Status expectObject(const json& v, const std::string& path) {
  return expectJsonObject(v, path);
}

Status checkMembers(const json& obj, const std::string& path,
                    std::initializer_list<std::string_view> allowed) {
  return checkJsonMembers(obj, path, allowed);
}

Result<const json*> member(const json& obj, const char* name, const std::string& path,
                           bool required) {
  return jsonMember(obj, name, path, required);
}

// The float32 that the decimal number `d` names: the float nearest to d, except when d lies so
// close to the midpoint between two floats that its decimal text may have named the other one;
// then the float whose shortest text reads back as d (so that our own output reads back exactly).
float nearestFloat(double d) {
  const float f = static_cast<float>(d);
  const float up = std::nextafter(f, std::numeric_limits<float>::infinity());
  const float down = std::nextafter(f, -std::numeric_limits<float>::infinity());
  const double ulp =
      std::min(std::abs(static_cast<double>(up) - f), std::abs(f - static_cast<double>(down)));
  if (!(std::abs(d - static_cast<double>(f)) < 0.25 * ulp)) {
    for (const float candidate : {f, down, up}) {
      if (!std::isfinite(candidate)) continue;
      const std::string text = floatText(candidate);
      if (std::strtod(text.c_str(), nullptr) == d) return candidate;
    }
  }
  return f;
}

Result<double> readReal(const json& v, const std::string& path) {
  if (!v.is_number()) return at(path, "expected a number, found " + typeName(v));
  const double d = v.get<double>();
  if (!std::isfinite(d)) return at(path, "number is not finite");
  if (std::abs(d) > static_cast<double>(FLT_MAX)) return at(path, num(d) + " is beyond float32");
  return static_cast<double>(nearestFloat(d));
}

Result<double> readRealMember(const json& obj, const char* name, const std::string& path) {
  auto m = member(obj, name, path, true);
  if (!m.ok()) return m.error();
  return readReal(**m, path + "." + name);
}

Result<std::int64_t> readInteger(const json& v, const std::string& path) {
  if (!v.is_number_integer()) return at(path, "expected an integer, found " + typeName(v));
  if (v.is_number_unsigned()) {
    const auto u = v.get<std::uint64_t>();
    if (u > static_cast<std::uint64_t>(INT64_MAX)) return at(path, "integer out of range");
    return static_cast<std::int64_t>(u);
  }
  return v.get<std::int64_t>();
}

Result<std::string> readString(const json& v, const std::string& path) {
  if (!v.is_string()) return at(path, "expected a string, found " + typeName(v));
  return v.get<std::string>();
}

template <int N>
Result<std::array<double, N>> readReals(const json& v, const std::string& path) {
  if (!v.is_array()) return at(path, "expected an array of " + std::to_string(N) + " numbers");
  if (v.size() != N) {
    return at(path,
              "expected " + std::to_string(N) + " numbers, found " + std::to_string(v.size()));
  }
  std::array<double, N> out{};
  for (int i = 0; i < N; ++i) {
    auto r = readReal(v[static_cast<std::size_t>(i)], path + "[" + std::to_string(i) + "]");
    if (!r.ok()) return r.error();
    out[i] = *r;
  }
  return out;
}

Result<glm::dvec3> readVec3(const json& v, const std::string& path) {
  auto r = readReals<3>(v, path);
  if (!r.ok()) return r.error();
  return glm::dvec3((*r)[0], (*r)[1], (*r)[2]);
}

Result<glm::dvec3> readVec3Member(const json& obj, const char* name, const std::string& path) {
  auto m = member(obj, name, path, true);
  if (!m.ok()) return m.error();
  return readVec3(**m, path + "." + name);
}

Result<glm::dmat3> readMatrix(const json& v, const std::string& path) {
  if (!v.is_array() || v.size() != 3) return at(path, "expected an array of 3 axes");
  glm::dmat3 m(1.0);
  for (int c = 0; c < 3; ++c) {
    auto col = readVec3(v[static_cast<std::size_t>(c)], path + "[" + std::to_string(c) + "]");
    if (!col.ok()) return col.error();
    m[c] = *col;
  }
  return m;
}

Status checkFormatAndVersion(const json& obj, const std::string& path, const char* format,
                             std::int64_t max_version = kFormatVersion) {
  auto f = member(obj, "format", path, true);
  if (!f.ok()) return f.error();
  auto name = readString(**f, path + ".format");
  if (!name.ok()) return name.error();
  if (*name != format) {
    return at(path + ".format", "\"" + *name + "\" (expected \"" + format + "\")");
  }
  auto v = member(obj, "version", path, true);
  if (!v.ok()) return v.error();
  auto version = readInteger(**v, path + ".version");
  if (!version.ok()) return version.error();
  if (*version > max_version) {
    return makeError(ErrorCode::kUnsupported, path + ".version: " + std::to_string(*version) +
                                                  " is newer than this reader (" +
                                                  std::to_string(max_version) + ")");
  }
  if (*version < 1) return at(path + ".version", std::to_string(*version) + " is invalid");
  return Status::Ok();
}

Result<Element> readElementJson(const json& v, const std::string& path) {
  COAB_TRY(expectObject(v, path));
  COAB_READ(type_member, member(v, "type", path, true));
  COAB_READ(type_name, readString(*type_member, path + ".type"));
  PrimitiveType type;
  if (!primitiveTypeFromName(type_name, type)) {
    return at(path + ".type",
              "\"" + type_name + "\" is unknown (box, triangular_prism, cylinder, truncated_cone)");
  }
  switch (type) {
    case PrimitiveType::kBox:
      COAB_TRY(checkMembers(
          v, path, {"type", "sign", "blend", "origin", "axes", "half_extents", "faces", "mirror"}));
      break;
    case PrimitiveType::kTriangularPrism:
      COAB_TRY(checkMembers(v, path,
                            {"type", "sign", "blend", "origin", "axes", "corners", "half_height",
                             "faces", "mirror"}));
      break;
    case PrimitiveType::kCylinder:
      COAB_TRY(checkMembers(
          v, path,
          {"type", "sign", "blend", "origin", "axes", "radius", "half_height", "faces", "mirror"}));
      break;
    case PrimitiveType::kTruncatedCone:
      COAB_TRY(checkMembers(v, path,
                            {"type", "sign", "blend", "origin", "axes", "radius_bottom",
                             "radius_top", "half_height", "faces", "mirror"}));
      break;
  }
  Element e;
  Primitive& p = e.subvolume.primitive;
  p.type = type;
  COAB_READ(sign_member, member(v, "sign", path, true));
  COAB_READ(sign, readString(*sign_member, path + ".sign"));
  if (sign == "positive") {
    e.sign = Sign::kPositive;
  } else if (sign == "negative") {
    e.sign = Sign::kNegative;
  } else {
    return at(path + ".sign", "\"" + sign + "\" (expected \"positive\" or \"negative\")");
  }
  COAB_READ(blend_member, member(v, "blend", path, false));
  if (blend_member) {
    COAB_READ(blend, readReal(*blend_member, path + ".blend"));
    e.blend_radius = blend;
  }
  COAB_READ(origin, readVec3Member(v, "origin", path));
  p.frame.origin = origin;
  COAB_READ(axes_member, member(v, "axes", path, false));
  if (axes_member) {
    COAB_READ(axes, readMatrix(*axes_member, path + ".axes"));
    p.frame.axes = axes;
  }
  switch (type) {
    case PrimitiveType::kBox: {
      COAB_READ(h, readVec3Member(v, "half_extents", path));
      p.params = {h.x, h.y, h.z, 0, 0, 0, 0};
      break;
    }
    case PrimitiveType::kTriangularPrism: {
      COAB_READ(corners_member, member(v, "corners", path, true));
      const std::string cpath = path + ".corners";
      if (!corners_member->is_array() || corners_member->size() != 3) {
        return at(cpath, "expected an array of 3 corners");
      }
      for (int i = 0; i < 3; ++i) {
        COAB_READ(q, readReals<2>((*corners_member)[static_cast<std::size_t>(i)],
                                  cpath + "[" + std::to_string(i) + "]"));
        p.params[2 * i] = q[0];
        p.params[2 * i + 1] = q[1];
      }
      COAB_READ(hz, readRealMember(v, "half_height", path));
      p.params[6] = hz;
      break;
    }
    case PrimitiveType::kCylinder: {
      COAB_READ(r, readRealMember(v, "radius", path));
      COAB_READ(hz, readRealMember(v, "half_height", path));
      p.params = {r, hz, 0, 0, 0, 0, 0};
      break;
    }
    case PrimitiveType::kTruncatedCone: {
      COAB_READ(r0, readRealMember(v, "radius_bottom", path));
      COAB_READ(r1, readRealMember(v, "radius_top", path));
      COAB_READ(hz, readRealMember(v, "half_height", path));
      p.params = {r0, r1, hz, 0, 0, 0, 0};
      break;
    }
  }
  COAB_READ(mirror_member, member(v, "mirror", path, false));
  if (mirror_member) {
    const std::string mpath = path + ".mirror";
    COAB_TRY(expectObject(*mirror_member, mpath));
    COAB_TRY(checkMembers(*mirror_member, mpath, {"normal", "offset"}));
    COAB_READ(normal, readVec3Member(*mirror_member, "normal", mpath));
    COAB_READ(offset, readRealMember(*mirror_member, "offset", mpath));
    e.mirrored = true;
    e.mirror.normal = normal;
    e.mirror.offset = offset;
  }
  COAB_READ(faces_member, member(v, "faces", path, false));
  const int faces = faceCount(type);
  if (faces_member) {
    const std::string fpath = path + ".faces";
    if (!faces_member->is_array()) return at(fpath, "expected an array of faces");
    if (faces_member->size() != static_cast<std::size_t>(faces)) {
      return at(fpath, "a " + type_name + " has " + std::to_string(faces) + " faces, found " +
                           std::to_string(faces_member->size()));
    }
    for (int f = 0; f < faces; ++f) {
      const json& face = (*faces_member)[static_cast<std::size_t>(f)];
      const std::string ppath = fpath + "[" + std::to_string(f) + "]";
      COAB_TRY(expectObject(face, ppath));
      COAB_TRY(checkMembers(face, ppath, {"degree", "coefficients"}));
      COAB_READ(degree_member, member(face, "degree", ppath, true));
      COAB_READ(degree, readInteger(*degree_member, ppath + ".degree"));
      const FaceKind kind = faceKind(type, f);
      const int n = degree >= kMinFaceDegree && degree <= kMaxFaceDegree
                        ? coefficientCount(kind, static_cast<int>(degree))
                        : 0;
      if (n == 0) {
        return at(ppath + ".degree", std::to_string(degree) + " (must be 1..4)");
      }
      COAB_READ(coeff_member, member(face, "coefficients", ppath, true));
      const std::string cpath = ppath + ".coefficients";
      if (!coeff_member->is_array()) return at(cpath, "expected an array of numbers");
      if (coeff_member->size() != static_cast<std::size_t>(n)) {
        return at(cpath, "degree " + std::to_string(degree) + " needs " + std::to_string(n) +
                             " coefficients, found " + std::to_string(coeff_member->size()));
      }
      FacePolynomial& poly = e.subvolume.faces[f];
      poly.degree = static_cast<int>(degree);
      for (int k = 0; k < n; ++k) {
        COAB_READ(c, readReal((*coeff_member)[static_cast<std::size_t>(k)],
                              cpath + "[" + std::to_string(k) + "]"));
        poly.coefficients[k] = c;
      }
    }
  }
  if (Status s = validateElement(e); !s.ok()) return at(path, s.error().message);
  return e;
}

Result<Spectrum> readSpectrumJson(const json& root, const std::string& path) {
  COAB_TRY(expectObject(root, path));
  COAB_TRY(
      checkMembers(root, path, {"format", "version", "source", "transform", "bbox", "levels"}));
  COAB_TRY(checkFormatAndVersion(root, path, kSpectrumFormatName));
  Spectrum s;
  COAB_READ(source_member, member(root, "source", path, false));
  if (source_member) {
    COAB_READ(source, readString(*source_member, path + ".source"));
    if (source.size() > kMaxSourceBytes) {
      return makeError(ErrorCode::kLimitExceeded,
                       path + ".source: " + std::to_string(source.size()) + " bytes (at most " +
                           std::to_string(kMaxSourceBytes) + ")");
    }
    s.source = source;
  }
  COAB_READ(transform_member, member(root, "transform", path, false));
  if (transform_member) {
    const std::string tpath = path + ".transform";
    COAB_TRY(expectObject(*transform_member, tpath));
    COAB_TRY(checkMembers(*transform_member, tpath, {"scale", "offset"}));
    COAB_READ(scale, readRealMember(*transform_member, "scale", tpath));
    COAB_READ(offset, readVec3Member(*transform_member, "offset", tpath));
    s.transform.scale = scale;
    s.transform.offset = offset;
  }
  COAB_READ(bbox_member, member(root, "bbox", path, true));
  {
    const std::string bpath = path + ".bbox";
    COAB_TRY(expectObject(*bbox_member, bpath));
    COAB_TRY(checkMembers(*bbox_member, bpath, {"min", "max"}));
    COAB_READ(bmin, readVec3Member(*bbox_member, "min", bpath));
    COAB_READ(bmax, readVec3Member(*bbox_member, "max", bpath));
    s.bbox.min = bmin;
    s.bbox.max = bmax;
  }
  COAB_READ(levels_member, member(root, "levels", path, true));
  const std::string lpath = path + ".levels";
  if (!levels_member->is_array()) return at(lpath, "expected an array of levels");
  if (levels_member->empty()) return at(lpath, "a spectrum needs at least one level");
  if (levels_member->size() > kMaxLevels) {
    return makeError(ErrorCode::kLimitExceeded,
                     lpath + ": " + std::to_string(levels_member->size()) + " levels (at most " +
                         std::to_string(kMaxLevels) + ")");
  }
  s.levels.resize(levels_member->size());
  std::size_t total = 0;
  for (std::size_t l = 0; l < levels_member->size(); ++l) {
    const json& level = (*levels_member)[l];
    const std::string ipath = lpath + "[" + std::to_string(l) + "]";
    COAB_TRY(expectObject(level, ipath));
    COAB_TRY(checkMembers(level, ipath, {"elements"}));
    COAB_READ(els, member(level, "elements", ipath, true));
    const std::string epath = ipath + ".elements";
    if (!els->is_array()) return at(epath, "expected an array of elements");
    if (els->empty()) return at(epath, "a level needs at least one element");
    if (l > 0 && els->size() != 1) {
      return at(epath, std::to_string(els->size()) +
                           " elements (every level after the first adds exactly one)");
    }
    total += els->size();
    if (total > kMaxElements || els->size() > kMaxLevelOneElements) {
      return makeError(ErrorCode::kLimitExceeded, epath + ": too many elements");
    }
    for (std::size_t e = 0; e < els->size(); ++e) {
      const std::string elpath = epath + "[" + std::to_string(e) + "]";
      Result<Element> el = readElementJson((*els)[e], elpath);
      if (!el.ok()) return el.error();
      if (l == 0 && e == 0 && el->sign != Sign::kPositive) {
        return at(elpath + ".sign", "the first element must be positive");
      }
      s.levels[l].elements.push_back(std::move(el).value());
    }
  }
  if (Status st = validateSpectrum(s); !st.ok()) return at(path, st.error().message);
  return s;
}

// One view: {"name", "eye", "target", "up" (optional), "fov_y_degrees" (optional)}.
Result<SceneView> readViewJson(const json& v, const std::string& path) {
  COAB_TRY(expectObject(v, path));
  COAB_TRY(checkMembers(v, path, {"name", "eye", "target", "up", "fov_y_degrees"}));
  SceneView view;
  COAB_READ(name_member, member(v, "name", path, true));
  COAB_READ(name, readString(*name_member, path + ".name"));
  view.name = name;
  COAB_READ(eye, readVec3Member(v, "eye", path));
  view.eye = eye;
  COAB_READ(target, readVec3Member(v, "target", path));
  view.target = target;
  COAB_READ(up_member, member(v, "up", path, false));
  if (up_member) {
    COAB_READ(up, readVec3(*up_member, path + ".up"));
    view.up = up;
  }
  COAB_READ(fov_member, member(v, "fov_y_degrees", path, false));
  if (fov_member) {
    COAB_READ(fov, readReal(*fov_member, path + ".fov_y_degrees"));
    view.fov_y_degrees = fov;
  }
  if (Status st = validateSceneView(view); !st.ok()) return at(path, st.error().message);
  return view;
}

Result<Scene> readSceneJson(const json& root) {
  const std::string path = "scene";
  COAB_TRY(expectObject(root, path));
  COAB_TRY(checkMembers(root, path, {"format", "version", "spectra", "instances", "views"}));
  COAB_TRY(checkFormatAndVersion(root, path, kSceneFormatName, kSceneMaxVersion));
  Scene scene;
  COAB_READ(spectra, member(root, "spectra", path, true));
  if (!spectra->is_array() || spectra->empty()) {
    return at(path + ".spectra", "expected a non-empty array of spectra");
  }
  if (spectra->size() > kMaxSceneSpectra) {
    return makeError(ErrorCode::kLimitExceeded, path + ".spectra: too many spectra");
  }
  for (std::size_t i = 0; i < spectra->size(); ++i) {
    Result<Spectrum> s = readSpectrumJson((*spectra)[i], "spectra[" + std::to_string(i) + "]");
    if (!s.ok()) return s.error();
    scene.spectra.push_back(std::move(s).value());
  }
  COAB_READ(instances, member(root, "instances", path, true));
  if (!instances->is_array()) return at(path + ".instances", "expected an array of instances");
  if (instances->size() > kMaxSceneInstances) {
    return makeError(ErrorCode::kLimitExceeded, path + ".instances: too many instances");
  }
  for (std::size_t i = 0; i < instances->size(); ++i) {
    const json& in = (*instances)[i];
    const std::string ipath = "instances[" + std::to_string(i) + "]";
    COAB_TRY(expectObject(in, ipath));
    COAB_TRY(checkMembers(in, ipath, {"spectrum", "level", "scale", "rotation", "translation"}));
    SceneInstance inst;
    COAB_READ(spectrum_member, member(in, "spectrum", ipath, true));
    COAB_READ(spectrum, readInteger(*spectrum_member, ipath + ".spectrum"));
    if (spectrum < 0 || static_cast<std::uint64_t>(spectrum) >= scene.spectra.size()) {
      return at(ipath + ".spectrum", std::to_string(spectrum) + " does not exist (" +
                                         std::to_string(scene.spectra.size()) + " spectra)");
    }
    inst.spectrum = static_cast<std::uint32_t>(spectrum);
    COAB_READ(level_member, member(in, "level", ipath, true));
    COAB_READ(level, readInteger(*level_member, ipath + ".level"));
    if (level < 1 || level > scene.spectra[inst.spectrum].levelCount()) {
      return at(ipath + ".level", std::to_string(level) + " does not exist");
    }
    inst.level = static_cast<int>(level);
    COAB_READ(scale, readRealMember(in, "scale", ipath));
    inst.scale = scale;
    COAB_READ(rotation_member, member(in, "rotation", ipath, true));
    COAB_READ(rotation, readMatrix(*rotation_member, ipath + ".rotation"));
    inst.rotation = rotation;
    COAB_READ(translation, readVec3Member(in, "translation", ipath));
    inst.translation = translation;
    scene.instances.push_back(inst);
  }
  COAB_READ(views, member(root, "views", path, false));
  if (views) {
    COAB_READ(version_member, member(root, "version", path, true));
    if (version_member->get<std::int64_t>() < kSceneViewsVersion) {
      return at("views", "views need version " + std::to_string(kSceneViewsVersion));
    }
    if (!views->is_array()) return at("views", "expected an array of views");
    if (views->size() > kMaxSceneViews) {
      return makeError(ErrorCode::kLimitExceeded, "views: " + std::to_string(views->size()) +
                                                      " views (at most " +
                                                      std::to_string(kMaxSceneViews) + ")");
    }
    for (std::size_t i = 0; i < views->size(); ++i) {
      const std::string vpath = "views[" + std::to_string(i) + "]";
      COAB_READ(view, readViewJson((*views)[i], vpath));
      if (const int k = findSceneView(scene.views, view.name); k >= 0) {
        return at(vpath + ".name",
                  "\"" + view.name + "\" is also the name of views[" + std::to_string(k) + "]");
      }
      scene.views.push_back(view);
    }
  }
  if (Status st = validateScene(scene); !st.ok()) return parseError(st.error().message);
  return scene;
}

// ---------------------------------------------------------------------------------------------
// Scenes, binary

void writeSceneBinary(Writer& w, const Scene& scene) {
  w.bytes(std::string_view(kMagic, 4));
  w.u16(scene.views.empty() ? kFormatVersion : kSceneViewsVersion);
  w.u16(kKindScene);
  w.u64(0);
  w.u32(static_cast<std::uint32_t>(scene.spectra.size()));
  w.u32(static_cast<std::uint32_t>(scene.instances.size()));
  w.u64(0);
  for (const Spectrum& s : scene.spectra) {
    const std::size_t size_at = w.size();
    w.u64(0);
    const std::size_t start = w.size();
    writeSpectrumBinary(w, s);
    w.patchU64(size_at, w.size() - start);
  }
  for (const SceneInstance& in : scene.instances) {
    w.u32(in.spectrum);
    w.u32(static_cast<std::uint32_t>(in.level));
    w.f32(in.scale);
    for (int c = 0; c < 3; ++c)
      w.vec3(in.rotation[c]);
    w.vec3(in.translation);
    w.u32(0);
  }
  if (!scene.views.empty()) {
    w.u32(static_cast<std::uint32_t>(scene.views.size()));
    w.u32(0);
    for (const SceneView& v : scene.views) {
      w.u32(static_cast<std::uint32_t>(v.name.size()));
      w.bytes(v.name);
      w.padTo4();
      w.vec3(v.eye);
      w.vec3(v.target);
      w.vec3(v.up);
      w.f32(v.fov_y_degrees);
    }
  }
  w.patchU64(8, w.size());
}

// The view section of a version 2 scene, which must end the file.
Status readViewsBinary(Cursor& c, Scene& scene) {
  const std::size_t section_at = c.offset();
  COAB_READ(view_count, c.u32("view count"));
  COAB_READ(reserved, c.u32("view section reserved field"));
  if (view_count == 0) {
    return atByte(section_at, ErrorCode::kParseError,
                  "view count is 0 (a scene without views is version 1)");
  }
  if (view_count > kMaxSceneViews) {
    return atByte(
        section_at, ErrorCode::kLimitExceeded,
        std::to_string(view_count) + " views (at most " + std::to_string(kMaxSceneViews) + ")");
  }
  if (reserved != 0) {
    return atByte(section_at + 4, ErrorCode::kParseError, "view section reserved field is not 0");
  }
  if (kMinViewBytes * std::uint64_t{view_count} > c.left()) {
    return atByte(section_at, ErrorCode::kParseError,
                  std::to_string(view_count) + " views need at least " +
                      std::to_string(kMinViewBytes * std::uint64_t{view_count}) + " more bytes, " +
                      std::to_string(c.left()) + " left");
  }
  scene.views.reserve(view_count);
  for (std::uint32_t i = 0; i < view_count; ++i) {
    const std::size_t at = c.offset();
    const std::string where = "view " + std::to_string(i) + ": ";
    COAB_READ(name_bytes, c.u32("view name length"));
    if (name_bytes == 0) return atByte(at, ErrorCode::kParseError, where + "the name is empty");
    if (name_bytes > kMaxSceneViewNameBytes) {
      return atByte(at, ErrorCode::kParseError,
                    where + "a name of " + std::to_string(name_bytes) + " bytes (at most " +
                        std::to_string(kMaxSceneViewNameBytes) + ")");
    }
    COAB_READ(name, c.take(name_bytes, "view name"));
    if (name.find('\0') != std::string_view::npos || !isValidUtf8(name)) {
      return atByte(at + 4, ErrorCode::kParseError, where + "the name is not valid UTF-8 text");
    }
    const std::size_t pad_at = c.offset();
    const std::uint64_t padded = (std::uint64_t{name_bytes} + 3) / 4 * 4;
    COAB_READ(padding, c.take(padded - name_bytes, "view name padding"));
    for (char ch : padding) {
      if (ch != 0)
        return atByte(pad_at, ErrorCode::kParseError, where + "name padding is not zero");
    }
    SceneView v;
    v.name = std::string(name);
    COAB_READ(eye, c.vec3("view eye"));
    COAB_READ(target, c.vec3("view target"));
    COAB_READ(up, c.vec3("view up"));
    COAB_READ(fov, c.f32("view field of view"));
    v.eye = eye;
    v.target = target;
    v.up = up;
    v.fov_y_degrees = fov;
    if (Status st = validateSceneView(v); !st.ok()) {
      return atByte(at, ErrorCode::kParseError, where + st.error().message);
    }
    scene.views.push_back(std::move(v));
  }
  if (c.left() != 0) {
    return atByte(c.offset(), ErrorCode::kParseError,
                  std::to_string(c.left()) + " bytes after the last view");
  }
  return Status::Ok();
}

Result<Scene> readSceneBinary(std::string_view bytes) {
  Cursor c(bytes);
  if (bytes.size() < kSceneHeaderBytes) {
    return atByte(0, ErrorCode::kParseError,
                  "file is " + std::to_string(bytes.size()) + " bytes, shorter than the " +
                      std::to_string(kSceneHeaderBytes) + "-byte scene header");
  }
  COAB_READ(magic, c.take(4, "magic"));
  if (std::memcmp(magic.data(), kMagic, 4) != 0) {
    return atByte(0, ErrorCode::kParseError, "bad magic (not a .coabscene file)");
  }
  COAB_READ(version, c.u16("version"));
  if (version == 0) return atByte(4, ErrorCode::kParseError, "version 0 is invalid");
  if (version > kSceneMaxVersion) {
    return atByte(4, ErrorCode::kUnsupported,
                  "version " + std::to_string(version) + " is newer than this reader (" +
                      std::to_string(kSceneMaxVersion) + ")");
  }
  const bool has_views = version >= kSceneViewsVersion;
  COAB_READ(kind, c.u16("kind"));
  if (kind != kKindScene) {
    return atByte(
        6, ErrorCode::kParseError,
        "kind " + std::to_string(kind) +
            (kind == kKindSpectrum ? " is a spectrum, not a scene" : " is not a scene (2)"));
  }
  COAB_READ(file_bytes, c.u64("size field"));
  if (file_bytes != bytes.size()) {
    return atByte(8, ErrorCode::kParseError,
                  "size field says " + std::to_string(file_bytes) + " bytes, the file has " +
                      std::to_string(bytes.size()));
  }
  COAB_READ(spectrum_count, c.u32("spectrum count"));
  COAB_READ(instance_count, c.u32("instance count"));
  COAB_READ(reserved, c.u64("reserved field"));
  if (spectrum_count == 0) return atByte(16, ErrorCode::kParseError, "spectrum count is 0");
  if (spectrum_count > kMaxSceneSpectra) {
    return atByte(16, ErrorCode::kLimitExceeded, std::to_string(spectrum_count) + " spectra");
  }
  if (instance_count > kMaxSceneInstances) {
    return atByte(20, ErrorCode::kLimitExceeded, std::to_string(instance_count) + " instances");
  }
  if (reserved != 0) return atByte(24, ErrorCode::kParseError, "reserved field is not 0");
  const std::uint64_t instance_bytes = kInstanceBytes * std::uint64_t{instance_count};
  // What follows the spectra: the instances, and in version 2 at least the view section header.
  const std::uint64_t tail_bytes = instance_bytes + (has_views ? kViewSectionHeaderBytes : 0);
  const std::uint64_t needed = (8 + kMinSpectrumBytes) * std::uint64_t{spectrum_count} + tail_bytes;
  if (needed > c.left()) {
    return atByte(16, ErrorCode::kParseError,
                  std::to_string(spectrum_count) + " spectra and " +
                      std::to_string(instance_count) + " instances need at least " +
                      std::to_string(needed) + " more bytes, " + std::to_string(c.left()) +
                      " left");
  }
  Scene scene;
  scene.spectra.reserve(spectrum_count);
  for (std::uint32_t i = 0; i < spectrum_count; ++i) {
    const std::size_t at = c.offset();
    COAB_READ(blob_bytes, c.u64("spectrum size"));
    if (blob_bytes > c.left() - std::min<std::uint64_t>(c.left(), tail_bytes)) {
      return atByte(at, ErrorCode::kParseError,
                    "spectrum " + std::to_string(i) + " of " + std::to_string(blob_bytes) +
                        " bytes runs past the end of the spectra");
    }
    COAB_READ(blob, c.take(blob_bytes, "spectrum"));
    Cursor inner(blob, at + 8);
    Result<Spectrum> s = readSpectrumBinary(inner);
    if (!s.ok()) {
      return makeError(s.error().code, "spectrum " + std::to_string(i) + ": " + s.error().message);
    }
    scene.spectra.push_back(std::move(s).value());
  }
  if (has_views ? c.left() < tail_bytes : c.left() != instance_bytes) {
    return atByte(c.offset(), ErrorCode::kParseError,
                  std::to_string(c.left()) + " bytes left for " + std::to_string(instance_count) +
                      " instances of " + std::to_string(kInstanceBytes) + " bytes" +
                      (has_views ? " and the view section" : ""));
  }
  scene.instances.reserve(instance_count);
  for (std::uint32_t i = 0; i < instance_count; ++i) {
    const std::size_t at = c.offset();
    SceneInstance in;
    COAB_READ(spectrum, c.u32("instance spectrum"));
    COAB_READ(level, c.u32("instance level"));
    COAB_READ(scale, c.f32("instance scale"));
    in.spectrum = spectrum;
    in.level = level > static_cast<std::uint32_t>(kMaxLevels) ? 0 : static_cast<int>(level);
    in.scale = scale;
    for (int k = 0; k < 3; ++k) {
      COAB_READ(axis, c.vec3("instance rotation"));
      in.rotation[k] = axis;
    }
    COAB_READ(translation, c.vec3("instance translation"));
    in.translation = translation;
    COAB_READ(pad, c.u32("instance reserved field"));
    if (pad != 0)
      return atByte(at + 60, ErrorCode::kParseError, "instance reserved field is not 0");
    scene.instances.push_back(in);
  }
  if (has_views) {
    if (Status st = readViewsBinary(c, scene); !st.ok()) return st.error();
  }
  if (Status st = validateScene(scene); !st.ok()) return parseError(st.error().message);
  return scene;
}

template <typename T, typename F>
Result<T> guarded(F&& f, const char* what) {
  try {
    return f();
  } catch (const std::bad_alloc&) {
    return makeError(ErrorCode::kLimitExceeded, std::string(what) + ": out of memory");
  } catch (const std::exception& e) {
    return makeError(ErrorCode::kInternal, std::string(what) + ": " + e.what());
  }
}

}  // namespace

Encoding detectEncoding(std::string_view bytes) {
  return bytes.size() >= 4 && std::memcmp(bytes.data(), kMagic, 4) == 0 ? Encoding::kBinary
                                                                        : Encoding::kJson;
}

std::uint16_t detectKind(std::string_view bytes) {
  if (detectEncoding(bytes) == Encoding::kBinary) {
    if (bytes.size() < 8) return 0;
    const auto kind = static_cast<std::uint16_t>(static_cast<std::uint8_t>(bytes[6]) |
                                                 (static_cast<std::uint8_t>(bytes[7]) << 8));
    return kind == kKindSpectrum || kind == kKindScene ? kind : 0;
  }
  Result<json> j = parseJson(bytes);
  if (!j.ok() || !j->is_object()) return 0;
  const auto it = j->find("format");
  if (it == j->end() || !it->is_string()) return 0;
  if (*it == kSpectrumFormatName) return kKindSpectrum;
  if (*it == kSceneFormatName) return kKindScene;
  return 0;
}

Result<std::string> encodeSpectrum(const Spectrum& spectrum, Encoding encoding) {
  return guarded<std::string>(
      [&]() -> Result<std::string> {
        Spectrum q = spectrum;
        quantizeToFloat32(q);
        if (Status s = validateSpectrum(q); !s.ok()) return s.error();
        if (encoding == Encoding::kBinary) {
          Writer w;
          writeSpectrumBinary(w, q);
          return w.take();
        }
        std::string out;
        JsonEmitter j(out);
        emitSpectrum(j, 0, q, true);
        return out;
      },
      "spectrum encoding");
}

Result<Spectrum> decodeSpectrumBinary(std::string_view bytes) {
  return guarded<Spectrum>(
      [&]() -> Result<Spectrum> {
        Cursor c(bytes);
        return readSpectrumBinary(c);
      },
      "spectrum");
}

Result<Spectrum> decodeSpectrumJson(std::string_view text) {
  return guarded<Spectrum>(
      [&]() -> Result<Spectrum> {
        Result<json> j = parseJson(text);
        if (!j.ok()) return j.error();
        return readSpectrumJson(*j, "spectrum");
      },
      "spectrum");
}

Result<Spectrum> decodeSpectrum(std::string_view bytes) {
  return detectEncoding(bytes) == Encoding::kBinary ? decodeSpectrumBinary(bytes)
                                                    : decodeSpectrumJson(bytes);
}

Result<std::string> encodeScene(const Scene& scene, Encoding encoding) {
  return guarded<std::string>(
      [&]() -> Result<std::string> {
        Scene q = scene;
        quantizeToFloat32(q);
        if (Status s = validateScene(q); !s.ok()) return s.error();
        if (encoding == Encoding::kBinary) {
          Writer w;
          writeSceneBinary(w, q);
          return w.take();
        }
        std::string out;
        JsonEmitter j(out);
        j.line(0, "{");
        j.line(1, JsonEmitter::key("format") + "\"" + kSceneFormatName + "\",");
        j.line(1, JsonEmitter::key("version") +
                      std::to_string(q.views.empty() ? kFormatVersion : kSceneViewsVersion) + ",");
        j.line(1, JsonEmitter::key("spectra") + "[");
        for (std::size_t i = 0; i < q.spectra.size(); ++i) {
          emitSpectrum(j, 2, q.spectra[i], i + 1 == q.spectra.size());
        }
        j.line(1, "],");
        j.line(1, JsonEmitter::key("instances") + "[");
        for (std::size_t i = 0; i < q.instances.size(); ++i) {
          const SceneInstance& in = q.instances[i];
          j.line(2, "{" + JsonEmitter::key("spectrum") + std::to_string(in.spectrum) + ", " +
                        JsonEmitter::key("level") + std::to_string(in.level) + ", " +
                        JsonEmitter::key("scale") + floatText(in.scale) + ", " +
                        JsonEmitter::key("rotation") + "[" + JsonEmitter::vec(in.rotation[0]) +
                        ", " + JsonEmitter::vec(in.rotation[1]) + ", " +
                        JsonEmitter::vec(in.rotation[2]) + "], " + JsonEmitter::key("translation") +
                        JsonEmitter::vec(in.translation) + "}" +
                        (i + 1 < q.instances.size() ? "," : ""));
        }
        if (q.views.empty()) {
          j.line(1, "]");
        } else {
          j.line(1, "],");
          j.line(1, JsonEmitter::key("views") + "[");
          for (std::size_t i = 0; i < q.views.size(); ++i) {
            const SceneView& v = q.views[i];
            std::string name;
            appendJsonString(name, v.name);
            j.line(2, "{" + JsonEmitter::key("name") + name + ", " + JsonEmitter::key("eye") +
                          JsonEmitter::vec(v.eye) + ", " + JsonEmitter::key("target") +
                          JsonEmitter::vec(v.target) + ", " + JsonEmitter::key("up") +
                          JsonEmitter::vec(v.up) + ", " + JsonEmitter::key("fov_y_degrees") +
                          floatText(v.fov_y_degrees) + "}" + (i + 1 < q.views.size() ? "," : ""));
          }
          j.line(1, "]");
        }
        j.line(0, "}");
        return out;
      },
      "scene encoding");
}

Result<Scene> decodeSceneBinary(std::string_view bytes) {
  return guarded<Scene>([&]() -> Result<Scene> { return readSceneBinary(bytes); }, "scene");
}

Result<Scene> decodeSceneJson(std::string_view text) {
  return guarded<Scene>(
      [&]() -> Result<Scene> {
        Result<json> j = parseJson(text);
        if (!j.ok()) return j.error();
        return readSceneJson(*j);
      },
      "scene");
}

Result<Scene> decodeScene(std::string_view bytes) {
  return detectEncoding(bytes) == Encoding::kBinary ? decodeSceneBinary(bytes)
                                                    : decodeSceneJson(bytes);
}

Result<Spectrum> readSpectrum(const std::filesystem::path& path) {
  Result<std::string> bytes = readFile(path, kMaxImplicitFileBytes);
  if (!bytes.ok()) return bytes.error();
  const std::string ext = lowerExtension(path);
  Result<Spectrum> s = ext == "coab"   ? decodeSpectrumBinary(*bytes)
                       : ext == "json" ? decodeSpectrumJson(*bytes)
                                       : decodeSpectrum(*bytes);
  if (!s.ok()) return s.error().withContext(path.string());
  return s;
}

Status writeSpectrum(const std::filesystem::path& path, const Spectrum& spectrum,
                     Encoding encoding) {
  Result<std::string> bytes = encodeSpectrum(spectrum, encoding);
  if (!bytes.ok()) return bytes.error().withContext(path.string());
  return writeFileAtomic(path, *bytes);
}

Result<Scene> readScene(const std::filesystem::path& path) {
  Result<std::string> bytes = readFile(path, kMaxImplicitFileBytes);
  if (!bytes.ok()) return bytes.error();
  const std::string ext = lowerExtension(path);
  Result<Scene> s = ext == "coabscene" ? decodeSceneBinary(*bytes)
                    : ext == "json"    ? decodeSceneJson(*bytes)
                                       : decodeScene(*bytes);
  if (!s.ok()) return s.error().withContext(path.string());
  return s;
}

Status writeScene(const std::filesystem::path& path, const Scene& scene, Encoding encoding) {
  Result<std::string> bytes = encodeScene(scene, encoding);
  if (!bytes.ok()) return bytes.error().withContext(path.string());
  return writeFileAtomic(path, *bytes);
}

}  // namespace coab::implicit
