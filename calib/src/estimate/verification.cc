#include "lscal/calib/estimate/verification.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include <ceres/solver.h>
#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "core/strprintf.h"
#include "estimate/calibration_problem.h"
#include "lscal/calib/core/singular_vectors.h"
#include "lscal/calib/estimate/model_selection.h"
#include "lscal/calib/estimate/rig_parameters.h"
#include "lscal/calib/estimate/view_rejection.h"
#include "lscal/calib/measure/pose_estimation.h"

namespace lscal {

using detail::strprintf;

Status VerificationOptions::check() const {
  if (Status s = kAlphaLimits.check("verify.alpha", alpha); !s) return s;
  if (Status s = kMinInformationRatioLimits.check("verify.min_information_ratio", min_information_ratio); !s) return s;
  if (max_iterations < 1) return Error(ErrorCode::kInvalidArgument, "verify.max_iterations: must be at least 1");
  return Status::ok();
}

const char* to_string(Verdict v) {
  switch (v) {
    case Verdict::kPass: return "pass";
    case Verdict::kRecalibrate: return "recalibrate";
    case Verdict::kCannotTest: return "cannot-test";
  }
  return "cannot-test";
}

namespace {

// z of the standard normal's upper tail probability p.
double normal_upper_quantile(double p) { return std::sqrt(chi_square_quantile_upper(2.0 * p, 1)); }
constexpr double kZ80 = 0.8416212335729143;  // power 80 %

// The test of `statistic` with `dof` at level p: chi-square, or F(dof, nu) of statistic / dof
// when the noise is estimated with nu degrees of freedom; the statistic is divided by `scale`
// first (the residual test's moment match, residual_reference below).
void decide(VerificationTest* t, double p, double nu, double scale = 1.0) {
  t->denominator_dof = nu > 0 ? nu : 0.0;
  t->scale = scale;
  if (!(nu > 0)) {
    t->p_value = chi_square_survival(t->statistic / scale, t->dof);
    t->threshold = scale * chi_square_quantile_upper(p, t->dof);
  } else {
    const double d1 = t->dof;
    t->p_value = f_distribution_survival(t->statistic / (scale * d1), d1, nu);
    // The F quantile by bisection on the survival function (decreasing in x).
    double lo = 0.0, hi = 1.0;
    while (f_distribution_survival(hi, d1, nu) > p && hi < 1e12) hi *= 2;
    for (int i = 0; i < 200 && hi - lo > 1e-12 * hi; ++i) {
      const double mid = 0.5 * (lo + hi);
      (f_distribution_survival(mid, d1, nu) > p ? lo : hi) = mid;
    }
    t->threshold = scale * d1 * hi;
  }
  t->rejected = t->p_value < p;
}

// The new poses linearised at `camera`: their poses fitted with the stored parameters held, the
// residuals z and Jacobian A projected onto the space the poses leave.
struct Linearised {
  Eigen::VectorXd z;    // Q^T r
  Eigen::MatrixXd A;    // Q^T J_theta, columns in the reference's parameter order
  // Q_g^T Q_g of the rows of Q in the edge and the marker group: z's covariance when only that
  // group's noise is there (they sum to I without other groups).
  Eigen::MatrixXd edge_gram, marker_gram;
  std::vector<VerifiedView> views;
};

// The problem's configuration for the reference: its distortion model, and the frame-camera
// parameters it refined free.
detail::ProblemConfig config_for(const ReferenceCalibration& ref) {
  detail::ProblemConfig config;
  config.distortion = ref.camera.intrinsics.distortion;
  std::array<bool, FrameCamera::kNumParams> frame_free{};
  for (const auto& name : ref.parameters.names)
    for (int i = 0; i < FrameCamera::kNumParams; ++i)
      if (name == std::string("frame.") + frame_parameter_name(i)) frame_free[static_cast<size_t>(i)] = true;
  config.refine_frame = std::count(frame_free.begin(), frame_free.end(), true) > 0;
  config.frame_free = frame_free;
  return config;
}

Expected<Linearised> linearise(const CalibrationInput& input, const detail::ProblemConfig& config, const LineScanCamera& camera,
                               const FrameCamera& frame, const std::vector<Rigid3d>& poses, const std::vector<int>& order) {
  CalibrationState state;
  state.camera = camera;
  state.frame_camera = frame;
  state.frame_from_pattern = poses;
  detail::CalibrationProblem problem(input, state, config);

  problem.set_reported_constant(true);
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = 100;
  so.function_tolerance = 1e-14;
  so.gradient_tolerance = 1e-16;
  so.parameter_tolerance = 1e-14;
  so.logging_type = ceres::SILENT;
  CalibrationResult fit;
  problem.solve(so, &fit);
  if (!fit.success) return Error(ErrorCode::kNotConverged, "the new poses' pattern poses did not converge: " + fit.termination);
  problem.set_reported_constant(false);

  Eigen::MatrixXd J;
  Eigen::VectorXd r;
  if (!problem.jacobian(&J, &r)) return Error(ErrorCode::kDegenerate, "the residuals of the new poses cannot be evaluated");
  const Eigen::Index p = static_cast<Eigen::Index>(order.size());
  if (J.cols() < p) return Error(ErrorCode::kInternal, "verification: the problem has fewer parameters than the reference");
  Eigen::MatrixXd Jt(J.rows(), p);
  for (Eigen::Index i = 0; i < p; ++i) Jt.col(order[static_cast<size_t>(i)]) = J.col(i);
  const Eigen::MatrixXd Jp = J.rightCols(J.cols() - p);
  const SingularVectors svd = left_singular_vectors(Jp);
  const Eigen::VectorXd& sv = svd.values;
  Eigen::Index rank = 0;
  for (Eigen::Index i = 0; i < sv.size(); ++i)
    if (sv[i] > 1e-10 * sv[0]) ++rank;
  const Eigen::MatrixXd Q = svd.vectors.rightCols(J.rows() - rank);
  Linearised out;
  out.z = Q.transpose() * r;
  out.A = Q.transpose() * Jt;
  const std::vector<int> groups = problem.jacobian_row_groups();
  if (static_cast<Eigen::Index>(groups.size()) != J.rows()) return Error(ErrorCode::kInternal, "verification: residual groups do not match the Jacobian");
  Eigen::MatrixXd Qe = Eigen::MatrixXd::Zero(Q.rows(), Q.cols()), Qm = Qe;
  for (Eigen::Index i = 0; i < Q.rows(); ++i) {
    if (groups[static_cast<size_t>(i)] == 0) Qe.row(i) = Q.row(i);
    if (groups[static_cast<size_t>(i)] == 1) Qm.row(i) = Q.row(i);
  }
  out.edge_gram = Qe.transpose() * Qe;
  out.marker_gram = Qm.transpose() * Qm;

  CalibrationResult residuals;
  detail::compute_residuals(input, problem.state(), &residuals);
  for (size_t j = 0; j < residuals.views.size(); ++j) {
    const ViewResiduals& vr = residuals.views[j];
    out.views.push_back({vr.view_id, static_cast<int>(input.views[j].edges.size() + 2 * input.views[j].markers.size()), vr.chi2,
                         vr.edge_rms, vr.marker_rms});
  }
  return out;
}

// The distribution the residual test refers its statistic to. T = |z|^2 + |u|^2 is, when linear,
// z^T C^-1 z with C = I + B B^T, B = A L: it mixes the new edges' noise, the new markers' and the
// stored parameters' uncertainty, each whitened with the stored noise of its group. If group g's
// noise is s_g times the stored one (s_g ~ nu_g / chi2(nu_g): the factor was estimated with
// redundancy nu_g), T = sum_g X_g s_g with X_g ~ chi2(k_g), k_g = tr(C^-1 C_g), sum k_g = m:
// C_edges = Q_e^T Q_e, C_markers = Q_m^T Q_m, and the stored parameters' part
// tr(C^-1 B B^T) = sum lambda / (1 + lambda) goes with the smaller redundancy (the drift test's
// conservative choice: the rig file does not say which group's noise it carries). So T / m is the
// weighted sum sum_g w_g F_g of F(k_g, nu_g) ratios, w_g = k_g / m, which is matched by its exact
// mean and variance to scale x F(m, nu) (Satterthwaite for the sum; one group gives F(m, nu_g)
// exactly). An exact group (nu_g = 0) is a chi2(k_g) / k_g. {0, 1}: every factor exact, chi2(m).
struct ResidualReference {
  double nu = 0.0;     // denominator dof (0: chi-square)
  double scale = 1.0;  // the statistic is divided by this first
  double k_e = 0.0, k_m = 0.0;  // the groups' shares of the dof
};

ResidualReference residual_reference(const Linearised& at, const Eigen::MatrixXd& L, const ReferenceCalibration& ref) {
  const double nu_e = ref.edge_redundancy, nu_m = ref.marker_redundancy;
  const double m = static_cast<double>(at.z.size());
  const Eigen::MatrixXd B = at.A * L;
  const Eigen::MatrixXd BtB = B.transpose() * B;
  const Eigen::LDLT<Eigen::MatrixXd> N(BtB + Eigen::MatrixXd::Identity(BtB.rows(), BtB.cols()));
  // tr(C^-1 G) = tr G - tr((I + B^T B)^-1 B^T G B) (Woodbury).
  auto share = [&](const Eigen::MatrixXd& G) { return G.trace() - N.solve(B.transpose() * G * B).trace(); };
  double k_e = share(at.edge_gram), k_m = share(at.marker_gram);
  const double k_prior = N.solve(BtB).trace();
  (nu_e > 0 && (!(nu_m > 0) || nu_e <= nu_m) ? k_e : k_m) += k_prior;
  if (!(nu_e > 0) && !(nu_m > 0)) return {0.0, 1.0, k_e, k_m};
  // Mean and variance of F(d1, d2) (d2 = 0: chi2(d1) / d1); finite for d2 > 4.
  auto f_mean = [](double d2) { return d2 > 0 ? d2 / (d2 - 2.0) : 1.0; };
  auto f_var = [](double d1, double d2) {
    return d2 > 0 ? 2.0 * d2 * d2 * (d1 + d2 - 2.0) / (d1 * (d2 - 2.0) * (d2 - 2.0) * (d2 - 4.0)) : 2.0 / d1;
  };
  double mean = 0.0, var = 0.0;
  for (const auto& [k, nu] : {std::pair{k_e, nu_e}, std::pair{k_m, nu_m}}) {
    if (!(k > 0)) continue;
    if (nu > 0 && !(nu > 4.0)) return {std::max(nu, 1e-3), 1.0, k_e, k_m};  // too little redundancy for moments: that group's F
    const double w = k / m;
    mean += w * f_mean(nu);
    var += w * w * f_var(k, nu);
  }
  // scale x F(m, nu) has CV^2 = 2 (m + nu - 2) / (m (nu - 4)), decreasing in nu towards 2 / m.
  const double cv2 = var / (mean * mean);
  auto cv2_of = [m](double nu) { return 2.0 * (m + nu - 2.0) / (m * (nu - 4.0)); };
  if (!(cv2 > 2.0 / m * (1.0 + 1e-9))) return {0.0, mean, k_e, k_m};  // as light-tailed as chi2(m) / m: its scaled chi-square
  double lo = 4.0, hi = 8.0;
  while (cv2_of(hi) > cv2 && hi < 1e9) hi *= 2.0;
  for (int i = 0; i < 200 && hi - lo > 1e-10 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (cv2_of(mid) > cv2 ? lo : hi) = mid;
  }
  const double nu = 0.5 * (lo + hi);
  return {nu, mean / f_mean(nu), k_e, k_m};
}

}  // namespace

Expected<VerificationResult> verify_calibration(const CalibrationInput& poses, const ReferenceCalibration& ref,
                                                const VerificationOptions& options) {
  if (Status s = options.check(); !s) return s.error();
  if (Status s = poses.check(); !s) return s.error();
  if (Status s = ref.camera.intrinsics.check(); !s) return s.error().with_context("the stored calibration");
  if (!(ref.edge_variance_factor > 0) || !(ref.marker_variance_factor > 0))
    return Error(ErrorCode::kInvalidArgument, "the stored calibration's noise variance factors must be positive");
  if (!(ref.edge_redundancy >= 0) || !(ref.marker_redundancy >= 0))
    return Error(ErrorCode::kInvalidArgument, "the stored calibration's noise redundancies must be zero (exact factors) or positive");
  VerificationResult out;
  out.alpha = options.alpha;

  // The new observations with the noise the stored calibration found for its own images.
  CalibrationInput input = poses;
  input.frame_camera = ref.frame_camera;
  input.views.clear();
  input.frame_calibration_views.clear();
  input.frame_prior.reset();
  std::vector<Rigid3d> pattern_poses;
  for (const ViewObservations& v : poses.views) {
    if (v.edges.empty()) {
      out.skipped.push_back({v.id, "no line-scan edges were detected: the pose says nothing about the line camera"});
      continue;
    }
    auto pose = estimate_pattern_pose(ref.frame_camera, poses.pattern, v.markers);
    if (!pose) {
      out.skipped.push_back({v.id, "no pattern pose from the frame image: " + pose.error().message});
      continue;
    }
    ViewObservations scaled = v;
    for (EdgeObservation& e : scaled.edges) e.sigma *= std::sqrt(ref.edge_variance_factor);
    for (MarkerObservation& m : scaled.markers) m.covariance *= ref.marker_variance_factor;
    input.views.push_back(std::move(scaled));
    pattern_poses.push_back(pose->frame_from_pattern);
  }
  if (input.views.empty())
    return Error(ErrorCode::kDegenerate, "no usable pose to verify with" +
                                             (out.skipped.empty() ? std::string() : ": " + out.skipped[0].id + ": " + out.skipped[0].reason));

  // The drift test's information comes from the line-scan edges (the stored parameters enter
  // their residuals; the markers mostly fix the new pattern poses), while the stored covariance
  // carries both groups' noise: it takes the smallest estimated redundancy (conservative). The
  // residual test's denominator dof follows from the groups' shares of its statistic (below).
  double nu_drift = 0.0;
  for (double r : {ref.edge_redundancy, ref.marker_redundancy})
    if (r > 0) nu_drift = nu_drift > 0 ? std::min(nu_drift, r) : r;

  // The problem's parameters in the reference's order.
  // Without a covariance (an old rig file) the residuals are still computed, for the user.
  ParameterCovariance P = ref.parameters;
  CalibrationState probe;
  probe.camera = ref.camera;
  probe.frame_camera = ref.frame_camera;
  probe.frame_from_pattern = pattern_poses;
  std::vector<int> order;  // problem column i -> reference index
  const detail::ProblemConfig config = config_for(ref);
  {
    detail::CalibrationProblem problem(input, probe, config);
    const ParameterCovariance described = problem.describe();
    if (!P.valid) P = described;
    for (const auto& name : described.names) {
      const int i = P.index(name);
      if (i < 0)
        return Error(ErrorCode::kInvalidArgument, "the stored calibration has no value for parameter '" + name +
                                                      "' of its distortion model " + std::string(to_string(ref.camera.intrinsics.distortion)));
      order.push_back(i);
    }
    if (order.size() != P.names.size())
      return Error(ErrorCode::kInvalidArgument, "the stored calibration lists parameters the rig model does not have");
  }
  const Eigen::Index p = static_cast<Eigen::Index>(P.names.size());

  auto lin = linearise(input, config, ref.camera, ref.frame_camera, pattern_poses, order);
  if (!lin) return lin.error();
  out.views = lin->views;
  const Eigen::Index m = lin->z.size();
  for (Eigen::Index i = 0; i < p; ++i) {
    ParameterCheck c;
    c.name = P.names[static_cast<size_t>(i)];
    c.unit = P.units.size() > static_cast<size_t>(i) ? P.units[static_cast<size_t>(i)] : rig_parameter_unit(c.name);
    c.stored = P.values[i];
    c.stored_sigma = P.valid ? std::sqrt(std::max(0.0, P.covariance(i, i))) : 0.0;
    c.reestimated = c.stored;
    out.parameters.push_back(c);
  }
  auto residual_text = [&] {
    double ss = 0;
    int n = 0;
    for (const auto& v : out.views) ss += v.chi2, n += v.residuals;
    return strprintf("%zu pose%s (%d residuals, whitened sum of squares %.1f under the stored parameters)", out.views.size(),
                     out.views.size() == 1 ? "" : "s", n, ss);
  };
  if (!P.valid) {
    out.verdict = Verdict::kCannotTest;
    out.summary = "Cannot test: " + (ref.missing_covariance_reason.empty() ? std::string("the stored calibration has no covariance")
                                                                           : ref.missing_covariance_reason) +
                  ". Without the stored parameters' uncertainty neither the residual test nor the drift test can be made; " +
                  residual_text() + ".";
    for (const auto& c : out.parameters) out.untestable.push_back(c.name);
    return out;
  }
  if (m == 0) {
    out.verdict = Verdict::kCannotTest;
    out.summary = "Cannot test: the new poses have no redundancy beyond their own pattern poses (" + residual_text() + ").";
    for (const auto& c : out.parameters) out.untestable.push_back(c.name);
    return out;
  }

  const Eigen::MatrixXd& S = P.covariance;
  const Eigen::MatrixXd& A = lin->A;
  const double half = 0.5 * options.alpha;
  // The stored covariance as S = L L^T, in correlation scale for conditioning: theta = theta_s + L u
  // makes the stored calibration a unit-Gaussian prior on u.
  const Eigen::VectorXd sd = S.diagonal().cwiseMax(0.0).cwiseSqrt();
  if ((sd.array() <= 0).any()) return Error(ErrorCode::kInvalidArgument, "the stored covariance has a zero variance");
  const Eigen::MatrixXd R = sd.cwiseInverse().asDiagonal() * S * sd.cwiseInverse().asDiagonal();
  const Eigen::LLT<Eigen::MatrixXd> Rllt(R);
  if (Rllt.info() != Eigen::Success) return Error(ErrorCode::kInvalidArgument, "the stored covariance is not positive definite");
  const Eigen::MatrixXd L = sd.asDiagonal() * Eigen::MatrixXd(Rllt.matrixL());

  // The combined estimate: Gauss-Newton on |z(theta)|^2 + |u|^2, the new poses' pattern poses
  // refitted at every step. Linearising at this point rather than at theta_s keeps both tests
  // right when the stored parameters are uncertain enough for the model to bend over their sigma.
  Eigen::VectorXd u = Eigen::VectorXd::Zero(p);
  Linearised at = *lin;
  for (int it = 0; it < options.max_iterations; ++it) {
    const Eigen::MatrixXd Au = at.A * L;
    const Eigen::VectorXd step =
        -(Au.transpose() * Au + Eigen::MatrixXd::Identity(p, p)).ldlt().solve(Au.transpose() * at.z + u);
    LineScanCamera camera = ref.camera;
    FrameCamera frame = ref.frame_camera;
    if (Status st = set_rig_parameters(P.names, P.values + L * (u + step), &camera, &frame); !st) return st.error();
    auto next = linearise(input, config, camera, frame, pattern_poses, order);
    if (!next) break;  // keep the last good point
    at = *next;
    u += step;
    if (!(step.cwiseAbs().maxCoeff() > 1e-6)) break;
  }

  // 1. The residual test: the combined fit's cost, chi2(m) under H0 (z^T (I + A S A^T)^-1 z when
  // linear).
  VerificationTest& rt = out.residual_test;
  rt.name = "residuals";
  rt.made = true;
  rt.statistic = at.z.squaredNorm() + u.squaredNorm();
  rt.dof = static_cast<int>(m);
  const ResidualReference reference = residual_reference(at, L, ref);
  decide(&rt, half, reference.nu, reference.scale);
  rt.edge_dof = reference.k_e, rt.marker_dof = reference.k_m;

  // 2. The drift test on the observable subspace: eigenvectors V of the new poses' information in
  // u (lambda_k: the share they add to the stored information along direction k). The combined
  // shift b = V^T u has variance lambda / (1 + lambda) per direction under H0.
  const Eigen::MatrixXd Au = at.A * L;
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(Au.transpose() * Au);
  const Eigen::VectorXd b = eig.eigenvectors().transpose() * u;
  VerificationTest& dt = out.drift_test;
  dt.name = "drift";
  for (Eigen::Index k = 0; k < p; ++k) {
    const double lambda = eig.eigenvalues()[k];
    if (!(lambda >= options.min_information_ratio)) continue;
    ++dt.dof;
    dt.statistic += b[k] * b[k] * (1.0 + lambda) / lambda;
  }
  if (dt.dof > 0) {
    dt.made = true;
    decide(&dt, half, nu_drift);
  }
  const Eigen::VectorXd theta = P.values + L * u;
  for (Eigen::Index i = 0; i < p; ++i) out.parameters[static_cast<size_t>(i)].reestimated = theta[i];

  // Single parameters are judged at theta_s: C = I + A S A^T is the new residuals' covariance.
  const Eigen::MatrixXd C = Eigen::MatrixXd::Identity(m, m) + A * S * A.transpose();
  const Eigen::LLT<Eigen::MatrixXd> Cllt(C);
  if (Cllt.info() != Eigen::Success) return Error(ErrorCode::kDegenerate, "verification: the residual covariance is not positive definite");
  const Eigen::VectorXd Ciz = Cllt.solve(lin->z);

  // 3. Each parameter on its own: the shift that explains the residuals best, and what is testable.
  const double z_level = normal_upper_quantile(0.5 * half);  // two-sided at alpha / 2
  for (Eigen::Index i = 0; i < p; ++i) {
    ParameterCheck& c = out.parameters[static_cast<size_t>(i)];
    const Eigen::VectorXd ai = A.col(i);
    const double info = ai.dot(Cllt.solve(ai));
    c.information_ratio = info * S(i, i);
    c.testable = c.information_ratio >= options.min_information_ratio;
    if (info > 0) {
      c.shift_sigma = 1.0 / std::sqrt(info);
      c.shift = -ai.dot(Ciz) / info;
      c.z = c.shift / c.shift_sigma;
      c.detectable_shift = (z_level + kZ80) * c.shift_sigma;
    } else {
      c.shift_sigma = c.detectable_shift = std::numeric_limits<double>::infinity();
    }
    (c.testable ? out.testable : out.untestable).push_back(c.name);
  }

  const bool recalibrate = rt.rejected || dt.rejected;
  out.verdict = recalibrate ? Verdict::kRecalibrate : Verdict::kPass;
  std::string tests = strprintf("residual test chi2 = %.1f / %d dof (p = %.3g)", rt.statistic, rt.dof, rt.p_value);
  tests += dt.made ? strprintf(", drift test chi2 = %.1f / %d dof (p = %.3g)", dt.statistic, dt.dof, dt.p_value)
                   : std::string(", no drift test (the poses observe no direction well enough)");
  if (rt.denominator_dof > 0)
    tests += strprintf(" (F-tests: the stored noise is estimated, with %.0f and %.0f degrees of freedom)", rt.denominator_dof, nu_drift);
  tests += strprintf("; each at %.3g %%, together %.3g %%", 100 * half, 100 * options.alpha);
  std::string scope = "tested: ";
  for (size_t i = 0; i < out.testable.size(); ++i) scope += (i ? ", " : "") + out.testable[i];
  if (out.testable.empty()) scope += "none";
  if (!out.untestable.empty()) {
    scope += "; not testable from these poses: ";
    for (size_t i = 0; i < out.untestable.size(); ++i) scope += (i ? ", " : "") + out.untestable[i];
  }
  if (recalibrate) {
    // The single testable parameter whose shift explains the most (z^2 is its chi-square drop).
    const ParameterCheck* best = nullptr;
    for (const auto& c : out.parameters)
      if (c.testable && (!best || std::abs(c.z) > std::abs(best->z))) best = &c;
    std::string moved_text = "no single parameter explains it";
    if (best && std::abs(best->z) > z_level) {
      out.moved = best->name;
      for (const auto& c : out.parameters)
        if (&c != best && c.testable && c.z * c.z > 0.8 * best->z * best->z) out.also_consistent.push_back(c.name);
      moved_text = strprintf("%s moved by %s +- %s (%.1f sigma; stored %s +- %s)", best->name.c_str(),
                             parameter_amount_text(best->shift, best->unit, true).c_str(), parameter_amount_text(best->shift_sigma, best->unit).c_str(),
                             std::abs(best->z), parameter_amount_text(best->stored, best->unit).c_str(),
                             parameter_amount_text(best->stored_sigma, best->unit).c_str());
      if (!out.also_consistent.empty()) {
        moved_text += "; these poses explain it nearly as well by ";
        for (size_t i = 0; i < out.also_consistent.size(); ++i) moved_text += (i ? ", " : "") + out.also_consistent[i];
      }
    }
    out.summary = "Recalibrate: the new poses disagree with the stored calibration: " + moved_text + ". " + tests + ". " +
                  scope + ".";
  } else {
    out.summary = strprintf("Pass: %zu pose%s agree with the stored calibration within its uncertainty: ", out.views.size(),
                            out.views.size() == 1 ? "" : "s") +
                  tests + ". " + scope + ".";
  }
  return out;
}

}  // namespace lscal
