#include "support/test_support.h"

#include <sys/wait.h>

#include <array>
#include <cmath>
#include <cstdio>

namespace lscal::testing {

SimulatedRig paper_rig_without_distortion() {
  SimulatedRig rig = paper_rig();
  rig.line_camera.intrinsics.distortion = LineDistortion::kNone;
  rig.line_camera.intrinsics.k = {};
  return rig;
}

CalibrationInput paper_input(const SimulatedRig& rig, const std::vector<int>& poses, const NoiseModel& noise,
                             uint64_t seed) {
  std::mt19937_64 rng(seed);
  auto input = simulate_observations(rig, paper_poses(rig.pattern, poses), noise, seed ? &rng : nullptr);
  EXPECT_TRUE(input.has_value()) << (input ? "" : input.error().message);
  return input ? *input : CalibrationInput{};
}

::testing::AssertionResult near_relative(double a, double b, double tol, double scale) {
  const double bound = tol * std::max(std::abs(b), scale);
  if (std::abs(a - b) <= bound) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << a << " vs " << b << ": |diff| = " << std::abs(a - b) << " > " << bound;
}

std::pair<int, std::string> run_command(const std::string& command) {
  std::string out;
  FILE* p = popen((command + " 2>&1").c_str(), "r");
  if (!p) return {-1, ""};
  std::array<char, 512> buf{};
  while (fgets(buf.data(), buf.size(), p)) out += buf.data();
  const int status = pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

void expect_camera_near(const LineScanCamera& got, const LineScanCamera& truth, double tol) {
  EXPECT_TRUE(near_relative(got.intrinsics.f, truth.intrinsics.f, tol, 1.0)) << "f";
  EXPECT_TRUE(near_relative(got.intrinsics.v0, truth.intrinsics.v0, tol, 1.0)) << "v0";
  for (int i = 0; i < 4; ++i)
    EXPECT_TRUE(near_relative(got.intrinsics.k[i], truth.intrinsics.k[i], tol, 1e-3)) << "k" << i;
  const Eigen::Vector3d dr = (got.line_from_frame.rotation * truth.line_from_frame.rotation.conjugate()).vec() * 2;
  EXPECT_LE(dr.norm(), tol) << "line_from_frame rotation";
  for (int i = 0; i < 3; ++i)
    EXPECT_TRUE(near_relative(got.line_from_frame.translation[i], truth.line_from_frame.translation[i], tol, 0.1))
        << "t" << i + 1;
}

}  // namespace lscal::testing
