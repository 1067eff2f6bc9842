// coabstract: the command-line front end of the co-abstraction engine.
#include <cstdio>
#include <exception>
#include <iostream>

#include "commands.h"

int main(int argc, char** argv) {
  CLI::App app{
      "coabstract: co-abstraction of shape collections (Yumer and Kara 2012).\n"
      "Loads mesh collections, builds abstraction spectra and renders implicit scenes."};
  app.set_version_flag("--version", "coabstract 0.1.0");
  app.require_subcommand(1);
  coab::host::Action run;
  coab::host::addInfoCommand(app, run);
  coab::host::addDevicesCommand(app, run);
  coab::host::addConvertCommand(app, run);
  coab::host::addExportCommand(app, run);
  coab::host::addSpectrumCommand(app, run);
  coab::host::addCollectionCommand(app, run);
  coab::host::addRenderCommand(app, run);
  coab::host::addViewCommand(app, run);
  coab::host::addBenchCommand(app, run);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);  // prints the message
    return coab::host::kExitUsage;
  }
  try {
    return run ? run() : coab::host::kExitUsage;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "coabstract: internal error: %s\n", e.what());
    return coab::host::kExitBadInput;
  }
}
