// Tests of the spectrum and scene files (coab/implicit/spectrum_file.h, docs/FORMAT.md): exact
// round trips between the binary and JSON encodings, determinism, float32 text that reads back
// bit for bit, the crafted bad-file corpus, every truncation and byte flip of a valid file,
// scenes, and atomic writing.
#include <unistd.h>

#include <bit>
#include <cfloat>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include <gtest/gtest.h>

#include "coab/core/file_io.h"
#include "coab/implicit/spectrum_file.h"
#include "implicit/implicit_test_support.h"

namespace coab::implicit {
namespace {

namespace fs = std::filesystem;
using testing::Rng;

const char* const kExamples[] = {"box_with_hole.json", "blended_box_cone.json",
                                 "mirrored_pair.json", "domed_box.json", "house.json"};

bool same(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}
bool same(const glm::dvec3& a, const glm::dvec3& b) {
  return same(a.x, b.x) && same(a.y, b.y) && same(a.z, b.z);
}

// Bit-exact comparison of every stored field; "" when equal, else the first difference.
std::string difference(const Spectrum& a, const Spectrum& b) {
  if (a.source != b.source) return "source";
  if (!same(a.transform.scale, b.transform.scale) ||
      !same(a.transform.offset, b.transform.offset)) {
    return "transform";
  }
  if (!same(a.bbox.min, b.bbox.min) || !same(a.bbox.max, b.bbox.max)) return "bbox";
  if (a.levels.size() != b.levels.size()) return "level count";
  for (std::size_t l = 0; l < a.levels.size(); ++l) {
    if (a.levels[l].elements.size() != b.levels[l].elements.size()) return "element count";
    for (std::size_t e = 0; e < a.levels[l].elements.size(); ++e) {
      const Element& x = a.levels[l].elements[e];
      const Element& y = b.levels[l].elements[e];
      const std::string at = "level " + std::to_string(l) + " element " + std::to_string(e) + ": ";
      const Primitive& p = x.subvolume.primitive;
      const Primitive& q = y.subvolume.primitive;
      if (p.type != q.type || x.sign != y.sign || x.mirrored != y.mirrored) return at + "enums";
      if (!same(x.blend_radius, y.blend_radius)) return at + "blend";
      if (!same(p.frame.origin, q.frame.origin)) return at + "origin";
      for (int k = 0; k < 3; ++k) {
        if (!same(p.frame.axes[k], q.frame.axes[k])) return at + "axes";
      }
      for (int k = 0; k < kMaxParams; ++k) {
        if (!same(p.params[k], q.params[k])) return at + "params";
      }
      if (!same(x.mirror.normal, y.mirror.normal) || !same(x.mirror.offset, y.mirror.offset)) {
        return at + "mirror";
      }
      for (int f = 0; f < kMaxFaces; ++f) {
        if (x.subvolume.faces[f].degree != y.subvolume.faces[f].degree) return at + "degree";
        for (int k = 0; k < kMaxCoefficients; ++k) {
          if (!same(x.subvolume.faces[f].coefficients[k], y.subvolume.faces[f].coefficients[k])) {
            return at + "face " + std::to_string(f) + " coefficient " + std::to_string(k);
          }
        }
      }
    }
  }
  return "";
}

std::string encode(const Spectrum& s, Encoding e) {
  Result<std::string> r = encodeSpectrum(s, e);
  if (!r.ok()) throw std::runtime_error(r.error().message);
  return std::move(r).value();
}

Spectrum decode(std::string_view bytes) {
  Result<Spectrum> r = decodeSpectrum(bytes);
  if (!r.ok()) throw std::runtime_error(r.error().message);
  return std::move(r).value();
}

TEST(SpectrumFile, ExamplesRoundTripBetweenBinaryAndJsonByteForByte) {
  for (const char* name : kExamples) {
    SCOPED_TRACE(name);
    const Spectrum s = testing::loadExample(name);
    const std::string binary = encode(s, Encoding::kBinary);
    const std::string json = encode(s, Encoding::kJson);
    EXPECT_EQ(detectEncoding(binary), Encoding::kBinary);
    EXPECT_EQ(detectEncoding(json), Encoding::kJson);
    // binary -> JSON -> binary and JSON -> binary -> JSON reproduce the bytes.
    EXPECT_EQ(encode(decode(json), Encoding::kBinary), binary);
    EXPECT_EQ(encode(decode(binary), Encoding::kJson), json);
    EXPECT_EQ(difference(decode(binary), decode(json)), "");
    // Deterministic.
    EXPECT_EQ(encode(s, Encoding::kBinary), binary);
    EXPECT_EQ(encode(s, Encoding::kJson), json);
    // The binary size follows from the layout: 72-byte header, the source padded to 4, 4 bytes
    // per level, and per element 56 + 4 * params (+ 16 mirrored) + per face 4 + 4 * coefficients.
    std::size_t expected = 72 + (s.source.size() + 3) / 4 * 4 + 4 * s.levels.size();
    for (const Level& l : s.levels) {
      for (const Element& e : l.elements) {
        const PrimitiveType t = e.subvolume.primitive.type;
        expected += 56 + 4 * paramCount(t) + (e.mirrored ? 16 : 0);
        for (int f = 0; f < faceCount(t); ++f) {
          expected += 4 + 4 * coefficientCount(faceKind(t, f), e.subvolume.faces[f].degree);
        }
      }
    }
    EXPECT_EQ(binary.size(), expected);
  }
}

TEST(SpectrumFile, RandomSpectraRoundTripFieldByField) {
  Rng rng(100);
  for (int trial = 0; trial < 40; ++trial) {
    const Spectrum s = testing::randomSpectrum(rng, rng.integer(1, 6), rng.integer(1, 4));
    const std::string binary = encode(s, Encoding::kBinary);
    const std::string json = encode(s, Encoding::kJson);
    EXPECT_EQ(difference(decode(binary), s), "") << "trial " << trial;
    EXPECT_EQ(difference(decode(json), s), "") << "trial " << trial;
    EXPECT_EQ(encode(decode(json), Encoding::kBinary), binary);
    EXPECT_EQ(encode(decode(binary), Encoding::kJson), json);
  }
}

TEST(SpectrumFile, EncodingStoresFloat32) {
  // 0.1 is not a float; the file holds float(0.1) and so does what a reader gets back.
  Spectrum s = testing::loadExample("box_with_hole.json");
  s.levels[0].elements[0].subvolume.primitive.params[0] = 0.1;
  const Spectrum back = decode(encode(s, Encoding::kBinary));
  EXPECT_EQ(back.levels[0].elements[0].subvolume.primitive.params[0], static_cast<double>(0.1f));
  EXPECT_NE(back.levels[0].elements[0].subvolume.primitive.params[0], 0.1);
}

TEST(SpectrumFile, JsonNumbersReadBackBitForBit) {
  // Coefficients set to awkward float32 values: extremes, denormals, -0, and many random bit
  // patterns. The JSON text holds the shortest decimal of each; reading must give the same bits.
  Rng rng(101);
  std::vector<float> values = {
      0.0f,   -0.0f,      1.0f,        1.0f / 3.0f,         FLT_MIN, -FLT_MIN, FLT_TRUE_MIN,
      1e-40f, 999999.94f, -999999.94f, 16777215.0f / 32.0f, 0.1f,    0.7f,     3.4028e5f};
  while (values.size() < 3000) {
    const auto bits = static_cast<std::uint32_t>(rng.engine()());
    const float f = std::bit_cast<float>(bits);
    if (std::isfinite(f) && std::abs(f) <= 1e6f) values.push_back(f);
  }
  Spectrum s = testing::loadExample("box_with_hole.json");
  s.levels.resize(1);
  Element box = s.levels[0].elements[0];
  s.levels[0].elements.clear();
  std::size_t next = 0;
  while (next < values.size()) {
    Element e = box;
    for (int f = 0; f < 6 && next < values.size(); ++f) {
      e.subvolume.faces[f].degree = 4;
      for (int k = 0; k < 15 && next < values.size(); ++k) {
        e.subvolume.faces[f].coefficients[k] = values[next++];
      }
    }
    s.levels[0].elements.push_back(e);
  }
  const std::string json = encode(s, Encoding::kJson);
  const Spectrum back = decode(json);
  EXPECT_EQ(difference(back, s), "");
  EXPECT_EQ(encode(back, Encoding::kJson), json);
}

struct Expected {
  ErrorCode code;
  const char* fragment;  // "" for the valid files
};

// The corpus and what each file must say (README.md in the corpus folder explains each rule).
const std::map<std::string, Expected>& corpus() {
  static const std::map<std::string, Expected> table = {
      {"good_box_with_hole.coab", {ErrorCode::kInternal, ""}},
      {"good_mirrored.coab", {ErrorCode::kInternal, ""}},
      {"good_minimal.json", {ErrorCode::kInternal, ""}},
      {"empty.coab", {ErrorCode::kParseError, "shorter than the 72-byte header"}},
      {"truncated_header.coab", {ErrorCode::kParseError, "shorter than the 72-byte header"}},
      {"bad_magic.coab", {ErrorCode::kParseError, "bad magic"}},
      {"version_zero.coab", {ErrorCode::kParseError, "version 0 is invalid"}},
      {"future_version.coab", {ErrorCode::kUnsupported, "newer than this reader"}},
      {"scene_kind.coab", {ErrorCode::kParseError, "is a scene, not a spectrum"}},
      {"size_field_mismatch.coab", {ErrorCode::kParseError, "size field says"}},
      {"zero_levels.coab", {ErrorCode::kParseError, "level count is 0"}},
      {"too_many_levels.coab", {ErrorCode::kLimitExceeded, "5000 levels"}},
      {"counts_exceed_file.coab", {ErrorCode::kParseError, "need at least"}},
      {"element_count_mismatch.coab",
       {ErrorCode::kParseError, "differs from the level table's sum"}},
      {"reserved_nonzero.coab", {ErrorCode::kParseError, "reserved field is not 0"}},
      {"source_too_long.coab", {ErrorCode::kLimitExceeded, "source name of 2000 bytes"}},
      {"source_not_utf8.coab", {ErrorCode::kParseError, "not valid UTF-8"}},
      {"source_padding_nonzero.coab", {ErrorCode::kParseError, "source padding is not zero"}},
      {"nan_scale.coab", {ErrorCode::kParseError, "transform scale is not a finite number"}},
      {"negative_scale.coab", {ErrorCode::kParseError, "transform scale -1"}},
      {"bbox_inverted.coab", {ErrorCode::kParseError, "bbox min exceeds max"}},
      {"level_without_elements.coab", {ErrorCode::kParseError, "each level has at least one"}},
      {"second_level_two_elements.coab",
       {ErrorCode::kParseError, "every level after the first adds exactly one"}},
      {"trailing_bytes.coab", {ErrorCode::kParseError, "bytes after the last element"}},
      {"truncated_element.coab", {ErrorCode::kParseError, "file ends inside"}},
      {"unknown_type.coab", {ErrorCode::kParseError, "primitive type 7 is unknown"}},
      {"bad_sign.coab", {ErrorCode::kParseError, "sign 2 is unknown"}},
      {"unknown_flags.coab", {ErrorCode::kParseError, "set unknown bits"}},
      {"wrong_face_count.coab", {ErrorCode::kParseError, "face count 5 (a box has 6)"}},
      {"degree_five.coab", {ErrorCode::kParseError, "degree 5 (must be 1..4)"}},
      {"degree_zero.coab", {ErrorCode::kParseError, "degree 0 (must be 1..4)"}},
      {"face_reserved_nonzero.coab", {ErrorCode::kParseError, "reserved byte is 9"}},
      {"inf_coefficient.coab", {ErrorCode::kParseError, "face coefficient is not a finite number"}},
      {"huge_coefficient.coab", {ErrorCode::kParseError, "magnitude over 1e6"}},
      {"nan_origin.coab", {ErrorCode::kParseError, "frame origin is not a finite number"}},
      {"not_orthonormal.coab", {ErrorCode::kParseError, "not orthonormal"}},
      {"left_handed.coab", {ErrorCode::kParseError, "left-handed"}},
      {"zero_extent.coab", {ErrorCode::kParseError, "half extent 1 is 0"}},
      {"negative_radius.coab", {ErrorCode::kParseError, "radius is -0.2"}},
      {"clockwise_triangle.coab", {ErrorCode::kParseError, "not counter-clockwise"}},
      {"cone_radii_zero.coab", {ErrorCode::kParseError, "both cone radii are 0"}},
      {"negative_first_element.coab", {ErrorCode::kParseError, "first element must be positive"}},
      {"negative_blend.coab", {ErrorCode::kParseError, "blend radius"}},
      {"mirror_not_unit.coab", {ErrorCode::kParseError, "not a unit vector"}},
      {"syntax_error.json", {ErrorCode::kParseError, "JSON: line 2, column 1"}},
      {"nan_literal.json", {ErrorCode::kParseError, "invalid literal"}},
      {"not_an_object.json", {ErrorCode::kParseError, "expected an object, found array"}},
      {"wrong_format.json", {ErrorCode::kParseError, "\"coab-mesh\" (expected \"coab-spectrum\")"}},
      {"future_version.json", {ErrorCode::kUnsupported, "newer than this reader"}},
      {"version_not_integer.json", {ErrorCode::kParseError, "expected an integer"}},
      {"unknown_member.json", {ErrorCode::kParseError, "unknown member \"colour\""}},
      {"box_with_cylinder_members.json", {ErrorCode::kParseError, "unknown member \"radius\""}},
      {"duplicate_member.json", {ErrorCode::kParseError, "duplicate member \"levels\""}},
      {"missing_bbox.json", {ErrorCode::kParseError, "missing member \"bbox\""}},
      {"no_levels.json", {ErrorCode::kParseError, "at least one level"}},
      {"unknown_type.json", {ErrorCode::kParseError, "\"sphere\" is unknown"}},
      {"bad_sign.json", {ErrorCode::kParseError, "\"plus\""}},
      {"degree_five.json", {ErrorCode::kParseError, "faces[0].degree: 5 (must be 1..4)"}},
      {"coefficient_count.json",
       {ErrorCode::kParseError, "degree 2 needs 6 coefficients, found 3"}},
      {"coefficient_string.json",
       {ErrorCode::kParseError, "coefficients[1]: expected a number, found string"}},
      {"faces_count.json", {ErrorCode::kParseError, "a box has 6 faces, found 5"}},
      {"beyond_float.json", {ErrorCode::kParseError, "beyond float32"}},
      {"not_orthonormal.json", {ErrorCode::kParseError, "not orthonormal"}},
      {"deep_nesting.json", {ErrorCode::kLimitExceeded, "nests deeper than 32"}},
      {"negative_radius.json", {ErrorCode::kParseError, "levels[1].elements[0]: radius is -0.2"}},
      {"first_element_negative.json", {ErrorCode::kParseError, "first element must be positive"}},
      {"second_level_two_elements.json", {ErrorCode::kParseError, "adds exactly one"}},
      {"mirror_missing_offset.json", {ErrorCode::kParseError, "missing member \"offset\""}},
      {"source_not_string.json", {ErrorCode::kParseError, "source: expected a string"}},
      {"clockwise_triangle.json", {ErrorCode::kParseError, "not counter-clockwise"}},
      {"cone_radii_zero.json", {ErrorCode::kParseError, "both cone radii are 0"}},
  };
  return table;
}

TEST(SpectrumFile, TheBadCorpusIsRejectedForTheRightReason) {
  std::set<std::string> seen;
  for (const fs::directory_entry& entry : fs::directory_iterator(testing::badCorpusDir())) {
    const std::string name = entry.path().filename().string();
    const std::string ext = lowerExtension(entry.path());
    if (ext != "coab" && ext != "json") continue;
    seen.insert(name);
    const auto it = corpus().find(name);
    ASSERT_NE(it, corpus().end()) << name << " is not in this test's table (add it)";
    Result<Spectrum> s = readSpectrum(entry.path());
    if (std::string(it->second.fragment).empty()) {
      EXPECT_TRUE(s.ok()) << name << ": " << (s.ok() ? "" : s.error().message);
      continue;
    }
    ASSERT_FALSE(s.ok()) << name << " was accepted";
    EXPECT_EQ(s.error().code, it->second.code) << name << ": " << errorCodeName(s.error().code);
    EXPECT_NE(s.error().message.find(it->second.fragment), std::string::npos)
        << name << ": " << s.error().message;
    // The message names the file, and says where for binary files.
    EXPECT_EQ(s.error().message.rfind(entry.path().string(), 0), 0u) << s.error().message;
  }
  for (const auto& [name, expected] : corpus()) {
    EXPECT_TRUE(seen.count(name)) << name << " is missing from the corpus folder";
  }
  // The independent Python writer and this encoder agree on the layout.
  Result<std::string> bytes = readFile(testing::badCorpusDir() / "good_box_with_hole.coab");
  ASSERT_TRUE(bytes.ok());
  Spectrum hole = testing::loadExample("box_with_hole.json");
  hole.source.clear();
  hole.bbox.min = glm::dvec3(-0.5);
  hole.bbox.max = glm::dvec3(0.5);
  EXPECT_EQ(encode(hole, Encoding::kBinary), *bytes);
}

TEST(SpectrumFile, EveryTruncationOfAValidFileIsRejected) {
  Rng rng(102);
  const Spectrum s = testing::randomSpectrum(rng, 4, 3);
  const std::string binary = encode(s, Encoding::kBinary);
  for (std::size_t n = 0; n < binary.size(); ++n) {
    std::string cut = binary.substr(0, n);
    EXPECT_FALSE(decodeSpectrum(cut).ok()) << n;
    // With the size field patched to the new length the decoder reads further in; still no.
    if (n >= 16) {
      for (int i = 0; i < 8; ++i)
        cut[8 + i] = static_cast<char>((n >> (8 * i)) & 0xFF);
      EXPECT_FALSE(decodeSpectrum(cut).ok()) << n;
    }
  }
  const std::string json = encode(s, Encoding::kJson);
  for (std::size_t n = 0; n + 1 < json.size(); n += 7) {
    EXPECT_FALSE(decodeSpectrum(json.substr(0, n)).ok()) << n;
  }
}

TEST(SpectrumFile, ByteFlipsAreRejectedOrDecodeToAFileThatReencodesIdentically) {
  // A flipped byte either breaks a rule (rejected, no crash) or still makes a valid file; a
  // valid file's decoding is exact, so it must re-encode to the very same bytes.
  Rng rng(103);
  const Spectrum s = testing::randomSpectrum(rng, 3, 2);
  const std::string binary = encode(s, Encoding::kBinary);
  int accepted = 0;
  for (std::size_t i = 0; i < binary.size(); ++i) {
    for (const std::uint8_t mask : {0x01, 0x80, 0xFF}) {
      std::string bad = binary;
      bad[i] = static_cast<char>(static_cast<std::uint8_t>(bad[i]) ^ mask);
      Result<Spectrum> r = decodeSpectrum(bad);
      if (!r.ok()) continue;
      ++accepted;
      EXPECT_EQ(encode(*r, Encoding::kBinary), bad) << "byte " << i;
    }
  }
  EXPECT_GT(accepted, 0);  // low mantissa bits of most floats are harmless
}

TEST(SpectrumFile, OversizedCountsInJsonAreLimits) {
  std::string text =
      "{\"format\": \"coab-spectrum\", \"version\": 1, \"bbox\": {\"min\": [0, 0, 0], \"max\": [1, "
      "1, "
      "1]}, \"levels\": [";
  for (int i = 0; i < 4097; ++i)
    text += std::string(i ? "," : "") + "{\"elements\": []}";
  text += "]}";
  Result<Spectrum> r = decodeSpectrumJson(text);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kLimitExceeded) << r.error().message;
}

Scene sampleScene() {
  Scene scene;
  scene.spectra.push_back(testing::loadExample("box_with_hole.json"));
  scene.spectra.push_back(testing::loadExample("mirrored_pair.json"));
  Rng rng(104);
  for (int i = 0; i < 3; ++i) {
    SceneInstance in;
    in.spectrum = static_cast<std::uint32_t>(i % 2);
    in.level = 1 + i % 2;
    in.scale = 0.5 + i;
    in.rotation = rng.rotation();
    in.translation = rng.inBox(glm::dvec3(-10), glm::dvec3(10));
    scene.instances.push_back(in);
  }
  return scene;
}

TEST(SceneFile, RoundTripsBetweenBinaryAndJsonByteForByte) {
  const Scene scene = sampleScene();
  Result<std::string> binary = encodeScene(scene, Encoding::kBinary);
  Result<std::string> json = encodeScene(scene, Encoding::kJson);
  ASSERT_TRUE(binary.ok()) << binary.error().message;
  ASSERT_TRUE(json.ok()) << json.error().message;
  EXPECT_EQ(detectKind(*binary), kKindScene);
  EXPECT_EQ(detectKind(*json), kKindScene);
  Result<Scene> from_json = decodeScene(*json);
  Result<Scene> from_binary = decodeScene(*binary);
  ASSERT_TRUE(from_json.ok()) << from_json.error().message;
  ASSERT_TRUE(from_binary.ok()) << from_binary.error().message;
  EXPECT_EQ(*encodeScene(*from_json, Encoding::kBinary), *binary);
  EXPECT_EQ(*encodeScene(*from_binary, Encoding::kJson), *json);
  ASSERT_EQ(from_binary->instances.size(), 3u);
  EXPECT_EQ(from_binary->instances[1].level, 2);
  EXPECT_EQ(from_binary->instances[2].scale, 2.5);
  for (std::size_t n = 0; n < binary->size(); n += 3) {
    EXPECT_FALSE(decodeScene(binary->substr(0, n)).ok()) << n;
  }
  // A spectrum is not a scene, and the reverse.
  EXPECT_FALSE(decodeScene(encode(scene.spectra[0], Encoding::kBinary)).ok());
  EXPECT_FALSE(decodeSpectrum(*binary).ok());
}

TEST(SceneFile, InstancesMustNameExistingSpectraAndLevels) {
  Scene scene = sampleScene();
  scene.instances[0].level = 3;  // box_with_hole has 2 levels
  EXPECT_FALSE(encodeScene(scene, Encoding::kBinary).ok());
  scene = sampleScene();
  scene.instances[0].spectrum = 2;
  EXPECT_FALSE(encodeScene(scene, Encoding::kJson).ok());
  scene = sampleScene();
  scene.instances[0].rotation[0] *= 2.0;
  Status st = validateScene(scene);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("instance 0: rotation"), std::string::npos);
}

