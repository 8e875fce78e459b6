// The motion cost functors' create(): the only place their autodiff evaluation is instantiated.
#include "lscal/calib/motion/motion_cost_functions.h"

#include <ceres/autodiff_cost_function.h>

namespace lscal {

ceres::CostFunction* ScanPointResidual::create(const Eigen::Vector2d& target, const Eigen::Vector2d& scan,
                                               double sigma) {
  return new ceres::AutoDiffCostFunction<ScanPointResidual, 2, 2, 4, 3, 3, 3>(
      new ScanPointResidual(target, scan, sigma));
}

ceres::CostFunction* ScanEdgeResidual::create(double line, double v, const Eigen::Vector3d& target_line,
                                              double sigma) {
  return new ceres::AutoDiffCostFunction<ScanEdgeResidual, 1, 2, 4, 3, 3, 3>(
      new ScanEdgeResidual(line, v, target_line, sigma));
}

ceres::CostFunction* TriggerFrameResidual::create(double line, const Eigen::Vector2d& target,
                                                  const Eigen::Vector2d& pixel, double sigma,
                                                  const Rigid3d& frame_from_line, const FrameCamera& frame) {
  return new ceres::AutoDiffCostFunction<TriggerFrameResidual, 2, 3, 3, 3>(
      new TriggerFrameResidual(line, target, pixel, sigma, frame_from_line, frame));
}

}  // namespace lscal
