#include "asyncrl/nn/gemm.h"

#include "asyncrl/nn/model.h"

namespace asyncrl::nn {

namespace {

using Eigen::Index;
using Stride = Eigen::OuterStride<>;
using CMap = Eigen::Map<const Matrix, Eigen::Unaligned, Stride>;
using MMap = Eigen::Map<Matrix, Eigen::Unaligned, Stride>;

template <int OrderA, int OrderB>
void Kernel(Index m, Index n, Index k, const float* a, Index lda, const float* b, Index ldb, float* c, Index ldc,
            Eigen::internal::level3_blocking<float, float>& blocking) {
  Eigen::internal::general_matrix_matrix_product<Index, float, OrderA, false, float, OrderB, false, Eigen::ColMajor,
                                                 1>::run(m, n, k, a, lda, b, ldb, c, 1, ldc, 1.0f, blocking, nullptr);
}

}  // namespace

void Gemm::Blocking::Fit(Index m, Index n, Index k) {
  if (m == m_ && n == n_ && k == k_) return;
  m_ = m;
  n_ = n;
  k_ = k;
  m_mc = m;
  m_nc = n;
  m_kc = k;
  Eigen::internal::computeProductBlockingSizes<float, float, 1, Index>(m_kc, m_mc, m_nc, 1);
  if (a_.size() < m_mc * m_kc) a_.resize(m_mc * m_kc);
  if (b_.size() < m_kc * m_nc) b_.resize(m_kc * m_nc);
  m_blockA = a_.data();
  m_blockB = b_.data();
}

void Gemm::Run(bool trans_a, bool trans_b, Index m, Index n, Index k, const float* a, Index lda, const float* b,
               Index ldb, float* c, Index ldc) {
  if (m == 0 || n == 0 || k == 0) return;
  if (n == 1 || m == 1) {
    // a vector result: Eigen's GEMV (no packing buffers)
    MMap cm(c, m, n, Stride(ldc));
    const CMap am(a, trans_a ? k : m, trans_a ? m : k, Stride(lda));
    const CMap bm(b, trans_b ? n : k, trans_b ? k : n, Stride(ldb));
    if (trans_a && trans_b) {
      cm.noalias() += am.transpose() * bm.transpose();
    } else if (trans_a) {
      cm.noalias() += am.transpose() * bm;
    } else if (trans_b) {
      cm.noalias() += am * bm.transpose();
    } else {
      cm.noalias() += am * bm;
    }
    return;
  }
  blocking_.Fit(m, n, k);
  // a column-major matrix read as row-major is its transpose
  constexpr int kN = Eigen::ColMajor, kT = Eigen::RowMajor;
  if (trans_a && trans_b) {
    Kernel<kT, kT>(m, n, k, a, lda, b, ldb, c, ldc, blocking_);
  } else if (trans_a) {
    Kernel<kT, kN>(m, n, k, a, lda, b, ldb, c, ldc, blocking_);
  } else if (trans_b) {
    Kernel<kN, kT>(m, n, k, a, lda, b, ldb, c, ldc, blocking_);
  } else {
    Kernel<kN, kN>(m, n, k, a, lda, b, ldb, c, ldc, blocking_);
  }
}

}  // namespace asyncrl::nn
