// glTF 2.0 reader (.gltf JSON and .glb binary containers), built on tinygltf 2.7.
//
// References:
//   The Khronos Group, "glTF 2.0 Specification" (2021): section 4.4 GLB file format (12-byte
//   header, 8-byte chunk headers, JSON chunk first, BIN chunk optional and second), 3.5 nodes and
//   hierarchy (matrix or T * R * S, disjoint strict trees), 3.6 buffers, buffer views and
//   accessors (byteStride, sparse accessors), 3.7.2.1 primitive topology (modes 4, 5, 6 and the
//   strip rule p_i = {v_i, v_(i+1+i%2), v_(i+2-i%2)}), 3.9 URIs (data: URIs, relative paths).
//   RFC 3986, "Uniform Resource Identifier (URI): Generic Syntax", 2.1 percent-encoding and 3.1
//   schemes.
//
// Nothing in the file is trusted, and tinygltf is not trusted to check it:
//   1. GLB: the header and chunk headers are checked here before tinygltf sees any byte (tinygltf
//      2.7 checks the BIN chunk's length without its 8-byte header).
//   2. JSON nesting is bounded by a linear scan (json_limits.h), because tinygltf converts
//      "extras" with one stack frame per level.
//   3. A SAX prescan (nlohmann::json, no tree built) collects asset.version, extensionsRequired,
//      every buffer's and image's URI, the buffer views and each mesh's primitive count. Required
//      extensions are judged, and every URI is validated and resolved, before tinygltf reads or
//      decodes anything. Image files are never read.
//   4. tinygltf parses with custom file-system callbacks that open exactly the buffer files the
//      prescan allowed (an allow-list keyed by the path string tinygltf builds) and an image
//      loader that ignores pixels.
//   5. The geometry is assembled here: node hierarchy checked (indices, one parent, no cycle,
//      bounded depth), every accessor checked against its buffer view and buffer, every index
//      against its POSITION count, every position finite after the node transform, and the total
//      of instanced vertices and triangles bounded by LoadOptions::max_elements.
#include <tiny_gltf.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <new>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "json_limits.h"
#include "readers.h"

namespace coab::mesh::detail {
namespace {

namespace fs = std::filesystem;

constexpr int kMaxNodeDepth = 256;  // far beyond real hierarchies; bounds the traversal stack
constexpr std::uint32_t kGlbMagic = 0x46546C67u;   // "glTF" read as a little-endian uint32
constexpr std::uint32_t kChunkJson = 0x4E4F534Au;  // "JSON"
constexpr std::uint32_t kChunkBin = 0x004E4942u;   // "BIN\0"

Error parseError(std::string message) {
  return makeError(ErrorCode::kParseError, std::move(message));
}

std::string str(std::uint64_t v) {
  return std::to_string(v);
}
std::string str(int v) {
  return std::to_string(v);
}

std::string hex32(std::uint32_t v) {
  static const char* digits = "0123456789ABCDEF";
  std::string s = "0x";
  for (int shift = 28; shift >= 0; shift -= 4)
    s += digits[(v >> shift) & 0xF];
  return s;
}

// A shortened copy of something from the file, for messages (URIs may be megabytes of base64).
std::string shown(std::string_view s) {
  constexpr std::size_t kMax = 80;
  std::string out = "'";
  for (char c : s.substr(0, kMax))
    out += (static_cast<unsigned char>(c) < 0x20) ? '?' : c;
  if (s.size() > kMax) out += "...";
  return out + "'";
}

// tinygltf's messages are several lines; ours are one.
std::string oneLine(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '\n' || c == '\r') {
      if (!out.empty() && out.back() != ' ') out += "; ";
    } else {
      out += c;
    }
  }
  while (!out.empty() && (out.back() == ' ' || out.back() == ';'))
    out.pop_back();
  if (out.size() > 300) out = out.substr(0, 300) + "...";
  return out.empty() ? "unknown error" : out;
}

// ------------------------------------------------------------------------------------------------
// GLB container

std::uint32_t readU32(std::string_view bytes, std::size_t offset) {
  const auto* p = reinterpret_cast<const unsigned char*>(bytes.data() + offset);
  return std::uint32_t{p[0]} | (std::uint32_t{p[1]} << 8) | (std::uint32_t{p[2]} << 16) |
         (std::uint32_t{p[3]} << 24);
}

struct GlbLayout {
  std::string_view json;
  bool has_bin = false;
  std::uint32_t length = 0;  // the declared total length, <= bytes.size()
};

Result<GlbLayout> parseGlbContainer(std::string_view bytes, WarningTally* warnings) {
  if (bytes.size() < 12) {
    return parseError("GLB header needs 12 bytes, the file has " +
                      str(std::uint64_t{bytes.size()}));
  }
  if (readU32(bytes, 0) != kGlbMagic) return parseError("GLB magic (bytes 0-3) is not 'glTF'");
  const std::uint32_t version = readU32(bytes, 4);
  if (version != 2) {
    return makeError(
        ErrorCode::kUnsupported,
        "GLB container version " + str(std::uint64_t{version}) + " is not supported (only 2)");
  }
  GlbLayout layout;
  layout.length = readU32(bytes, 8);
  if (layout.length < 20) {
    return parseError("GLB header declares a length of " + str(std::uint64_t{layout.length}) +
                      " bytes, less than the 20 of the header and a chunk header");
  }
  if (layout.length > bytes.size()) {
    return parseError("GLB header declares a length of " + str(std::uint64_t{layout.length}) +
                      " bytes, the file has " + str(std::uint64_t{bytes.size()}) + " (truncated?)");
  }
  if (layout.length < bytes.size()) {
    warnings->add("bytes after the declared GLB length ignored",
                  "byte offset " + str(std::uint64_t{layout.length}));
  }
  const std::uint64_t length = layout.length;
  const std::uint32_t json_length = readU32(bytes, 12);
  const std::uint32_t json_type = readU32(bytes, 16);
  if (json_type != kChunkJson) {
    return parseError("the first GLB chunk (byte offset 12) has type " + hex32(json_type) +
                      ", expected JSON (" + hex32(kChunkJson) + ")");
  }
  if (json_length == 0) return parseError("the GLB JSON chunk (byte offset 12) is empty");
  if (20 + std::uint64_t{json_length} > length) {
    return parseError("the GLB JSON chunk (byte offset 12) declares " +
                      str(std::uint64_t{json_length}) + " bytes, past the declared length " +
                      str(length));
  }
  if (json_length % 4 != 0) {
    warnings->add("GLB chunk lengths not a multiple of 4", "byte offset 12");
  }
  layout.json = bytes.substr(20, json_length);
  const std::uint64_t bin_header = 20 + std::uint64_t{json_length};
  if (bin_header < length) {
    if (length - bin_header < 8) {
      return parseError("truncated GLB chunk header at byte offset " + str(bin_header));
    }
    const std::uint32_t bin_length = readU32(bytes, bin_header);
    const std::uint32_t bin_type = readU32(bytes, bin_header + 4);
    if (bin_length > length - bin_header - 8) {
      return parseError("the GLB chunk at byte offset " + str(bin_header) + " declares " +
                        str(std::uint64_t{bin_length}) + " bytes, past the declared length " +
                        str(length));
    }
    if (bin_type != kChunkBin) {
      return makeError(ErrorCode::kUnsupported, "the GLB chunk at byte offset " + str(bin_header) +
                                                    " has type " + hex32(bin_type) +
                                                    "; only a BIN chunk (" + hex32(kChunkBin) +
                                                    ") may follow the JSON chunk");
    }
    if (bin_length == 0 || bin_length % 4 != 0) {
      return parseError("the GLB BIN chunk (byte offset " + str(bin_header) + ") has length " +
                        str(std::uint64_t{bin_length}) + ", not a positive multiple of 4");
    }
    layout.has_bin = true;
    const std::uint64_t after = bin_header + 8 + bin_length;
    if (after < length)
      warnings->add("GLB chunks after the BIN chunk ignored", "byte offset " + str(after));
  }
  return layout;
}

