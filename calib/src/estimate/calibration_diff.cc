#include "lscal/calib/estimate/calibration_diff.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>

#include "core/strprintf.h"
#include "lscal/calib/estimate/model_selection.h"
#include "lscal/calib/estimate/rig_parameters.h"
#include "lscal/calib/estimate/view_rejection.h"

namespace lscal {

using detail::strprintf;

Status DiffOptions::check() const {
  if (Status s = kAlphaLimits.check("diff.alpha", alpha); !s) return s;
  if (Status s = AccuracyTarget::kWorkingDistanceMLimits.check("diff.working_distance_m", working_distance_m); !s) return s;
  if (samples < 2) return Error(ErrorCode::kInvalidArgument, "diff.samples: at least 2 sensor positions");
  return Status::ok();
}

namespace {

// The covariance of `c` over `names` (zero rows and columns for parameters it does not estimate).
Eigen::MatrixXd embedded(const ReferenceCalibration& c, const std::vector<std::string>& names) {
  const Eigen::Index n = static_cast<Eigen::Index>(names.size());
  Eigen::MatrixXd S = Eigen::MatrixXd::Zero(n, n);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < n; ++j) {
      const int a = c.parameters.index(names[static_cast<size_t>(i)]), b = c.parameters.index(names[static_cast<size_t>(j)]);
      if (a >= 0 && b >= 0) S(i, j) = c.parameters.covariance(a, b);
    }
  return S;
}

// The redundancy a calibration's covariance was estimated with: its smallest estimated group
// (0: every factor exact).
double covariance_redundancy(const ReferenceCalibration& c) {
  double nu = 0.0;
  for (double r : {c.edge_redundancy, c.marker_redundancy})
    if (r > 0) nu = nu > 0 ? std::min(nu, r) : r;
  return nu;
}

// Satterthwaite: the degrees of freedom of wa ca + wb cb with ca, cb estimated with nu_a, nu_b
// (0: exact, no contribution); 0 when both are exact.
double satterthwaite(double wa, double nu_a, double wb, double nu_b) {
  const double den = (nu_a > 0 ? wa * wa / nu_a : 0.0) + (nu_b > 0 ? wb * wb / nu_b : 0.0);
  return den > 0 ? (wa + wb) * (wa + wb) / den : 0.0;
}

// p value and threshold of `statistic` with `dof`: chi-square, or F(dof, nu) of statistic / dof.
void test(double statistic, int dof, double nu, double alpha, double* p, double* threshold) {
  if (nu > 0) {
    *p = f_distribution_survival(statistic / dof, dof, nu);
    if (threshold) *threshold = dof * f_distribution_quantile_upper(alpha, dof, nu);
  } else {
    *p = chi_square_survival(statistic, dof);
    if (threshold) *threshold = chi_square_quantile_upper(alpha, dof);
  }
}

}  // namespace

bool any_significant(const CalibrationDifference& d) {
  return d.significant || std::any_of(d.parameters.begin(), d.parameters.end(), [](const ParameterDifference& p) { return p.significant; });
}

