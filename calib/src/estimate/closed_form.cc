#include "lscal/calib/estimate/closed_form.h"

#include <cmath>
#include <limits>

#include <Eigen/Dense>

#include "lscal/calib/core/singular_vectors.h"
namespace lscal {

namespace {

struct Sample {
  Eigen::Vector3d x;  // frame-camera coordinates
  double v;
};

// Similarity that moves the centroid to 0 and the mean distance to sqrt(dim) (Hartley 1997).
template <int Dim>
Eigen::Matrix<double, Dim + 1, Dim + 1> hartley(const std::vector<Eigen::Matrix<double, Dim, 1>>& pts,
                                                bool enabled) {
  using Mat = Eigen::Matrix<double, Dim + 1, Dim + 1>;
  Mat T = Mat::Identity();
  if (!enabled) return T;
  Eigen::Matrix<double, Dim, 1> c = Eigen::Matrix<double, Dim, 1>::Zero();
  for (const auto& p : pts) c += p;
  c /= static_cast<double>(pts.size());
  double mean = 0.0;
  for (const auto& p : pts) mean += (p - c).norm();
  mean /= static_cast<double>(pts.size());
  const double s = mean > 0 ? std::sqrt(static_cast<double>(Dim)) / mean : 1.0;
  T.template topLeftCorner<Dim, Dim>() *= s;
  T.template topRightCorner<Dim, 1>() = -s * c;
  return T;
}

// The view plane n.x + d = 0 (|n| = 1) through all points (eq. 17).
Expected<Eigen::Vector4d> fit_view_plane(const std::vector<Sample>& samples, bool normalise, double* rms) {
  std::vector<Eigen::Vector3d> pts;
  for (const auto& s : samples) pts.push_back(s.x);
  const Eigen::Matrix4d T = hartley<3>(pts, normalise);
  Eigen::MatrixXd A(pts.size(), 4);
  for (size_t i = 0; i < pts.size(); ++i) A.row(i) = (T * pts[i].homogeneous()).transpose();
  Eigen::VectorXd sv;
  const Eigen::Vector4d Jn = null_vector(A, &sv);
  if (sv.size() < 3 || sv[2] < 1e-9 * sv[0])
    return Error(ErrorCode::kDegenerate,
                 "all cuts are collinear: the view plane is not determined (show the pattern at "
                 "different tilts or distances)");
  Eigen::Vector4d J = T.transpose() * Jn;  // plane coefficients transform with T^T
  J /= J.head<3>().norm();
  double ss = 0.0;
  for (const auto& p : pts) ss += std::pow(J.head<3>().dot(p) + J[3], 2);
  *rms = std::sqrt(ss / pts.size());
  return J;
}

// The 1-D projective camera v ~ M [y; z; 1] with 2-D coordinates (y, z) of each sample.
Eigen::Matrix<double, 2, 3> fit_projective_1d(const std::vector<Eigen::Vector2d>& yz, const std::vector<double>& v,
                                              bool normalise) {
  const Eigen::Matrix3d T2 = hartley<2>(yz, normalise);
  std::vector<Eigen::Matrix<double, 1, 1>> vv;
  for (double x : v) vv.push_back(Eigen::Matrix<double, 1, 1>(x));
  const Eigen::Matrix2d T1 = hartley<1>(vv, normalise);
  Eigen::MatrixXd A(yz.size(), 6);
  for (size_t i = 0; i < yz.size(); ++i) {
    const Eigen::Vector3d p = T2 * yz[i].homogeneous();
    const double vn = T1(0, 0) * v[i] + T1(0, 1);
    A.row(i) << p.transpose(), -vn * p.transpose();
  }
  const Eigen::VectorXd K = null_vector(A);
  Eigen::Matrix<double, 2, 3> Mn;
  Mn << K[0], K[1], K[2], K[3], K[4], K[5];
  return T1.inverse() * Mn * T2;
}

double reprojection_rms(const LineScanCamera& cam, const std::vector<Sample>& samples, int* behind) {
  double ss = 0.0;
  *behind = 0;
  for (const auto& s : samples) {
    const Eigen::Vector3d p = cam.line_from_frame * s.x;
    if (p.z() <= 0) ++*behind;
    const double v = cam.intrinsics.project_normalised(p.y() / p.z());
    ss += (v - s.v) * (v - s.v);
  }
  return std::sqrt(ss / samples.size());
}

struct Candidate {
  LineScanCamera camera;
  double rms = std::numeric_limits<double>::infinity();
};

void consider(const Eigen::Matrix3d& R, const Eigen::Vector3d& t, double f, double v0,
              const std::vector<Sample>& samples, Candidate* best) {
  if (!(f > 0) || !R.allFinite() || !t.allFinite() || !std::isfinite(v0)) return;
  LineScanCamera cam;
  cam.intrinsics.f = f;
  cam.intrinsics.v0 = v0;
  cam.line_from_frame = Rigid3d(R, t);
  int behind = 0;
  const double rms = reprojection_rms(cam, samples, &behind);
  if (behind > 0) return;  // mirror solution: the pattern must be in front of the camera
  if (rms < best->rms) *best = {cam, rms};
}

// Eqs 18-26 with the square root of eq. 24; all four sign combinations are tried.
Expected<Candidate> solve_paper(const std::vector<Sample>& samples, const Eigen::Vector4d& plane, bool normalise) {
  std::vector<Eigen::Vector2d> yz;
  std::vector<double> v;
  for (const auto& s : samples) {
    yz.emplace_back(s.x.y(), s.x.z());
    v.push_back(s.v);
  }
  const Eigen::Matrix<double, 2, 3> M = fit_projective_1d(yz, v, normalise);
  const double K[6] = {M(0, 0), M(0, 1), M(0, 2), M(1, 0), M(1, 1), M(1, 2)};
  Candidate best;
  for (double sJ : {1.0, -1.0}) {
    const Eigen::Vector3d r1 = sJ * plane.head<3>();
    const double t1 = sJ * plane[3];
    if (std::abs(r1.x()) < 1e-6)
      return Error(ErrorCode::kDegenerate,
                   "the paper's closed form divides by r11, which is ~0 here (the view plane contains "
                   "the frame camera's X axis): use the general closed form");
    const double q = (r1.y() * K[4] - r1.z() * K[3]) / r1.x();
    for (double sg : {1.0, -1.0}) {
      const double gamma = sg / std::sqrt(q * q + K[3] * K[3] + K[4] * K[4]);
      Eigen::Vector3d r2;
      r2.y() = gamma * K[4];
      r2.z() = -gamma * K[3];
      r2.x() = -(r1.y() * r2.y() + r1.z() * r2.z()) / r1.x();
      const Eigen::Vector3d r3 = r1.cross(r2);
      Eigen::Matrix2d A;
      A << r3.z(), -r2.z(), -r3.y(), r2.y();
      const Eigen::Vector2d fv = A.colPivHouseholderQr().solve(Eigen::Vector2d(gamma * K[0], gamma * K[1]));
      const double f = fv[0], v0 = fv[1];
      const double t3 = (gamma * K[5] + r3.x() * t1) / r1.x();
      const double t2 = ((gamma * K[2] - v0 * gamma * K[5]) / f + r2.x() * t1) / r1.x();
      Eigen::Matrix3d R;
      R.row(0) = r1.transpose();
      R.row(1) = r2.transpose();
      R.row(2) = r3.transpose();
      consider(R, Eigen::Vector3d(t1, t2, t3), f, v0, samples, &best);
    }
  }
  if (!std::isfinite(best.rms))
    return Error(ErrorCode::kDegenerate, "no sign combination puts the pattern in front of the camera with f > 0");
  return best;
}

// View plane, then a 2x3 projective camera in plane coordinates, decomposed as [f v0; 0 1][Q | c].
Expected<Candidate> solve_general(const std::vector<Sample>& samples, const Eigen::Vector4d& plane, bool normalise) {
  const Eigen::Vector3d n = plane.head<3>();
  Eigen::Vector3d axis = Eigen::Vector3d::Zero();
  Eigen::Index least;
  n.cwiseAbs().minCoeff(&least);
  axis[least] = 1.0;
  const Eigen::Vector3d e1 = n.cross(axis).normalized();
  const Eigen::Vector3d e2 = n.cross(e1);
  const Eigen::Vector3d o = -plane[3] * n;
  std::vector<Eigen::Vector2d> ab;
  std::vector<double> v;
  for (const auto& s : samples) {
    ab.emplace_back(e1.dot(s.x - o), e2.dot(s.x - o));
    v.push_back(s.v);
  }
  const Eigen::Matrix<double, 2, 3> M = fit_projective_1d(ab, v, normalise);
  Candidate best;
  for (double sl : {1.0, -1.0}) {
    const double lambda = sl * M.row(1).head<2>().norm();
    if (!(std::abs(lambda) > 0)) break;
    const Eigen::Vector2d q2 = M.row(1).head<2>().transpose() / lambda;
    const double c2 = M(1, 2) / lambda;
    const Eigen::Vector2d m1 = M.row(0).head<2>().transpose() / lambda;
    const double v0 = m1.dot(q2);
    const Eigen::Vector2d g = m1 - v0 * q2;
    const double f = g.norm();
    const Eigen::Vector2d q1 = g / f;
    const double c1 = (M(0, 2) / lambda - v0 * c2) / f;
    const Eigen::Vector3d r2 = q1.x() * e1 + q1.y() * e2;
    const Eigen::Vector3d r3 = q2.x() * e1 + q2.y() * e2;
    const Eigen::Vector3d r1 = r2.cross(r3);
    Eigen::Matrix3d R;
    R.row(0) = r1.transpose();
    R.row(1) = r2.transpose();
    R.row(2) = r3.transpose();
    consider(R, Eigen::Vector3d(-r1.dot(o), c1 - r2.dot(o), c2 - r3.dot(o)), f, v0, samples, &best);
  }
  if (!std::isfinite(best.rms))
    return Error(ErrorCode::kDegenerate, "the pattern is not in front of the line-scan camera in any solution");
  return best;
}

}  // namespace

Expected<ClosedFormEstimate> closed_form_estimate(const Correspondences& correspondences,
                                                  const ClosedFormOptions& options) {
  if (Status s = options.check(); !s) return s.error();
  if (correspondences.views.size() < 2)
    return Error(ErrorCode::kDegenerate,
                 "the closed form needs at least 2 pattern poses (got " +
                     std::to_string(correspondences.views.size()) + "): one pose leaves the view plane undetermined");
  std::vector<Sample> samples;
  for (const auto& view : correspondences.views) {
    if (view.points_frame.size() != view.v.size())
      return Error(ErrorCode::kInvalidArgument, "view '" + view.view_id + "': points and edges differ in number");
    for (size_t i = 0; i < view.v.size(); ++i) {
      if (!view.points_frame[i].allFinite() || !std::isfinite(view.v[i]))
        return Error(ErrorCode::kInvalidArgument,
                     "view '" + view.view_id + "': correspondence " + std::to_string(i + 1) + " is not finite");
      samples.push_back({view.points_frame[i], view.v[i]});
    }
  }
  if (samples.size() < 6)
    return Error(ErrorCode::kDegenerate, "the closed form needs at least 6 correspondences (got " +
                                             std::to_string(samples.size()) + ")");
  ClosedFormEstimate out;
  auto plane = fit_view_plane(samples, options.normalise, &out.plane_rms_m);
  if (!plane) return plane.error();
  auto best = options.method == ClosedFormMethod::kPaper ? solve_paper(samples, *plane, options.normalise)
                                                         : solve_general(samples, *plane, options.normalise);
  if (!best) return best.error();
  out.camera = best->camera;
  out.rms_px = best->rms;
  return out;
}

}  // namespace lscal