// ------------------------------------------------------------------------------------------------
// SAX prescan

// A JSON number where the spec wants a non-negative integer.
struct UintField {
  bool present = false;
  bool valid = false;  // present and a non-negative integer
  std::uint64_t value = 0;
};

struct PrescanBuffer {
  bool has_uri = false;
  bool is_data = false;
  std::string uri;          // external URIs only
  std::string data_header;  // data: URIs: the part up to and including the first ','
  UintField byte_length;
};

struct PrescanView {
  UintField buffer;
  UintField byte_offset;
  UintField byte_length;
};

struct PrescanImage {
  bool has_uri = false;
  bool is_data = false;
  std::string uri;  // external URIs only
  UintField buffer_view;
};

struct Prescan {
  std::optional<std::string> version;
  std::vector<std::string> required;
  std::vector<std::string> used;
  std::vector<PrescanBuffer> buffers;
  std::vector<PrescanView> views;
  std::vector<PrescanImage> images;
  std::vector<std::uint64_t> primitives_per_mesh;
};

// nlohmann::json SAX handler that fills a Prescan. It tracks the path from the root (the
// nesting is already bounded) and records the few values listed above; everything else,
// including the megabytes of a data: URI past its header, is dropped as it streams by.
class PrescanSax {
 public:
  using json = nlohmann::json;
  explicit PrescanSax(Prescan* out) : out_(out) {}

  bool null() { return scalar(); }
  bool boolean(bool /*value*/) { return scalar(); }
  bool number_integer(json::number_integer_t value) {
    return number({true, value >= 0, value >= 0 ? static_cast<std::uint64_t>(value) : 0});
  }
  bool number_unsigned(json::number_unsigned_t value) { return number({true, true, value}); }
  bool number_float(json::number_float_t /*value*/, const json::string_t& /*text*/) {
    return number({true, false, 0});
  }
  bool binary(json::binary_t& /*value*/) { return scalar(); }

  bool string(json::string_t& value) {
    enterValue();
    if (std::size_t i; elementOf("extensionsRequired", &i)) out_->required.push_back(value);
    if (std::size_t i; elementOf("extensionsUsed", &i)) out_->used.push_back(value);
    if (stack_.size() == 2 && stack_[0].key == "asset" && !stack_[1].array &&
        stack_[1].key == "version") {
      out_->version = value;
    }
    if (std::size_t i; memberOf("buffers", "uri", &i)) {
      PrescanBuffer& b = out_->buffers[i];
      b.has_uri = true;
      b.is_data = isDataUri(value);
      if (b.is_data) {
        b.data_header = value.substr(0, std::min(value.find(','), std::size_t{120}) + 1);
      } else {
        b.uri = value;
      }
    }
    if (std::size_t i; memberOf("images", "uri", &i)) {
      PrescanImage& image = out_->images[i];
      image.has_uri = true;
      image.is_data = isDataUri(value);
      if (!image.is_data) image.uri = value;
    }
    return true;
  }

  bool start_object(std::size_t /*elements*/) {
    enterValue();
    stack_.push_back({false, {}, 0, 0});
    return true;
  }
  bool key(json::string_t& value) {
    if (stack_.size() == 1) {
      // A repeated top-level key replaces the earlier value (as in nlohmann's tree).
      if (value == "buffers") out_->buffers.clear();
      if (value == "bufferViews") out_->views.clear();
      if (value == "images") out_->images.clear();
      if (value == "meshes") out_->primitives_per_mesh.clear();
      if (value == "extensionsRequired") out_->required.clear();
      if (value == "extensionsUsed") out_->used.clear();
    }
    stack_.back().key = value;
    return true;
  }
  bool end_object() {
    stack_.pop_back();
    return true;
  }
  bool start_array(std::size_t /*elements*/) {
    enterValue();
    if (std::size_t i; memberOf("meshes", "primitives", &i)) out_->primitives_per_mesh[i] = 0;
    stack_.push_back({true, {}, 0, 0});
    return true;
  }
  bool end_array() {
    stack_.pop_back();
    return true;
  }
  bool parse_error(std::size_t position, const std::string& /*last_token*/,
                   const nlohmann::detail::exception& e) {
    // nlohmann's what() reads "[json.exception.parse_error.101] parse error at line 3, ...".
    std::string what = e.what();
    if (const std::size_t bracket = what.find("] ");
        !what.empty() && what[0] == '[' && bracket != std::string::npos) {
      what.erase(0, bracket + 2);
    }
    error_ = "JSON syntax error near byte " + std::to_string(position) + ": " + what;
    return false;
  }

  const std::string& error() const { return error_; }

  // The media types whose base64 data: URIs tinygltf 2.7 decodes (its IsDataURI list).
  static bool isKnownDataUri(std::string_view header) {
    static const char* const kKnown[] = {"data:application/octet-stream;base64,",
                                         "data:application/gltf-buffer;base64,",
                                         "data:image/jpeg;base64,",
                                         "data:image/png;base64,",
                                         "data:image/bmp;base64,",
                                         "data:image/gif;base64,",
                                         "data:text/plain;base64,"};
    for (const char* known : kKnown) {
      if (header == known) return true;
    }
    return false;
  }

 private:
  struct Frame {
    bool array;
    std::string key;    // objects: the current member's key
    std::size_t next;   // arrays: elements started so far
    std::size_t index;  // arrays: the current element's index
  };

  static bool isDataUri(std::string_view s) { return s.substr(0, 5) == "data:"; }

  bool scalar() {
    enterValue();
    return true;
  }

  bool number(UintField field) {
    enterValue();
    if (std::size_t i; memberOf("buffers", "byteLength", &i)) out_->buffers[i].byte_length = field;
    if (std::size_t i; memberOf("bufferViews", "buffer", &i)) out_->views[i].buffer = field;
    if (std::size_t i; memberOf("bufferViews", "byteOffset", &i)) {
      out_->views[i].byte_offset = field;
    }
    if (std::size_t i; memberOf("bufferViews", "byteLength", &i)) {
      out_->views[i].byte_length = field;
    }
    if (std::size_t i; memberOf("images", "bufferView", &i)) out_->images[i].buffer_view = field;
    return true;
  }

  // Called when any value starts: advances the enclosing array, creates the record for a new
  // element of buffers / bufferViews / images / meshes, and counts mesh primitives.
  void enterValue() {
    if (stack_.empty() || !stack_.back().array) return;
    Frame& array = stack_.back();
    array.index = array.next++;
    if (stack_.size() == 2 && !stack_[0].array) {
      const std::string& k = stack_[0].key;
      if (k == "buffers") out_->buffers.resize(array.index + 1);
      if (k == "bufferViews") out_->views.resize(array.index + 1);
      if (k == "images") out_->images.resize(array.index + 1);
      if (k == "meshes") out_->primitives_per_mesh.resize(array.index + 1);
    }
    if (stack_.size() == 4 && !stack_[0].array && stack_[0].key == "meshes" && stack_[1].array &&
        !stack_[2].array && stack_[2].key == "primitives") {
      ++out_->primitives_per_mesh[stack_[1].index];
    }
  }

  // The value now starting is element *index of the top-level array `root_key`.
  bool elementOf(const char* root_key, std::size_t* index) const {
    if (stack_.size() != 2 || stack_[0].array || stack_[0].key != root_key || !stack_[1].array) {
      return false;
    }
    *index = stack_[1].index;
    return true;
  }

