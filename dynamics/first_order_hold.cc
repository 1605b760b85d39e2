#include "dynamics/first_order_hold.h"

#include <unsupported/Eigen/MatrixFunctions>

namespace fetalsim::dynamics {

template <int N>
FirstOrderHold<N> firstOrderHold(const Eigen::Matrix<double, N, N>& A, const Eigen::Matrix<double, N, 1>& B,
                                 double h) {
  FirstOrderHold<N> f;
  if (!(h > 0)) {
    f.Phi.setIdentity();
    f.G0.setZero();
    f.G1.setZero();
    return f;
  }
  // Van Loan's augmented matrix on the state [z, s(0), s(h) − s(0)], time scaled by h.
  Eigen::Matrix<double, N + 2, N + 2> M = Eigen::Matrix<double, N + 2, N + 2>::Zero();
  M.template topLeftCorner<N, N>() = A * h;
  M.template block<N, 1>(0, N) = B * h;
  M(N, N + 1) = 1.0;
  const Eigen::Matrix<double, N + 2, N + 2> E = M.exp();
  f.Phi = E.template topLeftCorner<N, N>();
  f.G0 = E.template block<N, 1>(0, N);
  f.G1 = E.template block<N, 1>(0, N + 1);
  return f;
}

template FirstOrderHold<1> firstOrderHold<1>(const Eigen::Matrix<double, 1, 1>&, const Eigen::Matrix<double, 1, 1>&,
                                             double);
template FirstOrderHold<3> firstOrderHold<3>(const Eigen::Matrix<double, 3, 3>&, const Eigen::Matrix<double, 3, 1>&,
                                             double);

}  // namespace fetalsim::dynamics
