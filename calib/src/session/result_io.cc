#include "lscal/calib/session/result_io.h"

#include <algorithm>
#include <cmath>

#include <opencv2/core/persistence.hpp>

#include "lscal/calib/measure/pose_estimation.h"
#include "lscal/calib/session/serialization.h"
#include "lscal/calib/session/session.h"
#include "core/strprintf.h"

namespace lscal {

using nlohmann::json;
using detail::strprintf;

Status QualityOptions::check() const {
  if (Status s = kMinAcceptedViewsLimits.check("quality.min_accepted_views", min_accepted_views); !s) return s;
  if (Status s = kMaxVarianceFactorLimits.check("quality.max_variance_factor", max_variance_factor); !s) return s;
  if (Status s = kMaxSigmaFRelativeLimits.check("quality.max_sigma_f_relative", max_sigma_f_relative); !s) return s;
  return kMaxSigmaV0PxLimits.check("quality.max_sigma_v0_px", max_sigma_v0_px);
}

namespace {

PoseGeometry geometry_of(const std::string& id, const Rigid3d& frame_from_pattern, const LineScanCamera& camera,
                         const Pattern& pattern, const ViewObservations& view) {
  PoseGeometry g;
  g.view_id = id;
  const Rigid3d line_from_pattern = camera.line_from_frame * frame_from_pattern;
  const Eigen::Vector3d normal = line_from_pattern.rotation_matrix().col(2);
  g.tilt_deg = std::acos(std::min(1.0, std::abs(normal.z()))) * 180.0 / M_PI;
  g.depth_m = (line_from_pattern * Eigen::Vector3d(0.5 * pattern.triangle_width, 0.5 * pattern.height(), 0.0)).z();
  if (!view.edges.empty()) {
    auto [lo, hi] = std::minmax_element(view.edges.begin(), view.edges.end(),
                                        [](const EdgeObservation& a, const EdgeObservation& b) { return a.v < b.v; });
    g.v_min = lo->v;
    g.v_max = hi->v;
  }
  for (const PatternMarker& m : pattern.markers)
    if (std::none_of(view.markers.begin(), view.markers.end(), [&](const MarkerObservation& o) { return o.id == m.id; }))
      g.missing_markers.push_back(m.id);
  return g;
}

bool is_rejected(const RobustCalibration& c, const std::string& id) {
  return std::any_of(c.rejected.begin(), c.rejected.end(), [&](const RejectedView& r) { return r.view_id == id; });
}

json profile_to_json(const PositionErrorProfile& p) {
  json points = json::array();
  for (const SensorPositionError& e : p.points)
    points.push_back({{"v_px", e.v_px}, {"along_mm", e.along_mm}, {"across_mm", e.across_mm}, {"radius_mm", e.radius_mm}});
  return {{"working_distance_m", p.working_distance_m}, {"worst_mm", p.worst_mm}, {"worst_v_px", p.worst_v_px}, {"points", points}};
}

}  // namespace

std::vector<PoseGeometry> pose_geometry(const CalibrationInput& input, const RobustCalibration& c) {
  std::vector<PoseGeometry> out;
  const CalibrationResult& r = c.result;
  for (const auto& v : input.views) {
    auto it = std::find(c.accepted.begin(), c.accepted.end(), v.id);
    Rigid3d T;
    if (it != c.accepted.end() && static_cast<size_t>(it - c.accepted.begin()) < r.state.frame_from_pattern.size()) {
      T = r.state.frame_from_pattern[static_cast<size_t>(it - c.accepted.begin())];
    } else {
      auto pose = estimate_pattern_pose(input.frame_camera, input.pattern, v.markers);
      if (!pose) continue;
      T = pose->frame_from_pattern;
    }
    PoseGeometry g = geometry_of(v.id, T, r.state.camera, input.pattern, v);
    g.accepted = !is_rejected(c, v.id);
    out.push_back(g);
  }
  return out;
}

std::vector<QualityCheck> check_quality(const RobustCalibration& c, const QualityOptions& o) {
  std::vector<QualityCheck> q;
  const CalibrationResult& r = c.result;
  q.push_back({"solver_converged", r.success, r.termination});
  const int n = static_cast<int>(c.accepted.size());
  q.push_back({"enough_views", n >= o.min_accepted_views,
               strprintf("%d views used (at least %d required), %zu rejected", n, o.min_accepted_views, c.rejected.size())});
  if (r.degrees_of_freedom > 0 && r.estimator == "mle")
    q.push_back({"residuals_match_noise", r.variance_factor <= o.max_variance_factor,
                 strprintf("chi2/dof = %.3g (limit %.3g): residuals are %.2fx the stated detection noise", r.variance_factor,
                           o.max_variance_factor, std::sqrt(r.variance_factor))});
  const double sf = r.parameters.stddev("f"), sv = r.parameters.stddev("v0");
  const double f = r.state.camera.intrinsics.f;
  if (r.parameters.valid) {
    q.push_back({"f_determined", std::isfinite(sf) && sf / f <= o.max_sigma_f_relative,
                 strprintf("sigma(f) = %.3g px = %.3g of f (limit %.3g)", sf, sf / f, o.max_sigma_f_relative)});
    q.push_back({"v0_determined", std::isfinite(sv) && sv <= o.max_sigma_v0_px,
                 strprintf("sigma(v0) = %.3g px (limit %.3g px)", sv, o.max_sigma_v0_px)});
  } else {
    q.push_back({"covariance_available", false, "the covariance could not be computed: the poses do not determine the parameters"});
  }
  return q;
}

std::vector<std::string> plain_language_warnings(const RobustCalibration& c, const std::vector<PoseGeometry>& geometry) {
  std::vector<std::string> w;
  const CalibrationResult& r = c.result;
  const size_t n = c.accepted.size();
  if (n < static_cast<size_t>(kMinRecommendedPoses))
    w.push_back(strprintf("Too few poses: only %zu poses were used. Record %d or more, at different tilts and distances, "
                          "for a calibration that one bad pose cannot spoil.", n, kMinRecommendedPoses));
  double tmin = 1e9, tmax = -1e9, dmin = 1e9, dmax = -1e9;
  for (const auto& g : geometry) {
    if (!g.accepted) continue;
    tmin = std::min(tmin, g.tilt_deg), tmax = std::max(tmax, g.tilt_deg);
    dmin = std::min(dmin, g.depth_m), dmax = std::max(dmax, g.depth_m);
  }
  if (n >= 2 && tmax - tmin < 15.0 && dmax - dmin < 0.1 * std::max(dmin, 1e-9))
    w.push_back(strprintf("Poses too similar: tilts span only %.1f deg and distances only %.0f mm. Tilt the pattern "
                          "(20-50 deg) and vary its distance: f and v0 are separated by depth differences along the scan line.",
                          tmax - tmin, 1000.0 * (dmax - dmin)));
  if (r.distortion_selection) {
    const auto& s = *r.distortion_selection;
    if (s.chosen == LineDistortion::kNone)
      w.push_back("Distortion not observable: no line-scan distortion term improves the fit significantly (" + s.reason +
                  "). Distortion is taken as zero; if the lens distorts, add poses that put the pattern near both ends of the sensor.");
  } else if (r.state.camera.intrinsics.distortion != LineDistortion::kNone) {
    const LineDistortion m = r.state.camera.intrinsics.distortion;
    const auto free = free_coefficients(m);
    for (int i = 0; i < 4; ++i) {
      if (!free[static_cast<size_t>(i)]) continue;
      const std::string name = coefficient_name(m, i);
      const double k = r.parameters.value(name), sk = r.parameters.stddev(name);
      if (std::isfinite(sk) && std::abs(k) < 2.0 * sk)
        w.push_back(strprintf("Distortion not observable: %s = %.3g +- %.3g is not distinguishable from zero; estimating it "
                              "inflates the uncertainty of v0. Consider --estimator mle, which selects the distortion model.",
                              name.c_str(), k, sk));
    }
  }
  for (const auto& g : geometry) {
    if (g.missing_markers.empty() || !g.accepted) continue;
    std::string ids;
    for (int id : g.missing_markers) ids += (ids.empty() ? "" : ", ") + std::to_string(id);
    w.push_back(strprintf("Pose '%s': %s %s not found (hidden by a hand, out of the image or in shadow); the pose was used with "
                          "its other markers.", g.view_id.c_str(), g.missing_markers.size() == 1 ? "marker" : "markers", ids.c_str()));
  }
  for (const auto& rv : c.rejected) {
    // One heading per stage: a pose that was never measured is not a high-residual view.
    const char* what = rv.stage == "residual"      ? "High residual view"
                       : rv.stage == "measurement" ? "Detection failed"
                       : rv.stage == "session"     ? "Damaged pose"
                                                   : "Unusable pose";
    w.push_back(std::string(what) + ": pose '" + rv.view_id + "' was dropped (" + rv.stage + "): " + rv.reason);
  }
  for (const auto& t : c.tests)
    if (!t.rejected && t.chi2 > t.threshold)
      w.push_back(strprintf("High residual view: pose '%s' has chi-square %.1f over its threshold %.1f but was kept "
                            "(too few views to drop it). Check its detections.", t.view_id.c_str(), t.chi2, t.threshold));
  for (const NoiseGroup& g : r.noise)
    if (g.estimated && g.variance_factor > 4.0)
      w.push_back(strprintf("The %s are %.1fx noisier than their detector states (estimated sigma %.3g px, stated %.3g px): the "
                            "images depart from the detector's model (blur, sampling), or the model misses something (a moving "
                            "pattern, timing skew). The uncertainties use the estimated noise.",
                            g.name.c_str(), std::sqrt(g.variance_factor), g.estimated_sigma_px, g.stated_sigma_px));
  if (r.estimator == "mle" && r.noise.empty() && r.variance_factor > 4.0)
    w.push_back(strprintf("Residuals are %.1fx the stated detection noise (chi2/dof = %.2f): the detector underestimates its "
                          "noise or the model misses something (distortion, a moving pattern, timing skew).",
                          std::sqrt(r.variance_factor), r.variance_factor));
  return w;
}

json result_to_json(const SessionResult& s) {
  json out = to_json(s.calibration.result);
  out["stage"] = "result";
  out["format"] = kResultFormatName;
  out["format_version"] = kResultFormatVersion;
  out["session"] = s.session;
  out["rig_id"] = s.rig_id;
  out["software_version"] = s.software_version;
  out["created_utc"] = s.created_utc;
  out["num_poses"] = s.num_poses;
  out["distortion_model"] = std::string(to_string(s.calibration.result.state.camera.intrinsics.distortion));
  out["accepted_views"] = s.calibration.accepted;
  json rejected = json::array(), tests = json::array(), quality = json::array(), geometry = json::array();
  for (const auto& r : s.calibration.rejected)
    rejected.push_back({{"id", r.view_id}, {"stage", r.stage}, {"reason", r.reason}, {"chi2", r.chi2},
                        {"residuals", r.residuals}, {"threshold", r.threshold}});
  for (const auto& t : s.calibration.tests)
    tests.push_back({{"id", t.view_id}, {"chi2", t.chi2}, {"residuals", t.residuals}, {"threshold", t.threshold}, {"tail_factor", t.tail_factor},
                     {"rejected", t.rejected}});
  for (const auto& q : s.quality) quality.push_back({{"name", q.name}, {"passed", q.passed}, {"detail", q.detail}});
  for (const auto& g : s.geometry)
    geometry.push_back({{"id", g.view_id}, {"accepted", g.accepted}, {"tilt_deg", g.tilt_deg}, {"depth_m", g.depth_m},
                        {"v_min", g.v_min}, {"v_max", g.v_max}, {"missing_markers", g.missing_markers}});
  out["rejected_views"] = rejected;
  out["view_tests"] = tests;
  out["rejection"] = {{"distortion_model", std::string(to_string(s.calibration.rejection_distortion))},
                      {"edge_variance_factor", s.calibration.rejection_noise.edges},
                      {"marker_variance_factor", s.calibration.rejection_noise.markers}};
  out["quality"] = {{"passed", s.quality_passed}, {"checks", quality}};
  out["pose_geometry"] = geometry;
  out["warnings"] = s.warnings;
  if (s.guidance) {
    const Guidance& g = *s.guidance;
    json gj = {{"poses", g.poses}, {"sigma_f_px", std::isfinite(g.sigma_f_px) ? json(g.sigma_f_px) : json(nullptr)},
               {"sigma_v0_px", std::isfinite(g.sigma_v0_px) ? json(g.sigma_v0_px) : json(nullptr)},
               {"enough", g.enough}, {"summary", g.summary}, {"candidates_evaluated", g.candidates_evaluated}};
    if (g.next)
      gj["next"] = {{"distance_m", g.next->distance_m}, {"tilt_deg", g.next->tilt_deg}, {"turn_deg", g.next->turn_deg},
                    {"cut_position", g.next->cut_position}, {"sensor_position", g.next->sensor_position},
                    {"frame_from_pattern", to_json(g.next->frame_from_pattern)},
                    {"predicted_sigma_f_px", g.next->predicted_sigma_f_px},
                    {"predicted_sigma_v0_px", g.next->predicted_sigma_v0_px}, {"instruction", g.next->instruction}};
    if (g.position_error) gj["position_error"] = profile_to_json(*g.position_error);
    if (g.next && g.next->predicted_position_mm > 0 && std::isfinite(g.next->predicted_position_mm))
      gj["next"]["predicted_position_mm"] = g.next->predicted_position_mm;
    out["guidance"] = gj;
  }
  if (s.accuracy) {
    const AccuracyReport& a = *s.accuracy;
    out["accuracy"] = {{"target_position_mm", a.target.position_mm}, {"working_distance_m", a.target.working_distance_m},
                       {"met", a.met}, {"within", a.within}, {"summary", a.summary}, {"position_error", profile_to_json(a.profile)}};
  }
  return out;
}

std::string result_to_opencv_yaml(const SessionResult& s) {
  const CalibrationResult& r = s.calibration.result;
  const LineScanIntrinsics& in = r.state.camera.intrinsics;
  cv::FileStorage fs(".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  fs.writeComment("lscal calibration result. Units: pixels (_px), metres (_m), radians (_rad). "
                  "Line-scan model: v = f d(s) + v0, s = Y/Z in the line camera frame, d(s) = s + k0 s^2 + k1 s^3 + k2 s^5 + k3 s^7. "
                  "x_line = R(line_from_frame_rotation_vector_rad) x_frame + line_from_frame_translation_m.");
  fs << "format" << kResultFormatName << "format_version" << kResultFormatVersion;
  fs << "session" << s.session << "rig_id" << s.rig_id << "software_version" << s.software_version
     << "created_utc" << s.created_utc;
  fs << "estimator" << r.estimator << "success" << static_cast<int>(r.success) << "quality_passed"
     << static_cast<int>(s.quality_passed);
  fs << "distortion_model" << std::string(to_string(in.distortion));
  fs << "sensor_pixels" << in.sensor_pixels;
  fs << "f_px" << in.f << "f_stddev_px" << r.parameters.stddev("f");
  fs << "v0_px" << in.v0 << "v0_stddev_px" << r.parameters.stddev("v0");
  fs << "k" << cv::Mat(1, 4, CV_64F, const_cast<double*>(in.k.data())).clone();
  const Eigen::Vector3d rv = r.state.camera.line_from_frame.rotation_vector();
  const Eigen::Vector3d t = r.state.camera.line_from_frame.translation;
  fs << "line_from_frame_rotation_vector_rad" << (cv::Mat_<double>(3, 1) << rv[0], rv[1], rv[2]);
  fs << "line_from_frame_translation_m" << (cv::Mat_<double>(3, 1) << t[0], t[1], t[2]);
  fs << "frame_camera_matrix" << (cv::Mat_<double>(3, 3) << r.state.frame_camera.fx(), 0, r.state.frame_camera.cx(), 0,
                                  r.state.frame_camera.fy(), r.state.frame_camera.cy(), 0, 0, 1);
  const std::vector<double> dist = r.state.frame_camera.opencv_distortion();
  fs << "frame_distortion" << cv::Mat(dist, true).reshape(1, 1);
  fs << "parameters" << "[";
  for (size_t i = 0; i < r.parameters.names.size(); ++i)
    fs << "{" << "name" << r.parameters.names[i] << "unit" << r.parameters.units[i] << "value"
       << r.parameters.values[static_cast<Eigen::Index>(i)] << "stddev" << r.parameters.stddev(r.parameters.names[i]) << "}";
  fs << "]";
  if (r.parameters.valid) {
    const Eigen::MatrixXd corr = r.parameters.correlation();
    cv::Mat m(static_cast<int>(corr.rows()), static_cast<int>(corr.cols()), CV_64F);
    for (int i = 0; i < m.rows; ++i)
      for (int j = 0; j < m.cols; ++j) m.at<double>(i, j) = corr(i, j);
    fs << "correlation" << m;
  }
  auto summary = [&](const char* name, const ResidualSummary& rs) {
    fs << name << "{" << "count" << rs.count << "rms_px" << rs.rms << "median_abs_px" << rs.median_abs << "max_abs_px"
       << rs.max_abs << "}";
  };
  summary("edge_residuals", r.edges);
  summary("marker_residuals", r.markers);
  fs << "chi2" << r.chi2 << "degrees_of_freedom" << r.degrees_of_freedom << "variance_factor" << r.variance_factor;
  fs << "noise_groups" << "[";
  for (const NoiseGroup& g : r.noise)
    fs << "{" << "name" << g.name << "residuals" << g.residuals << "stated_sigma_px" << g.stated_sigma_px << "variance_factor"
       << g.variance_factor << "estimated_sigma_px" << g.estimated_sigma_px << "estimated" << static_cast<int>(g.estimated) << "}";
  fs << "]";
  fs << "views" << "[";
  for (const auto& v : r.views)
    fs << "{" << "id" << v.view_id << "edge_rms_px" << v.edge_rms << "marker_rms_px" << v.marker_rms << "chi2" << v.chi2 << "}";
  fs << "]";
  fs << "rejected_views" << "[";
  for (const auto& rv2 : s.calibration.rejected) fs << "{" << "id" << rv2.view_id << "stage" << rv2.stage << "reason" << rv2.reason << "}";
  fs << "]";
  fs << "warnings" << "[";
  for (const auto& w : s.warnings) fs << w;
  fs << "]";
  return fs.releaseAndGetString();
}

Status write_result_files(const std::filesystem::path& directory, const SessionResult& result) {
  if (Status st = write_file_atomically(directory / "result.json", result_to_json(result).dump(2) + "\n"); !st) return st;
  return write_file_atomically(directory / "result.yaml", result_to_opencv_yaml(result));
}

RigCalibration rig_calibration_of(const SessionResult& result) {
  const CalibrationResult& r = result.calibration.result;
  RigCalibration cal;
  cal.camera = r.state.camera;
  cal.f_stddev_px = r.parameters.stddev("f");
  cal.v0_stddev_px = r.parameters.stddev("v0");
  cal.session = result.session;
  cal.calibrated_utc = result.created_utc;
  // The full covariance of every calibrated parameter, for verification and differences, with
  // the noise it was computed with: the estimated factors per group and the redundancy each was
  // estimated with (verify's F-tests), or the stated noise (factors 1, exact) when it was trusted.
  if (r.parameters.valid) cal.covariance = r.parameters;
  for (const NoiseGroup& g : r.noise) {
    if (g.name == "edges") cal.edge_variance_factor = g.variance_factor, cal.edge_redundancy = g.estimated ? g.redundancy : 0.0;
    if (g.name == "markers") cal.marker_variance_factor = g.variance_factor, cal.marker_redundancy = g.estimated ? g.redundancy : 0.0;
  }
  return cal;
}

Expected<RigUpdate> update_rig_file(const std::filesystem::path& path, RigFile rig, const SessionResult& result) {
  RigUpdate u;
  if (!result.quality_passed) {
    u.message = "rig file not updated: the result failed its quality checks";
    return u;
  }
  rig.calibration = rig_calibration_of(result);
  // A calibration that refined the frame camera stores it: its covariance names frame.* values.
  const auto& names = rig.calibration->covariance.names;
  if (std::any_of(names.begin(), names.end(), [](const std::string& n) { return n.rfind("frame.", 0) == 0; }))
    rig.frame_camera = result.calibration.result.state.frame_camera;
  if (Status s = rig.check(); !s) return s.error().with_context("rig file " + path.string());
  if (Status s = write_file_atomically(path, rig_to_yaml(rig)); !s) return s.error().with_context("rig file " + path.string());
  u.updated = true;
  u.message = "rig file " + path.string() + " updated";
  return u;
}

}  // namespace lscal