  // The value now starting is member `member` of element *index of top-level array `root_key`.
  bool memberOf(const char* root_key, const char* member, std::size_t* index) const {
    if (stack_.size() != 3 || stack_[0].array || stack_[0].key != root_key || !stack_[1].array ||
        stack_[2].array || stack_[2].key != member) {
      return false;
    }
    *index = stack_[1].index;
    return true;
  }

  Prescan* out_;
  std::vector<Frame> stack_;
  std::string error_;
};

Result<Prescan> prescanJson(std::string_view json_text) {
  Prescan prescan;
  PrescanSax sax(&prescan);
  const bool ok = nlohmann::json::sax_parse(json_text.begin(), json_text.end(), &sax);
  if (!ok) return parseError(sax.error().empty() ? "JSON syntax error" : sax.error());
  return prescan;
}

// Extensions that change nothing about positions or topology; a file may require them and still
// load correctly here, because materials, textures, lights and metadata are ignored. Every other
// required extension (KHR_draco_mesh_compression, KHR_mesh_quantization, EXT_meshopt_compression,
// EXT_mesh_gpu_instancing, ...) changes how geometry is stored or instanced: kUnsupported.
bool isGeometryNeutral(std::string_view name) {
  if (name.substr(0, 14) == "KHR_materials_") return true;
  static const char* const kNeutral[] = {
      "KHR_texture_transform",  "KHR_texture_basisu", "EXT_texture_webp",
      "EXT_texture_avif",       "MSFT_texture_dds",   "KHR_lights_punctual",
      "EXT_lights_image_based", "KHR_xmp_json_ld",    "KHR_animation_pointer"};
  for (const char* n : kNeutral) {
    if (name == n) return true;
  }
  return false;
}

// ------------------------------------------------------------------------------------------------
// URIs and the file-system gate

// Percent-decoding (RFC 3986 2.1). A '%' not followed by two hex digits is an error.
std::optional<std::string> percentDecode(std::string_view uri) {
  auto hex = [](char c) -> int {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
  };
  std::string out;
  out.reserve(uri.size());
  for (std::size_t i = 0; i < uri.size(); ++i) {
    if (uri[i] != '%') {
      out += uri[i];
      continue;
    }
    if (i + 2 >= uri.size() || hex(uri[i + 1]) < 0 || hex(uri[i + 2]) < 0) return std::nullopt;
    out += static_cast<char>(hex(uri[i + 1]) * 16 + hex(uri[i + 2]));
    i += 2;
  }
  return out;
}

// The decoding tinygltf 2.7 applies before asking for a file (its dlib::urldecode: '+' becomes a
// space, "%XX" a byte), needed to predict the exact path string its callbacks will receive.
std::string tinygltfUrlDecode(std::string_view uri) {
  auto hex = [](char c) -> int {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return 0;
  };
  std::string out;
  for (std::size_t i = 0; i < uri.size(); ++i) {
    if (uri[i] == '+') {
      out += ' ';
    } else if (uri[i] == '%' && uri.size() > i + 2) {
      out += static_cast<char>(hex(uri[i + 1]) * 16 + hex(uri[i + 2]));
      i += 2;
    } else {
      out += uri[i];
    }
  }
  return out;
}

// tinygltf's JoinPath(base_dir, file).
std::string tinygltfJoin(const std::string& base, const std::string& file) {
  if (base.empty()) return file;
  return base.back() == '/' ? base + file : base + "/" + file;
}

bool isInside(const fs::path& folder, const fs::path& file) {
  auto f = folder.begin();
  auto p = file.begin();
  for (; f != folder.end(); ++f, ++p) {
    if (p == file.end() || *f != *p) return false;
  }
  return p != file.end();
}

struct ExternalFile {
  fs::path path;  // canonical, inside the base folder
  bool exists = false;
  std::uint64_t size = 0;    // when it exists
  std::string tinygltf_key;  // the path string tinygltf will pass to the callbacks
};

class UriResolver {
 public:
  explicit UriResolver(const fs::path& base_dir)
      : base_(base_dir), base_string_(base_dir.string()) {}

  // Validates a relative URI (not a data: URI) and finds its file. `what` names the referrer
  // ("buffer 0"). Errors: kParseError for URIs that could leave the folder (absolute, "..",
  // backslash, bad percent-escape, a symlink pointing out); kUnsupported for other schemes and
  // for an external file that is needed (`need_file`: buffers) when there is no base folder;
  // kIoError when the folder is missing. Without a base folder and with !need_file (images,
  // which are never read) only the URI's form is checked.
  Result<ExternalFile> resolve(const std::string& uri, const std::string& what, bool need_file) {
    const std::string q = shown(uri);
    if (uri.empty()) return parseError(what + ": empty URI");
    if (uri.find('\\') != std::string::npos) {
      return parseError(what + ": URI " + q + " contains a backslash (URIs use '/')");
    }
    const std::size_t colon = uri.find(':');
    if (colon != std::string::npos && uri.find('/') > colon) {
      return makeError(ErrorCode::kUnsupported,
                       what + ": URI " + q + " has a scheme; only relative paths and data: URIs " +
                           "are supported");
    }
    if (uri.find_first_of("?#") != std::string::npos) {
      return makeError(ErrorCode::kUnsupported,
                       what + ": URI " + q + " has a query or fragment ('?', '#')");
    }
    const std::optional<std::string> decoded = percentDecode(uri);
    if (!decoded) return parseError(what + ": URI " + q + " has a malformed percent-escape");
    if (decoded->find('\0') != std::string::npos) {
      return parseError(what + ": URI " + q + " decodes to a NUL byte");
    }
    if (decoded->find('\\') != std::string::npos) {
      return parseError(what + ": URI " + q + " decodes to a backslash");
    }
    if (!decoded->empty() && decoded->front() == '/') {
      return parseError(what + ": URI " + q + " is an absolute path; it must be relative to the " +
                        "model's folder");
    }
    std::size_t start = 0;
    while (start <= decoded->size()) {
      std::size_t end = decoded->find('/', start);
      if (end == std::string::npos) end = decoded->size();
      if (decoded->compare(start, end - start, "..") == 0 && end - start == 2) {
        return parseError(what + ": URI " + q + " has a '..' component; it must stay inside " +
                          "the model's folder");
      }
      start = end + 1;
    }
    if (base_.empty()) {
      if (!need_file) return ExternalFile{};  // nothing to look at, and nothing will be read
      return makeError(ErrorCode::kUnsupported,
                       what + ": external file " + q + " cannot be read: the model has no " +
                           "folder (parsed from memory), so only data: URIs are allowed");
    }
    COAB_TRY(canonicalBase());
    ExternalFile file;
    file.tinygltf_key = tinygltfJoin(base_string_, tinygltfUrlDecode(uri));
    const fs::path candidate = (canonical_base_ / fs::path(*decoded)).lexically_normal();
    std::error_code ec;
    const fs::file_status status = fs::status(candidate, ec);
    if (ec || !fs::exists(status)) {
      file.path = candidate;
      return file;  // missing: the caller decides (an error for buffers, a warning for images)
    }
    const fs::path real = fs::canonical(candidate, ec);
    if (ec)
      return makeError(ErrorCode::kIoError, what + ": cannot resolve " + q + ": " + ec.message());
    if (!isInside(canonical_base_, real)) {
      return parseError(what + ": URI " + q + " resolves outside the model's folder (through a " +
                        "symbolic link)");
    }
    if (!fs::is_regular_file(status)) {
      return makeError(ErrorCode::kIoError, what + ": " + q + " is not a regular file");
    }
    file.path = real;
    file.exists = true;
    file.size = fs::file_size(real, ec);
    if (ec) return makeError(ErrorCode::kIoError, what + ": cannot read the size of " + q);
    return file;
  }

