#include "lscal/calib/simulate/verification_experiment.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <random>

#include "core/strprintf.h"
#include "lscal/calib/estimate/calibrate.h"
#include "lscal/calib/simulate/rendered_observations.h"

namespace lscal {

using detail::strprintf;

namespace {

const std::vector<int> kReferencePoses = {1, 2, 3, 4, 5, 6, 7, 8};
const std::vector<int> kVerificationPoses = {2, 5, 9};
constexpr int kRenderedLines = 16;

CalibrationInput observations(const SimulatedRig& rig, const std::vector<int>& poses, uint64_t seed,
                              const VerificationTrialOptions& options, const std::string& prefix) {
  const std::vector<Rigid3d> T = paper_poses(rig.pattern, poses);
  if (options.rendered) {
    RenderOptions ro;
    ro.seed = seed;
    return render_observations(rig, T, ro, kRenderedLines, prefix).input;
  }
  std::mt19937_64 rng(seed);
  auto input = simulate_observations(rig, T, options.noise, &rng);
  return input ? *input : CalibrationInput{};
}

// Wilson score interval (95 %) of k successes in n trials.
void wilson(int k, int n, double* low, double* high) {
  if (n <= 0) {
    *low = 0, *high = 1;
    return;
  }
  const double z = 1.959963984540054, p = static_cast<double>(k) / n, z2n = z * z / n;
  const double centre = (p + 0.5 * z2n) / (1 + z2n);
  const double half = z * std::sqrt(p * (1 - p) / n + 0.25 * z2n / n) / (1 + z2n);
  *low = std::max(0.0, centre - half);
  *high = std::min(1.0, centre + half);
}

}  // namespace

std::string RigPerturbation::label() const {
  if (kind == "f") return strprintf("f %+.3g %%", 100 * amount);
  if (kind == "v0") return strprintf("v0 %+.3g px", amount);
  if (kind == "rotation") return strprintf("line_from_frame rotated %.3g deg about line %c", amount, "XYZ"[axis]);
  return "none (clean)";
}

std::string RigPerturbation::parameter() const {
  if (kind == "f" || kind == "v0") return kind;
  if (kind == "rotation") return "r" + std::to_string(axis + 1);  // line_from_frame's rotation is 0 in the paper's rig
  return "";
}

SimulatedRig perturbed_rig(const SimulatedRig& rig, const RigPerturbation& p) {
  SimulatedRig out = rig;
  if (p.kind == "f") out.line_camera.intrinsics.f *= 1 + p.amount;
  if (p.kind == "v0") out.line_camera.intrinsics.v0 += p.amount;
  if (p.kind == "rotation") {
    // x_line' = R_delta x_line: the line camera turned in its own frame.
    const Eigen::Matrix3d R = Eigen::AngleAxisd(p.amount * M_PI / 180, Eigen::Vector3d::Unit(p.axis)).toRotationMatrix();
    out.line_camera.line_from_frame = Rigid3d(Eigen::Quaterniond(R), Eigen::Vector3d::Zero()) * rig.line_camera.line_from_frame;
  }
  return out;
}

std::vector<RigPerturbation> standard_perturbations() {
  return {{"none", 0, 1},       {"f", 5e-4, 1},       {"v0", 1.0, 1},       {"rotation", 0.01, 1},
          {"rotation", 0.1, 1}, {"rotation", 0.1, 0}, {"rotation", 0.1, 2}};
}

std::vector<RigPerturbation> issue_perturbations() {
  std::vector<RigPerturbation> all = standard_perturbations();
  all.resize(5);
  return all;
}

Expected<ReferenceCalibration> verification_reference(const SimulatedRig& rig, uint64_t seed, const VerificationTrialOptions& options) {
  const CalibrationInput input = observations(rig, kReferencePoses, seed, options, "M");
  if (input.views.size() < 3) return Error(ErrorCode::kDegenerate, "too few reference poses were measured");
  CalibrationOptions o;
  o.select_distortion = false;
  o.mle.distortion = rig.line_camera.intrinsics.distortion;
  auto r = calibrate(input, o);
  if (!r) return r.error();
  ReferenceCalibration ref;
  ref.camera = r->state.camera;
  ref.frame_camera = r->state.frame_camera;
  ref.parameters = r->parameters;
  // As the rig file stores it (result_io.cc rig_calibration_of): the estimated noise and its
  // redundancy.
  for (const NoiseGroup& g : r->noise) {
    if (g.name == "edges") ref.edge_variance_factor = g.variance_factor, ref.edge_redundancy = g.estimated ? g.redundancy : 0.0;
    if (g.name == "markers") ref.marker_variance_factor = g.variance_factor, ref.marker_redundancy = g.estimated ? g.redundancy : 0.0;
  }
  return ref;
}

CalibrationInput verification_poses(const SimulatedRig& rig, uint64_t seed, const VerificationTrialOptions& options) {
  return observations(rig, kVerificationPoses, seed, options, "V");
}

Expected<std::vector<VerificationTrialRow>> run_verification_trials(const SimulatedRig& rig,
                                                                    const std::vector<RigPerturbation>& perturbations, int trials,
                                                                    uint64_t seed, const VerificationTrialOptions& options,
                                                                    const TrialProgressFn& progress) {
  if (trials < 1) return Error(ErrorCode::kInvalidArgument, "trials: must be at least 1");
  VerificationOptions vo;
  vo.alpha = options.alpha;
  if (Status s = vo.check(); !s) return s.error();
  DiffOptions dopt;
  dopt.alpha = options.alpha;
  std::vector<VerificationTrialRow> rows(perturbations.size() + (options.diff ? 1 : 0));
  std::vector<std::map<std::string, int>> named(perturbations.size());
  for (size_t i = 0; i < perturbations.size(); ++i) rows[i].perturbation = perturbations[i].label();
  if (options.diff) rows.back().perturbation = "diff of two calibrations";
  std::vector<SimulatedRig> rigs;
  for (const auto& p : perturbations) rigs.push_back(perturbed_rig(rig, p));
  for (int t = 0; t < trials; ++t) {
    const uint64_t base = seed * 100000 + static_cast<uint64_t>(t) * 100;
    auto ref = verification_reference(rig, base + 1, options);
    for (size_t i = 0; i < perturbations.size(); ++i) {
      VerificationTrialRow& row = rows[i];
      if (perturbations[i].kind != "none" && options.perturbed_trials >= 0 && t >= options.perturbed_trials) continue;
      ++row.trials;
      if (!ref) {
        ++row.failures;
        continue;
      }
      auto v = verify_calibration(verification_poses(rigs[i], base + 10 + i, options), *ref, vo);
      if (!v) {
        ++row.failures;
        continue;
      }
      row.positives += v->verdict == Verdict::kRecalibrate;
      row.cannot_test += v->verdict == Verdict::kCannotTest;
      if (v->moved) ++named[i][*v->moved];
      const std::string truth = perturbations[i].parameter();
      if (v->verdict == Verdict::kRecalibrate && !truth.empty() && v->moved &&
          (*v->moved == truth || std::find(v->also_consistent.begin(), v->also_consistent.end(), truth) != v->also_consistent.end()))
        ++row.named_true;
    }
    if (!options.diff) {
      if (progress) progress(t + 1, trials);
      continue;
    }
    VerificationTrialRow& d = rows.back();
    ++d.trials;
    auto second = verification_reference(rig, base + 2, options);
    if (!ref || !second) {
      ++d.failures;
    } else if (auto c = compare_calibrations(*ref, *second, dopt); !c) {
      ++d.failures;
    } else {
      d.positives += any_significant(*c);  // what lscal diff's exit code says
    }
    if (progress) progress(t + 1, trials);
  }
  for (size_t i = 0; i < rows.size(); ++i) {
    VerificationTrialRow& row = rows[i];
    const int n = row.trials - row.failures;
    row.rate = n > 0 ? static_cast<double>(row.positives) / n : 0.0;
    wilson(row.positives, n, &row.rate_low, &row.rate_high);
    if (i < named.size())
      for (const auto& [name, count] : named[i])
        if (count > row.most_named_count) row.most_named = name, row.most_named_count = count;
  }
  return rows;
}

std::string verification_csv_header() {
  return "perturbation,trials,failures,positives,cannot_test,rate,rate_low95,rate_high95,most_named,most_named_count,named_true";
}

std::string to_csv(const VerificationTrialRow& r) {
  return strprintf("\"%s\",%d,%d,%d,%d,%.4f,%.4f,%.4f,%s,%d,%d", r.perturbation.c_str(), r.trials, r.failures, r.positives,
                   r.cannot_test, r.rate, r.rate_low, r.rate_high, r.most_named.c_str(), r.most_named_count, r.named_true);
}

}  // namespace lscal
