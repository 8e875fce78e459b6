// Singular vectors of a dynamic-size matrix, for the homogeneous least squares of the closed forms
// (the null vector of A x = 0) and the left null space of a Jacobian. Defined in one unit: a
// JacobiSVD<MatrixXd> costs ~10 s to compile (~20 s instrumented) in every unit that instantiates it.
#pragma once

#include <Eigen/Core>

namespace lscal {

struct SingularVectors {
  Eigen::VectorXd values;   // descending
  Eigen::MatrixXd vectors;  // full V (cols x cols) or full U (rows x rows), column k for values[k]
};

// A = U S V^T: S and the full V.
SingularVectors right_singular_vectors(const Eigen::MatrixXd& A);
// A = U S V^T: S and the full U.
SingularVectors left_singular_vectors(const Eigen::MatrixXd& A);

// Homogeneous least squares: the unit x minimising |A x|, the right singular vector of the smallest
// singular value; `singular_values`, when given, receives S.
Eigen::VectorXd null_vector(const Eigen::MatrixXd& A, Eigen::VectorXd* singular_values = nullptr);

}  // namespace lscal
