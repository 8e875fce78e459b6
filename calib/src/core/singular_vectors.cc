#include "lscal/calib/core/singular_vectors.h"

#include <Eigen/SVD>

namespace lscal {

SingularVectors right_singular_vectors(const Eigen::MatrixXd& A) {
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  return {svd.singularValues(), svd.matrixV()};
}

SingularVectors left_singular_vectors(const Eigen::MatrixXd& A) {
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullU);
  return {svd.singularValues(), svd.matrixU()};
}

Eigen::VectorXd null_vector(const Eigen::MatrixXd& A, Eigen::VectorXd* singular_values) {
  SingularVectors s = right_singular_vectors(A);
  if (singular_values) *singular_values = std::move(s.values);
  return s.vectors.col(A.cols() - 1);
}

}  // namespace lscal
