// lscal measure: what the measurement finds in one stereo pair, as JSON.
#include <iostream>

#include <nlohmann/json.hpp>

#include "args.h"
#include "commands.h"
#include "exit_codes.h"
#include "lscal/calib/measure/frame_calibration.h"
#include "lscal/calib/measure/frame_measurement.h"
#include "lscal/calib/measure/image_io.h"
#include "lscal/calib/measure/line_measurement.h"
#include "lscal/calib/session/rig_file.h"
#include "lscal/calib/session/serialization.h"

namespace lscal::cli {

namespace {
const char* kMeasureHelp = R"(usage: lscal measure --rig RIG [--frame IMG] [--line IMG] [options]

Finds the pattern's markers in a frame image (ids, subpixel pixels and covariances, the pattern
pose and its covariance) and its 2n edges in a line-scan capture (v and sigma, per-line noise),
and prints them as JSON on stdout, with the reason for any rejection. Exit code 0 when everything
given was measured.

options:
  --rig FILE       rig file (docs/session-format.md) or a frame_camera YAML (docs/measurement.md)
  --frame IMG      frame image (8/16-bit, grey or colour)
  --line IMG       line-scan capture (rows = lines)
  --pattern FILE   pattern YAML (default: the paper's real-data pattern)
  --order ORDER    low (L1 at low v) or high (default: the rig file's line_camera.l1_end, else low)
  --line-bits B    significant bits of the line-scan capture: 12 for 12-bit data in a 16-bit
                   image (default: the image's container, 8 or 16)
  --frame-bits B   the same for the frame image
  --bit-depth B    both, for whichever of the two is a 16-bit image (an 8-bit one stays 8)
)";

// The one place the frame camera is read: a rig file (rig_file.h), or the small frame_camera
// YAML that lscal calibrate-frame wrote before rig files existed.
Expected<FrameCamera> load_rig_frame_camera(const std::string& path) {
  auto rig = load_rig_file(path);
  if (rig) return rig->frame_camera;
  auto small = load_frame_camera_yaml(path);
  if (small) return small;
  return rig.error();
}

nlohmann::json matrix_json(const Eigen::MatrixXd& m) {
  nlohmann::json j = nlohmann::json::array();
  for (int r = 0; r < m.rows(); ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (int c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    j.push_back(row);
  }
  return j;
}
}  // namespace

int run_measure(const Argv& argv) {
  auto args = Args::parse(argv, {"help"}, {"rig", "frame", "line", "pattern", "order", "bit-depth", "line-bits", "frame-bits"});
  if (!args) return report_error("measure", args.error());
  if (args->flag("help")) {
    std::cout << kMeasureHelp;
    return kExitOk;
  }
  auto loaded = pattern_option(*args);
  if (!loaded) return report_error("measure", loaded.error());
  Pattern pattern = *loaded;
  auto bits = args->integer("bit-depth", 0);
  auto line_bits = args->integer("line-bits", 0);
  auto frame_bits = args->integer("frame-bits", 0);
  for (const auto* b : {&bits, &line_bits, &frame_bits})
    if (!*b) return report_error("measure", b->error());
  // --bit-depth is the 16-bit images' depth: an 8-bit image keeps its 8.
  auto depth_of = [&](const cv::Mat& image, int own) { return own ? own : image.depth() == CV_8U ? 0 : *bits; };
  const auto frame_path = args->get("frame"), line_path = args->get("line");
  if (!frame_path && !line_path)
    return report_error("measure", Error(ErrorCode::kInvalidArgument, "give --frame IMG and/or --line IMG"));

  nlohmann::json out = {{"pattern", pattern.name}, {"rejections", nlohmann::json::array()}};
  int exit_code = kExitOk;
  auto reject = [&](const std::string& stage, const Error& e) {
    out["rejections"].push_back({{"stage", stage}, {"reason", e.message}});
    if (exit_code == kExitOk) exit_code = report_error("measure", e);
  };
  if (frame_path) {
    const auto rig = args->get("rig");
    if (!rig) return report_error("measure", Error(ErrorCode::kInvalidArgument, "--frame needs --rig FILE (the frame camera)"));
    auto camera = load_rig_frame_camera(*rig);
    if (!camera) return report_error("measure", camera.error());
    auto image = read_gray_image(*frame_path);
    MarkerDetectionOptions mo;
    if (image) mo.bit_depth = depth_of(*image, *frame_bits);
    if (!image) {
      reject("frame", image.error());
    } else if (auto m = measure_frame(*image, *camera, pattern, mo); !m) {
      reject("frame", m.error().with_context(*frame_path));
    } else {
      nlohmann::json markers = nlohmann::json::array();
      for (const auto& obs : m->markers)
        markers.push_back({{"id", obs.id}, {"pixel", {obs.pixel.x(), obs.pixel.y()}},
                           {"sigma", {std::sqrt(obs.covariance(0, 0)), std::sqrt(obs.covariance(1, 1))}},
                           {"covariance", matrix_json(obs.covariance)}});
      out["frame"] = {{"image", *frame_path}, {"candidates", m->candidates}, {"photometric_agreement", m->photometric_agreement},
                      {"markers", markers},
                      {"pose", {{"frame_from_pattern", to_json(m->pose.frame_from_pattern)},
                                {"covariance", matrix_json(m->pose.covariance)},
                                {"covariance_order", "rotation vector of a left perturbation (rad), translation (m)"},
                                {"rms_px", m->pose.rms_px}}}};
    }
  }
  if (line_path) {
    auto image = read_gray_image(*line_path);
    EdgeDetectionOptions eo;
    if (image) eo.bit_depth = depth_of(*image, *line_bits);
    // Default: the rig file's line_camera.l1_end (the rig's geometry decides it), else low.
    std::string fallback = "low";
    if (const auto rig = args->get("rig"))
      if (auto rf = load_rig_file(*rig); rf && rf->l1_at_high_v) fallback = "high";
    const std::string order = args->get_or("order", fallback);
    if (order != "low" && order != "high")
      return report_error("measure", Error(ErrorCode::kInvalidArgument, "--order must be low or high"));
    eo.order = order == "low" ? EdgeOrder::kL1AtLowV : EdgeOrder::kL1AtHighV;
    if (!image) {
      reject("line", image.error());
    } else if (auto m = measure_line(*image, pattern, eo); !m) {
      reject("line", m.error().with_context(*line_path));
    } else {
      nlohmann::json edges = nlohmann::json::array();
      for (const auto& e : m->edges) edges.push_back({{"line", e.line}, {"v", e.v}, {"sigma", e.sigma}});
      out["line"] = {{"image", *line_path}, {"lines", m->lines}, {"line_noise_dn", m->line_noise_dn}, {"white_dn", m->white_dn},
                     {"black_dn", m->black_dn}, {"edges", edges}, {"ignored", m->rejected}};
    }
  }
  std::cout << out.dump(2) << "\n";
  return exit_code;
}

}  // namespace lscal::cli
