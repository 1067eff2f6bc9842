// Tests of bounded reading and atomic writing (engine/core/src/file_io.cpp).
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "coab/core/file_io.h"

namespace coab {
namespace {

namespace fs = std::filesystem;

class FileIoTest : public testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("coab_file_io_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(FileIoTest, RoundTrip) {
  const fs::path p = dir_ / "a.bin";
  const std::string bytes("abc\0def", 7);  // embedded NUL: binary-safe
  ASSERT_TRUE(writeFileAtomic(p, bytes).ok());
  Result<std::string> back = readFile(p);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back.value(), bytes);
}

TEST_F(FileIoTest, SizeLimitIsCheckedBeforeReading) {
  const fs::path p = dir_ / "big.bin";
  ASSERT_TRUE(writeFileAtomic(p, std::string(100, 'x')).ok());
  Result<std::string> r = readFile(p, 99);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kLimitExceeded);
  EXPECT_THAT(r.error().message, testing::HasSubstr("100 bytes"));
  EXPECT_TRUE(readFile(p, 100).ok());  // the bound is inclusive
}

TEST_F(FileIoTest, AtomicWriteLeavesNoTemporaryAndReplaces) {
  const fs::path p = dir_ / "out.txt";
  ASSERT_TRUE(writeFileAtomic(p, "first").ok());
  ASSERT_TRUE(writeFileAtomic(p, "second").ok());
  EXPECT_EQ(readFile(p).value(), "second");
  int entries = 0;
  for (const auto& e : fs::directory_iterator(dir_)) {
    (void)e;
    ++entries;
  }
  EXPECT_EQ(entries, 1);  // only out.txt: the temporary was renamed away
}

TEST_F(FileIoTest, FailedWriteKeepsTheOldFile) {
  // Writing into a folder that does not exist fails before anything is renamed.
  const Status s = writeFileAtomic(dir_ / "missing" / "x.txt", "data");
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::kIoError);
  // A target that is a folder cannot be replaced by rename: the write fails and the folder stays.
  fs::create_directories(dir_ / "folder");
  EXPECT_FALSE(writeFileAtomic(dir_ / "folder", "data").ok());
  EXPECT_TRUE(fs::is_directory(dir_ / "folder"));
  int entries = 0;
  for (const auto& e : fs::directory_iterator(dir_)) {
    (void)e;
    ++entries;
  }
  EXPECT_EQ(entries, 1);  // no temporary left behind
}

TEST(LowerExtension, Cases) {
  EXPECT_EQ(lowerExtension("a/b/Chair.OBJ"), "obj");
  EXPECT_EQ(lowerExtension("noext"), "");
  EXPECT_EQ(lowerExtension("x.tar.GZ"), "gz");
}

TEST(ResultType, CarriesValueOrError) {
  Result<int> good(3);
  ASSERT_TRUE(good.ok());
  EXPECT_EQ(*good, 3);
  Result<int> bad(makeError(ErrorCode::kParseError, "line 3: bad"));
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().withContext("f.obj").message, "f.obj: line 3: bad");
  EXPECT_STREQ(errorCodeName(ErrorCode::kGpuUnavailable), "gpu unavailable");
}

}  // namespace
}  // namespace coab
