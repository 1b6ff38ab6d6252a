#include "asyncrl/nn/model.h"

#include <cmath>
#include <cstdlib>
#include <cstring>

#include "asyncrl/nn/head.h"
#include "asyncrl/nn/layers.h"
#include "asyncrl/util/error.h"
#include "asyncrl/util/rng.h"

namespace asyncrl::nn {

int OutputRows(HeadKind head, int num_actions) {
  switch (head) {
    case HeadKind::kPolicyValue:
      return num_actions + 1;
    case HeadKind::kQ:
    case HeadKind::kDuelingQ:
      return num_actions;
    case HeadKind::kPolicyQ:
      return 2 * num_actions;
    case HeadKind::kGaussianValue:
      return 2 * num_actions + 1;
  }
  throw InternalError("OutputRows: unknown HeadKind");
}

const char* HeadName(HeadKind head) {
  switch (head) {
    case HeadKind::kPolicyValue:
      return "policy_value";
    case HeadKind::kQ:
      return "q";
    case HeadKind::kDuelingQ:
      return "dueling_q";
    case HeadKind::kPolicyQ:
      return "policy_q";
    case HeadKind::kGaussianValue:
      return "gaussian_value";
  }
  return "?";
}

int Shape::Size() const {
  if (dims.empty()) return 0;
  int n = 1;
  for (int d : dims) n *= d;
  return n;
}

std::string Shape::ToString() const {
  std::string s;
  for (size_t i = 0; i < dims.size(); ++i) {
    if (i > 0) s += 'x';
    s += std::to_string(dims[i]);
  }
  return s;
}

void RecurrentState::Reset(int size) {
  h.setZero(size);
  c.setZero(size);
}

struct Model::Impl {
  std::vector<std::unique_ptr<Layer>> torso;
  std::unique_ptr<LSTMCell> lstm;
  std::unique_ptr<Head> head;
  std::vector<Layer*> all;       // torso, lstm, head in order
  std::vector<bool> input_grad;  // per layer of all: whether Backward needs d / d input
  bool copy_input = false;       // the first computing layer keeps a view of its input
  Buffer input;                  // the copy of obs when copy_input
  Eigen::Index batch = 0;        // of the last Forward
};

namespace {

void CheckGain(float gain, const char* field) {
  if (!std::isfinite(gain)) throw InputError(Format("ModelSpec.", field, " = ", gain, " must be finite"));
}

// Appends conv + relu to the torso; (c, h, w) becomes the output shape.
void AddConv(std::vector<std::unique_ptr<Layer>>& torso, const ModelSpec& spec, const Shape& obs, int& c, int& h,
             int& w, int out_c, int k, int stride, int index) {
  Conv2dShape s;
  s.in_c = c;
  s.in_h = h;
  s.in_w = w;
  s.out_c = out_c;
  s.kernel_h = s.kernel_w = k;
  s.stride_h = s.stride_w = stride;
  if (h < k || w < k) {
    throw InputError(Format("ModelSpec.torso: observation ", obs.ToString(), " is too small for ", spec.torso, ": conv",
                            index, " (", k, "x", k, " stride ", stride, ") gets a ", h, "x", w, " input"));
  }
  const ImageLayout layout = torso.empty() ? ImageLayout::kCHW : ImageLayout::kHWC;
  torso.push_back(std::make_unique<Conv2d>(s, layout, spec.init, spec.torso_gain));
  c = out_c;
  h = s.out_h();
  w = s.out_w();
  torso.push_back(std::make_unique<ReLU>(c * h * w));
}

}  // namespace

Model::Model(const ModelSpec& spec, const Shape& obs_shape, int num_actions)
    : spec_(spec), obs_shape_(obs_shape), num_actions_(num_actions), impl_(new Impl) {
  if (num_actions <= 0) throw InputError(Format("Model: num_actions = ", num_actions, " must be > 0"));
  if (obs_shape.dims.empty()) throw InputError("Model: the observation shape is empty");
  for (int d : obs_shape.dims) {
    if (d <= 0) throw InputError(Format("Model: observation shape ", obs_shape.ToString(), " has a dimension <= 0"));
  }
  if (spec.activation != "relu" && spec.activation != "tanh") {
    throw InputError(
        Format("ModelSpec.activation: unknown activation '", spec.activation, "' (expected relu or tanh)"));
  }
  if (spec.lstm < 0) throw InputError(Format("ModelSpec.lstm = ", spec.lstm, " must be >= 0"));
  CheckGain(spec.torso_gain, "torso_gain");
  CheckGain(spec.policy_gain, "policy_gain");
  CheckGain(spec.value_gain, "value_gain");
  CheckGain(spec.log_std_init, "log_std_init");

  auto& torso = impl_->torso;
  int features = obs_shape.Size();
  if (spec.torso == "mlp") {
    if (obs_shape.dims.size() > 1) torso.push_back(std::make_unique<Flatten>(obs_shape.ToString(), features));
    for (size_t i = 0; i < spec.hidden.size(); ++i) {
      const int h = spec.hidden[i];
      if (h <= 0) throw InputError(Format("ModelSpec.hidden[", i, "] = ", h, " must be > 0"));
      torso.push_back(std::make_unique<Linear>(features, h, spec.init, spec.torso_gain));
      if (spec.activation == "relu") {
        torso.push_back(std::make_unique<ReLU>(h));
      } else {
        torso.push_back(std::make_unique<Tanh>(h));
      }
      features = h;
    }
  } else if (spec.torso == "nature_cnn" || spec.torso == "a3c_cnn" || spec.torso == "minatar_cnn") {
    if (obs_shape.dims.size() != 3) {
      throw InputError(Format("ModelSpec.torso: ", spec.torso, " needs an image observation (CxHxW), got shape ",
                              obs_shape.ToString()));
    }
    int c = obs_shape.dims[0], h = obs_shape.dims[1], w = obs_shape.dims[2];
    int fc = 0;
    if (spec.torso == "nature_cnn") {  // Mnih et al. 2015
      AddConv(torso, spec, obs_shape, c, h, w, 32, 8, 4, 1);
      AddConv(torso, spec, obs_shape, c, h, w, 64, 4, 2, 2);
      AddConv(torso, spec, obs_shape, c, h, w, 64, 3, 1, 3);
      fc = 512;
    } else if (spec.torso == "a3c_cnn") {  // Mnih et al. 2013, 2016
      AddConv(torso, spec, obs_shape, c, h, w, 16, 8, 4, 1);
      AddConv(torso, spec, obs_shape, c, h, w, 32, 4, 2, 2);
      fc = 256;
    } else {  // Young & Tian 2019, for MinAtar's 10x10 grids: 16 3x3/1, no padding
      AddConv(torso, spec, obs_shape, c, h, w, 16, 3, 1, 1);
      fc = 128;
    }
    features = c * h * w;
    torso.push_back(std::make_unique<Flatten>(Format(c, "x", h, "x", w, "(hwc)"), features));
    torso.push_back(std::make_unique<Linear>(features, fc, spec.init, spec.torso_gain));
    torso.push_back(std::make_unique<ReLU>(fc));
    features = fc;
  } else {
    throw InputError(
        Format("ModelSpec.torso: unknown torso '", spec.torso, "' (expected mlp, nature_cnn, a3c_cnn or minatar_cnn)"));
  }

  for (auto& layer : torso) impl_->all.push_back(layer.get());
  if (spec.lstm > 0) {
    impl_->lstm = std::make_unique<LSTMCell>(features, spec.lstm, spec.init);
    impl_->all.push_back(impl_->lstm.get());
    features = spec.lstm;
  }
  impl_->head = std::make_unique<Head>(spec.head, features, num_actions, spec.init, spec.policy_gain, spec.value_gain,
                                       spec.log_std_init);
  impl_->all.push_back(impl_->head.get());

  // d / d input is needed only downstream of the first layer with parameters
  bool seen_params = false;
  for (Layer* layer : impl_->all) {
    impl_->input_grad.push_back(seen_params);
    if (!seen_params && layer->num_params() > 0) impl_->copy_input = layer->KeepsInputView();
    seen_params = seen_params || layer->num_params() > 0;
  }

  for (Layer* layer : impl_->all) num_params_ += layer->num_params();
  const size_t bytes = (num_params_ * sizeof(float) + 63) / 64 * 64;
  params_ = static_cast<float*>(std::aligned_alloc(64, bytes));
  grads_ = static_cast<float*>(std::aligned_alloc(64, bytes));
  if (params_ == nullptr || grads_ == nullptr) {
    std::free(params_);
    std::free(grads_);
    throw std::bad_alloc();
  }
  std::memset(params_, 0, bytes);
  std::memset(grads_, 0, bytes);
  size_t offset = 0;
  for (Layer* layer : impl_->all) {
    layer->Bind(params_ + offset, grads_ + offset);
    offset += layer->num_params();
  }
}

Model::~Model() {
  std::free(params_);
  std::free(grads_);
}

void Model::ZeroGrads() { std::memset(grads_, 0, num_params_ * sizeof(float)); }

void Model::Init(uint64_t seed) {
  for (size_t i = 0; i < impl_->all.size(); ++i) impl_->all[i]->Init(DeriveSeed(seed, i));
}

std::string Model::Signature() const {
  std::string s = spec_.torso + "[";
  for (size_t i = 0; i < impl_->torso.size(); ++i) {
    if (i > 0) s += ", ";
    s += impl_->torso[i]->Describe();
  }
  s += "]";
  if (impl_->lstm) s += Format(" ", impl_->lstm->Describe());
  s += Format(" ", impl_->head->Describe(), " params=", num_params_);
  return s;
}

const MatrixMap& Model::Forward(const Eigen::Ref<const Matrix>& obs, RecurrentState* state, const uint8_t* episode_start) {
  const int expected = obs_shape_.Size();
  if (obs.rows() != expected) {
    throw InputError(Format("Model::Forward: observation has ", obs.rows(), " rows, model expects ", expected,
                            " (obs shape ", obs_shape_.ToString(), ")"));
  }
  if (obs.cols() < 1) throw InputError("Model::Forward: the batch has no columns");
  if (impl_->lstm && state != nullptr) {
    const Eigen::Index h = spec_.lstm;
    if (state->h.size() == 0 && state->c.size() == 0) {
      state->Reset(spec_.lstm);
    } else if (state->h.size() != h || state->c.size() != h) {
      throw InputError(Format("Model::Forward: recurrent state has h of size ", state->h.size(), " and c of size ",
                              state->c.size(), ", model expects lstm ", h));
    }
  }
  ConstView x = View(obs);
  if (impl_->copy_input) {
    impl_->input.resize(obs.rows(), obs.cols());
    impl_->input = obs;
    Rebind(x, View(impl_->input));
  }
  for (Layer* layer : impl_->all) {
    if (layer == impl_->lstm.get()) {
      Rebind(x, impl_->lstm->Forward(x, state, episode_start));
    } else {
      Rebind(x, layer->Forward(x));
    }
  }
  impl_->batch = obs.cols();
  return impl_->head->output();
}

void Model::Backward(const Eigen::Ref<const Matrix>& grad_output) {
  if (impl_->batch == 0) throw InternalError("Model::Backward before Forward");
  if (grad_output.rows() != output_rows() || grad_output.cols() != impl_->batch) {
    throw InputError(Format("Model::Backward: grad_output is ", grad_output.rows(), "x", grad_output.cols(),
                            ", the last Forward output is ", output_rows(), "x", impl_->batch));
  }
  ConstView g = View(grad_output);
  for (size_t i = impl_->all.size(); i-- > 0;) {
    Rebind(g, impl_->all[i]->Backward(g, impl_->input_grad[i]));
    if (!impl_->input_grad[i]) break;
  }
}

size_t Model::num_layers() const { return impl_->all.size(); }

const Layer& Model::layer(size_t i) const {
  ASYNCRL_CHECK_LT(i, impl_->all.size());
  return *impl_->all[i];
}

double Model::ForwardFlops(int batch) const {
  double flops = 0.0;
  for (const Layer* layer : impl_->all) flops += layer->ForwardFlops(batch);
  return flops;
}

double Model::BackwardFlops(int batch) const {
  double flops = 0.0;
  for (size_t i = 0; i < impl_->all.size(); ++i) flops += impl_->all[i]->BackwardFlops(batch, impl_->input_grad[i]);
  return flops;
}

}  // namespace asyncrl::nn
