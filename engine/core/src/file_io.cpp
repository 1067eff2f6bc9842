#include "coab/core/file_io.h"

#include <unistd.h>

#include <atomic>
#include <cctype>
#include <cstdio>
#include <fstream>
#include <system_error>

namespace coab {

namespace fs = std::filesystem;

Result<std::string> readFile(const fs::path& path, std::uint64_t max_bytes) {
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (ec || !fs::exists(status)) {
    return makeError(ErrorCode::kIoError, path.string() + ": no such file");
  }
  if (!fs::is_regular_file(status)) {
    return makeError(ErrorCode::kIoError, path.string() + ": not a regular file");
  }
  const std::uintmax_t size = fs::file_size(path, ec);
  if (ec)
    return makeError(ErrorCode::kIoError, path.string() + ": cannot read size: " + ec.message());
  if (size > max_bytes) {
    return makeError(ErrorCode::kLimitExceeded,
                     path.string() + ": file is " + std::to_string(size) +
                         " bytes, over the limit of " + std::to_string(max_bytes));
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) return makeError(ErrorCode::kIoError, path.string() + ": cannot open for reading");
  std::string bytes(static_cast<std::size_t>(size), '\0');
  in.read(bytes.data(), static_cast<std::streamsize>(size));
  if (in.gcount() != static_cast<std::streamsize>(size)) {
    return makeError(ErrorCode::kIoError,
                     path.string() + ": short read (file changed while reading?)");
  }
  return bytes;
}

Status writeFileAtomic(const fs::path& path, std::string_view bytes) {
  static std::atomic<unsigned> counter{0};
  fs::path tmp = path;
  tmp += ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
  {
    std::FILE* f = std::fopen(tmp.c_str(), "wb");
    if (!f) return makeError(ErrorCode::kIoError, path.string() + ": cannot open for writing");
    const bool written = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
    const bool flushed = std::fflush(f) == 0 && ::fsync(::fileno(f)) == 0;
    const bool closed = std::fclose(f) == 0;
    if (!written || !flushed || !closed) {
      std::error_code ignored;
      fs::remove(tmp, ignored);
      return makeError(ErrorCode::kIoError, path.string() + ": write failed (disk full?)");
    }
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    return makeError(ErrorCode::kIoError,
                     path.string() + ": cannot rename into place: " + ec.message());
  }
  return Status::Ok();
}

std::string lowerExtension(const fs::path& path) {
  std::string ext = path.extension().string();
  if (!ext.empty() && ext[0] == '.') ext.erase(0, 1);
  for (char& c : ext)
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

}  // namespace coab
