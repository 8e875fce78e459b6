// A session written by hand from docs/session-format.md alone (plain file writes, no SessionWriter)
// loads, with every documented field read as written.
#include <fstream>
#include <random>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

#include "lscal/calib/estimate/calibrate.h"
#include "lscal/calib/session/result_io.h"
#include "lscal/calib/session/session.h"
#include "support/session_support.h"

namespace lscal {
namespace {

namespace fs = std::filesystem;

// What a third-party recorder would write: text files and PNGs, nothing from lscal.
void write_session_from_the_document(const fs::path& dir) {
  fs::create_directories(dir / "images");
  std::ofstream(dir / "session.json") << R"({
  "format": "lscal-session",
  "format_version": 1,
  "software_version": "acme-recorder 2.3",
  "rig_id": "acme-line-1",
  "created_utc": "2026-12-13T09:15:00Z",
  "rig_file": "rig.yaml",
  "pattern_file": "target.yaml",
  "journal_file": "journal.jsonl",
  "capture": {"line_width_px": 256, "lines_per_capture": 3, "line_rate_hz": 5000, "bit_depth": 16,
              "frame_width_px": 64, "frame_height_px": 48, "trigger": "external"},
  "some_future_field": {"ignored": true}
})";
  std::ofstream(dir / "rig.yaml") << R"(format: lscal-rig
format_version: 1
rig_id: acme-line-1
frame_camera:
  model: opencv
  image_width_px: 64
  image_height_px: 48
  fx_px: 80
  fy_px: 80
  cx_px: 31.5
  cy_px: 23.5
  distortion: {k1: -0.1, k2: 0.01, p1: 0, p2: 0, k3: 0}
line_camera:
  sensor_pixels: 256
  nominal: {f_px: 600, v0_px: 128}
)";
  std::ofstream(dir / "target.yaml") << R"(name: acme-target
units: metre
triangles: {width: 0.24, height: 0.06, count: 3}
markers:
  size: 0.02
  centres:
    - {id: 0, x: -0.03, y: -0.03}
    - {id: 1, x: 0.27, y: -0.03}
    - {id: 2, x: -0.03, y: 0.09}
    - {id: 3, x: 0.27, y: 0.09}
    - {id: 4, x: -0.03, y: 0.21}
    - {id: 5, x: 0.27, y: 0.21}
)";
  std::ofstream journal(dir / "journal.jsonl");
  for (int i = 0; i < 3; ++i) {
    const std::string id = "shot_" + std::to_string(i);
    cv::imwrite((dir / "images" / (id + "-frame.png")).string(), cv::Mat(48, 64, CV_16UC1, cv::Scalar(1000 * (i + 1))));
    cv::imwrite((dir / "images" / (id + "-line.png")).string(), cv::Mat(3, 256, CV_16UC1, cv::Scalar(20000)));
    journal << R"({"pose_id": ")" << id << R"(", "trigger_sequence": )" << 40 + i << R"(, "frame_image": "images/)" << id
            << R"(-frame.png", "line_image": "images/)" << id << R"(-line.png", "timestamps_ns": {"trigger": )" << 5000 + i
            << R"(, "line_buffer": 6000, "frame_buffer": 7000}, "sync_skew_us": -2.5, "exposure_us": {"line": 30, "frame": 1500},)"
            << R"( "camera_ids": {"line": "L", "frame": "F"}})" << "\n";
  }
}