Expected<CalibrationDifference> compare_calibrations(const ReferenceCalibration& a, const ReferenceCalibration& b,
                                                     const DiffOptions& options) {
  if (Status s = options.check(); !s) return s.error();
  for (const ReferenceCalibration* c : {&a, &b})
    if (!c->parameters.valid)
      return Error(ErrorCode::kInvalidArgument,
                   std::string(c == &a ? "the first" : "the second") + " calibration has no covariance" +
                       (c->missing_covariance_reason.empty() ? "" : " (" + c->missing_covariance_reason + ")") +
                       ": differences cannot be judged without the uncertainty of both");
  std::vector<std::string> names = a.parameters.names;
  for (const auto& n : b.parameters.names)
    if (a.parameters.index(n) < 0) names.push_back(n);
  const Eigen::Index n = static_cast<Eigen::Index>(names.size());
  const Eigen::MatrixXd Sa = embedded(a, names), Sb = embedded(b, names);

  CalibrationDifference out;
  out.alpha = options.alpha;
  out.working_distance_m = options.working_distance_m;
  Eigen::VectorXd d(n);
  const double per_parameter = options.alpha / static_cast<double>(n);
  const double nu_a = covariance_redundancy(a), nu_b = covariance_redundancy(b);
  for (Eigen::Index i = 0; i < n; ++i) {
    const std::string& name = names[static_cast<size_t>(i)];
    auto va = rig_parameter(name, a.camera, a.frame_camera), vb = rig_parameter(name, b.camera, b.frame_camera);
    if (!va) return va.error();
    if (!vb) return vb.error();
    ParameterDifference p;
    p.name = name;
    p.unit = rig_parameter_unit(name);
    p.a = *va;
    p.b = *vb;
    p.sigma_a = std::sqrt(Sa(i, i));
    p.sigma_b = std::sqrt(Sb(i, i));
    p.difference = p.b - p.a;
    p.sigma = std::hypot(p.sigma_a, p.sigma_b);
    p.z = p.difference / p.sigma;
    p.denominator_dof = satterthwaite(Sa(i, i), nu_a, Sb(i, i), nu_b);
    test(p.z * p.z, 1, p.denominator_dof, per_parameter, &p.p_value, nullptr);
    p.significant = p.p_value < per_parameter;
    d[i] = p.difference;
    out.parameters.push_back(p);
  }
  const Eigen::LLT<Eigen::MatrixXd> llt(Sa + Sb);
  if (llt.info() != Eigen::Success) return Error(ErrorCode::kDegenerate, "the combined covariance is not positive definite");
  out.statistic = d.dot(llt.solve(d));
  out.dof = static_cast<int>(n);
  out.denominator_dof = satterthwaite(llt.solve(Sa).trace(), nu_a, llt.solve(Sb).trace(), nu_b);
  test(out.statistic, out.dof, out.denominator_dof, options.alpha, &out.p_value, &out.threshold);
  out.significant = out.p_value < options.alpha;

  // On the object: the working plane of a, held fixed.
  const WorkingPlane plane = working_plane(a.camera, options.working_distance_m);
  auto steps = [](const ReferenceCalibration& c) {
    return Eigen::VectorXd((1e-3 * c.parameters.covariance.diagonal().cwiseSqrt()).cwiseMax(1e-12));
  };
  const Eigen::VectorXd ha = steps(a), hb = steps(b);
  for (double v : sensor_samples(a.camera.intrinsics, options.samples)) {
    auto pa = point_on_plane(a.camera, plane, v), pb = point_on_plane(b.camera, plane, v);
    auto Ja = point_on_plane_jacobian(a.camera, a.parameters.names, ha, plane, v);
    auto Jb = point_on_plane_jacobian(b.camera, b.parameters.names, hb, plane, v);
    if (!pa) return pa.error();
    if (!pb) return pb.error();
    if (!Ja) return Ja.error();
    if (!Jb) return Jb.error();
    const Eigen::Matrix2d C = *Ja * a.parameters.covariance * Ja->transpose() + *Jb * b.parameters.covariance * Jb->transpose();
    PlaneDisplacement p;
    p.v_px = v;
    p.along_mm = 1e3 * ((*pb)[0] - (*pa)[0]);
    p.across_mm = 1e3 * ((*pb)[1] - (*pa)[1]);
    p.sigma_along_mm = 1e3 * std::sqrt(std::max(0.0, C(0, 0)));
    p.sigma_across_mm = 1e3 * std::sqrt(std::max(0.0, C(1, 1)));
    if (out.displacement.empty() || std::abs(p.across_mm) > std::abs(out.largest_across.across_mm)) out.largest_across = p;
    if (out.displacement.empty() || std::abs(p.along_mm) > std::abs(out.largest_along.along_mm)) out.largest_along = p;
    out.displacement.push_back(p);
  }

  std::string text = out.significant ? "Significant difference" : "No significant difference";
  if (out.denominator_dof > 0)
    text += strprintf(": joint F = %.1f / %d = %.2f against F(%d, %.0f) (the stored noise is estimated; p = %.3g, level %.3g %%)", out.statistic,
                      out.dof, out.statistic / out.dof, out.dof, out.denominator_dof, out.p_value, 100 * options.alpha);
  else
    text += strprintf(": joint chi2 = %.1f / %d dof (p = %.3g, level %.3g %%)", out.statistic, out.dof, out.p_value, 100 * options.alpha);
  std::string which;
  for (const auto& p : out.parameters)
    if (p.significant)
      which += (which.empty() ? "" : ", ") + p.name + strprintf(" %+.1f sigma", p.z) + " (" + parameter_amount_text(p.difference, p.unit) +
               " +- " + parameter_amount_text(p.sigma, p.unit) + ")";
  if (!which.empty()) {
    text += "; differing at " + strprintf("%.3g %%", 100 * per_parameter) + " each: " + which;
  } else if (!out.parameters.empty()) {
    // No parameter alone: the difference lies across correlated parameters; the largest still guides.
    const ParameterDifference* top = &out.parameters[0];
    for (const auto& p : out.parameters)
      if (std::abs(p.z) > std::abs(top->z)) top = &p;
    text += "; no parameter differs alone at " + strprintf("%.3g %%", 100 * per_parameter) + ", the largest is " + top->name +
            strprintf(" %+.1f sigma", top->z) + " (" + parameter_amount_text(top->difference, top->unit) + " +- " +
            parameter_amount_text(top->sigma, top->unit) + ")";
  }
  text += strprintf(". On a plane at %.3g m the view plane moves by up to %+.3g +- %.2g mm across (sensor pixel %.0f) and the "
                    "point a pixel sees by up to %+.3g +- %.2g mm along the line (pixel %.0f).",
                    options.working_distance_m, out.largest_across.across_mm, out.largest_across.sigma_across_mm,
                    out.largest_across.v_px, out.largest_along.along_mm, out.largest_along.sigma_along_mm, out.largest_along.v_px);
  out.summary = text;
  return out;
}

}  // namespace lscal
