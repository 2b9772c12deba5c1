#pragma once
// Marginalization of the sliding window: the residuals that touch the states leaving the
// window are linearised at the current estimate, the leaving states are eliminated by a
// Schur complement, and what remains becomes a prior on the kept states:
//   H* = H_kk - H_kd H_dd^-1 H_dk,  b* = b_k - H_kd H_dd^-1 b_d,  H* = J*^T J*
//   r(x) = r* + J* (x [-] x0)        (r* = J*^-T b*, [-] the manifold difference)
// Blocks are given with their manifold (nullptr: Euclidean); Jacobians are carried in the
// manifold's tangent space, so the prior works with any factor, autodiff ones included.

#include <ceres/ceres.h>

#include <map>
#include <memory>
#include <set>
#include <vector>

namespace mfvins {

struct LinearizableResidual {
  std::shared_ptr<ceres::CostFunction> cost;
  std::shared_ptr<ceres::LossFunction> loss;  // may be null
  std::vector<double*> blocks;
};

class MarginalizationPrior {
 public:
  // `manifolds` maps every block to its manifold (blocks not in it are Euclidean, of the
  // size the cost functions declare). `drop` are the blocks to eliminate.
  static std::shared_ptr<MarginalizationPrior> Build(
      const std::vector<LinearizableResidual>& residuals, const std::set<double*>& drop,
      const std::map<double*, const ceres::Manifold*>& manifolds);

  // The kept blocks, in the order the factor takes them.
  const std::vector<double*>& kept_blocks() const { return kept_; }
  // A cost function over kept_blocks() (it refers to this object, keep it alive).
  ceres::CostFunction* MakeFactor() const;
  int dimension() const { return static_cast<int>(r0_.size()); }

  // Residual and tangent-space Jacobian columns, for the factor.
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const;

 private:
  std::vector<double*> kept_;
  std::vector<int> global_size_, local_size_, offset_;
  std::vector<std::vector<double>> x0_;
  std::vector<const ceres::Manifold*> manifold_;
  Eigen::MatrixXd J_;  // dimension x sum(local sizes)
  Eigen::VectorXd r0_;
};

// The pseudo-inverse of a symmetric matrix through its eigenvalues: directions whose
// eigenvalue is below 1e-10 of the largest carry no information and are dropped.
Eigen::MatrixXd SymmetricPseudoInverse(const Eigen::MatrixXd& A);

// The information a problem holds on the blocks `keep` at their current values, every other
// variable block eliminated (a Schur complement; constant blocks count as known): the
// Hessian J^T J of the whole problem, robust losses applied, in each block's tangent space,
// reduced onto `keep` in that order. The blocks in `scalars` (size 1, no residual touching
// two of them: a window's inverse depths) are eliminated through the sparse diagonal, the
// rest densely through a pseudo-inverse (directions without information drop out).
Eigen::MatrixXd MarginalInformation(ceres::Problem* problem, const std::vector<double*>& keep,
                                    const std::set<double*>& scalars);

}  // namespace mfvins
