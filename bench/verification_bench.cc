// Why verify raised false alarms (docs/method.md, "Verification"): on clean rigs, the residual and
// drift tests' rejections for three ways of treating the stored noise: the stated noise (factors
// 1, the stored covariance computed with the estimated noise), the estimated factors taken as
// exact (chi-square tests), and the estimated factors with their redundancy (F-tests, what verify
// does). Usage: lscal_verification_bench TRIALS SEED RENDERED(0|1).
#include <cstdio>
#include <cstdlib>
#include <random>

#include "lscal/calib/estimate/calibrate.h"
#include "lscal/calib/estimate/verification.h"
#include "lscal/calib/simulate/rendered_observations.h"
#include "lscal/calib/simulate/simulation.h"

using namespace lscal;

int main(int argc, char** argv) {
  const int n = argc > 1 ? std::atoi(argv[1]) : 5;
  const uint64_t seed = argc > 2 ? std::strtoull(argv[2], nullptr, 10) : 1;
  const bool rendered = argc > 3 && std::atoi(argv[3]);
  // LSCAL_BENCH_TRIALS=1: one line per trial with the residual test (F-tests variant), to compare
  // the statistic's empirical distribution with the F distribution it is referred to.
  const bool per_trial = std::getenv("LSCAL_BENCH_TRIALS") != nullptr;
  const SimulatedRig rig = paper_rig();
  auto obs = [&](const std::vector<int>& poses, uint64_t s, const char* prefix) {
    if (rendered) {
      RenderOptions ro;
      ro.seed = s;
      return render_observations(rig, paper_poses(rig.pattern, poses), ro, 16, prefix).input;
    }
    std::mt19937_64 rng(s);
    return *simulate_observations(rig, paper_poses(rig.pattern, poses), NoiseModel{0.1, 0.05, 1e-4}, &rng);
  };
  int rej[3][2] = {};
  double sum_fe = 0, sum_fm = 0;
  int done = 0;
  for (int t = 0; t < n; ++t) {
    const uint64_t base = seed * 100000 + static_cast<uint64_t>(t) * 100;
    CalibrationOptions o;
    o.select_distortion = false;
    o.mle.distortion = rig.line_camera.intrinsics.distortion;
    auto r = calibrate(obs({1, 2, 3, 4, 5, 6, 7, 8}, base + 1, "M"), o);
    if (!r) continue;
    ReferenceCalibration ref;
    ref.camera = r->state.camera;
    ref.frame_camera = r->state.frame_camera;
    ref.parameters = r->parameters;
    double fe = 1, fm = 1, re = 0, rm = 0;
    for (const auto& g : r->noise) {
      if (g.name == "edges") fe = g.variance_factor, re = g.redundancy;
      if (g.name == "markers") fm = g.variance_factor, rm = g.redundancy;
    }
    sum_fe += fe, sum_fm += fm, ++done;
    const CalibrationInput vi = obs({2, 5, 9}, base + 10, "V");
    ReferenceCalibration variants[3] = {ref, ref, ref};
    variants[1].edge_variance_factor = variants[2].edge_variance_factor = fe;
    variants[1].marker_variance_factor = variants[2].marker_variance_factor = fm;
    variants[2].edge_redundancy = re, variants[2].marker_redundancy = rm;
    for (int k = 0; k < 3; ++k) {
      auto v = verify_calibration(vi, variants[k]);
      if (!v) continue;
      rej[k][0] += v->residual_test.rejected, rej[k][1] += v->drift_test.rejected;
      if (k == 0 && per_trial) std::printf("stated %d T %.3f m %d p %.6g\n", t, v->residual_test.statistic, v->residual_test.dof, v->residual_test.p_value);
      if (k == 2 && per_trial)
        std::printf("trial %d a %.4f T %.3f m %d nu %.2f thr %.3f p %.6g fe %.3f fm %.3f re %.1f rm %.1f\n", t, v->residual_test.scale, v->residual_test.statistic,
                    v->residual_test.dof, v->residual_test.denominator_dof, v->residual_test.threshold, v->residual_test.p_value, fe, fm, re, rm);
      if (k == 2 && v->verdict == Verdict::kRecalibrate)
        std::printf("t%d F alarm: rt %.1f/%d (thr %.1f) dt %.1f/%d (thr %.1f) nu %.0f fe %.2f fm %.2f\n", t, v->residual_test.statistic,
                    v->residual_test.dof, v->residual_test.threshold, v->drift_test.statistic, v->drift_test.dof, v->drift_test.threshold,
                    v->residual_test.denominator_dof, fe, fm);
    }
  }
  std::printf("trials %d mean fe %.3f fm %.3f\n", done, sum_fe / done, sum_fm / done);
  const char* names[3] = {"stated noise (factors 1)", "factors exact, chi2", "factors, F-test"};
  for (int k = 0; k < 3; ++k) std::printf("%-26s residual rejects %d, drift rejects %d\n", names[k], rej[k][0], rej[k][1]);
}