  const std::string& tinygltfBase() const { return base_string_; }

 private:
  Status canonicalBase() {
    if (!canonical_base_.empty()) return Status::Ok();
    std::error_code ec;
    canonical_base_ = fs::canonical(base_, ec);
    if (ec || !fs::is_directory(canonical_base_, ec)) {
      canonical_base_.clear();
      return makeError(ErrorCode::kIoError,
                       "the model's folder " + shown(base_string_) + " does not exist");
    }
    return Status::Ok();
  }

  fs::path base_;
  std::string base_string_;
  fs::path canonical_base_;
};

// What tinygltf's file-system callbacks may read: exactly the buffer files the prescan resolved.
struct FsGate {
  struct Allowed {
    fs::path path;
    std::uint64_t bytes = 0;  // the buffer's byteLength: read this many bytes, no more
  };
  std::map<std::string, Allowed> allowed;  // key: the path string tinygltf builds
};

bool gateFileExists(const std::string& path, void* user) {
  return static_cast<const FsGate*>(user)->allowed.count(path) != 0;
}

std::string gateExpandFilePath(const std::string& path, void* /*user*/) {
  return path;
}

bool gateReadWholeFile(std::vector<unsigned char>* out, std::string* err, const std::string& path,
                       void* user) {
  const auto* gate = static_cast<const FsGate*>(user);
  const auto it = gate->allowed.find(path);
  if (it == gate->allowed.end()) {
    if (err) *err += "refused: not a file this model may read";
    return false;
  }
  std::ifstream in(it->second.path, std::ios::binary);
  if (!in) {
    if (err) *err += "cannot open";
    return false;
  }
  out->resize(static_cast<std::size_t>(it->second.bytes));
  in.read(reinterpret_cast<char*>(out->data()), static_cast<std::streamsize>(out->size()));
  if (in.gcount() != static_cast<std::streamsize>(out->size())) {
    if (err) *err += "short read (file changed while loading?)";
    return false;
  }
  return true;
}

bool gateWriteWholeFile(std::string* err, const std::string& /*path*/,
                        const std::vector<unsigned char>& /*contents*/, void* /*user*/) {
  if (err) *err += "writing is not allowed";
  return false;
}

// Image loader that keeps no pixels: images are not part of the geometry.
bool ignoreImage(tinygltf::Image* /*image*/, const int /*index*/, std::string* /*err*/,
                 std::string* /*warn*/, int /*req_width*/, int /*req_height*/,
                 const unsigned char* /*bytes*/, int /*size*/, void* /*user*/) {
  return true;
}

// Checks what the prescan found (version, extensions, buffers, images) and fills the gate.
Status judgePrescan(const Prescan& pre, bool binary, bool has_bin, const ReadContext& ctx,
                    FsGate* gate, WarningTally* warnings) {
  if (!pre.version) return parseError("asset.version is missing (not a glTF 2.0 file?)");
  if (pre.version->substr(0, 2) != "2.") {
    return makeError(ErrorCode::kUnsupported,
                     "glTF version " + shown(*pre.version) + " is not supported (only 2.x)");
  }
  for (const std::string& ext : pre.required) {
    if (!isGeometryNeutral(ext)) {
      return makeError(ErrorCode::kUnsupported,
                       "required extension " + shown(ext) + " is not supported");
    }
  }
  for (const std::string& ext : pre.used) {
    const bool required =
        std::find(pre.required.begin(), pre.required.end(), ext) != pre.required.end();
    if (!required && !isGeometryNeutral(ext)) {
      warnings->add("extensions used but not implemented (their fallback data is loaded)",
                    "extension " + shown(ext));
    }
  }

  UriResolver resolver(ctx.base_dir);
  for (std::size_t i = 0; i < pre.buffers.size(); ++i) {
    const PrescanBuffer& b = pre.buffers[i];
    const std::string what = "buffer " + str(std::uint64_t{i});
    if (!b.byte_length.valid || b.byte_length.value == 0) {
      return parseError(what + ": byteLength must be a positive integer");
    }
    if (!b.has_uri) {
      if (!binary) return parseError(what + " has no uri (only a GLB's first buffer may omit it)");
      if (i != 0)
        return parseError(what + " has no uri; only buffer 0 may refer to the GLB BIN chunk");
      if (!has_bin) return parseError(what + " refers to the GLB BIN chunk, but the file has none");
      continue;
    }
    if (b.is_data) {
      if (!PrescanSax::isKnownDataUri(b.data_header)) {
        return makeError(ErrorCode::kUnsupported,
                         what + ": data URI " + shown(b.data_header) +
                             " is not base64 with a media type tinygltf decodes " +
                             "(application/octet-stream or application/gltf-buffer)");
      }
      continue;
    }
    Result<ExternalFile> file = resolver.resolve(b.uri, what, /*need_file=*/true);
    if (!file.ok()) return file.error();
    if (!file->exists) {
      return makeError(ErrorCode::kIoError, what + ": external file " + shown(b.uri) +
                                                " not found in the model's folder");
    }
    if (file->size > ctx.options.max_file_bytes) {
      return makeError(ErrorCode::kLimitExceeded,
                       what + ": external file " + shown(b.uri) + " is " + str(file->size) +
                           " bytes, over the limit of " + str(ctx.options.max_file_bytes));
    }
    if (file->size < b.byte_length.value) {
      return parseError(what + ": external file " + shown(b.uri) + " has " + str(file->size) +
                        " bytes, byteLength says " + str(b.byte_length.value));
    }
    if (file->size > b.byte_length.value) {
      warnings->add("external buffer files longer than byteLength (the rest is ignored)", what);
    }
    // tinygltf names the file by its own decoding of the URI ('+' becomes a space), so two
    // different files could reach the callbacks under one name.
    const auto [it, inserted] =
        gate->allowed.emplace(file->tinygltf_key, FsGate::Allowed{file->path, b.byte_length.value});
    if (!inserted && (it->second.path != file->path || it->second.bytes != b.byte_length.value)) {
      return makeError(ErrorCode::kUnsupported,
                       what + ": URI " + shown(b.uri) + " and another buffer's URI name " +
                           "different files that tinygltf cannot tell apart ('+' reads as ' ')");
    }
  }

  for (std::size_t i = 0; i < pre.images.size(); ++i) {
    const PrescanImage& image = pre.images[i];
    const std::string what = "image " + str(std::uint64_t{i});
    if (image.has_uri && !image.is_data) {
      Result<ExternalFile> file = resolver.resolve(image.uri, what, /*need_file=*/false);
      if (!file.ok()) return file.error();
      if (!file->exists && !ctx.base_dir.empty()) {
        warnings->add("external image files not found (images are not loaded)", what);
      }
    }
    if (image.buffer_view.present) {
      // tinygltf 2.7 hands &buffer.data[view.byteOffset] to the image loader without checking
      // the view against its buffer, so the view is checked here, before tinygltf runs.
      const UintField& v = image.buffer_view;
      if (!v.valid || v.value >= pre.views.size()) {
        return parseError(what + ": bufferView is not the index of a buffer view");
      }
      const PrescanView& view = pre.views[v.value];
      const std::string vwhat = "bufferView " + str(v.value);
      if (!view.buffer.valid || view.buffer.value >= pre.buffers.size()) {
        return parseError(vwhat + " (used by " + what + "): buffer is not the index of a buffer");
      }
      if (!view.byte_length.valid || (view.byte_offset.present && !view.byte_offset.valid)) {
        return parseError(vwhat + " (used by " + what + "): byteOffset/byteLength are not " +
                          "non-negative integers");
      }
      const std::uint64_t buffer_length = pre.buffers[view.buffer.value].byte_length.value;
      const std::uint64_t offset = view.byte_offset.value;
      if (offset > buffer_length || view.byte_length.value > buffer_length - offset) {
        return parseError(vwhat + " (used by " + what + "): bytes [" + str(offset) + ", " +
                          str(offset) + "+" + str(view.byte_length.value) +
                          ") lie outside buffer " + str(view.buffer.value) + " (" +
                          str(buffer_length) + " bytes)");
      }
    }
  }
  return Status::Ok();
}

