// lscal calibrate-frame: Zhang's calibration of the frame camera from chessboard images.
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <iostream>

#include "args.h"
#include "commands.h"
#include "exit_codes.h"
#include "lscal/calib/frame_calibration.h"
#include "lscal/calib/image_io.h"
#include "lscal/calib/rig_file.h"

namespace lscal::cli {

namespace {
const char* kHelp = R"(usage: lscal calibrate-frame --board COLSxROWS --square M --out RIG.yaml IMAGE...

Calibrates the frame camera (OpenCV: pinhole + k1 k2 p1 p2 [k3]) from chessboard images, prints
the RMS, the per-view errors and the parameters' standard deviations, and writes the intrinsics as
the frame_camera of the rig file RIG.yaml (created, or updated keeping everything else). Views with RMS above --max-view-rms are dropped and listed.

options:
  --board CxR        inner corners per row x per column (e.g. 9x6)
  --square M         square side, metres
  --out FILE         YAML to write
  --k3               also estimate k3
  --max-view-rms PX  (default 2)
)";
}  // namespace

int run_calibrate_frame(const Argv& argv) {
  auto args = Args::parse(argv, {"help", "k3"}, {"board", "square", "out", "max-view-rms"});
  if (!args) return report_error("calibrate-frame", args.error());
  if (args->flag("help")) {
    std::cout << kHelp;
    return kExitOk;
  }
  FrameCalibrationOptions o;
  const std::string board = args->get_or("board", "");
  if (std::sscanf(board.c_str(), "%dx%d", &o.target.inner_cols, &o.target.inner_rows) != 2)
    return report_error("calibrate-frame", Error(ErrorCode::kInvalidArgument, "--board COLSxROWS is required, e.g. 9x6"));
  auto square = args->number("square", 0.0);
  auto max_rms = args->number("max-view-rms", o.max_view_rms_px);
  if (!square) return report_error("calibrate-frame", square.error());
  if (!max_rms) return report_error("calibrate-frame", max_rms.error());
  o.target.square = *square;
  o.max_view_rms_px = *max_rms;
  o.fix_k3 = !args->flag("k3");
  const auto out = args->get("out");
  if (!out) return report_error("calibrate-frame", Error(ErrorCode::kInvalidArgument, "--out FILE is required"));
  std::vector<cv::Mat> images;
  std::vector<std::string> ids;
  for (const auto& path : args->positional()) {
    auto img = read_gray_image(path);
    if (!img) return report_error("calibrate-frame", img.error());
    images.push_back(*img);
    ids.push_back(path);
  }
  auto result = calibrate_frame_camera(images, ids, o);
  if (!result) return report_error("calibrate-frame", result.error());
  const FrameCamera& c = result->camera;
  std::printf("RMS %.4f px over %zu views\n", result->rms_px, result->observations.size());
  static const char* kNames[] = {"fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3"};
  for (int i = 0; i < 9; ++i) std::printf("  %-3s %14.6f  +- %.6f\n", kNames[i], c.params[i], result->stddev[i]);
  for (const auto& v : result->views)
    std::printf("  %s: %s\n", v.id.c_str(), v.used ? ("RMS " + std::to_string(v.rms_px) + " px").c_str() : ("not used: " + v.rejection).c_str());
  // Into the rig file: an existing one keeps everything but its frame camera.
  RigFile rig;
  rig.rig_id = "rig";
  if (std::filesystem::exists(*out)) {
    auto existing = load_rig_file(*out);
    if (!existing) return report_error("calibrate-frame", existing.error().with_context("not overwriting"));
    rig = *existing;
  }
  rig.frame_camera = c;
  std::string text = rig_to_yaml(rig);
  std::ostringstream note;
  note << "# frame camera from lscal calibrate-frame: RMS " << result->rms_px << " px over " << result->observations.size()
       << " views; std dev fx " << result->stddev[0] << " fy " << result->stddev[1] << " cx " << result->stddev[2] << " cy "
       << result->stddev[3] << " px\n";
  if (Status s = write_file_atomically(*out, note.str() + text); !s) return report_error("calibrate-frame", s.error());
  std::printf("wrote %s\n", out->c_str());
  return kExitOk;
}

}  // namespace lscal::cli
