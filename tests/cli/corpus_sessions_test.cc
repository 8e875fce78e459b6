// The committed corpus sessions (tests/data/sessions/corpus-*: images lscal did not render, from
// the independent image-formation path of lscal/calib/simulate/corpus.h, with their truth.json)
// calibrate with `lscal calibrate` as a user runs it: every clean view is kept, the result is
// within four of its own standard deviations of the truth (f, v0, distortion, line_from_frame),
// and the noise it reports is the noise the detections actually have. `lscal corpus --small`
// regenerates them (docs/method.md, "Images lscal did not render").
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "lscal/calib/session/session.h"
#include "cli/cli_support.h"
#include "support/session_support.h"

namespace lscal {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

using testing::kSessions;

using testing::run_lscal;

std::vector<std::string> corpus_sessions() {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(kSessions, ec))
    if (fs::exists(e.path() / "truth.json")) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

class CorpusSession : public ::testing::TestWithParam<std::string> {};

TEST_P(CorpusSession, CalibratesToItsTruthWithinItsStatedUncertainty) {
  testing::TempDir tmp;
  const fs::path dir = tmp.path() / GetParam();
  fs::copy(kSessions / GetParam(), dir, fs::copy_options::recursive);
  fs::remove_all(dir / "cache");
  const json truth = json::parse(testing::read_file(dir / "truth.json"));
  const int rc = run_lscal("calibrate " + dir.string(), tmp.path() / "log");
  const std::string log = testing::read_file(tmp.path() / "log");
  ASSERT_TRUE(rc == 0 || rc == 3) << log;  // 3: a quality check failed (six small poses); the result is written
  const json r = json::parse(testing::read_file(dir / "result.json"));

  // Every corpus view is clean: none is rejected; a pose with a hidden marker is used.
  EXPECT_TRUE(r.at("rejected_views").empty()) << r.at("rejected_views").dump(1);
  EXPECT_EQ(r.at("accepted_views").size(), truth.at("poses").size());
  // A marker hidden by the hand is named, in the pose's geometry and in a warning.
  for (const auto& pose : truth.at("poses")) {
    const auto g = std::find_if(r.at("pose_geometry").begin(), r.at("pose_geometry").end(),
                                [&](const json& x) { return x.at("id") == pose.at("id"); });
    ASSERT_NE(g, r.at("pose_geometry").end()) << pose.at("id");
    EXPECT_EQ(g->at("missing_markers"), pose.at("hidden_markers")) << pose.at("id");
    if (pose.at("hidden_markers").empty()) continue;
    const std::string named = "marker " + std::to_string(pose.at("hidden_markers")[0].get<int>()) + " not found";
    EXPECT_TRUE(std::any_of(r.at("warnings").begin(), r.at("warnings").end(),
                            [&](const json& w) { return w.get<std::string>().find(named) != std::string::npos; }))
        << r.at("warnings").dump(1);
  }

  // The truth, within 4 sigma of the result's own uncertainty.
  const json& lc = truth.at("line_camera");
  std::map<std::string, double> t = {{"f", lc.at("f")}, {"v0", lc.at("v0")}};
  for (int i = 0; i < 4; ++i) t["k" + std::to_string(i)] = lc.at("k")[i];
  for (int i = 0; i < 3; ++i) {
    t["r" + std::to_string(i + 1)] = lc.at("line_from_frame").at("rotation_vector")[i];
    t["t" + std::to_string(i + 1)] = lc.at("line_from_frame").at("translation")[i];
  }
  int checked = 0;
  for (const auto& p : r.at("uncertainty").at("parameters")) {
    const std::string name = p.at("name");
    ASSERT_TRUE(t.count(name)) << name;
    const double z = (p.at("value").get<double>() - t[name]) / p.at("stddev").get<double>();
    EXPECT_LT(std::abs(z), 4.0) << name << " = " << p.at("value") << " +- " << p.at("stddev") << ", truth " << t[name];
    ++checked;
  }
  EXPECT_GE(checked, 8);

  // The reported noise per group is what the detections have (truth.json holds the exact values):
  // the estimated sigma is within a factor 2 of the actual error RMS, whatever the stated one.
  std::map<std::string, std::pair<double, int>> err;
  for (const auto& pose : truth.at("poses")) {
    const json c = json::parse(testing::read_file(dir / "cache" / (pose.at("id").get<std::string>() + ".detections.json")));
    for (const auto& e : c.at("edges"))
      for (const auto& te : pose.at("edges"))
        if (te.at("line") == e.at("line")) err["edges"].first += std::pow(e.at("v").get<double>() - te.at("v").get<double>(), 2), ++err["edges"].second;
    for (const auto& m : c.at("markers"))
      for (const auto& tm : pose.at("markers"))
        if (tm.at("id") == m.at("id"))
          for (int a = 0; a < 2; ++a)
            err["markers"].first += std::pow(m.at("pixel")[a].get<double>() - tm.at("pixel")[a].get<double>(), 2), ++err["markers"].second;
  }
  ASSERT_TRUE(r.contains("noise_groups")) << log;
  for (const auto& g : r.at("noise_groups")) {
    const auto& [ss, n] = err[g.at("name").get<std::string>()];
    ASSERT_GT(n, 0);
    const double actual = std::sqrt(ss / n), estimated = g.at("estimated_sigma_px");
    EXPECT_GT(estimated, 0.5 * actual) << g.dump();
    EXPECT_LT(estimated, 2.0 * actual) << g.dump();
  }
}

INSTANTIATE_TEST_SUITE_P(Committed, CorpusSession, ::testing::ValuesIn(corpus_sessions()));

TEST(CorpusSessions, EveryKindIsCommittedAndSmall) {
  const auto names = corpus_sessions();
  for (const char* kind : {"exact", "blur-after", "supersampled", "defocus", "rotated", "bits12", "hidden-marker"})
    EXPECT_NE(std::find(names.begin(), names.end(), std::string("corpus-") + kind), names.end()) << kind;
  uintmax_t total = 0;
  for (const auto& n : names) {
    for (const auto& e : fs::recursive_directory_iterator(kSessions / n))
      if (e.is_regular_file()) total += e.file_size();
    auto s = load_session(kSessions / n);
    EXPECT_TRUE(s) << n << ": " << s.error().message;
  }
  EXPECT_LT(total, 5u << 20);  // seven sessions of six small poses (the 12-bit one holds 16-bit PNGs of noise)
}

}  // namespace
}  // namespace lscal