// ------------------------------------------------------------------------------------------------
// Geometry

std::uint64_t componentSize(int component_type) {
  switch (component_type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
      return 2;
    case TINYGLTF_COMPONENT_TYPE_INT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
    case TINYGLTF_COMPONENT_TYPE_FLOAT:
      return 4;
    case TINYGLTF_COMPONENT_TYPE_DOUBLE:
      return 8;
    default:
      return 0;
  }
}

const char* componentName(int component_type) {
  switch (component_type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
      return "BYTE";
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return "UNSIGNED_BYTE";
    case TINYGLTF_COMPONENT_TYPE_SHORT:
      return "SHORT";
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
      return "UNSIGNED_SHORT";
    case TINYGLTF_COMPONENT_TYPE_INT:
      return "INT";
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
      return "UNSIGNED_INT";
    case TINYGLTF_COMPONENT_TYPE_FLOAT:
      return "FLOAT";
    case TINYGLTF_COMPONENT_TYPE_DOUBLE:
      return "DOUBLE";
    default:
      return "an unknown component type";
  }
}

const char* typeName(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR:
      return "SCALAR";
    case TINYGLTF_TYPE_VEC2:
      return "VEC2";
    case TINYGLTF_TYPE_VEC3:
      return "VEC3";
    case TINYGLTF_TYPE_VEC4:
      return "VEC4";
    case TINYGLTF_TYPE_MAT2:
      return "MAT2";
    case TINYGLTF_TYPE_MAT3:
      return "MAT3";
    case TINYGLTF_TYPE_MAT4:
      return "MAT4";
    default:
      return "an unknown type";
  }
}

// Where an accessor's elements lie, after every bound has been checked.
struct ElementSpan {
  const unsigned char* first = nullptr;  // nullptr: no bufferView, the elements are zeros
  std::uint64_t stride = 0;
  std::uint64_t count = 0;
};

class GeometryBuilder {
 public:
  GeometryBuilder(const tinygltf::Model& model, const LoadOptions& options, WarningTally* warnings,
                  RawMesh* out)
      : model_(model), options_(options), warnings_(warnings), out_(out) {
    vertex_limit_ =
        std::min<std::uint64_t>(options.max_elements, std::numeric_limits<std::uint32_t>::max());
    for (const tinygltf::Buffer& b : model.buffers)
      total_buffer_bytes_ += b.data.size();
  }

  Status build(const Prescan& prescan) {
    for (std::size_t m = 0; m < model_.meshes.size(); ++m) {
      if (m < prescan.primitives_per_mesh.size() &&
          model_.meshes[m].primitives.size() != prescan.primitives_per_mesh[m]) {
        return parseError("mesh " + str(std::uint64_t{m}) + " has " +
                          str(prescan.primitives_per_mesh[m]) + " primitives, but only " +
                          str(std::uint64_t{model_.meshes[m].primitives.size()}) +
                          " are well-formed (each needs an 'attributes' object of indices)");
      }
    }
    COAB_TRY(checkNodeForest());
    Result<std::vector<int>> roots = sceneRoots();
    if (!roots.ok()) return roots.error();
    mesh_used_.assign(model_.meshes.size(), false);
    COAB_TRY(traverse(*roots));
    for (std::size_t m = 0; m < mesh_used_.size(); ++m) {
      if (!mesh_used_[m]) {
        warnings_->add("meshes not instanced by any node of the scene",
                       "mesh " + str(std::uint64_t{m}));
      }
    }
    return Status::Ok();
  }

 private:
  // Node indices valid, at most one parent each, no cycles (glTF 2.0 3.5.3: "disjoint strict
  // trees"). With this, a scene visits each node at most once, so instancing cannot blow up.
  Status checkNodeForest() {
    const std::size_t n = model_.nodes.size();
    parent_.assign(n, -1);
    for (std::size_t p = 0; p < n; ++p) {
      for (int c : model_.nodes[p].children) {
        if (c < 0 || static_cast<std::size_t>(c) >= n) {
          return parseError("node " + str(std::uint64_t{p}) + ": child " + str(c) +
                            " does not exist (the file has " + str(std::uint64_t{n}) + " nodes)");
        }
        if (parent_[c] == static_cast<int>(p)) {
          return parseError("node " + str(std::uint64_t{p}) + " lists child " + str(c) + " twice");
        }
        if (parent_[c] >= 0) {
          return parseError("node " + str(c) + " has two parents (nodes " + str(parent_[c]) +
                            " and " + str(std::uint64_t{p}) +
                            "); glTF node hierarchies must be trees");
        }
        parent_[c] = static_cast<int>(p);
      }
    }
    // Follow each node's parent chain; meeting a node of the current walk again is a cycle.
    std::vector<std::uint8_t> state(n, 0);  // 0 unseen, 1 on the current walk, 2 known acyclic
    std::vector<int> walk;
    for (std::size_t start = 0; start < n; ++start) {
      walk.clear();
      int v = static_cast<int>(start);
      while (v >= 0 && state[v] == 0) {
        state[v] = 1;
        walk.push_back(v);
        v = parent_[v];
      }
      if (v >= 0 && state[v] == 1) {
        return parseError("nodes form a cycle through node " + str(v) +
                          " (a node cannot be its own ancestor)");
      }
      for (int w : walk)
        state[w] = 2;
    }
    return Status::Ok();
  }

  // The default scene (defaultScene, else scene 0); with no scenes, every root node.
  Result<std::vector<int>> sceneRoots() {
    std::vector<int> roots;
    if (model_.scenes.empty()) {
      if (model_.defaultScene >= 0) {
        return parseError("the default scene " + str(model_.defaultScene) +
                          " does not exist (the file has no scenes)");
      }
      for (std::size_t i = 0; i < model_.nodes.size(); ++i) {
        if (parent_[i] < 0) roots.push_back(static_cast<int>(i));
      }
      return roots;
    }
    const int s = model_.defaultScene >= 0 ? model_.defaultScene : 0;
    if (static_cast<std::size_t>(s) >= model_.scenes.size()) {
      return parseError("the default scene " + str(s) + " does not exist (the file has " +
                        str(std::uint64_t{model_.scenes.size()}) + " scenes)");
    }
    std::vector<bool> listed(model_.nodes.size(), false);
    for (int node : model_.scenes[s].nodes) {
      const std::string where = "scene " + str(s) + " lists node " + str(node);
      if (node < 0 || static_cast<std::size_t>(node) >= model_.nodes.size()) {
        return parseError(where + ", which does not exist");
      }
      if (parent_[node] >= 0) {
        return parseError(where + ", which is a child of node " + str(parent_[node]) +
                          " (scene nodes must be roots)");
      }
      if (listed[node]) return parseError(where + " twice");
      listed[node] = true;
      roots.push_back(node);
    }
    return roots;
  }

