// Where scripts/fetch_data.sh keeps the development collections, for tests that run on them.
//
// Cache: $COAB_DATA_DIR, else $XDG_CACHE_HOME/coabstract/data, else $HOME/.cache/coabstract/data
// (the same rule as fetch_data.sh). A test whose file is missing skips, unless COAB_REQUIRE_DATA=1
// (CI, which has fetched the data), which turns that into a failure.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <string>

namespace coab::testing {

// The cache folder by the rule above; empty when no variable names one.
inline std::filesystem::path devDataDir() {
  if (const char* dir = std::getenv("COAB_DATA_DIR"); dir && *dir) return dir;
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg) {
    return std::filesystem::path(xdg) / "coabstract" / "data";
  }
  if (const char* home = std::getenv("HOME"); home && *home) {
    return std::filesystem::path(home) / ".cache" / "coabstract" / "data";
  }
  return {};
}

// COAB_REQUIRE_DATA=1: a missing file is a failure, not a skip.
inline bool devDataRequired() {
  const char* value = std::getenv("COAB_REQUIRE_DATA");
  return value && std::string(value) == "1";
}

}  // namespace coab::testing

// In a GoogleTest body: skips the test unless `path` is a file of the cache, or fails it when
// COAB_REQUIRE_DATA=1.
#define COAB_SKIP_UNLESS_DEV_FILE(path)                                                 \
  do {                                                                                  \
    if (!std::filesystem::is_regular_file(path)) {                                      \
      if (::coab::testing::devDataRequired())                                           \
        FAIL() << (path) << " is missing: run scripts/fetch_data.sh";                   \
      GTEST_SKIP() << (path) << " is not in the data cache: run scripts/fetch_data.sh"; \
    }                                                                                   \
  } while (0)
