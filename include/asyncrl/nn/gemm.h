// Matrix products for the layers: C += op(A) op(B) through Eigen's own GEMM kernel (GEBP),
// with the packing buffers kept between calls. Eigen's product expressions allocate those
// buffers on every call once they exceed EIGEN_STACK_ALLOCATION_LIMIT (128 KiB), which is
// most products of a CNN; a Gemm object per product site allocates them once, when the
// size first appears, so a steady-state Forward/Backward allocates nothing.
//
// This uses Eigen's internal general_matrix_matrix_product and gemm_blocking_space (Eigen
// 3.4), exactly as Eigen's own dense product does; the gradient checks and the naive
// convolution test cover every call site. Products with a vector operand (batch 1) go
// through Eigen's GEMV, which never needs packing buffers.
#pragma once


#include "asyncrl/nn/eigen.h"  // Eigen, minus GCC 12 false warnings (see there)
#include "asyncrl/util/error.h"

namespace asyncrl::nn {

class Gemm {
 public:
  // c (rows x cols with outer stride c_stride, column-major) += op(a) op(b), where op(x) is
  // x or its transpose; a and b are column-major with any outer stride.
  template <typename A, typename B>
  void AddProduct(const A& a, bool trans_a, const B& b, bool trans_b, float* c, Eigen::Index c_stride) {
    const Eigen::Index m = trans_a ? a.cols() : a.rows();
    const Eigen::Index k = trans_a ? a.rows() : a.cols();
    const Eigen::Index n = trans_b ? b.rows() : b.cols();
    ASYNCRL_DCHECK((trans_b ? b.cols() : b.rows()) == k);
    Run(trans_a, trans_b, m, n, k, a.data(), a.outerStride(), b.data(), b.outerStride(), c, c_stride);
  }
  template <typename A, typename B, typename C>
  void AddProduct(const A& a, bool trans_a, const B& b, bool trans_b, C& c) {
    ASYNCRL_DCHECK(c.rows() == (trans_a ? a.cols() : a.rows()) && c.cols() == (trans_b ? b.rows() : b.cols()));
    AddProduct(a, trans_a, b, trans_b, c.data(), c.outerStride());
  }

  void Run(bool trans_a, bool trans_b, Eigen::Index m, Eigen::Index n, Eigen::Index k, const float* a, Eigen::Index lda,
           const float* b, Eigen::Index ldb, float* c, Eigen::Index ldc);

 private:
  // Eigen's blocking sizes for the product at hand, over packing buffers that only grow:
  // the shapes of one call site change from call to call (a rollout cut short by the end
  // of an episode, a replay batch), and reallocating at every change put malloc and free
  // in the hot loop. The sizes are those of Eigen's own gemm_blocking_space (one thread,
  // L3 blocking), so the products are the same as Eigen's.
  class Blocking : public Eigen::internal::level3_blocking<float, float> {
   public:
    Blocking() = default;
    // a copy starts empty: the block pointers point into the storage of the original
    Blocking(const Blocking&) {}
    Blocking& operator=(const Blocking&) {
      m_blockA = m_blockB = nullptr;
      m_ = n_ = k_ = -1;
      return *this;
    }
    void Fit(Eigen::Index m, Eigen::Index n, Eigen::Index k);
   private:
    Eigen::VectorXf a_, b_;  // aligned, capacity kept
    Eigen::Index m_ = -1, n_ = -1, k_ = -1;  // the shape of the sizes above
  };
  Blocking blocking_;
};

}  // namespace asyncrl::nn
