// How the CLI tests run the `lscal` they were built with (LSCAL_CLI_PATH, tests/CMakeLists.txt).
#pragma once

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <utility>

#include "support/test_support.h"

#ifndef LSCAL_CLI_PATH
#error "LSCAL_CLI_PATH must name the lscal executable"
#endif
#ifndef LSCAL_SOURCE_DIR
#error "LSCAL_SOURCE_DIR must name the source tree"
#endif

namespace lscal::testing {

// The sessions committed under tests/data/sessions/.
inline const std::filesystem::path kSessions = std::filesystem::path(LSCAL_SOURCE_DIR) / "tests" / "data" / "sessions";

// lscal's exit status (-1 if it did not exit) and everything it printed, stderr merged.
inline std::pair<int, std::string> run_lscal(const std::string& arguments) {
  return run_command(std::string(LSCAL_CLI_PATH) + " " + arguments);
}

// The same with the output written to `log`, which the test reads or shows on failure.
inline int run_lscal(const std::string& arguments, const std::filesystem::path& log) {
  const int status = std::system((std::string(LSCAL_CLI_PATH) + " " + arguments + " > " + log.string() + " 2>&1").c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace lscal::testing
