// asyncrl.load_policy: a checkpoint's network and parameters, for acting from Python
// without any training machinery (no workers, parameter server or replay).
//
//   actions   deterministic: argmax of the logits or Q values; a Gaussian policy's mean,
//             clipped to the action box (`asyncrl eval`'s greedy policy). Not
//             deterministic: a ~ pi(.|s) (a Gaussian sample clipped to the box), or for
//             the Q-value heads an epsilon-greedy action with dqn.eval_epsilon.
//   batches   an observation of the env's shape is one; a leading dimension makes a batch
//             of independent observations (one column each through the network).
//   LSTM      the policy keeps one recurrent state per batch row (row 0 for a single
//             observation); policy(obs) advances it, value(obs) does not; reset_state()
//             zeroes all rows, reset_state(i) row i (a new episode of env i). A batch of
//             another size starts from zeroed states.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "asyncrl/algo/categorical.h"
#include "asyncrl/env/env.h"
#include "asyncrl/io/config.h"
#include "asyncrl/nn/model.h"
#include "asyncrl/runtime/eval.h"
#include "asyncrl/runtime/factory.h"
#include "asyncrl/util/error.h"
#include "asyncrl/util/rng.h"
#include "bindings.h"
#include "python_env.h"

namespace py = pybind11;

namespace asyncrl::python {
namespace {

using FloatArray = py::array_t<float, py::array::c_style | py::array::forcecast>;

std::string ShapeText(const std::vector<py::ssize_t>& shape) {
  std::string s = "(";
  for (size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + (shape.size() == 1 ? ",)" : ")");
}

class Policy {
 public:
  Policy(const std::string& target, std::optional<uint64_t> seed) {
    try {
      py::gil_scoped_release nogil;  // a Python env's spaces take the GIL themselves
      runtime::Policy p = runtime::LoadPolicy(target);
      config_ = p.config;
      header_ = p.header;
      checkpoint_ = p.checkpoint_path;
      const std::unique_ptr<env::Env> env = runtime::MakeEnv(config_);
      action_space_ = env->action_space();
      obs_dims_ = env->observation_space().shape;
      model_ = std::make_unique<nn::Model>(runtime::MakeModelSpec(config_, action_space_), nn::Shape{obs_dims_},
                                           action_space_.discrete() ? action_space_.n : action_space_.Size());
      const std::string what = "checkpoint " + checkpoint_;
      if (model_->Signature() != header_.model_signature) {
        throw InputError(what + ": its model (" + header_.model_signature + ") is not the one its config builds (" +
                         model_->Signature() + ")");
      }
      if (p.params.size() != model_->num_params()) {
        throw InputError(Format(what, ": ", p.params.size(), " parameters, the model has ", model_->num_params()));
      }
      std::copy(p.params.begin(), p.params.end(), model_->params());
    } catch (const InputError& e) {
      throw py::value_error(e.what());
    }
    head_ = model_->spec().head;
    num_actions_ = model_->num_actions();
    obs_size_ = model_->obs_shape().Size();
    epsilon_ = runtime::EvalEpsilonFor(config_);
    rng_.Seed(seed.value_or(0));
  }

  py::object Act(const py::handle& obs, bool deterministic) {
    const Batch b = Input(obs);
    const int A = num_actions_;
    py::array out;
    std::vector<py::ssize_t> shape;
    if (!b.single) shape.push_back(b.size);
    if (action_space_.discrete()) {
      out = py::array_t<int64_t>(shape);
    } else {
      shape.insert(shape.end(), action_space_.shape.begin(), action_space_.shape.end());
      out = py::array_t<float>(shape);
    }
    void* dst = out.mutable_data();
    {
      py::gil_scoped_release nogil;
      std::lock_guard<std::mutex> lock(mu_);
      const bool advance = true;
      Forward(b, advance, [&](const float* z, int row) {
        if (action_space_.discrete()) {
          static_cast<int64_t*>(dst)[row] = Discrete(z, deterministic);
        } else {
          float* a = static_cast<float*>(dst) + static_cast<size_t>(row) * A;
          for (int i = 0; i < A; ++i) {
            float v = z[i];
            if (!deterministic) v += std::exp(z[A + i]) * static_cast<float>(rng_.Normal());
            a[i] = std::clamp(v, action_space_.low[i], action_space_.high[i]);
          }
        }
      });
    }
    if (b.single && action_space_.discrete()) return py::int_(static_cast<const int64_t*>(out.data())[0]);
    return out;
  }

  py::object Value(const py::handle& obs) {
    const Batch b = Input(obs);
    py::array_t<float> out(b.single ? std::vector<py::ssize_t>{} : std::vector<py::ssize_t>{b.size});
    float* dst = out.mutable_data();
    {
      py::gil_scoped_release nogil;
      std::lock_guard<std::mutex> lock(mu_);
      Forward(b, false, [&](const float* z, int row) { dst[row] = ValueOf(z); });
    }
    if (b.single) return py::float_(dst[0]);
    return out;
  }

  void ResetState(std::optional<int> row) {
    std::lock_guard<std::mutex> lock(mu_);  // GIL held: a forward pass never waits for it
    if (!row) {
      for (auto& s : states_) s.Reset(model_->spec().lstm);
      return;
    }
    if (*row < 0 || *row >= std::max<int>(1, static_cast<int>(states_.size()))) {
      throw py::index_error(Format("reset_state(", *row, "): the policy keeps ", std::max<size_t>(states_.size(), 1),
                                   " states (one per batch row of the last call)"));
    }
    if (!states_.empty()) states_[static_cast<size_t>(*row)].Reset(model_->spec().lstm);
  }

  py::dict Info() const {
    py::dict d;
    d["checkpoint"] = checkpoint_;
    d["algo"] = config_.algo;
    d["env_id"] = config_.env.id;
    d["global_steps"] = header_.global_steps;
    d["model"] = header_.model_signature;
    d["recurrent"] = model_->recurrent();
    return d;
  }

  std::vector<int> observation_shape() const { return obs_dims_; }
  const env::Space& action_space() const { return action_space_; }
  std::string config_yaml() const { return io::ToYaml(config_); }
  bool recurrent() const { return model_->recurrent(); }

 private:
  struct Batch {
    FloatArray array;
    bool single = true;
    py::ssize_t size = 1;
  };

  Batch Input(const py::handle& obs) const {
    Batch b;
    b.array = FloatArray::ensure(obs);
    if (!b.array) throw py::type_error("observation: expected an array of numbers");
    const std::vector<py::ssize_t> got(b.array.shape(), b.array.shape() + b.array.ndim());
    const std::vector<py::ssize_t> want(obs_dims_.begin(), obs_dims_.end());
    if (got == want) return b;
    if (got.size() == want.size() + 1 && std::equal(want.begin(), want.end(), got.begin() + 1) && got[0] >= 1) {
      b.single = false;
      b.size = got[0];
      return b;
    }
    std::vector<py::ssize_t> batched = want;
    batched.insert(batched.begin(), -1);
    std::string batch_text = ShapeText(batched);
    batch_text.replace(1, 2, "B");
    throw py::value_error("observation of shape " + ShapeText(got) + ": this policy (" + config_.env.id + ") takes " +
                          ShapeText(want) + " or a batch " + batch_text);
  }

  // The network over the batch, then `each(output column, row)` per row. GIL released.
  template <typename Each>
  void Forward(const Batch& b, bool advance, Each each) {
    const int n = static_cast<int>(b.size);
    if (!model_->recurrent()) {
      const Eigen::Map<const nn::Matrix> x(b.array.data(), obs_size_, n);
      const nn::MatrixMap& out = model_->Forward(x);
      for (int r = 0; r < n; ++r) each(out.col(r).data(), r);
      return;
    }
    if (static_cast<int>(states_.size()) != n) {
      states_.assign(static_cast<size_t>(n), nn::RecurrentState{});
      for (auto& s : states_) s.Reset(model_->spec().lstm);
    }
    for (int r = 0; r < n; ++r) {
      nn::RecurrentState scratch;
      nn::RecurrentState* state = &states_[static_cast<size_t>(r)];
      if (!advance) {
        scratch = *state;
        state = &scratch;
      }
      const Eigen::Map<const nn::Matrix> x(b.array.data() + static_cast<size_t>(r) * obs_size_, obs_size_, 1);
      each(model_->Forward(x, state).data(), r);
    }
  }

  bool QHead() const { return head_ == nn::HeadKind::kQ || head_ == nn::HeadKind::kDuelingQ; }

  int64_t Discrete(const float* z, bool deterministic) {
    const int A = num_actions_;
    if (!deterministic) {
      if (QHead()) {
        if (epsilon_ > 0.0 && rng_.Uniform() < epsilon_) return static_cast<int64_t>(rng_.Below(A));
      } else {
        weights_.resize(static_cast<size_t>(A));
        const double total = algo::SoftmaxWeights(z, A, weights_.data());
        return algo::SampleCategorical(weights_.data(), A, rng_.Uniform() * total);
      }
    }
    return std::max_element(z, z + A) - z;
  }

  float ValueOf(const float* z) {
    const int A = num_actions_;
    switch (head_) {
      case nn::HeadKind::kPolicyValue:
        return z[A];
      case nn::HeadKind::kGaussianValue:
        return z[2 * A];
      case nn::HeadKind::kPolicyQ: {  // V = sum_a pi(a) Q(a)
        weights_.resize(static_cast<size_t>(A));
        const double total = algo::SoftmaxWeights(z, A, weights_.data());
        double v = 0.0;
        for (int a = 0; a < A; ++a) v += weights_[a] / total * z[A + a];
        return static_cast<float>(v);
      }
      case nn::HeadKind::kQ:
      case nn::HeadKind::kDuelingQ:
        return *std::max_element(z, z + A);
    }
    return NAN;
  }

  io::Config config_;
  io::CheckpointHeader header_;
  std::string checkpoint_;
  env::Space action_space_;
  std::vector<int> obs_dims_;
  std::unique_ptr<nn::Model> model_;
  nn::HeadKind head_ = nn::HeadKind::kPolicyValue;
  int num_actions_ = 0;
  int obs_size_ = 0;
  double epsilon_ = 0.0;
  Rng rng_;
  std::vector<double> weights_;
  std::vector<nn::RecurrentState> states_;
  // guards the model's activations, rng_, weights_ and states_: calls from several Python
  // threads run their forward passes one at a time (each without the GIL)
  std::mutex mu_;
};

}  // namespace

void BindPolicy(py::module_& m) {
  py::class_<Policy>(m, "Policy",
                     "A trained policy: a checkpoint's network and parameters (asyncrl.load_policy makes one).")
      .def(py::init<const std::string&, std::optional<uint64_t>>(), py::arg("target"), py::arg("seed") = py::none())
      .def("__call__", &Policy::Act, py::arg("obs"), py::arg("deterministic") = true,
           "The action for one observation (an int, or a float32 array for a Box action space) or for a batch "
           "(an int64 array of B, or a float32 array of B x shape).")
      .def("value", &Policy::Value, py::arg("obs"),
           "V(s): the value head; max_a Q for DQN, sum_a pi(a) Q(a) for ACER. Does not advance an LSTM's state.")
      .def("reset_state", &Policy::ResetState, py::arg("index") = py::none(),
           "Zeroes the LSTM state of every batch row, or of one (a new episode); nothing for feed-forward nets.")
      .def_property_readonly("observation_shape", &Policy::observation_shape)
      .def_property_readonly("recurrent", &Policy::recurrent)
      .def_property_readonly("config_yaml", &Policy::config_yaml)
      .def_property_readonly("info", &Policy::Info)
      .def_property_readonly("action_n",
                             [](const Policy& p) -> py::object {
                               if (p.action_space().discrete()) return py::int_(p.action_space().n);
                               return py::none();
                             })
      .def_property_readonly("action_shape", [](const Policy& p) { return p.action_space().shape; });
}

}  // namespace asyncrl::python
