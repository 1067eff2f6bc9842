// Tests of format detection by content (engine/mesh/src/mesh_io.cpp). Each input is the smallest
// prefix that identifies its format; the comments give the rule that decides.
#include <cstring>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "coab/mesh/mesh_io.h"

namespace coab::mesh {
namespace {

// A binary STL of n zero triangles: 80-byte header (starting with `header`), count, 50 bytes each.
std::string binaryStl(const std::string& header, std::uint32_t n) {
  std::string bytes(84 + 50 * static_cast<std::size_t>(n), '\0');
  std::memcpy(bytes.data(), header.data(), std::min<std::size_t>(header.size(), 80));
  for (int b = 0; b < 4; ++b)
    bytes[80 + b] = static_cast<char>((n >> (8 * b)) & 0xff);
  return bytes;
}

TEST(DetectFormat, Magics) {
  EXPECT_EQ(detectFormat("glTF\x02\0\0\0", ""), MeshFormat::kGlb);  // GLB magic
  EXPECT_EQ(detectFormat("ply\nformat ascii 1.0\n", ""), MeshFormat::kPly);
  EXPECT_EQ(detectFormat("ply\r\nformat ascii 1.0\r\n", ""), MeshFormat::kPly);
  EXPECT_EQ(detectFormat("OFF\n3 1 0\n", ""), MeshFormat::kOff);
  EXPECT_EQ(detectFormat("  COFF 3 1 0", ""), MeshFormat::kOff);  // prefixes and counts inline
  EXPECT_EQ(detectFormat("STCNOFF\n", ""), MeshFormat::kOff);
  EXPECT_EQ(detectFormat("\n{ \"asset\": {\"version\": \"2.0\"} }", ""), MeshFormat::kGltf);
  EXPECT_EQ(detectFormat("solid cube\n facet normal 0 0 1\n", ""), MeshFormat::kStl);
  EXPECT_EQ(detectFormat("# made by hand\nv 0 0 0\nf 1 2 3\n", ""), MeshFormat::kObj);
}

TEST(DetectFormat, BinaryStlWhoseHeaderSaysSolid) {
  // The size is exactly 84 + 50 * 2, which an ascii STL of this length cannot be sure to match
  // by chance, and the header holds NULs: binary, despite the "solid" prefix.
  EXPECT_EQ(detectFormat(binaryStl("solid exported by a CAD tool", 2), "stl"), MeshFormat::kStl);
  EXPECT_EQ(detectFormat(binaryStl("", 0), ""), MeshFormat::kStl);
}

TEST(DetectFormat, ContentWinsOverExtension) {
  EXPECT_EQ(detectFormat("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "stl"), MeshFormat::kObj);
  EXPECT_EQ(detectFormat("ply\n", "obj"), MeshFormat::kPly);
}

TEST(DetectFormat, ExtensionBreaksTies) {
  // Random binary with no signature: only the extension can say what it was meant to be, so the
  // named reader reports the problem.
  const std::string junk("\x01\x02\x03\x04\x00\x05", 6);
  EXPECT_EQ(detectFormat(junk, "stl"), MeshFormat::kStl);
  EXPECT_EQ(detectFormat(junk, ""), std::nullopt);
  EXPECT_EQ(detectFormat("", "obj"), MeshFormat::kObj);
  EXPECT_EQ(detectFormat("hello world", ""), std::nullopt);
}

TEST(FormatNames, RoundTrip) {
  for (MeshFormat f : {MeshFormat::kObj, MeshFormat::kGltf, MeshFormat::kGlb, MeshFormat::kPly,
                       MeshFormat::kOff, MeshFormat::kStl}) {
    EXPECT_EQ(formatFromName(formatName(f)), f);
  }
  EXPECT_EQ(formatFromName(".STL"), MeshFormat::kStl);
  EXPECT_EQ(formatFromName("3ds"), std::nullopt);
}

TEST(ParseRawMesh, UnknownContentNamesTheFile) {
  Result<RawMesh> r = parseRawMesh("hello world", "notes.txt", std::nullopt, {}, {});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kParseError);
  EXPECT_THAT(r.error().message, testing::StartsWith("notes.txt: "));
}

TEST(ParseRawMesh, EmptyFileIsEmpty) {
  Result<RawMesh> r = parseRawMesh("", "nothing", std::nullopt, {}, {});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kEmpty);
}

TEST(ParseRawMesh, FileSizeLimit) {
  LoadOptions options;
  options.max_file_bytes = 4;
  Result<RawMesh> r = parseRawMesh("v 0 0 0\n", "big.obj", std::nullopt, {}, options);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kLimitExceeded);
}

TEST(ReadRawMesh, MissingFileIsIoError) {
  Result<RawMesh> r = readRawMesh("/nonexistent/dir/model.obj");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kIoError);
  EXPECT_THAT(r.error().message, testing::HasSubstr("/nonexistent/dir/model.obj"));
}

TEST(ReadRawMesh, DirectoryIsIoError) {
  Result<RawMesh> r = readRawMesh(COAB_TEST_DATA_DIR);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kIoError);
  EXPECT_THAT(r.error().message, testing::HasSubstr("not a regular file"));
}

}  // namespace
}  // namespace coab::mesh