  Status traverse(const std::vector<int>& roots) {
    struct Item {
      int node;
      int depth;
      glm::dmat4 parent_world;
    };
    std::vector<Item> stack;
    for (auto it = roots.rbegin(); it != roots.rend(); ++it)
      stack.push_back({*it, 1, glm::dmat4(1.0)});
    while (!stack.empty()) {
      const Item item = stack.back();
      stack.pop_back();
      if (item.depth > kMaxNodeDepth) {
        return makeError(ErrorCode::kLimitExceeded, "node hierarchy deeper than " +
                                                        str(kMaxNodeDepth) + " levels (at node " +
                                                        str(item.node) + ")");
      }
      const tinygltf::Node& node = model_.nodes[item.node];
      Result<glm::dmat4> local = localTransform(item.node);
      if (!local.ok()) return local.error();
      const glm::dmat4 world = item.parent_world * *local;
      if (node.mesh >= 0 || node.mesh < -1) {
        if (node.mesh < 0 || static_cast<std::size_t>(node.mesh) >= model_.meshes.size()) {
          return parseError("node " + str(item.node) + ": mesh " + str(node.mesh) +
                            " does not exist (the file has " +
                            str(std::uint64_t{model_.meshes.size()}) + " meshes)");
        }
        if (node.skin >= 0) {
          warnings_->add("skinned meshes loaded in their bind pose (skins ignored)",
                         "node " + str(item.node));
        }
        COAB_TRY(instanceMesh(node.mesh, item.node, world));
      }
      for (auto c = node.children.rbegin(); c != node.children.rend(); ++c) {
        stack.push_back({*c, item.depth + 1, world});
      }
    }
    return Status::Ok();
  }

  // The node's local matrix: `matrix` (column-major) or T * R * S, in double precision.
  Result<glm::dmat4> localTransform(int index) {
    const tinygltf::Node& node = model_.nodes[index];
    const std::string where = "node " + str(index);
    auto finite = [](const std::vector<double>& v) {
      return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
    };
    if (!node.matrix.empty()) {
      if (node.matrix.size() != 16) {
        return parseError(where + ": matrix has " + str(std::uint64_t{node.matrix.size()}) +
                          " numbers, expected 16");
      }
      if (!finite(node.matrix)) return parseError(where + ": matrix has a non-finite number");
      glm::dmat4 m(1.0);
      for (int c = 0; c < 4; ++c) {
        for (int r = 0; r < 4; ++r)
          m[c][r] = node.matrix[static_cast<std::size_t>(c * 4 + r)];
      }
      return m;
    }
    auto check = [&](const std::vector<double>& v, std::size_t size, const char* name) -> Status {
      if (!v.empty() && v.size() != size) {
        return parseError(where + ": " + name + " has " + str(std::uint64_t{v.size()}) +
                          " numbers, expected " + str(std::uint64_t{size}));
      }
      if (!finite(v)) return parseError(where + ": " + name + " has a non-finite number");
      return Status::Ok();
    };
    COAB_TRY(check(node.translation, 3, "translation"));
    COAB_TRY(check(node.rotation, 4, "rotation"));
    COAB_TRY(check(node.scale, 3, "scale"));
    const glm::dvec3 t =
        node.translation.empty()
            ? glm::dvec3(0.0)
            : glm::dvec3(node.translation[0], node.translation[1], node.translation[2]);
    const glm::dvec3 s = node.scale.empty()
                             ? glm::dvec3(1.0)
                             : glm::dvec3(node.scale[0], node.scale[1], node.scale[2]);
    double x = 0.0, y = 0.0, z = 0.0, w = 1.0;  // glTF stores quaternions as (x, y, z, w)
    if (!node.rotation.empty()) {
      x = node.rotation[0];
      y = node.rotation[1];
      z = node.rotation[2];
      w = node.rotation[3];
      const double norm = std::sqrt(x * x + y * y + z * z + w * w);
      if (!(norm > 1e-12) || !std::isfinite(norm)) {
        return parseError(where + ": rotation is not a unit quaternion (norm " +
                          std::to_string(norm) + ")");
      }
      if (std::abs(norm - 1.0) > 1e-3) {
        warnings_->add("non-unit rotation quaternions normalized", where);
      }
      x /= norm;
      y /= norm;
      z /= norm;
      w /= norm;
    }
    // Rotation matrix of the unit quaternion (x, y, z, w); glm indexes m[column][row].
    glm::dmat4 m(1.0);
    m[0][0] = 1 - 2 * (y * y + z * z);
    m[0][1] = 2 * (x * y + z * w);
    m[0][2] = 2 * (x * z - y * w);
    m[1][0] = 2 * (x * y - z * w);
    m[1][1] = 1 - 2 * (x * x + z * z);
    m[1][2] = 2 * (y * z + x * w);
    m[2][0] = 2 * (x * z + y * w);
    m[2][1] = 2 * (y * z - x * w);
    m[2][2] = 1 - 2 * (x * x + y * y);
    for (int c = 0; c < 3; ++c)
      m[c] *= s[c];  // R * S scales the columns
    m[3] = glm::dvec4(t, 1.0);
    return m;
  }

  // Validates an accessor's placement: count, buffer view, buffer, stride, and that its last
  // element ends inside the view (glTF 2.0 3.6.2.4). element_size is the accessor's element size.
  Result<ElementSpan> spanOf(int index, std::uint64_t element_size, const std::string& what) {
    const tinygltf::Accessor& a = model_.accessors[index];
    ElementSpan span;
    span.count = a.count;
    if (a.count == 0) return parseError(what + ": count is 0");
    if (a.bufferView == -1) {
      // No buffer view: the elements are zeros (possibly replaced by sparse values). Such an
      // accessor costs no bytes in the file, so its size is bounded by the bytes the file does
      // hold: as many elements as the buffers could store, which no real file comes near.
      const std::uint64_t bound = std::max<std::uint64_t>(total_buffer_bytes_ / element_size, 1);
      if (a.count > bound) {
        return makeError(ErrorCode::kLimitExceeded,
                         what + ": count " + str(std::uint64_t{a.count}) +
                             " without a bufferView is more elements than the file's buffers (" +
                             str(total_buffer_bytes_) + " bytes) could hold");
      }
      if (a.count > options_.max_elements) {
        return makeError(ErrorCode::kLimitExceeded,
                         what + ": count " + str(std::uint64_t{a.count}) +
                             " is over the limit of " + str(options_.max_elements));
      }
      span.stride = element_size;
      return span;
    }
    Result<const unsigned char*> view = viewBytes(a.bufferView, what);
    if (!view.ok()) return view.error();
    const tinygltf::BufferView& v = model_.bufferViews[a.bufferView];
    const std::string vname = "bufferView " + str(a.bufferView);
    span.stride = v.byteStride == 0 ? element_size : v.byteStride;
    if (span.stride < element_size || span.stride > 252) {
      return parseError(vname + " (used by " + what + "): byteStride " +
                        str(std::uint64_t{v.byteStride}) + " is not in [" + str(element_size) +
                        ", 252] for elements of " + str(element_size) + " bytes");
    }
    const std::uint64_t offset = a.byteOffset;
    const std::uint64_t length = v.byteLength;
    const bool fits = offset <= length && length - offset >= element_size &&
                      (a.count - 1) <= (length - offset - element_size) / span.stride;
    if (!fits) {
      return parseError(what + ": byteOffset " + str(offset) + " + stride " + str(span.stride) +
                        " x (count " + str(std::uint64_t{a.count}) + " - 1) + element " +
                        str(element_size) + " bytes exceeds the byteLength " + str(length) +
                        " of " + vname);
    }
    span.first = *view + offset;
    return span;
  }

