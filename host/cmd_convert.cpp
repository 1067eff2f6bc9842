// `coabstract convert IN -o OUT`: converts a spectrum (.coab) or a scene (.coabscene) between
// the binary and the JSON encodings (docs/FORMAT.md).
//
// The input's kind and encoding come from its extension (.coab, .coabscene: binary; .json and
// others: read from the content); the output encoding from OUT's extension: .coab / .coabscene
// write binary, .json writes JSON. Conversion is exact both ways (float32 numbers are written as
// the shortest decimal that reads back the same), so a round trip reproduces the original bytes.
// Converting to the same encoding rewrites the file canonically. Exit codes: 0 ok, 1 the input
// cannot be read or is invalid (the message names it), 2 usage (an output extension that does not
// fit the input's kind).
#include <cstdio>
#include <memory>
#include <string>

#include "coab/core/file_io.h"
#include "coab/implicit/spectrum_file.h"
#include "commands.h"

namespace coab::host {

namespace {

struct ConvertOptions {
  std::string input;
  std::string output;
};

int runConvert(const ConvertOptions& o) {
  using namespace coab::implicit;
  const std::string ext = lowerExtension(o.output);
  Result<std::string> bytes = readFile(o.input, kMaxImplicitFileBytes);
  if (!bytes.ok()) {
    std::fprintf(stderr, "coabstract: %s\n", bytes.error().message.c_str());
    return kExitBadInput;
  }
  const std::string in_ext = lowerExtension(o.input);
  std::uint16_t kind = in_ext == "coab"        ? kKindSpectrum
                       : in_ext == "coabscene" ? kKindScene
                                               : detectKind(*bytes);
  if (kind == 0) {
    // Decode as a spectrum for the detailed reason (bad magic, JSON syntax, wrong format name).
    Result<Spectrum> s = decodeSpectrum(*bytes);
    std::fprintf(stderr, "coabstract: %s: %s\n", o.input.c_str(),
                 s.ok() ? "neither a spectrum nor a scene" : s.error().message.c_str());
    return kExitBadInput;
  }
  const bool scene = kind == kKindScene;
  const char* binary_ext = scene ? "coabscene" : "coab";
  Encoding encoding;
  if (ext == "json") {
    encoding = Encoding::kJson;
  } else if (ext == binary_ext) {
    encoding = Encoding::kBinary;
  } else {
    std::fprintf(stderr, "coabstract: %s: the output of a %s must end in .%s or .json\n",
                 o.output.c_str(), scene ? "scene" : "spectrum", binary_ext);
    return kExitUsage;
  }
  Status written = Status::Ok();
  if (scene) {
    Result<Scene> s = in_ext == "coabscene" ? decodeSceneBinary(*bytes) : decodeScene(*bytes);
    if (!s.ok()) {
      std::fprintf(stderr, "coabstract: %s: %s\n", o.input.c_str(), s.error().message.c_str());
      return kExitBadInput;
    }
    written = writeScene(o.output, *s, encoding);
  } else {
    Result<Spectrum> s = in_ext == "coab" ? decodeSpectrumBinary(*bytes) : decodeSpectrum(*bytes);
    if (!s.ok()) {
      std::fprintf(stderr, "coabstract: %s: %s\n", o.input.c_str(), s.error().message.c_str());
      return kExitBadInput;
    }
    written = writeSpectrum(o.output, *s, encoding);
  }
  if (!written.ok()) {
    std::fprintf(stderr, "coabstract: %s\n", written.error().message.c_str());
    return kExitBadInput;
  }
  return kExitOk;
}

}  // namespace

void addConvertCommand(CLI::App& app, Action& run) {
  auto options = std::make_shared<ConvertOptions>();
  CLI::App* cmd = app.add_subcommand(
      "convert", "Convert a spectrum (.coab) or scene (.coabscene) between binary and JSON");
  cmd->add_option("input", options->input, "Input file (.coab, .coabscene or .json)")->required();
  cmd->add_option("-o,--output", options->output,
                  "Output file: .coab / .coabscene (binary) or .json")
      ->required();
  cmd->callback([options, &run] { run = [options] { return runConvert(*options); }; });
}

}  // namespace coab::host
