// lscal render: rendered stereo pairs of the paper's rig with their ground truth.
#include <cstdio>
#include <filesystem>
#include <iostream>

#include <nlohmann/json.hpp>

#include "args.h"
#include "commands.h"
#include "exit_codes.h"
#include "lscal/calib/core/file_io.h"
#include "lscal/calib/measure/frame_calibration.h"
#include "lscal/calib/measure/image_io.h"
#include "lscal/calib/simulate/render.h"
#include "lscal/calib/simulate/render_scan.h"
#include "lscal/calib/session/rig_file.h"
#include "lscal/calib/session/serialization.h"
#include "lscal/calib/simulate/simulation.h"

namespace lscal::cli {

namespace {
const char* kRenderHelp = R"(usage: lscal render --out DIR [options]

Renders the paper's simulated rig (frame 1600x1200, fx = fy = 3000; line-scan f = 5000,
2048 px) looking at the pattern in poses M1..Mn (docs/method.md): DIR/frame_NN.png,
DIR/line_NN.png (lines x 2048), DIR/rig.yaml (rig file: frame camera, sensor size), DIR/pattern.yaml
and DIR/truth.json (poses, exact marker pixels, exact edge coordinates).

options:
  --scan             render a scan of a moving target instead (lscal render --scan --help)
  --out DIR          output directory (required)
  --poses N          poses M1..MN, N <= 10 (default 10)
  --pattern FILE     pattern YAML (default: the paper's simulation pattern)
  --lines N          lines per line-scan capture (default 64)
  --blur PX          optical blur sigma (default 1)
  --noise DN         read noise, DN of 255 (default 2)
  --bit-depth B      8, 12 or 16 (default 8); 12-bit data are written into 16-bit PNGs, their
                     significant bits into truth.json (lscal measure --line-bits 12 --frame-bits 12)
  --gradient G       illumination gradient (default 0)
  --vignetting V     corner fall-off (default 0)
  --seed N           noise seed (default 1)
)";
const char* kScanHelp = R"(usage: lscal render --scan --target chessboard|pattern --out DIR [options]

Renders a scan of a target moving at constant velocity past the line-scan camera, and the frame
camera's images at the trigger lines, with exact truth: a scan directory (docs/scan-format.md):
DIR/scan.png (rows = lines), DIR/frames/line_NNNNNN.png, DIR/scan.json (triggers, line clock,
target, truth), DIR/rig.yaml (the rig with its static calibration: the truth) and, for the
pattern, DIR/pattern.yaml.

options:
  --target KIND      chessboard (9 x 6 inner corners) or pattern (lscal's triangle pattern)
  --out DIR          output directory (required)
  --scene NAME       paper: the paper's rig (2048-px line camera, f = 5000, target at 1 m; 20 mm
                     squares or the real pattern), the default; small: an 800-px camera at 0.5 m
                     (10 mm squares), for tests
  --lines N          lines of the scan (default 2400 paper, 600 small)
  --mm-per-line MM   target travel per line (default 0.1 paper, 0.2 small)
  --triggers N       frames, spread evenly over the scan (default 12 paper, 6 small; 0: none)
  --blur PX          optical blur sigma, across and along the track (default 1)
  --noise DN         read noise, DN of 255 (default 2)
  --bit-depth B      8, 12 or 16 (default 16)
  --seed N           noise seed (default 1)
)";