Scene sceneWithViews() {
  Scene scene = sampleScene();
  SceneView street;
  street.name = "street";
  street.eye = glm::dvec3(10.0, 1.7, 0.1);
  street.target = glm::dvec3(0.0, 1.0, -0.2);
  street.fov_y_degrees = 55.5;
  SceneView top;
  top.name =
      "vue d\xe2\x80\x99"
      "en haut";  // 15 bytes of UTF-8: padded to 16
  top.eye = glm::dvec3(0.0, 30.0, 0.0);
  top.up = glm::dvec3(0.0, 0.0, -1.0);  // looking straight down, so +y cannot be up
  scene.views = {street, top};
  return scene;
}

std::uint32_t u32At(const std::string& bytes, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i)
    v |= std::uint32_t{static_cast<std::uint8_t>(bytes[at + i])} << (8 * i);
  return v;
}

// FNV-1a 64 of sampleScene's encodings as written before views existed (see the test below).
constexpr std::uint64_t kV1BinaryHash = 16297802223132752309ull;
constexpr std::uint64_t kV1JsonHash = 3306325635894359617ull;

std::uint64_t fnv1a(std::string_view bytes) {
  std::uint64_t h = 14695981039346656037ull;
  for (char c : bytes) {
    h ^= static_cast<std::uint8_t>(c);
    h *= 1099511628211ull;
  }
  return h;
}

