#include "mfvins/estimator/marginalization.h"

#include <Eigen/Dense>
#include <Eigen/Sparse>
#include <algorithm>
#include <stdexcept>

namespace mfvins {
namespace {

class PriorFactor final : public ceres::CostFunction {
 public:
  explicit PriorFactor(const MarginalizationPrior* prior, const std::vector<int>& global_sizes)
      : prior_(prior) {
    for (int s : global_sizes) mutable_parameter_block_sizes()->push_back(s);
    set_num_residuals(prior->dimension());
  }
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    return prior_->Evaluate(parameters, residuals, jacobians);
  }

 private:
  const MarginalizationPrior* prior_;
};

// Plus-Jacobian (global x local) of a manifold at x; identity for Euclidean blocks.
Eigen::MatrixXd PlusJacobian(const ceres::Manifold* m, const double* x, int global) {
  if (!m) return Eigen::MatrixXd::Identity(global, global);
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> P(m->AmbientSize(),
                                                                           m->TangentSize());
  m->PlusJacobian(x, P.data());
  return P;
}

}  // namespace

std::shared_ptr<MarginalizationPrior> MarginalizationPrior::Build(
    const std::vector<LinearizableResidual>& residuals, const std::set<double*>& drop,
    const std::map<double*, const ceres::Manifold*>& manifolds) {
  // Index every block: dropped ones first, then kept ones in first-seen order.
  std::vector<double*> order;
  std::map<double*, int> global;
  for (const auto& r : residuals) {
    const auto& sizes = r.cost->parameter_block_sizes();
    for (size_t i = 0; i < r.blocks.size(); ++i) {
      if (!global.count(r.blocks[i])) {
        global[r.blocks[i]] = sizes[i];
        order.push_back(r.blocks[i]);
      }
    }
  }
  std::stable_partition(order.begin(), order.end(), [&](double* b) { return drop.count(b) > 0; });
  auto manifold_of = [&](double* b) -> const ceres::Manifold* {
    const auto it = manifolds.find(b);
    return it == manifolds.end() ? nullptr : it->second;
  };
  std::map<double*, int> offset, local;
  int total = 0, dropped_dim = 0;
  for (double* b : order) {
    const ceres::Manifold* m = manifold_of(b);
    local[b] = m ? m->TangentSize() : global[b];
    offset[b] = total;
    total += local[b];
    if (drop.count(b)) dropped_dim += local[b];
  }

  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(total, total);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(total);
  for (const auto& r : residuals) {
    const int nr = r.cost->num_residuals();
    const auto& sizes = r.cost->parameter_block_sizes();
    Eigen::VectorXd res(nr);
    std::vector<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> jg(
        r.blocks.size());
    std::vector<double*> jptr;
    for (size_t i = 0; i < r.blocks.size(); ++i) {
      jg[i].resize(nr, sizes[i]);
      jptr.push_back(jg[i].data());
    }
    r.cost->Evaluate(r.blocks.data(), res.data(), jptr.data());
    // Robust loss: first-order correction, residual and Jacobian scaled by sqrt(rho').
    double scale = 1.0;
    if (r.loss) {
      double rho[3];
      r.loss->Evaluate(res.squaredNorm(), rho);
      scale = std::sqrt(std::max(rho[1], 0.0));
    }
    res *= scale;
    std::vector<Eigen::MatrixXd> jl(r.blocks.size());
    for (size_t i = 0; i < r.blocks.size(); ++i) {
      jl[i] = scale * jg[i] * PlusJacobian(manifold_of(r.blocks[i]), r.blocks[i], sizes[i]);
    }
    for (size_t i = 0; i < r.blocks.size(); ++i) {
      const int oi = offset[r.blocks[i]], li = local[r.blocks[i]];
      g.segment(oi, li) += jl[i].transpose() * res;
      for (size_t j = 0; j < r.blocks.size(); ++j) {
        H.block(oi, offset[r.blocks[j]], li, local[r.blocks[j]]) += jl[i].transpose() * jl[j];
      }
    }
  }

  // Schur complement onto the kept states; H_dd inverted through its eigenvalues (it may be
  // rank deficient: unobservable directions carry no information and are dropped).
  const int m = dropped_dim, k = total - dropped_dim;
  const Eigen::MatrixXd Hdd = 0.5 * (H.topLeftCorner(m, m) + H.topLeftCorner(m, m).transpose());
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Hdd);
  const Eigen::VectorXd inv =
      (es.eigenvalues().array() > 1e-8).select(es.eigenvalues().array().inverse(), 0.0);
  const Eigen::MatrixXd Hdd_inv =
      es.eigenvectors() * inv.asDiagonal() * es.eigenvectors().transpose();
  const Eigen::MatrixXd Hkd = H.block(m, 0, k, m);
  const Eigen::MatrixXd Hs = H.bottomRightCorner(k, k) - Hkd * Hdd_inv * Hkd.transpose();
  const Eigen::VectorXd gs = g.tail(k) - Hkd * Hdd_inv * g.head(m);

  // H* = J*^T J*, r* with J*^T r* = b*.
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es2(0.5 * (Hs + Hs.transpose()));
  const Eigen::VectorXd S =
      (es2.eigenvalues().array() > 1e-8).select(es2.eigenvalues().array(), 0.0);
  const Eigen::VectorXd S_sqrt = S.cwiseSqrt();
  const Eigen::VectorXd S_inv_sqrt = (S.array() > 0).select(S_sqrt.array().inverse(), 0.0);

  auto prior = std::shared_ptr<MarginalizationPrior>(new MarginalizationPrior());
  prior->J_ = S_sqrt.asDiagonal() * es2.eigenvectors().transpose();
  prior->r0_ = S_inv_sqrt.asDiagonal() * es2.eigenvectors().transpose() * gs;
  int off = 0;
  for (double* b : order) {
    if (drop.count(b)) continue;
    prior->kept_.push_back(b);
    prior->global_size_.push_back(global[b]);
    prior->local_size_.push_back(local[b]);
    prior->offset_.push_back(off);
    prior->x0_.emplace_back(b, b + global[b]);
    prior->manifold_.push_back(manifold_of(b));
    off += local[b];
  }
  return prior;
}

