// The committed replay sessions (tests/data/sessions/, rendered by the project's renderer, see
// tests/support/replay_sessions.cc) calibrate with `lscal calibrate` within the tolerances of their
// expected.yaml, and the deliberately bad pose is rejected and named in result.json, result.yaml
// and report.html. A session written by hand from docs/session-format.md with the same images
// calibrates too.
#include <sys/wait.h>

#include <cstdlib>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

#include "lscal/calib/session/session.h"
#include "cli/cli_support.h"
#include "support/session_support.h"

namespace lscal {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

using testing::kSessions;

using testing::run_lscal;

class Replay : public ::testing::TestWithParam<std::string> {};

TEST_P(Replay, CalibratesWithinTolerance) {
  testing::TempDir tmp;
  const fs::path dir = tmp.path() / GetParam();
  fs::copy(kSessions / GetParam(), dir, fs::copy_options::recursive);
  fs::remove_all(dir / "cache");
  const YAML::Node expected = YAML::LoadFile((dir / "expected.yaml").string());
  const int rc = run_lscal("calibrate " + dir.string(), tmp.path() / "log");
  const std::string log = testing::read_file(tmp.path() / "log");
  ASSERT_EQ(rc, 0) << log;
  EXPECT_NE(log.find("measured"), std::string::npos);
  const json r = json::parse(testing::read_file(dir / "result.json"));
  const double f = r.at("line_camera").at("f").get<double>(), v0 = r.at("line_camera").at("v0").get<double>();
  EXPECT_NEAR(f, expected["truth"]["f_px"].as<double>(), expected["tolerance"]["f_px"].as<double>()) << log;
  EXPECT_NEAR(v0, expected["truth"]["v0_px"].as<double>(), expected["tolerance"]["v0_px"].as<double>()) << log;
  const auto t_true = expected["truth"]["line_from_frame_translation_m"].as<std::vector<double>>();
  const auto r_true = expected["truth"]["line_from_frame_rotation_vector_rad"].as<std::vector<double>>();
  const json& lff = r.at("line_camera").at("line_from_frame");
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(lff.at("translation")[i].get<double>(), t_true[static_cast<size_t>(i)], expected["tolerance"]["translation_m"].as<double>());
    EXPECT_NEAR(lff.at("rotation_vector")[i].get<double>(), r_true[static_cast<size_t>(i)], expected["tolerance"]["rotation_rad"].as<double>());
  }
  // Exactly the bad poses are rejected, and named everywhere a person looks.
  std::vector<std::string> rejected;
  for (const auto& v : r.at("rejected_views")) rejected.push_back(v.at("id").get<std::string>());
  const auto bad = expected["bad_poses"].as<std::vector<std::string>>();
  EXPECT_EQ(rejected, bad) << log;
  const std::string report = testing::read_file(dir / "report.html");
  const std::string yaml = testing::read_file(dir / "result.yaml");
  for (const auto& id : bad) {
    EXPECT_NE(report.find(id + " (rejected)"), std::string::npos);
    EXPECT_NE(yaml.find("id: " + id), std::string::npos);
    EXPECT_NE(log.find("rejected " + id), std::string::npos) << log;
  }
  // A second run uses the cache.
  ASSERT_EQ(run_lscal("calibrate " + dir.string() + " --estimator mle --alpha 1e-3", tmp.path() / "log2"), 0);
  EXPECT_NE(testing::read_file(tmp.path() / "log2").find("0 measured"), std::string::npos);
}

std::vector<std::string> committed_sessions() {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(kSessions, ec))
    if (fs::exists(e.path() / "expected.yaml")) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

INSTANTIATE_TEST_SUITE_P(Sessions, Replay, ::testing::ValuesIn(committed_sessions()));

TEST(Replay, SessionsAreCommittedAndSmall) {
  const auto names = committed_sessions();
  ASSERT_GE(names.size(), 3u);
  for (const auto& n : names) {
    uintmax_t bytes = 0;
    for (const auto& e : fs::recursive_directory_iterator(kSessions / n))
      if (e.is_regular_file()) bytes += e.file_size();
    EXPECT_LT(bytes, 1u << 20) << n;
    auto s = load_session(kSessions / n);
    EXPECT_TRUE(s) << n << ": " << s.error().message;
  }
}

// A third-party recorder following docs/session-format.md only: its own file names, its own JSON.
TEST(Replay, HandWrittenSessionCalibrates) {
  const fs::path src = kSessions / "tilts-8bit";
  auto original = load_session(src);
  ASSERT_TRUE(original) << original.error().message;
  testing::TempDir tmp;
  const fs::path dir = tmp.path() / "handwritten";
  fs::create_directories(dir / "img");
  fs::copy_file(src / "rig.yaml", dir / "my-rig.yaml");
  fs::copy_file(src / "pattern.yaml", dir / "my-pattern.yaml");
  std::ofstream(dir / "session.json") << R"({"format": "lscal-session", "format_version": 1, "software_version": "acme 1",
 "rig_id": "replay-rig", "created_utc": "2026-12-13T10:00:00Z", "rig_file": "my-rig.yaml",
 "pattern_file": "my-pattern.yaml", "journal_file": "poses.jsonl"})";
  std::ofstream journal(dir / "poses.jsonl");
  int seq = 100;
  for (const auto& p : original->poses) {
    fs::copy_file(src / p.frame_image, dir / "img" / (p.id + "_F.png"));
    fs::copy_file(src / p.line_image, dir / "img" / (p.id + "_L.png"));
    journal << R"({"pose_id": ")" << p.id << R"(", "trigger_sequence": )" << seq++ << R"(, "frame_image": "img/)" << p.id
            << R"(_F.png", "line_image": "img/)" << p.id << "_L.png\"}\n";
  }
  journal.close();
  const int rc = run_lscal("calibrate " + dir.string(), tmp.path() / "log");
  ASSERT_EQ(rc, 0) << testing::read_file(tmp.path() / "log");
  const json r = json::parse(testing::read_file(dir / "result.json"));
  EXPECT_NEAR(r.at("line_camera").at("f").get<double>(), 5000.0, 25.0);
}

}  // namespace
}  // namespace lscal
