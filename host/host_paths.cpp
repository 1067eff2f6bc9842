// Folders of mesh files and the user's cache folder (commands.h), shared by the commands.
#include <algorithm>
#include <cstdlib>
#include <system_error>

#include "coab/core/file_io.h"
#include "coab/mesh/mesh_io.h"
#include "commands.h"

namespace coab::host {

Result<std::vector<std::filesystem::path>> meshFilesInFolder(const std::filesystem::path& folder) {
  std::vector<std::filesystem::path> found;
  std::error_code ec;
  for (const std::filesystem::directory_entry& e :
       std::filesystem::directory_iterator(folder, ec)) {
    if (e.is_regular_file(ec) && mesh::formatFromName(lowerExtension(e.path()))) {
      found.push_back(e.path());
    }
  }
  if (ec) {
    return makeError(ErrorCode::kIoError,
                     folder.string() + ": cannot list folder: " + ec.message());
  }
  if (found.empty()) {
    return makeError(ErrorCode::kEmpty, folder.string() + ": folder holds no mesh files");
  }
  std::sort(found.begin(), found.end());
  return found;
}

std::filesystem::path userCacheDir() {
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg) {
    return std::filesystem::path(xdg) / "coabstract";
  }
  if (const char* home = std::getenv("HOME"); home && *home) {
    return std::filesystem::path(home) / ".cache" / "coabstract";
  }
  return {};
}

}  // namespace coab::host