ceres::CostFunction* MarginalizationPrior::MakeFactor() const {
  return new PriorFactor(this, global_size_);
}

bool MarginalizationPrior::Evaluate(double const* const* parameters, double* residuals,
                                    double** jacobians) const {
  Eigen::VectorXd dx(J_.cols());
  for (size_t i = 0; i < kept_.size(); ++i) {
    const int l = local_size_[i];
    if (manifold_[i]) {
      manifold_[i]->Minus(parameters[i], x0_[i].data(), dx.data() + offset_[i]);
    } else {
      for (int j = 0; j < l; ++j) dx[offset_[i] + j] = parameters[i][j] - x0_[i][j];
    }
  }
  Eigen::Map<Eigen::VectorXd>(residuals, r0_.size()) = r0_ + J_ * dx;
  if (jacobians) {
    for (size_t i = 0; i < kept_.size(); ++i) {
      if (!jacobians[i]) continue;
      const Eigen::MatrixXd Jl = J_.middleCols(offset_[i], local_size_[i]);
      // d r / d x_global chosen so that (d r / d x_global) PlusJacobian = J_local.
      Eigen::MatrixXd Jg;
      if (manifold_[i]) {
        const Eigen::MatrixXd P = PlusJacobian(manifold_[i], parameters[i], global_size_[i]);
        Jg = Jl * (P.transpose() * P).ldlt().solve(P.transpose());
      } else {
        Jg = Jl;
      }
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
          jacobians[i], r0_.size(), global_size_[i]) = Jg;
    }
  }
  return true;
}