int run_render_scan(const Args& args) {
  const auto out = args.get("out");
  if (!out) return report_error("render", Error(ErrorCode::kInvalidArgument, "--out DIR is required"));
  const auto target_name = args.get("target");
  if (!target_name) return report_error("render", Error(ErrorCode::kInvalidArgument, "--scan needs --target chessboard|pattern"));
  auto kind = parse_scan_target_kind(*target_name);
  if (!kind) return report_error("render", kind.error().with_context("--target"));
  const std::string scene_name = args.get_or("scene", "paper");
  if (scene_name != "paper" && scene_name != "small")
    return report_error("render", Error(ErrorCode::kInvalidArgument, "--scene '" + scene_name + "': must be paper or small"));
  const bool paper = scene_name == "paper";
  auto lines = args.integer("lines", paper ? 2400 : 600);
  auto mm = args.number("mm-per-line", paper ? 0.1 : 0.2);
  auto triggers = args.integer("triggers", paper ? 12 : 6);
  ScanRenderOptions o;
  o.image.bit_depth = 16;
  auto blur = args.number("blur", o.image.blur_sigma_px);
  auto noise = args.number("noise", o.image.read_noise_dn);
  auto bits = args.integer("bit-depth", o.image.bit_depth);
  auto seed = args.integer("seed", 1);
  for (const auto* e : {&mm, &blur, &noise})
    if (!*e) return report_error("render", e->error());
  for (const auto* e : {&lines, &triggers, &bits, &seed})
    if (!*e) return report_error("render", e->error());
  if (*lines < 2 || *lines > 65536) return report_error("render", Error(ErrorCode::kInvalidArgument, "--lines must be 2..65536"));
  if (*triggers < 0 || *triggers > *lines) return report_error("render", Error(ErrorCode::kInvalidArgument, "--triggers must be 0..lines"));
  if (!(*mm > 0 && *mm < 100)) return report_error("render", Error(ErrorCode::kInvalidArgument, "--mm-per-line must be in (0, 100)"));
  o.image.blur_sigma_px = *blur, o.image.read_noise_dn = *noise, o.image.bit_depth = *bits;
  o.image.seed = static_cast<uint64_t>(*seed);
  if (Status s = o.check(); !s) return report_error("render", s.error());

  ScanScene scene = paper ? paper_scan_scene(*kind, *lines, *mm * 1e-3, *triggers) : small_scan_scene(*kind, *lines);
  if (!paper) {
    // The small scene at another speed or trigger count: the same pose at the middle line.
    const double mid = 0.5 * (scene.lines - 1);
    const Eigen::Vector3d t_mid = scene.geometry.line_from_target.translation + mid * scene.geometry.velocity;
    scene.geometry.velocity = *mm * 1e-3 * scene.geometry.velocity.normalized();
    scene.geometry.line_from_target.translation = t_mid - mid * scene.geometry.velocity;
    scene.trigger_every = *triggers > 0 ? std::max(1, *lines / *triggers) : 0;
    scene.first_trigger = scene.trigger_every / 2;
  }
  auto scan = render_scan(scene, o);
  if (!scan) return report_error("render", scan.error());

  std::error_code ec;
  std::filesystem::create_directories(*out + "/frames", ec);
  if (ec) return report_error("render", Error(ErrorCode::kIo, *out + "/frames: " + ec.message()));
  ScanDirectory dir;
  dir.lines = scene.lines;
  dir.sensor_pixels = scene.geometry.intrinsics.sensor_pixels;
  dir.significant_bits = o.image.bit_depth;
  dir.clock = scene.clock;
  dir.target = scene.target;
  dir.board = scene.board;
  if (Status s = write_image(*out + "/" + dir.image, scan->image); !s) return report_error("render", s.error());
  nlohmann::json frames_truth = nlohmann::json::array();
  for (const RenderedTriggerFrame& f : scan->frames) {
    char name[48];
    std::snprintf(name, sizeof name, "frames/line_%06d.png", f.line);
    if (Status s = write_image(*out + "/" + name, f.image); !s) return report_error("render", s.error());
    dir.triggers.push_back({f.line, name});
    nlohmann::json points = nlohmann::json::array();
    for (const auto& m : f.truth) points.push_back({{"id", m.id}, {"pixel", {m.pixel.x(), m.pixel.y()}}});
    frames_truth.push_back({{"line", f.line}, {"frame_from_target", to_json(f.frame_from_target)}, {"points", points}});
  }
  if (scene.target == ScanTargetKind::kPattern) {
    if (Status s = write_file_atomically(*out + "/" + dir.pattern_file, pattern_to_yaml(scene.pattern)); !s)
      return report_error("render", s.error());
  }
  nlohmann::json j = scan_directory_to_json(dir);
  const ScanGeometry& g = scene.geometry;
  LineScanCamera line_camera{g.intrinsics, scene.line_from_frame};
  nlohmann::json corners = nlohmann::json::array(), edges = nlohmann::json::array();
  for (const auto& c : scan->corners)
    corners.push_back({{"id", c.id}, {"target", {c.target.x(), c.target.y()}}, {"scan", {c.scan.x(), c.scan.y()}}});
  for (const auto& e : scan->edges) edges.push_back({{"row", e.row}, {"line", e.line}, {"v", e.v}});
  j["truth"] = {{"line_camera", to_json(line_camera)},
                {"frame_camera", to_json(scene.frame_camera)},
                {"line_from_target_at_line0", to_json(g.line_from_target)},
                {"velocity_m_per_line", {g.velocity.x(), g.velocity.y(), g.velocity.z()}},
                {"corners", corners},
                {"edges", edges},
                {"frames", frames_truth}};
  if (Status s = write_file_atomically(*out + "/scan.json", j.dump(1) + "\n"); !s) return report_error("render", s.error());
  // The rig file with its static calibration (the truth of this simulation).
  RigFile rig_file;
  rig_file.rig_id = paper ? "simulated-paper-rig" : "simulated-small-rig";
  rig_file.frame_camera = scene.frame_camera;
  rig_file.line_sensor_pixels = g.intrinsics.sensor_pixels;
  RigCalibration cal;
  cal.camera = line_camera;
  cal.session = "lscal render --scan (truth)";
  rig_file.calibration = cal;
  if (Status s = write_file_atomically(*out + "/rig.yaml", rig_to_yaml(rig_file)); !s) return report_error("render", s.error());
  std::cout << *out << ": scan " << scene.lines << " x " << dir.sensor_pixels << " (" << to_string(scene.target) << ", "
            << g.velocity.norm() * 1e3 << " mm per line), " << scan->frames.size() << " frames, "
            << (scene.target == ScanTargetKind::kChessboard ? scan->corners.size() : scan->edges.size())
            << (scene.target == ScanTargetKind::kChessboard ? " corners" : " edge points") << " of truth\n";
  return kExitOk;
}

}  // namespace

