// Models built from a description: a torso (mlp, nature_cnn, a3c_cnn), an optional
// LSTM, and a head. All parameters of a model live in one flat, 64-byte-aligned float
// buffer and all gradients in another; layers hold Eigen maps into them, so a parameter
// sync is one memcpy and an optimiser step is one loop over num_params() floats.
//
// Batches are column-major: a batch of B observations is a (obs_size x B) matrix, one
// sample per column. Image observations are flattened per sample in CHW order.
#pragma once

#include <cstdint>
#include <memory>
#include <new>
#include <string>
#include <vector>

#include "asyncrl/nn/eigen.h"  // Eigen, minus GCC 12 false warnings (see there)

namespace asyncrl::nn {

using Matrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor>;
using Vector = Eigen::VectorXf;
using MatrixMap = Eigen::Map<Matrix>;

// A matrix whose storage only grows, used as the Map it is: resize to a shape that fits
// reuses the storage, where an Eigen::Matrix reallocates at every change of size. The
// activations of a forward pass alternate between batches of 1 (acting) and of the
// rollout (learning); with Matrix buffers every layer allocated twice per rollout.
// Assignment does not resize: resize first, as for a Map.
class Buffer : public MatrixMap {
 public:
  Buffer() : MatrixMap(nullptr, 0, 0) {}
  Buffer(const Buffer& other) : Buffer() { *this = other; }
  Buffer& operator=(const Buffer& other) {
    if (this != &other) {
      resize(other.rows(), other.cols());
      MatrixMap::operator=(other);
    }
    return *this;
  }
  using MatrixMap::operator=;
  void resize(Eigen::Index rows, Eigen::Index cols) {
    if (storage_.size() < rows * cols) storage_.resize(rows * cols);
    new (static_cast<MatrixMap*>(this)) MatrixMap(storage_.data(), rows, cols);
  }
  void setZero(Eigen::Index rows, Eigen::Index cols) {
    resize(rows, cols);
    MatrixMap::setZero();
  }
  using MatrixMap::setZero;

 private:
  Vector storage_;
};

// What the network outputs, per column (rows listed top to bottom); A = num_actions
// (action dimensions for the Gaussian head).
enum class HeadKind {
  kPolicyValue,    // [logits(A), value(1)]                   A3C
  kQ,              // [q(A)]                                  DQN
  kDuelingQ,       // [q(A)], q = v + (adv - mean adv)        Dueling DQN
  kPolicyQ,        // [logits(A), q(A)]                       ACER
  kGaussianValue,  // [mean(A), log_std(A), value(1)]         continuous A3C
};

// Number of output rows of a head for A actions.
int OutputRows(HeadKind head, int num_actions);
const char* HeadName(HeadKind head);

enum class InitKind { kOrthogonal, kXavier, kHe };

struct ModelSpec {
  std::string torso = "mlp";        // mlp | nature_cnn | a3c_cnn
  std::vector<int> hidden = {128};  // mlp hidden sizes
  std::string activation = "relu";  // mlp activation: relu | tanh
  int lstm = 0;                     // LSTM cells after the torso (0 = feed-forward)
  HeadKind head = HeadKind::kPolicyValue;
  InitKind init = InitKind::kOrthogonal;
  // clang-format off
  float torso_gain = 1.41421356f;   // sqrt(2), the ReLU gain
  float policy_gain = 0.01f;        // small policy init: near-uniform initial policy
  float value_gain = 1.0f;
  float log_std_init = 0.0f;        // Gaussian head: initial log standard deviation
  // clang-format on
};

// Observation shape: {D} for vectors, {C, H, W} for images.
struct Shape {
  std::vector<int> dims;
  int Size() const;
  std::string ToString() const;  // "4" or "4x84x84"
};

// LSTM state of one sequence: h and c, each (lstm x 1).
struct RecurrentState {
  Vector h;
  Vector c;
  void Reset(int size);  // zeros
};

class Layer;

class Model {
 public:
  // Throws InputError for an unknown torso/activation, a CNN torso on a non-image
  // shape, an image too small for the convolutions, or sizes <= 0.
  Model(const ModelSpec& spec, const Shape& obs_shape, int num_actions);
  ~Model();
  Model(const Model&) = delete;
  Model& operator=(const Model&) = delete;

  const ModelSpec& spec() const { return spec_; }
  const Shape& obs_shape() const { return obs_shape_; }
  int num_actions() const { return num_actions_; }
  int output_rows() const { return OutputRows(spec_.head, num_actions_); }
  bool recurrent() const { return spec_.lstm > 0; }

  size_t num_params() const { return num_params_; }
  float* params() { return params_; }
  const float* params() const { return params_; }
  float* grads() { return grads_; }
  const float* grads() const { return grads_; }
  void ZeroGrads();

  // Deterministic for a given seed: same seed, same parameters, bit for bit.
  void Init(uint64_t seed);

  // Layer kinds and shapes and the parameter count, e.g.
  // "mlp[linear 4->128, relu, linear 128->128, relu] policy_value(2) params=17539".
  // Two models with equal signatures have interchangeable parameter buffers.
  std::string Signature() const;

  // Forward pass over the columns of obs (obs_shape().Size() x B). Keeps the activations
  // that Backward needs; the returned matrix (output_rows() x B) stays valid until the
  // next Forward. Throws InputError naming both shapes if obs has the wrong row count.
  // Recurrent models: columns are consecutive steps of one sequence; *state is the state
  // before column 0 and is updated to the state after the last column; when episode_start
  // is given and episode_start[t] != 0, the state is zeroed before step t.
  const MatrixMap& Forward(const Eigen::Ref<const Matrix>& obs, RecurrentState* state = nullptr,
                        const uint8_t* episode_start = nullptr);

  // Adds d loss / d params into grads(), given d loss / d output of the last Forward
  // (output_rows() x B). Backpropagates through time over the whole batch for LSTMs.
  void Backward(const Eigen::Ref<const Matrix>& grad_output);

  // Floating point operations of one forward pass at batch size B (multiply-add = 2);
  // backward counts as twice the forward.
  double ForwardFlops(int batch) const;
  // Floating point operations Backward actually computes at batch size B: about twice the
  // forward, less the input gradient of the first layer, which is skipped (nobody needs
  // d loss / d obs).
  double BackwardFlops(int batch) const;

  // The layers in order (torso, LSTM, head), for inspection; Layer is in nn/layers.h.
  size_t num_layers() const;
  const Layer& layer(size_t i) const;

 private:
  ModelSpec spec_;
  Shape obs_shape_;
  int num_actions_;
  size_t num_params_ = 0;
  float* params_ = nullptr;  // 64-byte aligned, owned
  float* grads_ = nullptr;   // 64-byte aligned, owned
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace asyncrl::nn
