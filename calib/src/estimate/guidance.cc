#include "lscal/calib/estimate/guidance.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/strprintf.h"
#include <limits>

#include "lscal/calib/estimate/uncertainty.h"

namespace lscal {

Status GuidanceOptions::check() const {
  if (Status s = kTargetFRelativeLimits.check("guidance.target_f_relative", target_f_relative); !s) return s;
  if (Status s = kTargetV0PxLimits.check("guidance.target_v0_px", target_v0_px); !s) return s;
  if (Status s = accuracy.check(); !s) return s.error().with_context("guidance.accuracy");
  if (min_poses < 2) return Error(ErrorCode::kInvalidArgument, "guidance.min_poses: must be at least 2");
  if (!(max_distortion_sigma_px > 0)) return Error(ErrorCode::kInvalidArgument, "guidance.max_distortion_sigma_px: must be positive");
  if (tilt_deg.empty() || turn_deg.empty() || distance_m.empty() || cut_position.empty() || sensor_position.empty())
    return Error(ErrorCode::kInvalidArgument, "guidance: every candidate list must have at least one entry");
  for (double d : distance_m)
    if (!(d > 0)) return Error(ErrorCode::kInvalidArgument, "guidance.distance_m: distances must be positive");
  for (double c : cut_position)
    if (!(c > 0 && c < 1)) return Error(ErrorCode::kInvalidArgument, "guidance.cut_position: must be in (0, 1)");
  if (Status s = kHoldToleranceDistanceMLimits.check("guidance.hold_tolerance_distance_m", hold_tolerance_distance_m); !s) return s;
  if (Status s = kHoldToleranceDegLimits.check("guidance.hold_tolerance_tilt_deg", hold_tolerance_tilt_deg); !s) return s;
  if (Status s = kHoldToleranceDegLimits.check("guidance.hold_tolerance_turn_deg", hold_tolerance_turn_deg); !s) return s;
  return Status::ok();
}

Rigid3d candidate_pose(const LineScanCamera& camera, const Pattern& pattern, double distance_m, double tilt_deg,
                       double turn_deg, double cut_position, double sensor_position) {
  const double deg = M_PI / 180.0;
  // Pattern axes start parallel to the line camera's (pattern X across the view plane), then turn
  // about the pattern Y axis and tilt about the pattern X axis.
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(turn_deg * deg, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(tilt_deg * deg, Eigen::Vector3d::UnitX()))
                                .toRotationMatrix();
  const Eigen::Vector3d centre(cut_position * pattern.triangle_width, 0.5 * pattern.height(), 0.0);
  const LineScanIntrinsics& in = camera.intrinsics;
  const double half = 0.5 * (in.sensor_pixels > 0 ? in.sensor_pixels : 2.0 * in.v0);
  const double s = (in.v0 + sensor_position * half - in.v0) / in.f;
  const Eigen::Vector3d target(0.0, s * distance_m, distance_m);
  const Rigid3d line_from_pattern(R, target - R * centre);
  return camera.line_from_frame.inverse() * line_from_pattern;
}

namespace {

double median(std::vector<double> v, double fallback) {
  if (v.empty()) return fallback;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// The view the line camera and frame camera would record at `pose`, or nullopt if it is not usable.
std::optional<ViewObservations> candidate_view(const CalibrationState& state, const Pattern& pattern,
                                               const Rigid3d& frame_from_pattern, double edge_sigma,
                                               double marker_sigma, double margin) {
  ViewObservations view;
  view.id = "candidate";
  const FrameCamera& fc = state.frame_camera;
  for (const PatternMarker& m : pattern.markers) {
    const Eigen::Vector3d p = frame_from_pattern * Eigen::Vector3d(m.centre.x(), m.centre.y(), 0.0);
    if (p.z() <= 0.05) return std::nullopt;
    const Eigen::Vector2d px = fc.project(p);
    if (px.x() < margin || px.y() < margin || px.x() > fc.width - 1 - margin || px.y() > fc.height - 1 - margin)
      return std::nullopt;
    view.markers.push_back({m.id, px, Eigen::Matrix2d::Identity() * marker_sigma * marker_sigma});
  }
  const Rigid3d line_from_pattern = state.camera.line_from_frame * frame_from_pattern;
  const Eigen::Matrix3d R = line_from_pattern.rotation_matrix();
  auto cut = cut_pattern_with_plane(pattern, Eigen::Vector4d(R(0, 0), R(0, 1), R(0, 2), line_from_pattern.translation.x()));
  if (!cut) return std::nullopt;
  const int n = state.camera.intrinsics.sensor_pixels;
  for (size_t i = 0; i < cut->points.size(); ++i) {
    const Eigen::Vector3d p = line_from_pattern * Eigen::Vector3d(cut->points[i].x(), cut->points[i].y(), 0.0);
    if (p.z() <= 0.05) return std::nullopt;
    const double v = state.camera.intrinsics.project_normalised(p.y() / p.z());
    if (n > 0 && (v < 2 || v > n - 3)) return std::nullopt;
    view.edges.push_back({static_cast<int>(i) + 1, v, edge_sigma});
  }
  return view;
}

// True when the candidate stays usable wherever within the hold tolerance the operator holds it:
// the geometry is checked at the box's eight corners (a cut edge moves monotonically with each of
// distance, tilt and turn over a few degrees, so the corners bound it).
bool holdable(const CalibrationState& state, const Pattern& pattern, const GuidanceOptions& o, double distance_m, double tilt_deg,
              double turn_deg, double cut_position, double sensor_position) {
  // Without a tolerance the eight corners are the candidate itself: one check.
  const bool exact = o.hold_tolerance_distance_m == 0 && o.hold_tolerance_tilt_deg == 0 && o.hold_tolerance_turn_deg == 0;
  for (int corner = 0; corner < (exact ? 1 : 8); ++corner) {
    const double d = distance_m + (corner & 1 ? 1 : -1) * o.hold_tolerance_distance_m;
    const double tilt = tilt_deg + (corner & 2 ? 1 : -1) * o.hold_tolerance_tilt_deg;
    const double turn = turn_deg + (corner & 4 ? 1 : -1) * o.hold_tolerance_turn_deg;
    const Rigid3d T = candidate_pose(state.camera, pattern, d, tilt, turn, cut_position, sensor_position);
    if (!candidate_view(state, pattern, T, 1.0, 1.0, o.frame_margin_px)) return false;
  }
  return true;
}

// The grid's sensor position, or the nearest one towards the sensor middle at which the candidate
// is holdable: the informative candidates near a sensor end have their outer edge close to it,
// and pulling the pattern in by a little keeps most of what they add (nullopt: not even at the middle).
constexpr double kSensorPositionStep = 0.05;  // fraction of half the sensor
std::optional<double> holdable_sensor_position(const CalibrationState& state, const Pattern& pattern, const GuidanceOptions& o,
                                               double distance_m, double tilt_deg, double turn_deg, double cut_position,
                                               double grid_position) {
  const int steps = static_cast<int>(std::ceil(std::abs(grid_position) / kSensorPositionStep));
  for (int i = 0; i <= steps; ++i) {
    const double pos = grid_position * (1.0 - static_cast<double>(i) / std::max(steps, 1));
    if (holdable(state, pattern, o, distance_m, tilt_deg, turn_deg, cut_position, pos)) return pos;
  }
  return std::nullopt;
}

struct Bound {
  double f = std::numeric_limits<double>::infinity();
  double v0 = std::numeric_limits<double>::infinity();
  double distortion_px = std::numeric_limits<double>::infinity();
  double position_mm = std::numeric_limits<double>::infinity();  // worst over the sensor (accuracy target)
  std::optional<PositionErrorProfile> profile;
};

// `profile_samples` > 0: also the position error profile at the target's working distance.
Bound bound(const CalibrationInput& structure, const CalibrationState& state, const MleOptions& mle,
            const AccuracyTarget& target = {}, int profile_samples = 0) {
  Bound b;
  if (structure.views.size() < 2) return b;
  auto crlb = cramer_rao_bound(structure, state, mle);
  if (!crlb) return b;
  const double sf = crlb->stddev("f"), sv = crlb->stddev("v0");
  if (std::isfinite(sf) && std::isfinite(sv)) b.f = sf, b.v0 = sv;
  if (target.set() && profile_samples > 0 && std::isfinite(sf)) {
    auto p = position_error_profile(state.camera, *crlb, target.working_distance_m, profile_samples);
    if (p && std::isfinite(p->worst_mm)) {
      b.position_mm = p->worst_mm;
      b.profile = std::move(*p);
    }
  }
  return b;
}
constexpr int kCandidateProfileSamples = 9;  // per candidate; the current profile uses kProfileSamples

// The bound on a k1 term, as its bend at the farther sensor end: f sigma(k1) s_end^3.
double distortion_bound_px(const CalibrationInput& structure, CalibrationState state) {
  if (structure.views.size() < 2) return std::numeric_limits<double>::infinity();
  LineScanIntrinsics& in = state.camera.intrinsics;
  in.distortion = LineDistortion::kK1;
  in.k = {0.0, in.k[1], 0.0, 0.0};
  MleOptions mle;
  mle.distortion = LineDistortion::kK1;
  auto crlb = cramer_rao_bound(structure, state, mle);
  if (!crlb) return std::numeric_limits<double>::infinity();
  const double sk = crlb->stddev("k1");
  const double n = in.sensor_pixels > 0 ? in.sensor_pixels : 2.0 * in.v0;
  const double s_end = std::max(in.v0, n - 1 - in.v0) / in.f;
  return std::isfinite(sk) ? in.f * sk * s_end * s_end * s_end : std::numeric_limits<double>::infinity();
}

}  // namespace

Expected<Guidance> advise_next_pose(const CalibrationInput& poses, const CalibrationState& current,
                                    const GuidanceOptions& options) {
  if (Status s = options.check(); !s) return s.error();
  if (Status s = current.camera.intrinsics.check(); !s) return s.error().with_context("guidance: current estimate");
  if (current.frame_from_pattern.size() != poses.views.size())
    return Error(ErrorCode::kInvalidArgument, "guidance: the current estimate has " +
                                                  std::to_string(current.frame_from_pattern.size()) + " pattern poses for " +
                                                  std::to_string(poses.views.size()) + " views");
  Guidance g;
  g.poses = static_cast<int>(poses.views.size());
  g.f_px = current.camera.intrinsics.f;
  std::vector<double> edge_sigmas, marker_sigmas;
  for (const auto& v : poses.views) {
    for (const auto& e : v.edges) edge_sigmas.push_back(e.sigma);
    for (const auto& m : v.markers) marker_sigmas.push_back(std::sqrt(0.5 * m.covariance.trace()));
  }
  g.edge_sigma_px = options.edge_sigma_px > 0 ? options.edge_sigma_px : median(edge_sigmas, 0.05);
  g.marker_sigma_px = options.marker_sigma_px > 0 ? options.marker_sigma_px : median(marker_sigmas, 0.1);

  MleOptions mle;
  mle.distortion = options.distortion;
  CalibrationState state = current;
  state.camera.intrinsics.distortion = options.distortion;
  const auto free = free_coefficients(options.distortion);
  for (int i = 0; i < 4; ++i)
    if (!free[static_cast<size_t>(i)]) state.camera.intrinsics.k[static_cast<size_t>(i)] = 0.0;
  if (state.camera.intrinsics.sensor_pixels == 0) state.camera.intrinsics.sensor_pixels = poses.line_sensor_pixels;
  CalibrationInput structure = poses;
  structure.frame_camera = current.frame_camera;
  const AccuracyTarget& target = options.accuracy;
  Bound now = bound(structure, state, mle, target, kProfileSamples);
  if (now.profile) g.position_error = now.profile;
  now.distortion_px = distortion_bound_px(structure, state);
  g.sigma_f_px = now.f;
  g.sigma_v0_px = now.v0;
  g.sigma_distortion_px = now.distortion_px;
  g.distortion_decidable = now.distortion_px <= options.max_distortion_sigma_px;
  // While the distortion is not decidable, a candidate also scores by how far it resolves it.
  const bool seek_distortion = !g.distortion_decidable;
  auto score = [&](const Bound& b) {
    const double d = seek_distortion ? b.distortion_px / options.max_distortion_sigma_px : 0.0;
    if (target.set()) {
      const double m = b.position_mm / target.position_mm;
      return m * m + d * d;
    }
    const double a = b.f / g.f_px / options.target_f_relative, c = b.v0 / options.target_v0_px;
    return a * a + c * c + d * d;
  };
  const bool targets_met = target.set() ? now.position_mm <= target.position_mm
                                        : now.f / g.f_px < options.target_f_relative && now.v0 < options.target_v0_px;
  g.enough = targets_met && g.distortion_decidable && g.poses >= options.min_poses;
  if (g.enough && target.set()) {
    g.summary = detail::strprintf("Enough: %d poses; predicted position error on the view plane at %.2f m: at most %.3g mm (at pixel %.0f), "
                                  "target %.3g mm at every sensor position; distortion resolved to %.2g px at the sensor ends.",
                                  g.poses, target.working_distance_m, now.position_mm, now.profile->worst_v_px, target.position_mm,
                                  now.distortion_px);
    return g;
  }
  if (g.enough) {
    g.summary = detail::strprintf("Enough: %d poses, predicted sigma(f) = %.3g px (%.2g of f, target %.2g), sigma(v0) = %.3g px "
                                  "(target %.3g px), distortion resolved to %.2g px at the sensor ends.",
                                  g.poses, now.f, now.f / g.f_px, options.target_f_relative, now.v0, options.target_v0_px,
                                  now.distortion_px);
    return g;
  }

  double best = std::numeric_limits<double>::infinity();
  structure.views.push_back({});
  state.frame_from_pattern.push_back({});
  for (double d : options.distance_m)
    for (double tilt : options.tilt_deg)
      for (double turn : options.turn_deg)
        for (double cut : options.cut_position)
          for (double grid_pos : options.sensor_position) {
            const std::optional<double> held = holdable_sensor_position(state, poses.pattern, options, d, tilt, turn, cut, grid_pos);
            if (!held) continue;
            const double pos = *held;
            const Rigid3d T = candidate_pose(state.camera, poses.pattern, d, tilt, turn, cut, pos);
            auto view = candidate_view(state, poses.pattern, T, g.edge_sigma_px, g.marker_sigma_px, options.frame_margin_px);
            if (!view) continue;
            view->id = "candidate-" + std::to_string(g.candidates_evaluated);
            structure.views.back() = *view;
            state.frame_from_pattern.back() = T;
            Bound b = bound(structure, state, mle, target, kCandidateProfileSamples);
            if (seek_distortion) b.distortion_px = distortion_bound_px(structure, state);
            ++g.candidates_evaluated;
            const double sc = score(b);
            if (!(sc < best)) continue;
            best = sc;
            PoseSuggestion s;
            s.distance_m = d;
            s.tilt_deg = tilt;
            s.turn_deg = turn;
            s.cut_position = cut;
            s.sensor_position = pos;
            s.frame_from_pattern = T;
            s.predicted_sigma_f_px = b.f;
            s.predicted_sigma_v0_px = b.v0;
            s.predicted_position_mm = b.position_mm;
            g.next = s;
          }
  std::string now_text = std::isfinite(now.f)
                             ? detail::strprintf("Predicted now: sigma(f) = %.3g px (%.2g of f; target %.2g), sigma(v0) = %.3g px (target %.3g px). ",
                                                 now.f, now.f / g.f_px, options.target_f_relative, now.v0, options.target_v0_px)
                             : std::string("f and v0 are not yet determined by these poses (at least 2 distinct poses are needed). ");
  if (target.set() && now.profile) {
    int within = 0;
    for (const auto& p : now.profile->points) within += p.radius_mm <= target.position_mm;
    now_text += detail::strprintf("Position error on the view plane at %.2f m: at most %.3g mm (pixel %.0f), target %.3g mm; %d of %zu "
                                  "sensor positions within it (",
                                  target.working_distance_m, now.position_mm, now.profile->worst_v_px, target.position_mm, within,
                                  now.profile->points.size()) +
                sensor_parts_text(*now.profile, target.position_mm) + "). ";
  }
  if (std::isfinite(now.f) && !g.distortion_decidable)
    now_text += detail::strprintf("The distortion is not yet decidable (a k1 term is resolved to %.2g px at the sensor ends, %.2g px "
                                  "needed): show the pattern near both ends of the sensor. ",
                                  now.distortion_px, options.max_distortion_sigma_px);
  if (targets_met && g.distortion_decidable && g.poses < options.min_poses)
    now_text += detail::strprintf("%d of at least %d poses recorded. ", g.poses, options.min_poses);
  if (!g.next) {
    g.summary = now_text + "No candidate pose keeps all markers in the frame image and all edges on the sensor; "
                           "check the rig file and the current estimate.";
    return g;
  }
  PoseSuggestion& s = *g.next;
  const LineScanIntrinsics& in = current.camera.intrinsics;
  const double half = 0.5 * (in.sensor_pixels > 0 ? in.sensor_pixels : 2.0 * in.v0);
  const std::string side = (s.sensor_position < -0.2 ? std::string("towards the low-v end of the sensor")
                            : s.sensor_position > 0.2 ? std::string("towards the high-v end of the sensor")
                                                      : std::string("at the middle of the sensor")) +
                           detail::strprintf(" (its centre near pixel %.0f)", in.v0 + s.sensor_position * half);
  s.instruction = detail::strprintf("Hold the pattern %.2f m from the line-scan camera, tilted %+.0f deg about its horizontal (X) axis and turned %+.0f deg about its vertical axis, ",
                      s.distance_m, s.tilt_deg, s.turn_deg) +
                  detail::strprintf("with the scan line crossing the triangles at %.0f%% of their width, ", 100.0 * s.cut_position) + side + ".";
  g.summary = now_text + "Next pose: " + s.instruction +
              detail::strprintf(" Expected afterwards: sigma(f) = %.3g px, sigma(v0) = %.3g px.", s.predicted_sigma_f_px, s.predicted_sigma_v0_px);
  return g;
}

}  // namespace lscal
