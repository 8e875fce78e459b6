// Helpers for the daemon tests: a scratch state directory and a config derived from the shipped
// config/simulated.yaml (so the tests run what the demo and the unit run), with overrides.
#pragma once

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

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

// config/simulated.yaml with the state and runtime directories under `dir`, the pattern path made
// absolute, and `edit` applied; written to dir/lscald.yaml.
inline std::filesystem::path write_simulated_config(const std::filesystem::path& dir,
                                                    const std::function<void(YAML::Node&)>& edit = {}) {
  YAML::Node root = YAML::LoadFile((source_dir() / "config/simulated.yaml").string());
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
