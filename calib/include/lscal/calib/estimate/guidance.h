// Guidance for the operator: how well the poses so far determine f and v0 (their Cramer-Rao
// bound at the current estimate, with the measured noise), and which pose to show next to reduce
// that bound most. The daemon shows it live; `lscal calibrate --advise` prints it.
//
// A candidate pose is described as the operator would hold the pattern, relative to the line-scan
// camera: its distance along the optical axis, its tilt about the pattern's X axis (the axis across
// the scan line, which spreads the cut in depth), its turn about the pattern's Y axis, where along
// the triangles' width the scan line crosses (cut position), and where on the sensor the pattern
// centre appears. Candidates whose markers leave the frame image or whose 2n edges leave the
// sensor, at the advice or anywhere within the operator's hold tolerance, are skipped.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "lscal/calib/estimate/calibration_result.h"
#include "lscal/calib/estimate/view_plane_accuracy.h"
#include "lscal/calib/core/expected.h"
#include "lscal/calib/core/limits.h"
#include "lscal/calib/model/line_camera.h"
#include "lscal/calib/model/observations.h"

namespace lscal {

// The fewest poses a calibration should use: one rule for the guidance ("enough") and for the
// result's warning ("Too few poses").
inline constexpr int kMinRecommendedPoses = 5;

struct GuidanceOptions {
  // "Enough" when there are at least min_poses poses, both predicted standard deviations are below
  // these targets, and the distortion is decidable: the bound on a k1 term resolves its bend at
  // the sensor ends (f sigma(k1) s_end^3) to max_distortion_sigma_px, which takes edges on both
  // sides of v0 out towards the sensor ends (with every edge in one half, k1 trades against v0
  // and f, and the result could not tell whether the lens distorts).
  double target_f_relative = 2e-4;  // sigma(f) / f
  double target_v0_px = 0.5;        // sigma(v0), pixels
  // The user's accuracy instead (rig file `accuracy`, view_plane_accuracy.h): when set, "enough"
  // needs the predicted position error on the view plane at the working distance, propagated from
  // the full covariance, within position_mm at every sensor position (the sigma targets above are
  // then not used), and candidates are scored by the worst position error they leave.
  AccuracyTarget accuracy;
  int min_poses = kMinRecommendedPoses;
  double max_distortion_sigma_px = 0.25;
  // The allowed targets, for check() and every reader of these options (lscald's guidance.*).
  static constexpr Limits kTargetFRelativeLimits = Limits::above(0, 1);
  static constexpr Limits kTargetV0PxLimits = Limits::above(0, 1e6);
  LineDistortion distortion = LineDistortion::kNone;  // the model whose bound is predicted
  // Noise of a new pose; <= 0: the median of the poses so far (measured), else 0.05 px edges, 0.1 px markers.
  double edge_sigma_px = 0.0;
  double marker_sigma_px = 0.0;
  // The candidate grid.
  std::vector<double> tilt_deg = {-50, -40, -30, -20, -10, 0, 10, 20, 30, 40, 50};
  std::vector<double> turn_deg = {-25, 0, 25};
  std::vector<double> distance_m = {0.6, 0.8, 1.0, 1.25, 1.5};
  std::vector<double> cut_position = {0.2, 0.35, 0.5, 0.65, 0.8};  // fraction of the triangle width
  std::vector<double> sensor_position = {-0.6, 0.0, 0.6};          // pattern centre, fraction of half the sensor
  double frame_margin_px = 8.0;  // markers must be this far inside the frame image
  // How far a hand-held pose may be off the advice (each way) and still be usable: a candidate is
  // advised only if its markers stay in the frame image and its edges on the line sensor at every
  // corner of this box, so an operator a few degrees off is not told to show a pose the rig then
  // rejects (an edge off the sensor end). All zero: the exact candidate only.
  double hold_tolerance_distance_m = 0.03;
  double hold_tolerance_tilt_deg = 5.0;
  double hold_tolerance_turn_deg = 5.0;
  static constexpr Limits kHoldToleranceDistanceMLimits = Limits::closed(0, 0.5);
  static constexpr Limits kHoldToleranceDegLimits = Limits::closed(0, 30);

  Status check() const;
};

// A pose to show, in the operator's terms and as a transform.
struct PoseSuggestion {
  double distance_m = 0.0;
  double tilt_deg = 0.0;
  double turn_deg = 0.0;
  double cut_position = 0.5;
  double sensor_position = 0.0;
  Rigid3d frame_from_pattern;
  double predicted_sigma_f_px = 0.0;   // after adding this pose
  double predicted_sigma_v0_px = 0.0;
  double predicted_position_mm = 0.0;  // worst over the sensor, with an accuracy target
  std::string instruction;             // one sentence for the operator
};

struct Guidance {
  int poses = 0;
  double f_px = 0.0;                   // the estimate the bound is evaluated at
  double sigma_f_px = 0.0;             // predicted now (infinity: not yet determined)
  double sigma_v0_px = 0.0;
  double sigma_distortion_px = 0.0;    // f sigma(k1) s_end^3: how well a k1 term is resolved (infinity: not at all)
  bool distortion_decidable = false;
  double edge_sigma_px = 0.0;          // noise used for the next pose
  double marker_sigma_px = 0.0;
  bool enough = false;
  // With an accuracy target: the predicted position error along the whole sensor now (how close
  // each part of the sensor is to the target).
  std::optional<PositionErrorProfile> position_error;
  std::optional<PoseSuggestion> next;  // empty when enough or when no candidate is usable
  int candidates_evaluated = 0;
  std::string summary;                 // plain language
};

// `poses` holds the observations so far (their noise is read from it; values are not used) and
// `current` the estimate to evaluate at: camera, frame camera and one frame_from_pattern per view.
Expected<Guidance> advise_next_pose(const CalibrationInput& poses, const CalibrationState& current,
                                    const GuidanceOptions& options = {});

// The transform of a candidate pose (see the header comment), given the rig.
Rigid3d candidate_pose(const LineScanCamera& camera, const Pattern& pattern, double distance_m, double tilt_deg,
                       double turn_deg, double cut_position, double sensor_position);

}  // namespace lscal