TEST(SceneFile, ASceneWithoutViewsIsVersion1AsBefore) {
  const Scene scene = sampleScene();
  const std::string binary = *encodeScene(scene, Encoding::kBinary);
  const std::string json = *encodeScene(scene, Encoding::kJson);
  // The version field (bytes 4..5) is 1 and the file ends with the 64-byte instances.
  EXPECT_EQ(binary[4], 1);
  EXPECT_EQ(binary[5], 0);
  EXPECT_EQ(u32At(binary, binary.size() - 64), scene.instances[2].spectrum);
  EXPECT_EQ(json.find("\"views\""), std::string::npos);
  EXPECT_NE(json.find("\"version\": 1,"), std::string::npos);
  // The bytes the writer gave before views existed: the hashes are of this scene's JSON converted
  // to binary, and back to JSON, by `coabstract convert` built from the sources before views were
  // added (both gave these very bytes), so a change to the version 1 bytes fails here.
  EXPECT_EQ(fnv1a(binary), kV1BinaryHash);
  EXPECT_EQ(fnv1a(json), kV1JsonHash);
}

TEST(SceneFile, ViewsRoundTripInVersion2) {
  const Scene scene = sceneWithViews();
  Result<std::string> binary = encodeScene(scene, Encoding::kBinary);
  Result<std::string> json = encodeScene(scene, Encoding::kJson);
  ASSERT_TRUE(binary.ok()) << binary.error().message;
  ASSERT_TRUE(json.ok()) << json.error().message;
  EXPECT_EQ((*binary)[4], 2);  // version 2: the view section follows the instances
  EXPECT_NE(json->find("\"version\": 2,"), std::string::npos);
  Result<Scene> from_binary = decodeScene(*binary);
  Result<Scene> from_json = decodeScene(*json);
  ASSERT_TRUE(from_binary.ok()) << from_binary.error().message;
  ASSERT_TRUE(from_json.ok()) << from_json.error().message;
  EXPECT_EQ(*encodeScene(*from_json, Encoding::kBinary), *binary);
  EXPECT_EQ(*encodeScene(*from_binary, Encoding::kJson), *json);
  for (const Scene* back : {&*from_binary, &*from_json}) {
    ASSERT_EQ(back->views.size(), 2u);
    EXPECT_EQ(back->views[0].name, "street");
    EXPECT_EQ(back->views[1].name, scene.views[1].name);
    // Stored as float32: 55.5 and the small integers are exact floats, 1.7 and 0.1 are not.
    EXPECT_EQ(back->views[0].fov_y_degrees, 55.5);
    EXPECT_EQ(back->views[0].eye, glm::dvec3(static_cast<float>(10.0), static_cast<float>(1.7),
                                             static_cast<float>(0.1)));
    EXPECT_EQ(back->views[1].up, glm::dvec3(0.0, 0.0, -1.0));
    EXPECT_EQ(back->views[1].fov_y_degrees, 40.0);  // the default
  }
  // The layout (docs/FORMAT.md): version 1's bytes, then the view section. Without the views the
  // same scene encodes to exactly the first part, with version 1 and its own size.
  Scene plain = scene;
  plain.views.clear();
  const std::string v1 = *encodeScene(plain, Encoding::kBinary);
  const std::size_t section = v1.size();
  // u32 count, u32 0; "street": 4 + 8 + 40 bytes; the 15-byte name: 4 + 16 + 40.
  ASSERT_EQ(binary->size(), section + 8 + 52 + 60);
  EXPECT_EQ(binary->substr(16, section - 16), v1.substr(16));
  EXPECT_EQ(u32At(*binary, section), 2u);
  EXPECT_EQ(u32At(*binary, section + 4), 0u);
  EXPECT_EQ(u32At(*binary, section + 8), 6u);
  EXPECT_EQ(binary->substr(section + 12, 6), "street");
  EXPECT_EQ(binary->substr(section + 18, 2), std::string(2, '\0'));
  EXPECT_EQ(u32At(*binary, section + 60), 15u);
}

