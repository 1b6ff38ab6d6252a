// The output head of a model: one fused linear map from the torso features to every
// output of a HeadKind, plus the combination the kind needs (model.h lists the output
// rows). Fusing the policy, value and Q rows into one W makes the head one GEMM.
#pragma once

#include "asyncrl/nn/layers.h"

namespace asyncrl::nn {

// Rows of the fused linear map z = W x + b, per kind (A = num_actions):
//   kPolicyValue   [logits(A); value(1)]  output = z
//   kQ             [q(A)]                 output = z
//   kDuelingQ      [adv(A); v(1)]         output q = v + (adv - mean adv)  (Wang et al. 2016, eq. 9)
//   kPolicyQ       [logits(A); q(A)]      output = z
//   kGaussianValue [mean(A); value(1)]    output [mean; log_std; value], log_std a learned
//                                         state-independent vector broadcast over the batch
// Params: W (rows x in) column-major, b (rows), then log_std (A) for kGaussianValue.
// Init: policy logits, DQN Q values, advantages and means use policy_gain; values and
// ACER's Q values (kPolicyQ) use value_gain; biases zero; log_std = log_std_init.
class Head : public Layer {
 public:
  Head(HeadKind kind, int in, int num_actions, InitKind init = InitKind::kOrthogonal, float policy_gain = 0.01f,
       float value_gain = 1.0f, float log_std_init = 0.0f);

  std::string Describe() const override;
  int input_rows() const override { return in_; }
  int output_rows() const override { return OutputRows(kind_, actions_); }
  size_t num_params() const override;
  void Bind(float* params, float* grads) override;
  void Init(uint64_t seed) override;
  ConstView Forward(ConstView in) override;
  ConstView Backward(ConstView grad_out, bool want_input_grad) override;
  bool KeepsInputView() const override { return true; }
  double ForwardFlops(int batch) const override;
  double BackwardFlops(int batch, bool input_grad) const override;

  HeadKind kind() const { return kind_; }
  // The matrix the last Forward's view points at.
  const MatrixMap& output() const;
  int linear_rows() const { return rows_; }
  MatrixMap& weight() { return w_; }
  VectorMap& bias() { return b_; }
  VectorMap& log_std() { return log_std_; }  // empty unless kGaussianValue

 private:
  HeadKind kind_;
  int in_, actions_, rows_;
  InitKind init_;
  float policy_gain_, value_gain_, log_std_init_;
  MatrixMap w_{nullptr, 0, 0}, dw_{nullptr, 0, 0};
  VectorMap b_{nullptr, 0}, db_{nullptr, 0};
  VectorMap log_std_{nullptr, 0}, dlog_std_{nullptr, 0};
  ConstView x_ = Empty();
  Buffer z_, y_, dz_, dx_;
  Gemm gemm_z_, gemm_dw_, gemm_dx_;
};

}  // namespace asyncrl::nn
