#pragma once
// The one numeric-differentiation helper every Jacobian test uses: central differences of
// a vector function, in the tangent space given by a "plus" operation (plain addition for
// vectors, x * Exp(delta) for rotations and poses).

#include <Eigen/Core>
#include <functional>

namespace mfvins::test {

// J(i, j) = d f_i / d delta_j at delta = 0, for f(x (+) delta).
template <int Rows, int Cols, typename X>
Eigen::Matrix<double, Rows, Cols> NumericJacobian(
    const std::function<Eigen::Matrix<double, Rows, 1>(const X&)>& f, const X& x,
    const std::function<X(const X&, const Eigen::Matrix<double, Cols, 1>&)>& plus,
    double h = 1e-6) {
  Eigen::Matrix<double, Rows, Cols> J;
  for (int j = 0; j < Cols; ++j) {
    Eigen::Matrix<double, Cols, 1> d = Eigen::Matrix<double, Cols, 1>::Zero();
    d[j] = h;
    const Eigen::Matrix<double, Rows, 1> fp = f(plus(x, d));
    d[j] = -h;
    const Eigen::Matrix<double, Rows, 1> fm = f(plus(x, d));
    J.col(j) = (fp - fm) / (2.0 * h);
  }
  return J;
}

// Euclidean case: x is a vector and x (+) delta = x + delta.
template <int Rows, int Cols>
Eigen::Matrix<double, Rows, Cols> NumericJacobian(
    const std::function<Eigen::Matrix<double, Rows, 1>(const Eigen::Matrix<double, Cols, 1>&)>& f,
    const Eigen::Matrix<double, Cols, 1>& x, double h = 1e-6) {
  using V = Eigen::Matrix<double, Cols, 1>;
  return NumericJacobian<Rows, Cols, V>(
      f, x,
      [](const V& a, const V& d) {
        V r = a + d;
        return r;
      },
      h);
}

}  // namespace mfvins::test