TEST(SessionDocument, HandWrittenSessionLoads) {
  testing::TempDir tmp;
  write_session_from_the_document(tmp.path() / "s");
  auto s = load_session(tmp.path() / "s");
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_EQ(s->manifest.software_version, "acme-recorder 2.3");
  EXPECT_EQ(s->manifest.capture.bit_depth, 16);
  EXPECT_EQ(s->manifest.capture.lines_per_capture, 3);
  EXPECT_EQ(s->rig.frame_camera.params[FrameCamera::kK1], -0.1);
  EXPECT_EQ(s->pattern.name, "acme-target");
  ASSERT_EQ(s->poses.size(), 3u);
  EXPECT_EQ(s->poses[2].id, "shot_2");
  EXPECT_EQ(s->poses[2].trigger_sequence, 42u);
  EXPECT_EQ(s->poses[2].trigger_ns, 5002);
  EXPECT_EQ(s->poses[1].sync_skew_us, -2.5);
  EXPECT_EQ(s->poses[0].frame_exposure_us, 1500);
  EXPECT_EQ(s->poses[0].frame_camera_id, "F");
  auto frame = read_pose_image(*s, s->poses[1], PoseImage::kFrame);
  ASSERT_TRUE(frame);
  EXPECT_EQ(frame->at<uint16_t>(5, 5), 2000);
  // The library's writer can append to it.
  auto w = SessionWriter::resume(tmp.path() / "s");
  ASSERT_TRUE(w) << w.error().message;
  PoseRecord p;
  p.id = "shot_3";
  ASSERT_TRUE(w->add_pose(p, cv::Mat(48, 64, CV_16UC1, cv::Scalar(7)), cv::Mat(3, 256, CV_16UC1, cv::Scalar(7))));
  EXPECT_EQ(load_session(tmp.path() / "s")->poses.size(), 4u);
}

// The manifest and journal that lscal writes satisfy docs/session-format.schema.json (checked with
// Python's jsonschema when it is installed).
TEST(SessionDocument, WrittenFilesSatisfyTheJsonSchema) {
  if (std::system("python3 -c 'import jsonschema' > /dev/null 2>&1") != 0)
    GTEST_SKIP() << "python3-jsonschema is not installed (Debian package python3-jsonschema)";
  testing::TempDir tmp;
  const RigFile rig = testing::small_rig();
  auto w = SessionWriter::create(tmp.path() / "s", {}, rig, Pattern::paper_simulation());
  ASSERT_TRUE(w);
  PoseRecord p;
  p.id = "p1";
  ASSERT_TRUE(w->add_pose(p, cv::Mat(48, 64, CV_8UC1, cv::Scalar(1)), cv::Mat(2, 256, CV_8UC1, cv::Scalar(1))));
  ScanDirectory d;  // and a recorded scan: every kind of journal record
  d.sensor_pixels = 256;
  d.clock.line_rate_hz = 1000;
  auto scan = w->begin_scan("s1", d);
  ASSERT_TRUE(scan.has_value()) << scan.error().message;
  ASSERT_TRUE(scan->add_frame(1, cv::Mat(48, 64, CV_8UC1, cv::Scalar(1)), 5));
  ASSERT_TRUE(scan->add_chunk(0, cv::Mat(4, 256, CV_8UC1, cv::Scalar(1)), 1, 4));
  ASSERT_TRUE(scan->add_lost(4, 2, "buffer underrun"));
  ASSERT_TRUE(scan->finish("complete"));
  write_session_from_the_document(tmp.path() / "doc");
  const std::string script = tmp.path() / "check.py";
  std::ofstream(script) << R"(import json, sys, jsonschema
schema = json.load(open(sys.argv[1]))
for d in sys.argv[2:]:
    jsonschema.validate(json.load(open(d + "/session.json")), schema)
    line_schema = dict(schema["$defs"]["journal_line"], **{"$defs": schema["$defs"]})
    for line in open(d + "/journal.jsonl"):
        jsonschema.validate(json.loads(line), line_schema)
scan_schema = dict(schema["$defs"]["scan_json"], **{"$defs": schema["$defs"]})
scan_line_schema = dict(schema["$defs"]["scan_journal_line"], **{"$defs": schema["$defs"]})
scan = sys.argv[2] + "/scans/s1"
jsonschema.validate(json.load(open(scan + "/scan.json")), scan_schema)
kinds = set()
for line in open(scan + "/journal.jsonl"):
    jsonschema.validate(json.loads(line), scan_line_schema)
    kinds |= set(json.loads(line))
if kinds != {"chunk", "trigger", "lost", "end"}:
    sys.exit("not every record kind: %s" % kinds)
bad = json.load(open(sys.argv[2] + "/session.json"))
bad["rig_file"] = "../x.yaml"
try:
    jsonschema.validate(bad, schema)
    sys.exit("schema accepted a path traversal")
except jsonschema.ValidationError:
    pass
)";
  const std::string cmd = "python3 " + script + " " + LSCAL_SOURCE_DIR "/docs/session-format.schema.json " +
                          (tmp.path() / "s").string() + " " + (tmp.path() / "doc").string() + " > " +
                          (tmp.path() / "out.txt").string() + " 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << testing::read_file(tmp.path() / "out.txt");
}

