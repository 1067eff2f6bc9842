// Bounded file reading and atomic file writing.
//
// Nothing read from disk is trusted: readFile refuses files larger than the caller's bound before
// allocating, and writeFileAtomic writes to a temporary name in the destination folder and renames
// it over the target, so a crash or an error never leaves a half-written output file.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

#include "coab/core/result.h"

namespace coab {

// Default bound on any single input file (2 GiB). Callers may pass a smaller one.
inline constexpr std::uint64_t kDefaultMaxFileBytes = std::uint64_t{2} << 30;

// Reads the whole file into a string. Errors: kIoError (missing, not a regular file, unreadable),
// kLimitExceeded (size over max_bytes). Messages name the path.
Result<std::string> readFile(const std::filesystem::path& path,
                             std::uint64_t max_bytes = kDefaultMaxFileBytes);

// Writes `bytes` to `path` atomically: to "<path>.tmp-<pid>-<n>" beside it, flushed, then renamed.
// On any failure the temporary is removed and `path` is left as it was.
Status writeFileAtomic(const std::filesystem::path& path, std::string_view bytes);

// Lower-case extension without the dot ("OBJ" -> "obj"; "" when none).
std::string lowerExtension(const std::filesystem::path& path);

}  // namespace coab