int run_render(const Argv& argv) {
  auto args = Args::parse(argv, {"help", "scan"}, {"out", "poses", "pattern", "lines", "blur", "noise", "bit-depth",
                                                     "gradient", "vignetting", "seed", "target", "scene", "mm-per-line", "triggers"});
  if (!args) return report_error("render", args.error());
  if (args->flag("help")) {
    std::cout << (args->flag("scan") ? kScanHelp : kRenderHelp);
    return kExitOk;
  }
  if (args->flag("scan")) return run_render_scan(*args);
  const auto out = args->get("out");
  if (!out) return report_error("render", Error(ErrorCode::kInvalidArgument, "--out DIR is required"));
  SimulatedRig rig = paper_rig();
  if (auto file = args->get("pattern")) {
    auto p = load_pattern(*file);
    if (!p) return report_error("render", p.error());
    rig.pattern = *p;
  }
  RenderOptions o;
  auto poses = args->integer("poses", 10);
  auto lines = args->integer("lines", 64);
  auto blur = args->number("blur", o.blur_sigma_px);
  auto noise = args->number("noise", o.read_noise_dn);
  auto bits = args->integer("bit-depth", o.bit_depth);
  auto grad = args->number("gradient", 0.0);
  auto vig = args->number("vignetting", 0.0);
  auto seed = args->integer("seed", 1);
  for (const auto* e : {&blur, &noise, &grad, &vig})
    if (!*e) return report_error("render", e->error());
  for (const auto* e : {&poses, &lines, &bits, &seed})
    if (!*e) return report_error("render", e->error());
  if (*poses < 1 || *poses > 10) return report_error("render", Error(ErrorCode::kInvalidArgument, "--poses must be 1..10"));
  o.blur_sigma_px = *blur, o.read_noise_dn = *noise, o.bit_depth = *bits, o.illumination_gradient = *grad, o.vignetting = *vig;
  if (Status s = o.check(); !s) return report_error("render", s.error());
  std::error_code ec;
  std::filesystem::create_directories(*out, ec);
  if (ec) return report_error("render", Error(ErrorCode::kIo, *out + ": " + ec.message()));

  // The images' significant bits, for a reader of 12-bit data in 16-bit PNGs (lscal measure
  // --line-bits/--frame-bits; in a session, significant_bits: docs/session-format.md).
  nlohmann::json truth = {{"frame_camera", to_json(rig.frame_camera)},
                          {"line_camera", to_json(rig.line_camera)},
                          {"significant_bits", {{"frame", o.bit_depth}, {"line", o.bit_depth}}},
                          {"views", nlohmann::json::array()}};
  for (int j = 1; j <= *poses; ++j) {
    const Rigid3d pose = paper_pose(rig.pattern, j);
    o.seed = static_cast<uint64_t>(*seed) * 1000 + j;
    auto frame = render_frame(rig.frame_camera, rig.pattern, pose, o);
    auto line = render_line_capture(rig.line_camera, rig.pattern, pose, *lines, o);
    if (!frame || !line) {
      std::cerr << "lscal render: pose M" << j << " skipped: " << (frame ? line.error() : frame.error()).message << "\n";
      continue;
    }
    char name[32];
    std::snprintf(name, sizeof name, "%02d", j);
    const std::string fpath = *out + "/frame_" + name + ".png", lpath = *out + "/line_" + name + ".png";
    if (Status s = write_image(fpath, frame->image); !s) return report_error("render", s.error());
    if (Status s = write_image(lpath, line->image); !s) return report_error("render", s.error());
    nlohmann::json v = {{"id", std::string("M") + std::to_string(j)}, {"frame", fpath}, {"line", lpath},
                        {"frame_from_pattern", to_json(pose)}, {"markers", nlohmann::json::array()}, {"edges", nlohmann::json::array()}};
    for (const auto& m : frame->truth) v["markers"].push_back({{"id", m.id}, {"pixel", {m.pixel.x(), m.pixel.y()}}});
    for (const auto& e : line->truth) v["edges"].push_back({{"line", e.line}, {"v", e.v}});
    truth["views"].push_back(v);
    std::cout << "M" << j << ": " << fpath << ", " << lpath << "\n";
  }
  if (Status s = write_file_atomically(*out + "/truth.json", truth.dump(2) + "\n"); !s) return report_error("render", s.error());
  RigFile rig_file;
  rig_file.rig_id = "simulated-paper-rig";
  rig_file.frame_camera = rig.frame_camera;
  rig_file.line_sensor_pixels = rig.line_camera.intrinsics.sensor_pixels;
  rig_file.nominal_f_px = rig.line_camera.intrinsics.f;
  rig_file.nominal_v0_px = rig.line_camera.intrinsics.v0;
  if (Status s = write_file_atomically(*out + "/rig.yaml", rig_to_yaml(rig_file)); !s)
    return report_error("render", s.error());
  if (Status s = write_file_atomically(*out + "/pattern.yaml", pattern_to_yaml(rig.pattern)); !s)
    return report_error("render", s.error());
  return kExitOk;
}

}  // namespace lscal::cli