Eigen::MatrixXd SymmetricPseudoInverse(const Eigen::MatrixXd& A) {
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (A + A.transpose()));
  const double tol = 1e-10 * std::max(1.0, es.eigenvalues().cwiseAbs().maxCoeff());
  const Eigen::VectorXd inv =
      (es.eigenvalues().array() > tol).select(es.eigenvalues().array().inverse(), 0.0);
  return es.eigenvectors() * inv.asDiagonal() * es.eigenvectors().transpose();
}

Eigen::MatrixXd MarginalInformation(ceres::Problem* problem, const std::vector<double*>& keep,
                                    const std::set<double*>& scalars) {
  std::vector<double*> all;
  problem->GetParameterBlocks(&all);
  const std::set<double*> kept(keep.begin(), keep.end());
  std::vector<double*> order, rest;
  for (double* b : all) {
    if (problem->IsParameterBlockConstant(b) || kept.count(b)) continue;
    if (scalars.count(b) && problem->ParameterBlockTangentSize(b) == 1)
      order.push_back(b);
    else
      rest.push_back(b);
  }
  const int n_scalar = static_cast<int>(order.size());
  order.insert(order.end(), rest.begin(), rest.end());
  int n_keep = 0;
  for (double* b : keep) {
    if (problem->IsParameterBlockConstant(b))
      throw std::invalid_argument("MarginalInformation: a kept block is constant");
    n_keep += problem->ParameterBlockTangentSize(b);
    order.push_back(b);
  }
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = order;
  ceres::CRSMatrix crs;
  problem->Evaluate(eo, nullptr, nullptr, nullptr, &crs);
  const Eigen::Map<const Eigen::SparseMatrix<double, Eigen::RowMajor>> J(
      crs.num_rows, crs.num_cols, static_cast<int>(crs.values.size()), crs.rows.data(),
      crs.cols.data(), crs.values.data());
  const Eigen::SparseMatrix<double> H = Eigen::SparseMatrix<double>(J.transpose()) * J;
  const int n = crs.num_cols, n_other = n - n_scalar;
  // The scalars' diagonal out first: H_oo - H_os diag(1/h_ss) H_so.
  Eigen::VectorXd inv_d(n_scalar);
  for (int i = 0; i < n_scalar; ++i) {
    const double d = H.coeff(i, i);
    inv_d[i] = d > 1e-12 ? 1.0 / d : 0.0;
  }
  const Eigen::SparseMatrix<double> H_so = H.block(0, n_scalar, n_scalar, n_other);
  const Eigen::SparseMatrix<double> W = inv_d.asDiagonal() * H_so;
  Eigen::MatrixXd R = Eigen::MatrixXd(H.block(n_scalar, n_scalar, n_other, n_other));
  R -= Eigen::MatrixXd(Eigen::SparseMatrix<double>(H_so.transpose()) * W);
  // Then the other blocks, densely, onto the kept ones (the last n_keep columns).
  const int m = n_other - n_keep;
  if (m == 0) return R;
  const Eigen::MatrixXd Hkm = R.block(m, 0, n_keep, m);
  const Eigen::MatrixXd Hmm = 0.5 * (R.topLeftCorner(m, m) + R.topLeftCorner(m, m).transpose());
  // A window's states are pinned (gauge and priors): a Cholesky factor is the fast way, the
  // pseudo-inverse the way for a matrix without full rank.
  Eigen::LLT<Eigen::MatrixXd> llt(Hmm);
  if (llt.info() == Eigen::Success &&
      llt.matrixLLT().diagonal().minCoeff() > 1e-6 * llt.matrixLLT().diagonal().maxCoeff())
    return R.bottomRightCorner(n_keep, n_keep) - Hkm * llt.solve(Hkm.transpose());
  return R.bottomRightCorner(n_keep, n_keep) - Hkm * SymmetricPseudoInverse(Hmm) * Hkm.transpose();
}

}  // namespace mfvins
