// The cost functors' create(): the only place their autodiff evaluation is instantiated.
#include "lscal/calib/estimate/cost_functions.h"

#include <ceres/autodiff_cost_function.h>

namespace lscal {

ceres::CostFunction* LineEdgeResidual::create(const Eigen::Vector3d& feature_line, double v, double sigma) {
  return new ceres::AutoDiffCostFunction<LineEdgeResidual, 1, 2, 4, 3, 3, 4, 3>(
      new LineEdgeResidual(feature_line, v, sigma));
}

ceres::CostFunction* FrameReprojectionResidual::create(const Eigen::Vector3d& point, const Eigen::Vector2d& pixel,
                                                       const Eigen::Matrix2d& sqrt_information) {
  return new ceres::AutoDiffCostFunction<FrameReprojectionResidual, 2, FrameCamera::kNumParams, 4, 3>(
      new FrameReprojectionResidual(point, pixel, sqrt_information));
}

ceres::CostFunction* FramePriorResidual::create(const Params& mean, const Params& sigma) {
  return new ceres::AutoDiffCostFunction<FramePriorResidual, FrameCamera::kNumParams, FrameCamera::kNumParams>(
      new FramePriorResidual(mean, sigma));
}

}  // namespace lscal
