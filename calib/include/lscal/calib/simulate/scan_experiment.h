// The rendered scan experiment (issue 13): a scan of a moving chessboard (or of lscal's triangle
// pattern) and its trigger frames rendered (render_scan.h), measured as lscal calibrate-motion
// measures them (scan_measurement_io.h: corners, or the pattern's edges in every row and its markers),
// the frames-only and the joint motion estimates with their covariances beside the CRLB, and the
// scan rectified at 0.1 mm per pixel with its sigma map (chessboard only), each against the exact truth.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "lscal/calib/motion/motion_calibration.h"
#include "lscal/calib/simulate/render_scan.h"

namespace lscal {

struct ScanTrialOptions {
  ScanRenderOptions render;   // the noise: its seed is replaced by the trial's
  MotionOptions motion;
  // Two passes: the second states each group's noise as the first pass's residual RMS (a variance
  // component estimate), so that the covariance is in the data's own noise.
  bool estimate_noise = true;
  bool rectify = true;             // also rectify and compare the corners
  double rectify_pixel_m = 1e-4;   // 0.1 mm
};

struct ScanTrial {
  ScanGeometry truth;
  MotionCalibration frames_only, joint;
  Eigen::MatrixXd crlb;  // joint problem at the truth, the trial's design and stated noise
  // Along-track pixel size on the target plane at v0 (mm per line): truth, and per estimator value and sigma.
  double along_truth = 0, along_joint = 0, along_joint_sigma = 0, along_frames = 0, along_frames_sigma = 0;
  // At every board corner: the error of the estimated map (where the rectified image puts the
  // true corner minus where it is; mm, length), the sigma map there (mm), and the error of the
  // corner found in the rectified image (mm, length).
  std::vector<double> map_error_mm, map_sigma_mm, rectified_error_mm;
};

Expected<ScanTrial> run_scan_trial(const ScanScene& scene, uint64_t seed, const ScanTrialOptions& options = {});

// `runs` trials (seeds seed, seed + 1, ..): the Monte-Carlo figures of the rendered experiment
// ("scan-rendered": lscal simulate --experiment scan-rendered; bench/scan_bench.cc).
struct ScanExperimentSummary {
  int runs = 0, succeeded = 0;
  double mae_joint[3] = {}, mae_frames[3] = {}, crlb_mae[3] = {};  // V components, m/line; CRLB: sqrt(2/pi) sqrt(CRLB)
  double v_z_rms_joint = 0, v_z_rms_frames = 0;                    // per component, against each estimator's own sigma
  double along_max_rel_joint = 0, along_z_rms_joint = 0, along_z_rms_frames = 0;
  double along_mae_rel_joint = 0;  // mean |relative error| of the joint along-track pixel size
  double along_max_z_joint = 0;    // the largest |error| / stated sigma of it over the runs
  double rectified_rms_mm = 0, sigma_map_z_rms = 0;
  int corners = 0;
  std::vector<std::string> failures;
};
Expected<ScanExperimentSummary> run_scan_experiment(const ScanScene& scene, int runs, uint64_t seed, const ScanTrialOptions& options);
// A person's summary, one figure per line.
std::string to_text(const ScanExperimentSummary& s);

}  // namespace lscal
