// Draréni's linear method with Donné's normalisation (motion_calibration.h, closed_form_motion).
#include <cmath>

#include <Eigen/Dense>

#include "core/strprintf.h"
#include "lscal/calib/core/singular_vectors.h"
#include "lscal/calib/motion/motion_calibration.h"

namespace lscal {
namespace {

using detail::strprintf;

// Per scan: u = a . (X, Y, 1) exactly, s = (b . q) / (c . q) with (b, c) up to one scale.
struct ScanFit {
  Eigen::Vector3d a, b, c;
  double mean_depth_sign = 1.0;  // sign of c . q over the points
};

Expected<ScanFit> fit_scan(const LineScanIntrinsics& in, const std::vector<ScanPoint>& pts, int index,
                           const ClosedFormMotionOptions& options) {
  const int n = static_cast<int>(pts.size());
  if (n < options.min_points)
    return Error(ErrorCode::kDegenerate,
                 strprintf("closed-form motion: scan %d has %d corners; the DLT of [u, s, 1] ~ H [X, Y, 1, X^2, Y^2, "
                           "XY] has 11 unknowns and needs at least %d corners",
                           index, n, options.min_points));
  std::vector<double> s(n);
  for (int i = 0; i < n; ++i) {
    Expected<double> si = in.unproject(pts[i].scan.y());
    if (!si) return si.error().with_context(strprintf("closed-form motion: scan %d, corner %d", index, i));
    s[i] = *si;
  }
  // Normalisation of the data (Hartley): target points to zero mean and unit RMS distance, u and s
  // to zero mean and unit RMS.
  Eigen::Vector2d m = Eigen::Vector2d::Zero();
  double mu = 0, ms = 0;
  for (int i = 0; i < n; ++i) {
    m += pts[i].target;
    mu += pts[i].scan.x();
    ms += s[i];
  }
  m /= n;
  mu /= n;
  ms /= n;
  double sq = 0, su = 0, ss = 0;
  for (int i = 0; i < n; ++i) {
    sq += (pts[i].target - m).squaredNorm();
    su += (pts[i].scan.x() - mu) * (pts[i].scan.x() - mu);
    ss += (s[i] - ms) * (s[i] - ms);
  }
  sq = std::sqrt(sq / n);
  su = std::sqrt(su / n);
  ss = std::sqrt(ss / n);
  if (!(sq > 0) || !(su > 0) || !(ss > 0))
    return Error(ErrorCode::kDegenerate, strprintf("closed-form motion: scan %d: the corners do not spread", index));
  Eigen::Matrix3d T;
  T << 1 / sq, 0, -m.x() / sq, 0, 1 / sq, -m.y() / sq, 0, 0, 1;
  // Unknowns h = [row_u (X, Y, 1, X^2, Y^2, XY), row_s (3), row_w (3)].
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(2 * n, 12);
  for (int i = 0; i < n; ++i) {
    const double x = (pts[i].target.x() - m.x()) / sq, y = (pts[i].target.y() - m.y()) / sq;
    const double u = (pts[i].scan.x() - mu) / su, sv = (s[i] - ms) / ss;
    const double mono[6] = {x, y, 1, x * x, y * y, x * y};
    const double q[3] = {x, y, 1};
    for (int j = 0; j < 6; ++j) A(2 * i, j) = -mono[j];
    for (int j = 0; j < 3; ++j) A(2 * i, 9 + j) = u * q[j];
    for (int j = 0; j < 3; ++j) A(2 * i + 1, 6 + j) = -q[j];
    for (int j = 0; j < 3; ++j) A(2 * i + 1, 9 + j) = sv * q[j];
  }
  const SingularVectors svd = right_singular_vectors(A);
  const Eigen::VectorXd& sv = svd.values;
  if (!(sv[10] > 1e-9 * sv[0]))
    return Error(ErrorCode::kDegenerate,
                 strprintf("closed-form motion: scan %d: the corners do not determine the scan's homography (collinear "
                           "corners, or a board seen edge-on)",
                           index));
  const Eigen::VectorXd h = svd.vectors.col(11);
  const double hX = h[0], hY = h[1], h1 = h[2], hXX = h[3], hYY = h[4];
  Eigen::Vector3d bn = h.segment<3>(6), cn = h.segment<3>(9), an;
  if (options.donne_normalisation) {
    // Donné: H / h33, with h33 = lambda t_z (the board is in front of the camera: never 0).
    if (!(std::abs(cn[2]) > 1e-12 * cn.norm()))
      return Error(ErrorCode::kDegenerate, strprintf("closed-form motion: scan %d: h33 = 0", index));
    const double k = 1.0 / cn[2];
    bn *= k;
    cn *= k;
    an[2] = h1 * k;
    an[0] = hX * k - an[2] * cn[0];
    an[1] = hY * k - an[2] * cn[1];
  } else {
    // Draréni: u's affine map from the quadratic entries, divided by H's r31 and r32 entries.
    const double tiny = 1e-9 * cn.norm();
    if (!(std::abs(cn[0]) > tiny) || !(std::abs(cn[1]) > tiny))
      return Error(ErrorCode::kDegenerate,
                   strprintf("closed-form motion (Draréni): scan %d: the board is parallel to the image plane "
                             "(H's r31, r32 entries vanish); use Donné's normalisation",
                             index));
    an[0] = hXX / cn[0];
    an[1] = hYY / cn[1];
    an[2] = h1 / cn[2];
  }
  // Back to metres, lines and s: u = su u' + mu, s = ss s' + ms, q' = T q.
  ScanFit fit;
  fit.a = T.transpose() * (su * an + Eigen::Vector3d(0, 0, mu));
  fit.b = T.transpose() * (ss * bn + ms * cn);
  fit.c = T.transpose() * cn;
  double depth = 0;
  for (const ScanPoint& p : pts) depth += fit.c.dot(Eigen::Vector3d(p.target.x(), p.target.y(), 1));
  fit.mean_depth_sign = depth >= 0 ? 1.0 : -1.0;
  return fit;
}

// The columns g_k = lambda e_k - a_k V of [r_1 r_2 t] (e_k = (0, b_k, c_k)).
Eigen::Matrix3d columns(const ScanFit& f, double lambda, const Eigen::Vector3d& V) {
  Eigen::Matrix3d G;
  for (int k = 0; k < 3; ++k) G.col(k) = lambda * Eigen::Vector3d(0, f.b[k], f.c[k]) - f.a[k] * V;
  return G;
}

}  // namespace

Expected<std::vector<ScanGeometry>> closed_form_motion_scans(const LineScanIntrinsics& intrinsics,
                                                             const std::vector<std::vector<ScanPoint>>& scans,
                                                             const ClosedFormMotionOptions& options) {
  if (Status s = intrinsics.check(); !s) return s.error();
  if (scans.empty()) return Error(ErrorCode::kInvalidArgument, "closed-form motion: no scan");
  if (options.vx_sign != 1 && options.vx_sign != -1)
    return Error(ErrorCode::kInvalidArgument, "closed-form motion: vx_sign must be +1 or -1");
  const int n = static_cast<int>(scans.size());
  std::vector<ScanFit> fits;
  for (int j = 0; j < n; ++j) {
    Expected<ScanFit> f = fit_scan(intrinsics, scans[j], j, options);
    if (!f) return f.error();
    fits.push_back(*f);
  }
  // One scan at a time with Draréni's motion V = (V_x, 0, 0): the orthonormality of g_0, g_1 is
  // linear in (V_x^2, lambda^2).
  std::vector<double> lambda(n);
  double vx = 0;
  for (int j = 0; j < n; ++j) {
    const ScanFit& f = fits[j];
    Eigen::Matrix<double, 3, 2> M;
    M << f.a[0] * f.a[0], f.b[0] * f.b[0] + f.c[0] * f.c[0], f.a[1] * f.a[1], f.b[1] * f.b[1] + f.c[1] * f.c[1],
        f.a[0] * f.a[1], f.b[0] * f.b[1] + f.c[0] * f.c[1];
    const Eigen::Vector2d xy = M.colPivHouseholderQr().solve(Eigen::Vector3d(1, 1, 0));
    if (!(xy[0] > 0) || !(xy[1] > 0))
      return Error(ErrorCode::kDegenerate,
                   strprintf("closed-form motion: scan %d: no real pose explains the scan (V_x^2 = %.3g, lambda^2 = "
                             "%.3g); the corners or the intrinsics are wrong",
                             j, xy[0], xy[1]));
    vx += options.vx_sign * std::sqrt(xy[0]) / n;
    lambda[j] = f.mean_depth_sign * std::sqrt(xy[1]);
  }
  Eigen::Vector3d V(vx, 0, 0);
  if (n >= 2) {
    // The general V shared by the scans: Gauss-Newton (Levenberg-Marquardt damped) on the 3n
    // orthonormality equations in (V, lambda_1..n).
    const int p = 3 + n;
    Eigen::VectorXd x(p);
    x.head<3>() = V;
    for (int j = 0; j < n; ++j) x[3 + j] = lambda[j];
    auto residual = [&](const Eigen::VectorXd& z, Eigen::VectorXd* r, Eigen::MatrixXd* J) {
      r->resize(3 * n);
      if (J) *J = Eigen::MatrixXd::Zero(3 * n, p);
      for (int j = 0; j < n; ++j) {
        const ScanFit& f = fits[j];
        const Eigen::Matrix3d G = columns(f, z[3 + j], z.head<3>());
        const Eigen::Vector3d g0 = G.col(0), g1 = G.col(1);
        (*r)[3 * j] = g0.squaredNorm() - 1;
        (*r)[3 * j + 1] = g1.squaredNorm() - 1;
        (*r)[3 * j + 2] = g0.dot(g1);
        if (!J) continue;
        const Eigen::Vector3d e0(0, f.b[0], f.c[0]), e1(0, f.b[1], f.c[1]);
        J->block<1, 3>(3 * j, 0) = -2 * f.a[0] * g0.transpose();
        J->block<1, 3>(3 * j + 1, 0) = -2 * f.a[1] * g1.transpose();
        J->block<1, 3>(3 * j + 2, 0) = -(f.a[0] * g1 + f.a[1] * g0).transpose();
        (*J)(3 * j, 3 + j) = 2 * e0.dot(g0);
        (*J)(3 * j + 1, 3 + j) = 2 * e1.dot(g1);
        (*J)(3 * j + 2, 3 + j) = e0.dot(g1) + e1.dot(g0);
      }
    };
    Eigen::VectorXd r;
    Eigen::MatrixXd J;
    residual(x, &r, &J);
    double cost = r.squaredNorm(), mu = 1e-6;
    for (int it = 0; it < 100 && cost > 1e-30; ++it) {
      const Eigen::MatrixXd N = J.transpose() * J;
      Eigen::MatrixXd D = N.diagonal().asDiagonal();
      const Eigen::VectorXd step = (N + mu * D).ldlt().solve(-J.transpose() * r);
      Eigen::VectorXd r2;
      residual(x + step, &r2, nullptr);
      if (r2.squaredNorm() < cost) {
        x += step;
        cost = r2.squaredNorm();
        residual(x, &r, &J);
        mu = std::max(mu * 0.1, 1e-12);
        if (step.norm() < 1e-16 * (1 + x.norm())) break;
      } else {
        mu *= 10;
        if (mu > 1e8) break;
      }
    }
    V = x.head<3>();
    for (int j = 0; j < n; ++j) lambda[j] = x[3 + j];
  }
  std::vector<ScanGeometry> out;
  for (int j = 0; j < n; ++j) {
    const Eigen::Matrix3d G = columns(fits[j], lambda[j], V);
    Eigen::Matrix3d R;
    R << G.col(0), G.col(1), G.col(0).cross(G.col(1));
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
    R = svd.matrixU() * svd.matrixV().transpose();
    if (R.determinant() < 0)
      return Error(ErrorCode::kDegenerate, strprintf("closed-form motion: scan %d: improper rotation", j));
    ScanGeometry g;
    g.intrinsics = intrinsics;
    g.line_from_target = Rigid3d(R, G.col(2));
    g.velocity = V;
    if (Status s = g.check(); !s) return s.error().with_context("closed-form motion");
    out.push_back(g);
  }
  return out;
}

Expected<ScanGeometry> closed_form_motion(const LineScanIntrinsics& intrinsics,
                                          const std::vector<std::vector<ScanPoint>>& scans_of_planar_board,
                                          bool donne_normalisation) {
  ClosedFormMotionOptions o;
  o.donne_normalisation = donne_normalisation;
  Expected<std::vector<ScanGeometry>> g = closed_form_motion_scans(intrinsics, scans_of_planar_board, o);
  if (!g) return g.error();
  return g->front();
}

}  // namespace lscal
