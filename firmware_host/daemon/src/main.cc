// lscald: the rig daemon. Usage: lscald [--config FILE] [--check-config]
// Without --config it runs the embedded default, config/simulated.yaml (installed under
// /etc/lscal/, or found beside the source tree when run from a build directory).
#include <cstring>
#include <filesystem>
#include <iostream>
#include <string>

#include "lscal/daemon/config.h"
#include "lscal/daemon/daemon.h"
#include "lscal/daemon/exit_codes.h"

namespace {

int usage(const char* why) {
  std::cerr << "lscald: " << why << "\nusage: lscald [--config FILE] [--check-config]\n";
  return lscal::daemon::kDaemonBadConfig;
}

std::filesystem::path default_config() {
#ifdef LSCAL_DEFAULT_CONFIG
  if (std::filesystem::exists(LSCAL_DEFAULT_CONFIG)) return LSCAL_DEFAULT_CONFIG;
#endif
#ifdef LSCAL_SOURCE_CONFIG
  return LSCAL_SOURCE_CONFIG;
#else
  return "/etc/lscal/simulated.yaml";
#endif
}

int fail(const lscal::Error& e) {
  std::cerr << "lscald: " << e.message << "\n";
  return lscal::daemon::daemon_exit_code(e);
}

}  // namespace

int main(int argc, char** argv) {
  std::filesystem::path config_path;
  bool check_only = false;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--config") == 0 && i + 1 < argc) config_path = argv[++i];
    else if (std::strcmp(argv[i], "--check-config") == 0) check_only = true;
    else if (std::strcmp(argv[i], "--help") == 0) {
      std::cout << "usage: lscald [--config FILE] [--check-config]\n";
      return 0;
    } else return usage((std::string("unknown argument '") + argv[i] + "'").c_str());
  }
  if (config_path.empty()) config_path = default_config();
  auto config = lscal::daemon::load_daemon_config(config_path);
  if (!config) return fail(config.error());
  if (check_only) {
    std::cout << config_path.string() << ": ok\n";
    return 0;
  }
  // Before any thread exists, so that only the loop's signalfd sees these signals.
  lscal::daemon::block_daemon_signals();
  auto daemon = lscal::daemon::Daemon::create(std::move(*config), lscal::daemon::Notifier::from_environment());
  if (!daemon) return fail(daemon.error());
  lscal::Status s = (*daemon)->run();
  if (!s) return fail(s.error());
  return 0;
}