TEST(SceneFile, EveryTruncationOfAVersion2FileIsRejected) {
  const std::string binary = *encodeScene(sceneWithViews(), Encoding::kBinary);
  for (std::size_t n = 0; n < binary.size(); ++n) {
    std::string cut = binary.substr(0, n);
    EXPECT_FALSE(decodeScene(cut).ok()) << n;
    // With the size field patched the reader goes on into the sections; still rejected.
    if (n >= 16) {
      for (int i = 0; i < 8; ++i)
        cut[8 + i] = static_cast<char>((n >> (8 * i)) & 0xFF);
      Result<Scene> r = decodeScene(cut);
      EXPECT_FALSE(r.ok()) << n;
      if (!r.ok()) {
        EXPECT_TRUE(r.error().code == ErrorCode::kParseError ||
                    r.error().code == ErrorCode::kLimitExceeded)
            << n << ": " << r.error().message;
      }
    }
  }
  // Bytes after the last view, a version 2 file without views, a view count past the bytes.
  auto patched = [&](std::string bytes) {
    for (int i = 0; i < 8; ++i)
      bytes[8 + i] = static_cast<char>((bytes.size() >> (8 * i)) & 0xFF);
    return bytes;
  };
  Result<Scene> extra = decodeScene(patched(binary + std::string(4, '\0')));
  ASSERT_FALSE(extra.ok());
  EXPECT_NE(extra.error().message.find("after the last view"), std::string::npos)
      << extra.error().message;
  Scene plain = sceneWithViews();
  plain.views.clear();
  std::string v2_empty = *encodeScene(plain, Encoding::kBinary) + std::string(8, '\0');
  v2_empty[4] = 2;
  Result<Scene> empty = decodeScene(patched(v2_empty));
  ASSERT_FALSE(empty.ok());
  EXPECT_NE(empty.error().message.find("view count is 0"), std::string::npos);
  std::string huge = binary;
  const std::size_t section = encodeScene(plain, Encoding::kBinary)->size();
  huge[section + 1] = 1;  // 258 views, over kMaxSceneViews
  Result<Scene> over = decodeScene(huge);
  ASSERT_FALSE(over.ok());
  EXPECT_EQ(over.error().code, ErrorCode::kLimitExceeded);
  huge = binary;
  huge[section] = 100;  // 100 views cannot fit in the bytes left
  EXPECT_FALSE(decodeScene(huge).ok());
  huge = binary;
  huge[section + 8] = 65;  // a 65-byte name is over the limit
  Result<Scene> long_name = decodeScene(huge);
  ASSERT_FALSE(long_name.ok());
  EXPECT_NE(long_name.error().message.find("at most 64"), std::string::npos);
  huge = binary;
  huge[section + 60] = 60;  // the last view's name of 60 bytes runs past the 56 bytes left
  EXPECT_FALSE(decodeScene(huge).ok());
  huge = binary;
  huge[section + 12] = 0;  // a NUL in a name
  EXPECT_FALSE(decodeScene(huge).ok());
  huge = binary;
  huge[section + 18] = 'x';  // padding that is not zero
  EXPECT_FALSE(decodeScene(huge).ok());
  // A newer version is kUnsupported.
  std::string v3 = binary;
  v3[4] = 3;
  Result<Scene> newer = decodeScene(v3);
  ASSERT_FALSE(newer.ok());
  EXPECT_EQ(newer.error().code, ErrorCode::kUnsupported);
}

