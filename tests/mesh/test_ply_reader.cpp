// Tests of the PLY reader (engine/mesh/src/ply_reader.cpp) through the public parseRawMesh().
//
// The meshes are small and made by hand so that every expected count and coordinate can be
// checked by reading the test: a corner tetrahedron (4 vertices, 4 triangles), a unit cube of
// quads (8 vertices, 6 quads = 12 triangles) and a pentagon (one 5-gon = 3 fan triangles).
// Binary bodies are built here byte by byte in an explicit byte order, independent of the host.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "coab/core/file_io.h"
#include "coab/mesh/mesh_io.h"
#include "mesh/reader_test_support.h"

namespace {

using namespace coab::mesh::test_support;  // NOLINT: test helpers

using coab::ErrorCode;
using coab::Result;
using coab::mesh::MeshFormat;
using coab::mesh::RawMesh;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

Result<RawMesh> parsePly(std::string_view bytes, const coab::mesh::LoadOptions& options = {}) {
  return coab::mesh::parseRawMesh(bytes, "test.ply", MeshFormat::kPly, {}, options);
}

// Appends the `size` low bytes of `bits`, most significant first when `big_endian`.
void putBytes(std::string& out, std::uint64_t bits, int size, bool big_endian) {
  for (int i = 0; i < size; ++i) {
    const int shift = 8 * (big_endian ? size - 1 - i : i);
    out.push_back(static_cast<char>((bits >> shift) & 0xffu));
  }
}

enum class Encoding { kAscii, kLittle, kBig };

const char* formatLine(Encoding e) {
  switch (e) {
    case Encoding::kAscii:
      return "format ascii 1.0\n";
    case Encoding::kLittle:
      return "format binary_little_endian 1.0\n";
    case Encoding::kBig:
      return "format binary_big_endian 1.0\n";
  }
  return "";
}

struct TypeInfo {
  const char* name;
  int size;
  bool is_float;
};

// Every type name of the PLY specification with its size in bytes.
constexpr std::array<TypeInfo, 16> kTypes = {{
    {"char", 1, false},
    {"int8", 1, false},
    {"uchar", 1, false},
    {"uint8", 1, false},
    {"short", 2, false},
    {"int16", 2, false},
    {"ushort", 2, false},
    {"uint16", 2, false},
    {"int", 4, false},
    {"int32", 4, false},
    {"uint", 4, false},
    {"uint32", 4, false},
    {"float", 4, true},
    {"float32", 4, true},
    {"double", 8, true},
    {"float64", 8, true},
}};

TypeInfo typeInfo(std::string_view name) {
  for (const TypeInfo& t : kTypes) {
    if (name == t.name) return t;
  }
  ADD_FAILURE() << "unknown type " << name;
  return kTypes[0];
}

bool isSigned(std::string_view name) {
  return name == "char" || name == "int8" || name == "short" || name == "int16" || name == "int" ||
         name == "int32";
}

// Writes PLY bodies value by value in one of the three encodings.
class BodyWriter {
 public:
  explicit BodyWriter(Encoding encoding) : encoding_(encoding) {}

  // One value of the named PLY type.
  BodyWriter& value(std::string_view type, double v) {
    const TypeInfo t = typeInfo(type);
    if (encoding_ == Encoding::kAscii) {
      std::array<char, 64> text{};
      const auto end = t.is_float ? std::to_chars(text.data(), text.data() + text.size(), v).ptr
                                  : std::to_chars(text.data(), text.data() + text.size(),
                                                  static_cast<std::int64_t>(v))
                                        .ptr;
      out_.append(text.data(), end);
      out_ += ' ';
      return *this;
    }
    std::uint64_t bits = 0;
    if (t.is_float && t.size == 4) {
      bits = std::bit_cast<std::uint32_t>(static_cast<float>(v));
    } else if (t.is_float) {
      bits = std::bit_cast<std::uint64_t>(v);
    } else {
      bits = static_cast<std::uint64_t>(static_cast<std::int64_t>(v));  // two's complement
    }
    putBytes(out_, bits, t.size, encoding_ == Encoding::kBig);
    return *this;
  }
  // Ends a record (a line feed in ascii, nothing in binary).
  BodyWriter& end() {
    if (encoding_ == Encoding::kAscii) out_ += '\n';
    return *this;
  }
  const std::string& bytes() const { return out_; }

