#include "lscal/calib/session/verification_io.h"

#include <cmath>

namespace lscal {

using nlohmann::json;

namespace {

// Infinity (a parameter the poses say nothing about) as null: JSON has no infinity.
json finite_or_null(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json test_to_json(const VerificationTest& t) {
  return {{"name", t.name},   {"made", t.made},           {"statistic", t.statistic}, {"dof", t.dof},
          {"p_value", t.p_value}, {"threshold", t.threshold}, {"rejected", t.rejected},
          {"denominator_dof", t.denominator_dof}, {"scale", t.scale}};
}

}  // namespace

Expected<ReferenceCalibration> reference_calibration(const RigFile& rig, const std::string& source) {
  if (!rig.calibration)
    return Error(ErrorCode::kInvalidArgument, source + ": the rig file has no calibration to verify against: calibrate the rig "
                                                       "first (lscal calibrate SESSION --rig-out " + source + ")");
  const RigCalibration& c = *rig.calibration;
  ReferenceCalibration ref;
  ref.camera = c.camera;
  ref.frame_camera = rig.frame_camera;
  ref.parameters = c.covariance;
  ref.edge_variance_factor = c.edge_variance_factor;
  ref.marker_variance_factor = c.marker_variance_factor;
  ref.edge_redundancy = c.edge_redundancy;
  ref.marker_redundancy = c.marker_redundancy;
  if (!c.covariance.valid)
    ref.missing_covariance_reason = source + " has no calibration.covariance (written before lscal stored it); recalibrate "
                                             "to store it";
  return ref;
}

json verification_to_json(const VerificationRecord& rec) {
  const VerificationResult& v = rec.result;
  json params = json::array(), views = json::array(), skipped = json::array();
  for (const ParameterCheck& c : v.parameters)
    params.push_back({{"name", c.name}, {"unit", c.unit}, {"stored", c.stored}, {"stored_sigma", c.stored_sigma},
                      {"shift", c.shift}, {"shift_sigma", finite_or_null(c.shift_sigma)}, {"z", c.z},
                      {"information_ratio", c.information_ratio}, {"detectable_shift", finite_or_null(c.detectable_shift)},
                      {"testable", c.testable}, {"reestimated", c.reestimated}});
  for (const VerifiedView& w : v.views)
    views.push_back({{"id", w.id}, {"residuals", w.residuals}, {"chi2", w.chi2}, {"edge_rms_px", w.edge_rms_px},
                     {"marker_rms_px", w.marker_rms_px}});
  for (const SkippedView& s : v.skipped) skipped.push_back({{"id", s.id}, {"reason", s.reason}});
  json out = {{"format", kVerificationFormatName},
              {"format_version", kVerificationFormatVersion},
              {"session", rec.session},
              {"rig_file", rec.rig_file},
              {"rig_id", rec.rig_id},
              {"calibrated_utc", rec.calibrated_utc},
              {"created_utc", rec.created_utc},
              {"software_version", rec.software_version},
              {"verdict", to_string(v.verdict)},
              {"alpha", v.alpha},
              {"residual_test", test_to_json(v.residual_test)},
              {"drift_test", test_to_json(v.drift_test)},
              {"moved", v.moved ? json(*v.moved) : json(nullptr)},
              {"also_consistent", v.also_consistent},
              {"testable", v.testable},
              {"untestable", v.untestable},
              {"parameters", params},
              {"views", views},
              {"skipped_views", skipped},
              {"summary", v.summary}};
  return out;
}

json difference_to_json(const CalibrationDifference& d, const std::string& rig_a, const std::string& rig_b) {
  json params = json::array(), profile = json::array();
  for (const ParameterDifference& p : d.parameters)
    params.push_back({{"name", p.name}, {"unit", p.unit}, {"a", p.a}, {"b", p.b}, {"sigma_a", p.sigma_a}, {"sigma_b", p.sigma_b},
                      {"difference", p.difference}, {"sigma", p.sigma}, {"z", p.z}, {"p_value", p.p_value},
                      {"denominator_dof", p.denominator_dof}, {"significant", p.significant}});
  auto point = [](const PlaneDisplacement& p) {
    return json{{"v_px", p.v_px}, {"along_mm", p.along_mm}, {"across_mm", p.across_mm}, {"sigma_along_mm", p.sigma_along_mm},
                {"sigma_across_mm", p.sigma_across_mm}};
  };
  for (const PlaneDisplacement& p : d.displacement) profile.push_back(point(p));
  return {{"format", "lscal-difference"},
          {"format_version", 1},
          {"a", rig_a},
          {"b", rig_b},
          {"significant", d.significant},
          {"statistic", d.statistic},
          {"dof", d.dof},
          {"p_value", d.p_value},
          {"threshold", d.threshold},
          {"denominator_dof", d.denominator_dof},
          {"alpha", d.alpha},
          {"parameters", params},
          {"working_distance_m", d.working_distance_m},
          {"displacement", profile},
          {"largest_across", point(d.largest_across)},
          {"largest_along", point(d.largest_along)},
          {"summary", d.summary}};
}

}  // namespace lscal