TEST(SceneFile, BadViewsAreRejected) {
  const struct {
    const char* what;
    void (*spoil)(SceneView&, Scene&);
    const char* expect;
  } cases[] = {
      {"duplicate name", [](SceneView&, Scene& s) { s.views[1].name = "street"; }, "used twice"},
      {"empty name", [](SceneView& v, Scene&) { v.name.clear(); }, "empty"},
      {"long name", [](SceneView& v, Scene&) { v.name = std::string(65, 'a'); }, "65 bytes"},
      {"bad UTF-8", [](SceneView& v, Scene&) { v.name = "a\xff"; }, "UTF-8"},
      {"eye == target", [](SceneView& v, Scene&) { v.target = v.eye; }, "differ"},
      {"up along the view",
       [](SceneView& v, Scene&) {
         v.eye = glm::dvec3(0.0, 5.0, 0.0);  // straight down: +y (the default up) is parallel
         v.target = glm::dvec3(0.0, -1.0, 0.0);
       },
       "parallel"},
      {"fov 0", [](SceneView& v, Scene&) { v.fov_y_degrees = 0.0; }, "field of view"},
      {"fov 170", [](SceneView& v, Scene&) { v.fov_y_degrees = 170.0; }, "field of view"},
      {"NaN eye", [](SceneView& v, Scene&) { v.eye.y = std::nan(""); }, "finite"},
      {"far target", [](SceneView& v, Scene&) { v.target.x = 2e9; }, "within"},
  };
  for (const auto& c : cases) {
    Scene scene = sceneWithViews();
    c.spoil(scene.views[0], scene);
    Status st = validateScene(scene);
    ASSERT_FALSE(st.ok()) << c.what;
    EXPECT_NE(st.error().message.find("view "), std::string::npos) << st.error().message;
    EXPECT_NE(st.error().message.find(c.expect), std::string::npos) << st.error().message;
    EXPECT_FALSE(encodeScene(scene, Encoding::kBinary).ok()) << c.what;
  }
  Scene many = sampleScene();
  for (std::size_t i = 0; i <= kMaxSceneViews; ++i) {
    SceneView v;
    v.name = "v" + std::to_string(i);
    many.views.push_back(v);
  }
  EXPECT_EQ(validateScene(many).error().code, ErrorCode::kLimitExceeded);
  many.views.pop_back();
  EXPECT_TRUE(validateScene(many).ok());  // exactly kMaxSceneViews

  // The JSON reader names the member; 169.9 degrees is within the range.
  const std::string good = *encodeScene(sceneWithViews(), Encoding::kJson);
  const struct {
    std::string from, to, expect;
  } edits[] = {
      {"\"fov_y_degrees\": 55.5", "\"fov_y_degrees\": 170", "views[0]: the field of view"},
      {"\"fov_y_degrees\": 55.5", "\"fov_y_degrees\": 0", "views[0]: the field of view"},
      {"\"fov_y_degrees\": 55.5", "\"fov_y_degrees\": \"wide\"", "views[0].fov_y_degrees"},
      {"\"name\": \"street\"", "\"name\": \"street\", \"zoom\": 2", "unknown member"},
      {"\"name\": \"street\"", "\"name\": \"street\", \"name\": \"b\"", "duplicate"},
      {"\"eye\": [10, 1.7, 0.1]", "\"eye\": [10, 1.7]", "views[0].eye"},
      {"\"version\": 2,", "\"version\": 1,", "views need version 2"},
  };
  for (const auto& e : edits) {
    std::string text = good;
    const std::size_t at = text.find(e.from);
    ASSERT_NE(at, std::string::npos) << e.from;
    text.replace(at, e.from.size(), e.to);
    Result<Scene> r = decodeSceneJson(text);
    ASSERT_FALSE(r.ok()) << e.to;
    EXPECT_NE(r.error().message.find(e.expect), std::string::npos) << r.error().message;
  }
  std::string wide = good;
  wide.replace(wide.find("\"fov_y_degrees\": 55.5"), 21, "\"fov_y_degrees\": 169.9");
  Result<Scene> ok = decodeSceneJson(wide);
  ASSERT_TRUE(ok.ok()) << ok.error().message;
  EXPECT_EQ(ok->views[0].fov_y_degrees, static_cast<double>(169.9f));
}

TEST(SpectrumFile, WritingIsAtomicAndAFailedWriteKeepsTheOldFile) {
  const fs::path dir =
      fs::temp_directory_path() / ("coab_spectrum_file_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path path = dir / "s.coab";
  const Spectrum good = testing::loadExample("box_with_hole.json");
  ASSERT_TRUE(writeSpectrum(path, good, Encoding::kBinary).ok());
  Result<std::string> before = readFile(path);
  ASSERT_TRUE(before.ok());
  Spectrum bad = good;
  bad.levels[0].elements[0].sign = Sign::kNegative;  // invalid: refused before anything is written
  EXPECT_FALSE(writeSpectrum(path, bad, Encoding::kBinary).ok());
  EXPECT_EQ(*readFile(path), *before);
  Result<Spectrum> back = readSpectrum(path);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(difference(*back, decode(*before)), "");
  // Nothing but the file is left in the folder (no temporary).
  int entries = 0;
  for (const auto& e : fs::directory_iterator(dir))
    entries += e.is_regular_file() ? 1 : 0;
  EXPECT_EQ(entries, 1);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace coab::implicit