 private:
  Encoding encoding_;
  std::string out_;
};

// A tetrahedron file with coordinates of type `coord` and faces "list count_type index_type".
std::string tetraFile(Encoding encoding, std::string_view coord, std::string_view count_type,
                      std::string_view index_type, const std::vector<glm::vec3>& positions) {
  std::string header = std::string("ply\n") + formatLine(encoding) + "element vertex 4\n";
  for (const char* axis : {"x", "y", "z"}) {
    header += "property " + std::string(coord) + " " + axis + "\n";
  }
  header += "element face 4\nproperty list " + std::string(count_type) + " " +
            std::string(index_type) + " vertex_indices\nend_header\n";
  BodyWriter body(encoding);
  for (const glm::vec3& p : positions)
    body.value(coord, p.x).value(coord, p.y).value(coord, p.z).end();
  for (const glm::uvec3& t : kTetraTriangles) {
    body.value(count_type, 3)
        .value(index_type, t.x)
        .value(index_type, t.y)
        .value(index_type, t.z)
        .end();
  }
  return header + body.bytes();
}

// The bytes of tests/data/good/ply/tetra_binary_le.ply, built here.
std::string tetraBinaryLittle() {
  return "ply\nformat binary_little_endian 1.0\n"
         "comment Corner tetrahedron (see tetra_ascii.ply): float coordinates, uchar/int face "
         "lists.\n"
         "element vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
         "element face 4\nproperty list uchar int vertex_indices\nend_header\n" +
         [] {
           BodyWriter body(Encoding::kLittle);
           for (const glm::vec3& p : kTetraPositions) {
             body.value("float", p.x).value("float", p.y).value("float", p.z);
           }
           for (const glm::uvec3& t : kTetraTriangles) {
             body.value("uchar", 3).value("int", t.x).value("int", t.y).value("int", t.z);
           }
           return body.bytes();
         }();
}

// The bytes of tests/data/good/ply/tetra_binary_be.ply, built here: vertex i carries a list of
// i shorts (-100 i - k), and an element "group" of two int lists follows the faces.
std::string tetraBinaryBig() {
  return "ply\nformat binary_big_endian 1.0\n"
         "comment Corner tetrahedron (see tetra_ascii.ply): double coordinates, a skipped list in "
         "each\n"
         "comment vertex, ushort/uint face lists, and a skipped element of lists after the "
         "faces.\n"
         "element vertex 4\nproperty double x\nproperty double y\nproperty double z\n"
         "property list uchar short weights\n"
         "element face 4\nproperty list ushort uint vertex_indices\n"
         "element group 2\nproperty list uint int members\nend_header\n" +
         [] {
           BodyWriter body(Encoding::kBig);
           for (int i = 0; i < 4; ++i) {
             const glm::vec3& p = kTetraPositions[i];
             body.value("double", p.x).value("double", p.y).value("double", p.z);
             body.value("uchar", i);
             for (int k = 0; k < i; ++k)
               body.value("short", -100 * i - k);
           }
           for (const glm::uvec3& t : kTetraTriangles) {
             body.value("ushort", 3).value("uint", t.x).value("uint", t.y).value("uint", t.z);
           }
           body.value("uint", 2).value("int", 0).value("int", 1);
           body.value("uint", 3).value("int", 2).value("int", 3).value("int", 1);
           return body.bytes();
         }();
}

// The RawMesh contract: every index in range, every coordinate finite.
TEST(PlyReader, ReadsTheAsciiTetrahedron) {
  // tetra_ascii.ply lists kTetraPositions and kTetraTriangles literally.
  Result<RawMesh> mesh = parsePly(readData("good/ply/tetra_ascii.ply"));
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  EXPECT_EQ(mesh->positions, kTetraPositions);
  EXPECT_EQ(mesh->triangles, kTetraTriangles);
  EXPECT_TRUE(mesh->warnings.empty());
}

TEST(PlyReader, ReadsTheCrlfCubeOfQuadsSkippingEveryExtraElementAndList) {
  // cube_quads_crlf.ply puts a color before x and a list between y and z in each vertex, an edge
  // element between vertex and face, a texcoord list before the indices and a scalar after them,
  // and a material element at the end. Reading the corners in this order proves that each
  // skipped value consumed exactly its own tokens.
  Result<RawMesh> mesh = parsePly(readData("good/ply/cube_quads_crlf.ply"));
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  EXPECT_EQ(mesh->positions, kCubeCorners);
  // Six quads (a b c d) fan into (a b c) (a c d): 12 triangles, in file order.
  EXPECT_EQ(mesh->triangles, kCubeFanTriangles);
  EXPECT_TRUE(mesh->warnings.empty());
}

TEST(PlyReader, BinaryFilesOnDiskAreTheBytesBuiltHereAndReadAsTheTetrahedron) {
  // Both binary samples encode kTetraPositions / kTetraTriangles (tetraBinaryLittle/Big say
  // how); comparing bytes first ties the committed files to this description.
  const std::string little = readData("good/ply/tetra_binary_le.ply");
  const std::string big = readData("good/ply/tetra_binary_be.ply");
  EXPECT_EQ(little, tetraBinaryLittle());
  EXPECT_EQ(big, tetraBinaryBig());
  for (const std::string* bytes : {&little, &big}) {
    Result<RawMesh> mesh = parsePly(*bytes);
    ASSERT_TRUE(mesh.ok()) << mesh.error().message;
    EXPECT_EQ(mesh->positions, kTetraPositions);
    EXPECT_EQ(mesh->triangles, kTetraTriangles);
    EXPECT_TRUE(mesh->warnings.empty());
  }
}

TEST(PlyReader, EveryCoordinateTypeInEveryEncoding) {
  // The tetrahedron moved to x in {1,2}, y in {2,3}, z in {3,4} (distinct per axis, so a swapped
  // or misaligned value shows), and by -3 for signed types so that negative values are covered.
  // Every value is an integer, exact in all 16 types.
  for (Encoding encoding : {Encoding::kAscii, Encoding::kLittle, Encoding::kBig}) {
    for (const TypeInfo& type : kTypes) {
      SCOPED_TRACE(std::string(formatLine(encoding)) + type.name);
      const glm::vec3 shift =
          glm::vec3(1, 2, 3) - (isSigned(type.name) ? glm::vec3(3.0f) : glm::vec3(0.0f));
      std::vector<glm::vec3> positions;
      for (const glm::vec3& p : kTetraPositions)
        positions.push_back(p + shift);
      Result<RawMesh> mesh = parsePly(tetraFile(encoding, type.name, "uchar", "int", positions));
      ASSERT_TRUE(mesh.ok()) << mesh.error().message;
      EXPECT_EQ(mesh->positions, positions);
      EXPECT_EQ(mesh->triangles, kTetraTriangles);
    }
  }
}

TEST(PlyReader, FractionalCoordinatesInFloatTypes) {
  // 0.5, -1.25 and 1e-3 are exact or correctly rounded float values; double storage rounds to
  // the same float as parsing the text does.
  const std::vector<glm::vec3> positions = {
      {0.5f, -1.25f, 1e-3f}, {2.5f, 0, 0}, {0, 3.75f, 0}, {0, 0, -0.125f}};
  for (Encoding encoding : {Encoding::kAscii, Encoding::kLittle, Encoding::kBig}) {
    for (const char* type : {"float", "double"}) {
      SCOPED_TRACE(std::string(formatLine(encoding)) + type);
      Result<RawMesh> mesh = parsePly(tetraFile(encoding, type, "uchar", "int", positions));
      ASSERT_TRUE(mesh.ok()) << mesh.error().message;
      EXPECT_EQ(mesh->positions, positions);
    }
  }
}

TEST(PlyReader, EveryIntegerCountTypeAndIndexTypeInEveryEncoding) {
  // 12 integer type names for the count x 12 for the indices x 3 encodings: each must give the
  // same 4 triangles (indices 0..3 and the count 3 fit every integer type).
  for (Encoding encoding : {Encoding::kAscii, Encoding::kLittle, Encoding::kBig}) {
    for (const TypeInfo& count : kTypes) {
      if (count.is_float) continue;
      for (const TypeInfo& index : kTypes) {
        if (index.is_float) continue;
        SCOPED_TRACE(std::string(formatLine(encoding)) + count.name + " " + index.name);
        Result<RawMesh> mesh =
            parsePly(tetraFile(encoding, "float", count.name, index.name, kTetraPositions));
        ASSERT_TRUE(mesh.ok()) << mesh.error().message;
        EXPECT_EQ(mesh->triangles, kTetraTriangles);
      }
    }
  }
}

TEST(PlyReader, FanTriangulatesAPentagon) {
  // One face with 5 corners becomes the fan (0 1 2) (0 2 3) (0 3 4): n - 2 = 3 triangles.
  const std::string file =
      "ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
      "1 0 0\n0.25 0.75 0\n-0.75 0.5 0\n-0.75 -0.5 0\n0.25 -0.75 0\n5 0 1 2 3 4\n";
  Result<RawMesh> mesh = parsePly(file);
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  EXPECT_EQ(mesh->positions.size(), 5u);
  EXPECT_EQ(mesh->triangles, (std::vector<glm::uvec3>{{0, 1, 2}, {0, 2, 3}, {0, 3, 4}}));
}

TEST(PlyReader, FacesWithFewerThanThreeCornersAreSkippedInOneWarning) {
  // Faces of 0, 2 and 1 corners give no triangle; the fourth face gives one. The three skipped
  // faces are reported once, with their count.
  const std::string file =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 4\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0\n1 0 0\n0 1 0\n0\n2 0 1\n1 2\n3 0 1 2\n";
  Result<RawMesh> mesh = parsePly(file);
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  EXPECT_EQ(mesh->triangles, (std::vector<glm::uvec3>{{0, 1, 2}}));
  ASSERT_EQ(mesh->warnings.size(), 1u);
  EXPECT_THAT(mesh->warnings[0], HasSubstr("skipped 3 face(s) with fewer than 3 corners"));
}

TEST(PlyReader, VerticesWithoutFacesAreNotAnErrorForTheReader) {
  // A point cloud: 2 vertices, no face element. The reader returns them with no triangle; it is
  // the finalizer's job to report "no triangles".
  const std::string file =
      "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
      "property float z\nproperty uchar red\nend_header\n0 0 0 255\n1 2 3 0\n";
  Result<RawMesh> mesh = parsePly(file);
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  EXPECT_EQ(mesh->positions, (std::vector<glm::vec3>{{0, 0, 0}, {1, 2, 3}}));
  EXPECT_TRUE(mesh->triangles.empty());
}

TEST(PlyReader, FacesMayComeBeforeVertices) {
  // Indices are checked against the vertex count in the header, so element order is free.
  const std::string file =
      "ply\nformat ascii 1.0\nelement face 1\nproperty list uchar int vertex_indices\n"
      "element vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n"
      "3 2 1 0\n0 0 0\n1 0 0\n0 1 0\n";
  Result<RawMesh> mesh = parsePly(file);
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  EXPECT_EQ(mesh->triangles, (std::vector<glm::uvec3>{{2, 1, 0}}));
  EXPECT_EQ(mesh->positions[1], glm::vec3(1, 0, 0));
}

TEST(PlyReader, UnknownHeaderLinesAndTrailingDataAreWarnings) {
  // Blender 2.47 wrote a bare "Created by ..." line in the header; it is skipped and reported.
  // Text after the last element is reported too.
  const std::string file =
      "ply\nformat ascii 1.0\nCreated by hand\nelement vertex 3\nproperty float x\n"
      "property float y\nproperty float z\nelement face 1\nproperty list uchar int "
      "vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\nextra\n";
  Result<RawMesh> mesh = parsePly(file);
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  EXPECT_EQ(mesh->triangles.size(), 1u);
  ASSERT_EQ(mesh->warnings.size(), 2u);
  EXPECT_THAT(mesh->warnings[0],
              HasSubstr("line 3: ignored 1 header line(s) with an unknown keyword"));
  EXPECT_THAT(mesh->warnings[1], HasSubstr("line 15: text after the last element ignored"));

  // Binary: 3 bytes after the faces of the little-endian tetrahedron.
  Result<RawMesh> binary = parsePly(tetraBinaryLittle() + "xyz");
  ASSERT_TRUE(binary.ok()) << binary.error().message;
  ASSERT_EQ(binary->warnings.size(), 1u);
  EXPECT_THAT(binary->warnings[0], HasSubstr("3 byte(s) after the last element ignored"));
}

TEST(PlyReader, ElementsWithoutPropertiesAreNotIterated) {
  // A record with no properties occupies no bytes, so even the largest count is consistent with
  // the file size; the reader must not loop over it (this returns at once or never).
  const std::string file =
      "ply\nformat binary_little_endian 1.0\nelement nothing 18446744073709551615\n"
      "element vertex 0\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  Result<RawMesh> mesh = parsePly(file);
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  EXPECT_TRUE(mesh->positions.empty());
}

TEST(PlyReader, HeaderIsBoundedTo64KiB) {
  // 59 comment lines of 1000 bytes fit in 64 KiB (65536 bytes); 70 do not.
  const std::string comment = "comment " + std::string(991, 'c') + "\n";  // 1000 bytes
  const std::string tetra = readData("good/ply/tetra_ascii.ply");
  const std::size_t after_magic = std::string("ply\n").size();
  std::string fits = tetra;
  std::string too_long = tetra;
  for (int i = 0; i < 59; ++i)
    fits.insert(after_magic, comment);
  for (int i = 0; i < 70; ++i)
    too_long.insert(after_magic, comment);
  EXPECT_TRUE(parsePly(fits).ok());
  Result<RawMesh> mesh = parsePly(too_long);
  ASSERT_FALSE(mesh.ok());
  EXPECT_EQ(mesh.error().code, ErrorCode::kLimitExceeded);
  EXPECT_THAT(mesh.error().message, HasSubstr("header is longer than 65536 bytes"));
}

TEST(PlyReader, VertexCountOverMaxElementsIsRefusedBeforeReading) {
  // The tetrahedron declares 4 vertices; with a bound of 3 it is over the limit.
  coab::mesh::LoadOptions options;
  options.max_elements = 3;
  Result<RawMesh> mesh = parsePly(readData("good/ply/tetra_ascii.ply"), options);
  ASSERT_FALSE(mesh.ok());
  EXPECT_EQ(mesh.error().code, ErrorCode::kLimitExceeded);
  EXPECT_THAT(mesh.error().message, HasSubstr("declares 4 vertices, over the limit of 3"));
}

TEST(PlyReader, MessagesNameTheFileAndTheFormat) {
  // The dispatcher prefixes "<name>: ply: " to the reader's message.
  Result<RawMesh> mesh = coab::mesh::parseRawMesh("ply\nformat ascii 1.0\n", "some/model.ply",
                                                  MeshFormat::kPly, {}, {});
  ASSERT_FALSE(mesh.ok());
  EXPECT_EQ(mesh.error().message.rfind("some/model.ply: ply: ", 0), 0u) << mesh.error().message;
}

// --- the crafted bad-file corpus: tests/data/bad/ply (README.md there lists each file's rule) ---

constexpr ErrorCode kParse = ErrorCode::kParseError;

const BadFile kBadFiles[] = {
    {"not_ply.ply", kParse, "line 1: expected 'ply', found 'PLX'"},
    {"garbage.ply", kParse, "line 1: expected 'ply'"},
    {"no_end_header.ply", kParse, "header has no 'end_header' line"},
    {"no_format.ply", kParse, "header has no 'format' line"},
    {"unknown_format.ply", kParse, "line 2: unknown format 'binary_middle_endian'"},
    {"unsupported_version.ply", ErrorCode::kUnsupported, "line 2: format version '2.0' is not"},
    {"unknown_type.ply", kParse, "line 5: unknown property type 'float16'"},
    {"float_list_count.ply", kParse, "line 8: list count type 'float' is not an integer type"},
    {"float_indices.ply", kParse, "has item type float; vertex indices must be integers"},
    {"missing_z.ply", kParse, "element 'vertex' has no property z"},
    {"x_is_list.ply", kParse, "property 'x' of element 'vertex' is a list"},
    {"no_vertex_element.ply", kParse, "header has no element 'vertex'"},
    {"face_without_indices.ply", kParse, "element 'face' has no list property 'vertex_indices'"},
    {"property_before_element.ply", kParse, "line 3: 'property' before any 'element'"},
    {"duplicate_element.ply", kParse, "line 9: element 'vertex' declared twice"},
    {"duplicate_property.ply", kParse, "line 6: property 'y' of element 'vertex' declared twice"},
    {"bad_element_count.ply", kParse, "element 'face' count '-1' is not a non-negative integer"},
    {"too_many_elements.ply", ErrorCode::kLimitExceeded, "line 71: more than 64 elements"},
    {"too_many_properties.ply", ErrorCode::kLimitExceeded,
     "element 'vertex' has more than 256 properties"},
    {"count_over_size.ply", kParse,
     "element 'vertex' declares 1000000 records of at least 6 characters"},
    {"count_over_size_binary.ply", kParse,
     "element 'face' declares 4000000000 records of at least 1 bytes"},
    {"index_out_of_range.ply", kParse,
     "line 13: face 0, corner 2: index 3 is out of range (3 "
     "vertices)"},
    {"index_out_of_range_binary.ply", kParse,
     "byte offset 212: face 0, corner 2: index 4294967295 is out of range"},
    {"negative_index.ply", kParse, "line 13: face 0, corner 1: negative index -1"},
    {"negative_index_binary.ply", kParse, "byte offset 210: face 0, corner 1: negative index -2"},
    {"nan_coordinate.ply", kParse, "line 11: vertex 1, property 'y': 'nan' is not finite"},
    {"inf_coordinate.ply", kParse, "line 12: vertex 2, property 'z': '-inf' is not finite"},
    {"nan_coordinate_binary.ply", kParse,
     "byte offset 197: vertex 2, property 'y': value nan is not finite"},
    {"inf_coordinate_binary.ply", kParse,
     "byte offset 183: vertex 1, property 'x': value inf is not finite"},
    {"double_over_float_range.ply", kParse, "value 1e+300 is out of range for float"},
    {"coordinate_out_of_range.ply", kParse, "vertex 1, property 'x': value 1e+39 is out of range"},
    {"bad_number.ply", kParse, "line 12: vertex 2, property 'y': '1.0abc' is not a number"},
    {"value_out_of_type_range.ply", kParse, "'300' is out of range for uchar"},
    {"truncated_binary.ply", kParse, "face 1, property 'flags': file ends (needs 4 bytes, 0 left)"},
    {"truncated_binary_list.ply", kParse,
     "face 1, list 'vertex_indices': count 3 needs 12 bytes but 8 remain"},
    {"truncated_ascii.ply", kParse, "face 0, list 'vertex_indices': file ends (expected a value)"},
    {"huge_list_count.ply", kParse, "count 4000000000 needs 16000000000 bytes but 12 remain"},
    {"huge_list_count_ascii.ply", kParse,
     "count 4000000000 needs at least 8000000000 characters but 7 remain"},
    {"negative_list_count.ply", kParse, "face 0, list 'vertex_indices': count -3 is negative"},
    {"huge_skipped_list.ply", kParse,
     "extra 0, list 'values': count 1073741824 needs 8589934592 bytes but 16 remain"},
};

class PlyBadFile : public ::testing::TestWithParam<BadFile> {};

TEST_P(PlyBadFile, IsRejectedWithItsCodeAndMessage) {
  // Each file breaks exactly the rule its README line names; the message must say so.
  expectRejected(GetParam(), "bad/ply", MeshFormat::kPly);
}

INSTANTIATE_TEST_SUITE_P(Corpus, PlyBadFile, ::testing::ValuesIn(kBadFiles), badFileTestName);

TEST(PlyBadCorpus, EveryFileIsTestedAndListedInTheReadme) {
  // A file added to the folder without a row above (or a README line) would go untested.
  expectCorpusIsCovered("bad/ply", kBadFiles);
}

// --- robustness: truncations and random mutations of every good sample ---

std::vector<std::pair<std::string, std::string>> goodSamples() {
  auto samples = readSamples("good/ply", ".ply");
  samples.emplace_back("tetra big endian, uint/uint lists",
                       tetraFile(Encoding::kBig, "double", "uint", "uint", kTetraPositions));
  samples.emplace_back("tetra little endian, char/short lists",
                       tetraFile(Encoding::kLittle, "short", "char", "short", kTetraPositions));
  return samples;
}

TEST(PlyRobustness, EveryTruncationIsOkOrAnError) {
  // A prefix of a valid file may still be valid (a cut in trailing text) or must be an error;
  // either way the result obeys the RawMesh contract. ASan/UBSan runs catch reads past the end.
  for (const auto& [name, bytes] : goodSamples()) {
    SCOPED_TRACE(name);
    expectTruncationsOkOrError(bytes, [](std::string_view b) { return parsePly(b); });
  }
}

TEST(PlyRobustness, RandomByteMutationsAreOkOrAnError) {
  // 300 mutants per sample, each with 1 to 4 bytes replaced by random values (a fixed seed, so a
  // failure reproduces). The result must be an error or a mesh that obeys the contract.
  std::mt19937 rng(20121128);
  for (const auto& [name, bytes] : goodSamples()) {
    SCOPED_TRACE(name);
    expectMutationsOkOrError(bytes, rng, 300, [](std::string_view b) { return parsePly(b); });
  }
}

}  // namespace
