// privauctiond's command line (CLI11).
//
//   privauctiond [--config FILE] [--check] [--version] [--help]
//
// ParseDaemonArgs never throws and never exits: --help, --version and usage errors come back
// as DaemonArgsExit with the text to print and the exit code (0, or 2 for a usage error with
// its reason). What --check checks is setup_check.h.
#pragma once

#include <string>
#include <variant>

namespace privauctiond {

// The project version this daemon was built from (CMake's PROJECT_VERSION).
const char* PrivauctiondVersion();

inline constexpr const char* kDefaultConfigPath = "/etc/privauctiond/privauctiond.conf";

struct DaemonArgs {
  std::string config_path = kDefaultConfigPath;
  bool check = false;  // validate config, certificate, key and CA, then exit 0 or 78
};

struct DaemonArgsExit {
  int code = 0;        // 0 (--help, --version) or 2 (usage error)
  std::string out;     // for stdout
  std::string err;     // for stderr
};

// `version` is what --version prints after "privauctiond ".
std::variant<DaemonArgs, DaemonArgsExit> ParseDaemonArgs(int argc, const char* const* argv,
                                                         const std::string& version);

}  // namespace privauctiond
