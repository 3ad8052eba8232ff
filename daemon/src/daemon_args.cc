// privauctiond's command line (daemon_args.h). CLI11 is an adapter edge: its exceptions end
// here.
#include "privauctiond/daemon_args.h"

#include <CLI/CLI.hpp>

namespace privauctiond {

const char* PrivauctiondVersion() { return PRIVAUCTIOND_VERSION; }

std::variant<DaemonArgs, DaemonArgsExit> ParseDaemonArgs(int argc, const char* const* argv,
                                                         const std::string& version) {
  DaemonArgs args;
  bool show_version = false;
  CLI::App app("privauctiond: the privacy-preserving task auction daemon of one robot or helper",
               "privauctiond");
  app.add_option("-c,--config", args.config_path, "configuration file (TOML)")
      ->capture_default_str();
  app.add_flag("--check", args.check,
               "validate the configuration, certificate, key and CA, print the problems, exit "
               "0 (all well) or 78 (EX_CONFIG)");
  app.add_flag("--version", show_version, "print the version and exit");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    return DaemonArgsExit{0, app.help(), ""};
  } catch (const CLI::CallForAllHelp&) {
    return DaemonArgsExit{0, app.help("", CLI::AppFormatMode::All), ""};
  } catch (const CLI::ParseError& e) {
    return DaemonArgsExit{2, "", std::string("privauctiond: ") + e.what() +
                                     "\nRun with --help for more information.\n"};
  }
  if (show_version) return DaemonArgsExit{0, "privauctiond " + version + "\n", ""};
  return args;
}

}  // namespace privauctiond