  // The first byte of a buffer view, after checking the view lies inside its buffer.
  Result<const unsigned char*> viewBytes(int view_index, const std::string& what) {
    if (view_index < 0 || static_cast<std::size_t>(view_index) >= model_.bufferViews.size()) {
      return parseError(what + ": bufferView " + str(view_index) +
                        " does not exist (the file has " +
                        str(std::uint64_t{model_.bufferViews.size()}) + " buffer views)");
    }
    const tinygltf::BufferView& v = model_.bufferViews[view_index];
    const std::string vname = "bufferView " + str(view_index);
    if (v.buffer < 0 || static_cast<std::size_t>(v.buffer) >= model_.buffers.size()) {
      return parseError(vname + ": buffer " + str(v.buffer) + " does not exist");
    }
    const std::vector<unsigned char>& data = model_.buffers[v.buffer].data;
    const std::uint64_t size = data.size();
    if (v.byteOffset > size || v.byteLength > size - v.byteOffset) {
      return parseError(vname + ": bytes [" + str(std::uint64_t{v.byteOffset}) + ", " +
                        str(std::uint64_t{v.byteOffset}) + "+" + str(std::uint64_t{v.byteLength}) +
                        ") lie outside buffer " + str(v.buffer) + " (" + str(size) + " bytes)");
    }
    return data.data() + v.byteOffset;
  }

  // A sparse accessor's indices and values (glTF 2.0 3.6.2.3): `apply(target_index, value_bytes)`
  // is called for each substituted element, after all bounds are checked.
  template <typename Apply>
  Status applySparse(int index, std::uint64_t element_size, const std::string& what, Apply apply) {
    const tinygltf::Accessor& a = model_.accessors[index];
    const auto& sparse = a.sparse;
    if (sparse.count < 1 || static_cast<std::uint64_t>(sparse.count) > a.count) {
      return parseError(what + ": sparse count " + str(sparse.count) + " is not in [1, " +
                        str(std::uint64_t{a.count}) + "]");
    }
    const std::uint64_t k = static_cast<std::uint64_t>(sparse.count);
    const std::uint64_t index_size = componentSize(sparse.indices.componentType);
    if (sparse.indices.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
        sparse.indices.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
        sparse.indices.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT) {
      return parseError(what + ": sparse indices have componentType " +
                        componentName(sparse.indices.componentType) +
                        ", expected UNSIGNED_BYTE/SHORT/INT");
    }
    auto region = [&](int view, int offset, std::uint64_t size,
                      const char* part) -> Result<const unsigned char*> {
      Result<const unsigned char*> base = viewBytes(view, what + " sparse " + part);
      if (!base.ok()) return base.error();
      const std::uint64_t length = model_.bufferViews[view].byteLength;
      if (offset < 0 || static_cast<std::uint64_t>(offset) > length ||
          size > length - static_cast<std::uint64_t>(offset)) {
        return parseError(what + ": sparse " + part + " (byteOffset " + str(offset) + ", " +
                          str(size) + " bytes) exceed the byteLength " + str(length) +
                          " of bufferView " + str(view));
      }
      return *base + offset;
    };
    Result<const unsigned char*> indices =
        region(sparse.indices.bufferView, sparse.indices.byteOffset, k * index_size, "indices");
    if (!indices.ok()) return indices.error();
    Result<const unsigned char*> values =
        region(sparse.values.bufferView, sparse.values.byteOffset, k * element_size, "values");
    if (!values.ok()) return values.error();
    for (std::uint64_t i = 0; i < k; ++i) {
      const std::uint64_t target = readIndex(*indices + i * index_size, index_size);
      if (target >= a.count) {
        return parseError(what + ": sparse index " + str(target) + " (entry " + str(i) +
                          ") is not below the accessor count " + str(std::uint64_t{a.count}));
      }
      apply(target, *values + i * element_size);
    }
    return Status::Ok();
  }

  static std::uint64_t readIndex(const unsigned char* p, std::uint64_t size) {
    if (size == 1) return p[0];
    if (size == 2) {
      std::uint16_t v;
      std::memcpy(&v, p, 2);
      return v;
    }
    std::uint32_t v;
    std::memcpy(&v, p, 4);
    return v;
  }

