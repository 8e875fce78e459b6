// Helpers for the daemon tests: a scratch state directory and a config derived from the shipped
// config/simulated.yaml (so the tests run what the demo and the unit run), with overrides.
#pragma once

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "lscal/acquire/factory.h"

namespace lscal::daemon::testing {

inline std::filesystem::path source_dir() { return LSCAL_SOURCE_DIR; }

class ScratchDir {
 public:
  explicit ScratchDir(const std::string& tag) {
    std::string tmpl = (std::filesystem::temp_directory_path() / ("lscald-" + tag + "-XXXXXX")).string();
    char* made = ::mkdtemp(tmpl.data());
    EXPECT_NE(made, nullptr);
    path_ = tmpl;
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

// The shipped config's line camera is the Aravis backend on Aravis's fake GigE camera: it needs
// Aravis in the build and a private network namespace with only loopback (the integration tests
// re-execute themselves in one: tests/support/netns_main.cc). Without either, the tests run on
// acquire's simulated line camera (the same rendered scene) and say so once.
inline bool fake_gige_camera_usable() {
  const auto backends = acquire::available_backends("line_camera");
  const char* in_netns = std::getenv("LSCAL_IN_NETNS");
  return std::find(backends.begin(), backends.end(), "aravis") != backends.end() && in_netns != nullptr &&
         std::string(in_netns) == "1";
}

// Acquire's simulated line camera (same rendered scene, no network; has the fault plan:
// drop_triggers, late_triggers, fail_triggers).
inline void use_simulated_line_camera(YAML::Node& root) {
  YAML::Node line = root["devices"]["line_camera"];
  line["backend"] = "simulated";
  line.remove("simulated_camera");
  line.remove("watchdog_ms");
}

// Encoder scans: LineStart on Line1 (the input the simulated belt's encoder drives: the shipped
// simulated GigE camera's encoder_line), a line every 2 pulses of 200 um.
inline void use_encoder_scan_clock(YAML::Node& root) {
  root["scan"]["line_clock"] = "encoder";
  root["scan"]["encoder"]["trigger"] = "Line1";
  root["scan"]["encoder"]["divider"] = 2;
  root["scan"]["encoder"]["um_per_tick"] = 200;
}

// Encoder scans on acquire's simulated line camera, its encoder_line driven by the belt.
inline void use_encoder_scans(YAML::Node& root) {
  use_simulated_line_camera(root);
  root["devices"]["line_camera"]["encoder_line"] = "encoder";
  use_encoder_scan_clock(root);
}

inline void use_simulated_line_camera_unless_usable(YAML::Node& root) {
  if (fake_gige_camera_usable()) return;
  static bool said = false;
  if (!said) {
    std::fprintf(stderr, "note: no Aravis in this build or no private network namespace: the line camera is "
                         "acquire's simulated backend instead of Aravis on the fake GigE camera\n");
    said = true;
  }
  use_simulated_line_camera(root);
}

// config/simulated.yaml with the state and runtime directories under `dir`, the pattern path made
// absolute, the line camera as fake_gige_camera_usable() allows, and `edit` applied; written to
// dir/lscald.yaml.
inline std::filesystem::path write_simulated_config(const std::filesystem::path& dir,
                                                    const std::function<void(YAML::Node&)>& edit = {}) {
  YAML::Node root = YAML::LoadFile((source_dir() / "config/simulated.yaml").string());
  use_simulated_line_camera_unless_usable(root);
  root["control"]["socket"] = (dir / "lscald.sock").string();
  root["session_root"] = (dir / "sessions").string();
  root["rig_file"] = (dir / "rig.yaml").string();
  root["pattern_file"] = (source_dir() / "config/patterns/li2016-simulation.yaml").string();
  if (edit) edit(root);
  YAML::Emitter out;
  out << root;
  const auto path = dir / "lscald.yaml";
  std::ofstream(path) << out.c_str() << "\n";
  return path;
}

inline std::string read_text(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace lscal::daemon::testing