// YAML as JSON: quoted scalars stay strings, plain ones that read as numbers become numbers.
nlohmann::json yaml_as_json(const YAML::Node& n) {
  if (n.IsMap()) {
    nlohmann::json j = nlohmann::json::object();
    for (const auto& kv : n) j[kv.first.Scalar()] = yaml_as_json(kv.second);
    return j;
  }
  if (n.IsSequence()) {
    nlohmann::json j = nlohmann::json::array();
    for (const auto& e : n) j.push_back(yaml_as_json(e));
    return j;
  }
  double d = 0;
  if (n.Tag() != "!" && YAML::convert<double>::decode(n, d)) return d;
  return n.Scalar();
}

// The covariance lscal writes into a rig file satisfies the schema's $defs/rig_covariance.
TEST(SessionDocument, RigFileCovarianceSatisfiesTheJsonSchema) {
  if (std::system("python3 -c 'import jsonschema' > /dev/null 2>&1") != 0)
    GTEST_SKIP() << "python3-jsonschema is not installed (Debian package python3-jsonschema)";
  testing::TempDir tmp;
  const SimulatedRig sim = paper_rig();
  CalibrationOptions o;
  o.select_distortion = false;
  o.mle.distortion = sim.line_camera.intrinsics.distortion;
  std::mt19937_64 rng(3);
  auto input = simulate_observations(sim, paper_poses(sim.pattern, {1, 2, 3, 4, 5, 6}), {0.1, 0.05, 1e-4}, &rng);
  ASSERT_TRUE(input);
  auto r = calibrate(*input, o);
  ASSERT_TRUE(r) << r.error().message;
  SessionResult result;
  result.calibration.result = *r;
  RigFile rig = testing::rig_file_of(sim, "paper-rig");
  rig.calibration = rig_calibration_of(result);
  ASSERT_TRUE(rig.calibration->covariance.valid);
  const YAML::Node cov = YAML::Load(rig_to_yaml(rig))["calibration"]["covariance"];
  std::ofstream(tmp.path() / "cov.json") << yaml_as_json(cov).dump();
  const std::string script = tmp.path() / "check.py";
  std::ofstream(script) << R"(import json, sys, jsonschema
schema = json.load(open(sys.argv[1]))
s = dict(schema["$defs"]["rig_covariance"], **{"$defs": schema["$defs"]})
c = json.load(open(sys.argv[2]))
jsonschema.validate(c, s)
assert c["matrix"]["rows"] == len(c["parameters"]) == len(c["units"]), c
c["parameters"][0] = "focal"
if jsonschema.Draft202012Validator(s).is_valid(c):
    sys.exit("schema accepted an unknown parameter name")
)";
  const std::string cmd = "python3 " + script + " " + LSCAL_SOURCE_DIR "/docs/session-format.schema.json " +
                          (tmp.path() / "cov.json").string() + " > " + (tmp.path() / "out.txt").string() + " 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << testing::read_file(tmp.path() / "out.txt");
}

}  // namespace
}  // namespace lscal