  // POSITION data of an accessor, decoded once and cached (meshes are instanced many times).
  Result<const std::vector<glm::vec3>*> positionsOf(int index, const std::string& what) {
    if (const auto it = positions_.find(index); it != positions_.end()) return &it->second;
    if (index < 0 || static_cast<std::size_t>(index) >= model_.accessors.size()) {
      return parseError(what + ": accessor " + str(index) + " does not exist");
    }
    const tinygltf::Accessor& a = model_.accessors[index];
    const std::string name = "accessor " + str(index) + " (" + what + ")";
    if (a.type != TINYGLTF_TYPE_VEC3 || a.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT) {
      return makeError(ErrorCode::kUnsupported, name + " is " + typeName(a.type) + " " +
                                                    componentName(a.componentType) +
                                                    "; only FLOAT VEC3 positions are supported");
    }
    Result<ElementSpan> span = spanOf(index, 12, name);
    if (!span.ok()) return span.error();
    std::vector<glm::vec3> points(span->count, glm::vec3(0.0f));
    if (span->first) {
      for (std::uint64_t i = 0; i < span->count; ++i) {
        std::memcpy(&points[i], span->first + i * span->stride, 12);
      }
    }
    if (a.sparse.isSparse) {
      COAB_TRY(applySparse(index, 12, name, [&](std::uint64_t target, const unsigned char* bytes) {
        std::memcpy(&points[target], bytes, 12);
      }));
    }
    for (std::uint64_t i = 0; i < points.size(); ++i) {
      const glm::vec3& p = points[i];
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
        return parseError(name + ": element " + str(i) + " is not finite");
      }
    }
    return &positions_.emplace(index, std::move(points)).first->second;
  }

  struct IndexData {
    std::vector<std::uint32_t> values;
    std::uint32_t max = 0;
  };

  // Index data of an accessor (SCALAR, unsigned 8/16/32-bit), decoded once and cached.
  Result<const IndexData*> indicesOf(int index, const std::string& what) {
    if (const auto it = indices_.find(index); it != indices_.end()) return &it->second;
    if (index < 0 || static_cast<std::size_t>(index) >= model_.accessors.size()) {
      return parseError(what + ": accessor " + str(index) + " does not exist");
    }
    const tinygltf::Accessor& a = model_.accessors[index];
    const std::string name = "accessor " + str(index) + " (" + what + ")";
    const int ct = a.componentType;
    if (a.type != TINYGLTF_TYPE_SCALAR || (ct != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
                                           ct != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
                                           ct != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)) {
      return parseError(name + " is " + typeName(a.type) + " " + componentName(ct) +
                        "; indices must be SCALAR UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT");
    }
    const std::uint64_t size = componentSize(ct);
    Result<ElementSpan> span = spanOf(index, size, name);
    if (!span.ok()) return span.error();
    IndexData data;
    data.values.assign(span->count, 0);
    if (span->first) {
      for (std::uint64_t i = 0; i < span->count; ++i) {
        data.values[i] =
            static_cast<std::uint32_t>(readIndex(span->first + i * span->stride, size));
      }
    }
    if (a.sparse.isSparse) {
      COAB_TRY(
          applySparse(index, size, name, [&](std::uint64_t target, const unsigned char* bytes) {
            data.values[target] = static_cast<std::uint32_t>(readIndex(bytes, size));
          }));
    }
    for (std::uint32_t v : data.values)
      data.max = std::max(data.max, v);
    return &indices_.emplace(index, std::move(data)).first->second;
  }

  Status instanceMesh(int mesh_index, int node_index, const glm::dmat4& world) {
    mesh_used_[mesh_index] = true;
    const tinygltf::Mesh& mesh = model_.meshes[mesh_index];
    if (mesh.primitives.empty()) {
      warnings_->add("meshes without primitives", "mesh " + str(mesh_index));
    }
    std::map<int, std::uint32_t>
        base_of_accessor;  // this instance's copy of each POSITION accessor
    for (std::size_t p = 0; p < mesh.primitives.size(); ++p) {
      const tinygltf::Primitive& prim = mesh.primitives[p];
      const std::string where = "mesh " + str(mesh_index) + " primitive " + str(std::uint64_t{p});
      if (prim.mode >= 0 && prim.mode <= 3) {
        warnings_->add("point and line primitives skipped", where);
        continue;
      }
      if (prim.mode < 0 || prim.mode > 6) {
        return parseError(where + ": mode " + str(prim.mode) + " is not a glTF primitive mode");
      }
      const auto attr = prim.attributes.find("POSITION");
      if (attr == prim.attributes.end()) {
        warnings_->add("primitives without POSITION skipped", where);
        continue;
      }
      if (!prim.targets.empty()) warnings_->add("morph targets ignored", where);
      Result<const std::vector<glm::vec3>*> points =
          positionsOf(attr->second, "POSITION of " + where);
      if (!points.ok()) return points.error();
      const std::vector<glm::vec3>& pts = **points;

      std::uint32_t base = 0;
      if (const auto it = base_of_accessor.find(attr->second); it != base_of_accessor.end()) {
        base = it->second;
      } else {
        if (out_->positions.size() + pts.size() > vertex_limit_) {
          return makeError(ErrorCode::kLimitExceeded, where + " (node " + str(node_index) +
                                                          "): more than " + str(vertex_limit_) +
                                                          " vertices after instancing");
        }
        base = static_cast<std::uint32_t>(out_->positions.size());
        for (std::size_t i = 0; i < pts.size(); ++i) {
          const glm::dvec4 q = world * glm::dvec4(glm::dvec3(pts[i]), 1.0);
          const glm::vec3 f(static_cast<float>(q.x), static_cast<float>(q.y),
                            static_cast<float>(q.z));
          if (!std::isfinite(f.x) || !std::isfinite(f.y) || !std::isfinite(f.z)) {
            return parseError(where + ": position " + str(std::uint64_t{i}) + " is not finite " +
                              "after the transform of node " + str(node_index));
          }
          out_->positions.push_back(f);
        }
        base_of_accessor[attr->second] = base;
      }

      const IndexData* index_data = nullptr;
      std::uint64_t n = pts.size();
      if (prim.indices >= 0) {
        Result<const IndexData*> idx = indicesOf(prim.indices, "indices of " + where);
        if (!idx.ok()) return idx.error();
        index_data = *idx;
        n = index_data->values.size();
        if (index_data->max >= pts.size()) {
          const auto bad = std::find_if(index_data->values.begin(), index_data->values.end(),
                                        [&](std::uint32_t v) { return v >= pts.size(); });
          return parseError("accessor " + str(prim.indices) + " (indices of " + where +
                            "): index " + str(std::uint64_t{*bad}) + " at position " +
                            str(std::uint64_t(bad - index_data->values.begin())) +
                            " is out of range (POSITION has " + str(std::uint64_t{pts.size()}) +
                            " vertices)");
        }
      } else if (prim.indices < -1) {
        return parseError(where + ": indices " + str(prim.indices) + " is not an accessor index");
      }
      auto at = [&](std::uint64_t i) -> std::uint32_t {
        return base + (index_data ? index_data->values[i] : static_cast<std::uint32_t>(i));
      };
      std::uint64_t triangles = 0;
      if (prim.mode == TINYGLTF_MODE_TRIANGLES) {
        triangles = n / 3;
        if (n % 3 != 0)
          warnings_->add(
              "triangle lists whose length is not a multiple of 3 (the "
              "last indices are ignored)",
              where);
      } else {
        triangles = n >= 3 ? n - 2 : 0;
      }
      if (triangles == 0) {
        warnings_->add("triangle primitives with fewer than 3 vertices", where);
        continue;
      }
      if (out_->triangles.size() + triangles > options_.max_elements) {
        return makeError(ErrorCode::kLimitExceeded,
                         where + " (node " + str(node_index) + "): more than " +
                             str(options_.max_elements) + " triangles after instancing");
      }
      for (std::uint64_t t = 0; t < triangles; ++t) {
        if (prim.mode == TINYGLTF_MODE_TRIANGLES) {
          out_->triangles.emplace_back(at(3 * t), at(3 * t + 1), at(3 * t + 2));
        } else if (prim.mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
          // Odd triangles swap their last two corners so every triangle keeps the winding.
          if (t % 2 == 0) {
            out_->triangles.emplace_back(at(t), at(t + 1), at(t + 2));
          } else {
            out_->triangles.emplace_back(at(t), at(t + 2), at(t + 1));
          }
        } else {  // TINYGLTF_MODE_TRIANGLE_FAN
          out_->triangles.emplace_back(at(0), at(t + 1), at(t + 2));
        }
      }
    }
    return Status::Ok();
  }

  const tinygltf::Model& model_;
  const LoadOptions& options_;
  WarningTally* warnings_;
  RawMesh* out_;
  std::uint64_t vertex_limit_ = 0;
  std::uint64_t total_buffer_bytes_ = 0;
  std::vector<int> parent_;
  std::vector<bool> mesh_used_;
  std::map<int, std::vector<glm::vec3>> positions_;
  std::map<int, IndexData> indices_;
};

Result<RawMesh> readGltfUnchecked(std::string_view bytes, const ReadContext& ctx, bool binary) {
  WarningTally warnings;
  std::string_view json_text = bytes;
  GlbLayout glb;
  if (binary) {
    Result<GlbLayout> layout = parseGlbContainer(bytes, &warnings);
    if (!layout.ok()) return layout.error();
    glb = *layout;
    json_text = glb.json;
  }
  if (json_text.size() > std::numeric_limits<unsigned int>::max()) {
    return makeError(ErrorCode::kLimitExceeded, "the JSON text is over 4 GiB");
  }
  COAB_TRY(checkJsonNesting(json_text));
  Result<Prescan> prescan = prescanJson(json_text);
  if (!prescan.ok()) return prescan.error();

  FsGate gate;
  COAB_TRY(judgePrescan(*prescan, binary, glb.has_bin, ctx, &gate, &warnings));

  tinygltf::TinyGLTF loader;
  loader.SetFsCallbacks(
      {&gateFileExists, &gateExpandFilePath, &gateReadWholeFile, &gateWriteWholeFile, &gate});
  loader.SetImageLoader(&ignoreImage, nullptr);
  tinygltf::Model model;
  std::string err;
  std::string warn;  // tinygltf's warnings repeat what the prescan reported; not forwarded
  const std::string base = ctx.base_dir.string();
  bool loaded = false;
  if (binary) {
    loaded = loader.LoadBinaryFromMemory(&model, &err, &warn,
                                         reinterpret_cast<const unsigned char*>(bytes.data()),
                                         glb.length, base);
  } else {
    loaded = loader.LoadASCIIFromString(&model, &err, &warn, json_text.data(),
                                        static_cast<unsigned int>(json_text.size()), base);
  }
  if (!loaded) return parseError("tinygltf: " + oneLine(err));

  RawMesh mesh;
  GeometryBuilder builder(model, ctx.options, &warnings, &mesh);
  COAB_TRY(builder.build(*prescan));
  warnings.appendTo(&mesh.warnings);
  return mesh;
}

}  // namespace

Result<RawMesh> readGltf(std::string_view bytes, const ReadContext& ctx, bool binary) {
  try {
    return readGltfUnchecked(bytes, ctx, binary);
  } catch (const std::bad_alloc&) {
    return makeError(ErrorCode::kLimitExceeded, "out of memory while reading the glTF data");
  } catch (const std::exception& e) {
    return makeError(ErrorCode::kParseError,
                     std::string("tinygltf failed with an exception: ") + oneLine(e.what()));
  } catch (...) {
    return makeError(ErrorCode::kInternal, "unexpected non-standard exception");
  }
}

}  // namespace coab::mesh::detail
