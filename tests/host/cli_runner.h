// Runs the coabstract program built with the tests (COAB_CLI_PATH) and captures what it prints,
// for the end-to-end CLI tests.
#pragma once

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace coab::testing {

struct CliRun {
  int exit_code = -1;  // -1 when the program could not be started or did not exit normally
  std::string output;  // stdout, and stderr too when merged
  // The last non-empty line of the output (where --json puts its object).
  std::string lastLine() const {
    std::string s = output;
    while (!s.empty() && s.back() == '\n')
      s.pop_back();
    const std::size_t nl = s.rfind('\n');
    return nl == std::string::npos ? s : s.substr(nl + 1);
  }
};

// Runs the program with `args` (shell syntax), optionally after environment assignments `env`;
// stderr is merged into the output or discarded.
inline CliRun runCli(const std::string& args, bool merge_stderr = true,
                     const std::string& env = "") {
  const std::string cmd =
      env + " '" + COAB_CLI_PATH + "' " + args + (merge_stderr ? " 2>&1" : " 2>/dev/null");
  CliRun run;
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) return run;
  std::array<char, 4096> buf;
  std::size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), pipe)) > 0)
    run.output.append(buf.data(), n);
  const int status = pclose(pipe);
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return run;
}

// The whole content of a file ("" when it cannot be read).
inline std::string readAll(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// A fresh, empty folder <temp>/<prefix><name>.
inline std::filesystem::path freshTempDir(const std::string& prefix, const std::string& name) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / (prefix + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace coab::testing
