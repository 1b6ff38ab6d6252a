#include "asyncrl/nn/head.h"

#include "asyncrl/nn/init.h"
#include "asyncrl/util/error.h"

namespace asyncrl::nn {

namespace {

int LinearRows(HeadKind kind, int a) {
  switch (kind) {
    case HeadKind::kPolicyValue:
    case HeadKind::kDuelingQ:
    case HeadKind::kGaussianValue:
      return a + 1;
    case HeadKind::kQ:
      return a;
    case HeadKind::kPolicyQ:
      return 2 * a;
  }
  throw InternalError("Head: unknown HeadKind");
}

// Whether the output is z itself.
bool Identity(HeadKind kind) {
  return kind == HeadKind::kPolicyValue || kind == HeadKind::kQ || kind == HeadKind::kPolicyQ;
}

}  // namespace

Head::Head(HeadKind kind, int in, int num_actions, InitKind init, float policy_gain, float value_gain,
           float log_std_init)
    : kind_(kind),
      in_(in),
      actions_(num_actions),
      rows_(LinearRows(kind, num_actions)),
      init_(init),
      policy_gain_(policy_gain),
      value_gain_(value_gain),
      log_std_init_(log_std_init) {
  ASYNCRL_CHECK(in > 0 && num_actions > 0, "Head ", in, " -> ", num_actions, " actions");
}

std::string Head::Describe() const { return Format(HeadName(kind_), "(", actions_, ")"); }

size_t Head::num_params() const {
  return static_cast<size_t>(rows_) * in_ + rows_ + (kind_ == HeadKind::kGaussianValue ? actions_ : 0);
}

void Head::Bind(float* params, float* grads) {
  const size_t nw = static_cast<size_t>(rows_) * in_;
  Rebind(w_, params, rows_, in_);
  Rebind(b_, params + nw, rows_);
  Rebind(dw_, grads, rows_, in_);
  Rebind(db_, grads + nw, rows_);
  const int ns = kind_ == HeadKind::kGaussianValue ? actions_ : 0;
  Rebind(log_std_, params + nw + rows_, ns);
  Rebind(dlog_std_, grads + nw + rows_, ns);
}

void Head::Init(uint64_t seed) {
  Rng rng(seed);
  const int a = actions_;
  auto block = [&](int row, int n, float gain) { InitWeight(init_, w_.middleRows(row, n), gain, in_, n, rng); };
  switch (kind_) {
    case HeadKind::kPolicyValue:
    case HeadKind::kDuelingQ:
    case HeadKind::kGaussianValue:
      block(0, a, policy_gain_);  // logits / advantages / means
      block(a, 1, value_gain_);   // value
      break;
    case HeadKind::kQ:
      block(0, a, policy_gain_);
      break;
    case HeadKind::kPolicyQ:
      block(0, a, policy_gain_);  // logits
      block(a, a, value_gain_);   // q: a value estimate, initialised like the value row
      break;
  }
  b_.setZero();
  log_std_.setConstant(log_std_init_);
}

ConstView Head::Forward(ConstView in) {
  ASYNCRL_DCHECK(in.rows() == in_);
  const Eigen::Index batch = in.cols();
  const Eigen::Index a = actions_;
  Rebind(x_, in);
  z_.resize(rows_, batch);
  z_.colwise() = b_;
  gemm_z_.AddProduct(w_, false, in, false, z_);
  switch (kind_) {
    case HeadKind::kPolicyValue:
    case HeadKind::kQ:
    case HeadKind::kPolicyQ:
      return View(z_);
    case HeadKind::kDuelingQ:
      y_.resize(a, batch);
      for (Eigen::Index j = 0; j < batch; ++j) {
        const float shift = z_(a, j) - z_.col(j).head(a).mean();
        y_.col(j).array() = z_.col(j).head(a).array() + shift;
      }
      return View(y_);
    case HeadKind::kGaussianValue:
      y_.resize(2 * a + 1, batch);
      y_.topRows(a) = z_.topRows(a);
      y_.middleRows(a, a).colwise() = log_std_;
      y_.row(2 * a) = z_.row(a);
      return View(y_);
  }
  throw InternalError("Head: unknown HeadKind");
}

ConstView Head::Backward(ConstView grad_out, bool want_input_grad) {
  const Eigen::Index batch = grad_out.cols();
  const Eigen::Index a = actions_;
  ASYNCRL_DCHECK(grad_out.rows() == output_rows() && batch == x_.cols());
  ConstView dz = grad_out;
  if (!Identity(kind_)) {
    dz_.resize(rows_, batch);
    if (kind_ == HeadKind::kDuelingQ) {
      // q_i = v + adv_i - mean(adv): dv = sum_i dq_i, dadv_j = dq_j - mean(dq)
      for (Eigen::Index j = 0; j < batch; ++j) {
        const float sum = grad_out.col(j).sum();
        dz_.col(j).head(a).array() = grad_out.col(j).array() - sum / static_cast<float>(a);
        dz_(a, j) = sum;
      }
    } else {
      dz_.topRows(a) = grad_out.topRows(a);
      dz_.row(a) = grad_out.row(2 * a);
      dlog_std_.noalias() += grad_out.middleRows(a, a).rowwise().sum();
    }
    Rebind(dz, View(dz_));
  }
  gemm_dw_.AddProduct(dz, false, x_, true, dw_);
  db_.noalias() += dz.rowwise().sum();
  if (!want_input_grad) return Empty();
  dx_.setZero(in_, batch);
  gemm_dx_.AddProduct(w_, true, dz, false, dx_);
  return View(dx_);
}

const MatrixMap& Head::output() const { return Identity(kind_) ? z_ : y_; }

double Head::ForwardFlops(int batch) const {
  double combine = 0.0;
  if (kind_ == HeadKind::kDuelingQ) combine = 2.0 * actions_ + 1;
  return (2.0 * rows_ * in_ + rows_ + combine) * batch;
}

double Head::BackwardFlops(int batch, bool input_grad) const {
  double combine = 0.0;
  if (kind_ == HeadKind::kDuelingQ) combine = 2.0 * actions_ + 1;
  if (kind_ == HeadKind::kGaussianValue) combine = actions_;
  return (2.0 * rows_ * in_ + rows_ + combine + (input_grad ? 2.0 * rows_ * in_ : 0.0)) * batch;
}

}  // namespace asyncrl::nn
