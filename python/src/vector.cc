// _core.VectorEnv: num_envs envs of one id stepped by a StepPool with the GIL released;
// asyncrl/vector.py wraps it in asyncrl.vector.make. Gymnasium 1.x VectorEnv semantics
// (docs/PYTHON.md has the step-by-step table):
//
//   next_step: an env whose episode ended on step t is reset on step t + 1 instead of being
//              stepped (its action ignored); step t + 1 returns the new episode's first
//              observation, reward 0, terminated = truncated = False.
//   same_step: the env is reset within step t; step t returns the new episode's first
//              observation, the ended episode's last one in info["final_obs"][i] and
//              info["_final_obs"][i] = True (info["final_info"], info["_final_info"] too).
//
// The envs write into arrays allocated once (observations, rewards, terminations,
// truncations, final observations); with copy the step returns copies of them, without
// it the arrays themselves, overwritten by the next step.
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <exception>
#include <mutex>
#include <optional>
#include <thread>

#include "asyncrl/util/error.h"
#include "bindings.h"
#include "convert.h"
#include "step_pool.h"

namespace py = pybind11;

namespace asyncrl::python {
namespace {

class VectorEnv {
 public:
  VectorEnv(const std::string& id, const std::vector<std::string>& overrides, int num_envs,
            std::optional<int> num_threads, bool same_step, bool copy, py::handle seed, double inline_below_us)
      : same_step_(same_step), copy_(copy), make_seed_(SeedOf(seed)) {
    if (!(inline_below_us >= 0.0)) throw InputError(Format("inline_below_us: must be >= 0, got ", inline_below_us));
    inline_below_ns_ = inline_below_us * 1e3;
    if (num_envs < 1) throw InputError(Format("num_envs: must be >= 1, got ", num_envs));
    if (num_threads && *num_threads < 1) throw InputError(Format("num_threads: must be >= 1, got ", *num_threads));
    envs_.reserve(static_cast<std::size_t>(num_envs));
    for (int i = 0; i < num_envs; ++i) envs_.push_back(MakeEnvFromOverrides(id, overrides));
    const env::Env& first = *envs_.front();
    id_ = first.spec().id;
    obs_size_ = static_cast<std::size_t>(first.observation_space().Size());
    discrete_ = first.action_space().discrete();
    action_size_ = static_cast<std::size_t>(first.action_space().Size());
    std::vector<py::ssize_t> batch = {num_envs};
    for (const py::ssize_t d : ShapeOf(first.observation_space())) batch.push_back(d);
    obs_shape_ = batch;
    obs_ = py::array_t<float>(obs_shape_);
    rewards_ = py::array_t<double>(num_envs);
    terminated_ = py::array_t<bool>(num_envs);
    truncated_ = py::array_t<bool>(num_envs);
    final_mask_ = py::array_t<bool>(num_envs);
    if (same_step_) final_obs_ = py::array_t<float>(obs_shape_);
    std::fill_n(obs_.mutable_data(), obs_.size(), 0.0f);
    std::fill_n(rewards_.mutable_data(), num_envs, 0.0);
    std::fill_n(terminated_.mutable_data(), num_envs, false);
    std::fill_n(truncated_.mutable_data(), num_envs, false);
    std::fill_n(final_mask_.mutable_data(), num_envs, false);
    obs_ptr_ = obs_.mutable_data();
    rewards_ptr_ = rewards_.mutable_data();
    terminated_ptr_ = terminated_.mutable_data();
    truncated_ptr_ = truncated_.mutable_data();
    final_mask_ptr_ = final_mask_.mutable_data();
    final_obs_ptr_ = same_step_ ? final_obs_.mutable_data() : nullptr;
    needs_reset_.assign(envs_.size(), 0);
    reset_seeds_.assign(envs_.size(), std::nullopt);
    action_index_.assign(envs_.size(), 0);
    action_values_.assign(envs_.size() * action_size_, 0.0f);
    const int hardware = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
    threads_ = std::min(num_envs, num_threads.value_or(hardware));
    // a few chunks per thread, so that a thread done early takes over (envs whose steps
    // differ in cost: resets, CarRacing tiles), but not so many that claiming costs more
    // than stepping cheap envs
    chunks_ = std::min(num_envs, threads_ == 1 ? 1 : 2 * threads_);
    // the calling thread is one of the num_threads: it steps in step() and recv()
    pool_ = std::make_unique<StepPool>(threads_ - 1, [this](int c) { RunChunk(c); });
  }

  // a pending send() is finished first: the pool threads may still be writing the buffers
  ~VectorEnv() {
    if (pending_ && pool_) pool_->Finish();
    pool_.reset();
  }

  py::tuple Reset(py::handle seed, py::handle options) {
    CheckUsable(/*need_reset=*/false);
    if (!options.is_none() && !py::isinstance<py::dict>(options)) {
      throw InputError("options: expected None or a dict, got " + py::repr(options).cast<std::string>());
    }
    const std::size_t n = envs_.size();
    if (py::isinstance<py::list>(seed) || py::isinstance<py::tuple>(seed)) {
      py::sequence seeds = py::reinterpret_borrow<py::sequence>(seed);
      if (seeds.size() != n) throw InputError(Format("seed: a list of ", n, " seeds expected, got ", seeds.size()));
      for (std::size_t i = 0; i < n; ++i) reset_seeds_[i] = SeedOf(seeds[i]);
    } else {
      std::optional<uint64_t> base = SeedOf(seed);
      if (!base && !seeded_) base = make_seed_ ? *make_seed_ : EntropySeed();
      for (std::size_t i = 0; i < n; ++i) reset_seeds_[i] = base ? std::optional<uint64_t>(*base + i) : std::nullopt;
    }
    // an env never reset takes an entropy seed of its own (a list holding None)
    if (!seeded_) {
      for (auto& s : reset_seeds_) {
        if (!s) s = EntropySeed();
      }
    }
    mode_ = Mode::kReset;
    Run();
    seeded_ = true;
    broken_ = false;
    std::fill(needs_reset_.begin(), needs_reset_.end(), 0);
    return py::make_tuple(Out(obs_), py::dict());
  }

  void Send(py::handle actions) {
    CheckUsable(/*need_reset=*/true);
    ReadActions(actions);
    mode_ = Mode::kStep;
    pending_ = true;
    pool_->Start(chunks_);
    if (pool_->threads() == 0) {  // one thread: it is this one, the step happens here
      py::gil_scoped_release release;
      pool_->Finish();
    }
  }

  py::tuple Recv() {
    if (!pending_) throw std::runtime_error(id_ + " vector env: recv() without a send()");
    Wait();
    return Results();
  }

  py::tuple Step(py::handle actions) {
    CheckUsable(/*need_reset=*/true);
    ReadActions(actions);
    mode_ = Mode::kStep;
    // A batch that steps faster than a hand-over to the pool threads costs (16 CartPoles:
    // ~1.5 us) runs on this thread alone. Every kProbeEvery-th step runs here and is timed,
    // which decides for the steps up to the next probe.
    const bool probe = threads_ > 1 && inline_below_ns_ > 0 && steps_ % kProbeEvery == 0;
    ++steps_;
    if (threads_ == 1 || probe || run_inline_) {
      py::gil_scoped_release release;
      const auto start = std::chrono::steady_clock::now();
      for (int c = 0; c < chunks_; ++c) RunChunk(c);
      if (probe) {
        const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - start);
        run_inline_ = static_cast<double>(ns.count()) < inline_below_ns_;
      }
    } else {
      pool_->Start(chunks_);
      pending_ = true;
      Wait();  // this thread steps too
    }
    return Results();
  }

  bool running_inline() const { return threads_ == 1 || run_inline_; }

  py::tuple Render() {
    CheckUsable(/*need_reset=*/true);
    py::tuple frames(envs_.size());
    cv::Mat frame;
    for (std::size_t i = 0; i < envs_.size(); ++i) {
      {
        py::gil_scoped_release release;
        envs_[i]->RenderInto(frame);
      }
      frames[i] = FrameToArray(frame, id_);
    }
    return frames;
  }

  void Close() {
    if (closed_) return;
    if (pending_) Wait();
    closed_ = true;
    py::gil_scoped_release release;
    pool_.reset();
  }

  int num_envs() const { return static_cast<int>(envs_.size()); }
  int num_threads() const { return threads_; }
  bool closed() const { return closed_; }
  const env::Env& first() const { return *envs_.front(); }

 private:
  enum class Mode { kReset, kStep };

  void CheckUsable(bool need_reset) const {
    if (closed_) throw std::runtime_error(id_ + " vector env: closed");
    if (pending_) throw std::runtime_error(id_ + " vector env: a send() is pending; recv() it first");
    if (need_reset && (!seeded_ || broken_)) {
      throw std::runtime_error(id_ + " vector env: " + (broken_ ? "an env failed; " : "") + "call reset() first");
    }
  }

  // the batch of actions into action_index_ / action_values_, checked here under the GIL
  // so that the pool threads never see a bad one
  void ReadActions(py::handle actions) {
    const std::size_t n = envs_.size();
    const env::Space& space = first().action_space();
    py::array raw = py::array::ensure(actions);
    if (!raw) {
      PyErr_Clear();
      throw InputError(Format("actions: expected an array of ", n, " actions for ", space.ToString(), " of ", id_));
    }
    if (discrete_) {
      const char kind = raw.dtype().kind();
      if ((kind != 'i' && kind != 'u') || raw.ndim() != 1 || raw.shape(0) != static_cast<py::ssize_t>(n)) {
        throw InputError(Format("actions ", ShortRepr(actions), " are not valid for ", n, " envs of ", id_,
                                " (an integer array of shape (", n, ",), each in [0, ", space.n, "))"));
      }
      auto values = py::array_t<int64_t, py::array::c_style | py::array::forcecast>::ensure(raw);
      const int64_t* p = values.data();
      for (std::size_t i = 0; i < n; ++i) {
        if (p[i] < 0 || p[i] >= space.n) {
          throw InputError(Format("actions[", i, "] = ", p[i], " is not valid for the action space ", space.ToString(),
                                  " of ", id_, " (an integer in [0, ", space.n, "))"));
        }
        action_index_[i] = static_cast<int>(p[i]);
      }
      return;
    }
    const char kind = raw.dtype().kind();
    bool shape_ok = (kind == 'f' || kind == 'i' || kind == 'u') &&
                    raw.ndim() == static_cast<py::ssize_t>(space.shape.size() + 1) &&
                    raw.shape(0) == static_cast<py::ssize_t>(n);
    for (std::size_t d = 0; shape_ok && d < space.shape.size(); ++d) {
      shape_ok = raw.shape(static_cast<py::ssize_t>(d + 1)) == space.shape[d];
    }
    if (!shape_ok) {
      throw InputError(Format("actions ", ShortRepr(actions), " are not valid for ", n, " envs of ", id_,
                              " (a float array of shape (", n, ", ", space.ToString(), "), finite values)"));
    }
    auto values = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(raw);
    const float* p = values.data();
    for (std::size_t k = 0; k < n * action_size_; ++k) {
      if (!std::isfinite(p[k])) {
        throw InputError(Format("actions[", k / action_size_, "] holds ", p[k], ": not valid for the action space ",
                                space.ToString(), " of ", id_, " (finite values)"));
      }
    }
    std::memcpy(action_values_.data(), p, n * action_size_ * sizeof(float));
  }

  static std::string ShortRepr(py::handle x) {
    std::string s = py::repr(x).cast<std::string>();
    return s.size() > 80 ? s.substr(0, 80) + "..." : s;
  }

  void Run() {
    pool_->Start(chunks_);
    pending_ = true;
    Wait();
    RethrowError();
  }

  void Wait() {
    {
      py::gil_scoped_release release;
      pool_->Finish();
    }
    pending_ = false;
  }

  void RethrowError() {
    if (!error_) return;
    std::exception_ptr e = std::exchange(error_, nullptr);
    broken_ = true;
    try {
      std::rethrow_exception(e);
    } catch (const InputError& x) {
      throw InputError(Format(id_, " env ", error_env_, " of ", envs_.size(), ": ", x.what()));
    } catch (const std::exception& x) {
      throw std::runtime_error(Format(id_, " env ", error_env_, " of ", envs_.size(), ": ", x.what()));
    }
  }

  py::tuple Results() {
    RethrowError();
    py::dict info;
    if (same_step_) {
      const std::size_t n = envs_.size();
      bool any = false;
      for (std::size_t i = 0; i < n; ++i) any = any || final_mask_ptr_[i];
      if (any) {
        for (std::size_t i = 0; i < n; ++i) {
          if (!final_mask_ptr_[i]) std::fill_n(final_obs_ptr_ + i * obs_size_, obs_size_, 0.0f);
        }
        py::object mask = Out(final_mask_);
        info["final_obs"] = Out(final_obs_);
        info["_final_obs"] = mask;
        info["final_info"] = py::dict();
        info["_final_info"] = copy_ ? Out(final_mask_) : mask;
      }
    }
    return py::make_tuple(Out(obs_), Out(rewards_), Out(terminated_), Out(truncated_), std::move(info));
  }

  // a buffer as the step returns it: a copy, or the buffer itself
  template <typename T>
  py::object Out(const py::array_t<T>& buffer) const {
    if (!copy_) return buffer;
    py::array_t<T> out(std::vector<py::ssize_t>(buffer.shape(), buffer.shape() + buffer.ndim()));
    std::memcpy(out.mutable_data(), buffer.data(), static_cast<std::size_t>(buffer.size()) * sizeof(T));
    return out;
  }

  // runs on the pool threads (and the caller): no Python, no allocation
  void RunChunk(int c) {
    const std::size_t n = envs_.size();
    const std::size_t begin = n * static_cast<std::size_t>(c) / static_cast<std::size_t>(chunks_);
    const std::size_t end = n * static_cast<std::size_t>(c + 1) / static_cast<std::size_t>(chunks_);
    for (std::size_t i = begin; i < end; ++i) {
      try {
        RunEnv(i);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(error_mutex_);
        if (!error_) {
          error_ = std::current_exception();
          error_env_ = i;
        }
      }
    }
  }

  void RunEnv(std::size_t i) {
    env::Env& e = *envs_[i];
    const std::span<float> obs(obs_ptr_ + i * obs_size_, obs_size_);
    if (mode_ == Mode::kReset) {
      e.Reset(reset_seeds_[i], obs);
      rewards_ptr_[i] = 0.0;
      terminated_ptr_[i] = truncated_ptr_[i] = final_mask_ptr_[i] = false;
      return;
    }
    if (needs_reset_[i]) {  // next_step: the step after the episode's end
      needs_reset_[i] = 0;
      e.Reset(std::nullopt, obs);
      rewards_ptr_[i] = 0.0;
      terminated_ptr_[i] = truncated_ptr_[i] = false;
      return;
    }
    env::Action action;
    if (discrete_) {
      action.index = action_index_[i];
    } else {
      action.values = std::span<const float>(action_values_.data() + i * action_size_, action_size_);
    }
    const env::StepResult r = e.Step(action, obs);
    rewards_ptr_[i] = r.reward;
    terminated_ptr_[i] = r.terminated;
    truncated_ptr_[i] = r.truncated;
    if (!same_step_) {
      if (r.done()) needs_reset_[i] = 1;
      return;
    }
    final_mask_ptr_[i] = r.done();
    if (r.done()) {
      std::memcpy(final_obs_ptr_ + i * obs_size_, obs.data(), obs_size_ * sizeof(float));
      e.Reset(std::nullopt, obs);
    }
  }

  const bool same_step_;
  const bool copy_;
  const std::optional<uint64_t> make_seed_;
  std::vector<std::unique_ptr<env::Env>> envs_;
  std::string id_;
  std::size_t obs_size_ = 0;
  bool discrete_ = true;
  std::size_t action_size_ = 0;
  std::vector<py::ssize_t> obs_shape_;
  // the buffers the envs write (their data pointers below, for the pool threads)
  py::array_t<float> obs_;
  py::array_t<double> rewards_;
  py::array_t<bool> terminated_;
  py::array_t<bool> truncated_;
  py::array_t<bool> final_mask_;
  py::array_t<float> final_obs_;
  float* obs_ptr_ = nullptr;
  double* rewards_ptr_ = nullptr;
  bool* terminated_ptr_ = nullptr;
  bool* truncated_ptr_ = nullptr;
  bool* final_mask_ptr_ = nullptr;
  float* final_obs_ptr_ = nullptr;
  std::vector<char> needs_reset_;  // next_step: env i ended on the previous step
  std::vector<std::optional<uint64_t>> reset_seeds_;
  std::vector<int> action_index_;
  std::vector<float> action_values_;
  Mode mode_ = Mode::kStep;
  static constexpr uint64_t kProbeEvery = 256;
  double inline_below_ns_ = 0.0;  // step(): batches faster than this run on the calling thread
  uint64_t steps_ = 0;            // step() calls
  bool run_inline_ = false;       // the last probe's verdict
  int threads_ = 1;               // the pool's threads and the caller
  int chunks_ = 1;
  bool seeded_ = false;   // reset at least once
  bool pending_ = false;  // a send() not yet recv()'d
  bool broken_ = false;   // an env threw: reset() before stepping again
  bool closed_ = false;
  std::mutex error_mutex_;
  std::exception_ptr error_;
  std::size_t error_env_ = 0;
  std::unique_ptr<StepPool> pool_;  // last: destroyed (joined) first
};

}  // namespace

void BindVector(py::module_& m) {
  py::class_<VectorEnv>(m, "VectorEnv", "num_envs asyncrl envs stepped by C++ threads (asyncrl.vector.make)")
      .def(py::init<const std::string&, const std::vector<std::string>&, int, std::optional<int>, bool, bool,
                    py::handle, double>(),
           py::arg("id"), py::arg("overrides"), py::arg("num_envs"), py::arg("num_threads"), py::arg("same_step"),
           py::arg("copy"), py::arg("seed"), py::arg("inline_below_us"))
      .def_property_readonly("running_inline", &VectorEnv::running_inline)
      .def("reset", &VectorEnv::Reset, py::arg("seed") = py::none(), py::arg("options") = py::none())
      .def("step", &VectorEnv::Step, py::arg("actions"))
      .def("send", &VectorEnv::Send, py::arg("actions"))
      .def("recv", &VectorEnv::Recv)
      .def("render", &VectorEnv::Render)
      .def("close", &VectorEnv::Close)
      .def_property_readonly("closed", &VectorEnv::closed)
      .def_property_readonly("num_envs", &VectorEnv::num_envs)
      .def_property_readonly("num_threads", &VectorEnv::num_threads)
      .def_property_readonly("spec", [](const VectorEnv& v) { return SpecToDict(v.first().spec()); })
      .def_property_readonly("observation_space",
                             [](const VectorEnv& v) { return SpaceToDict(v.first().observation_space()); })
      .def_property_readonly("action_space", [](const VectorEnv& v) { return SpaceToDict(v.first().action_space()); });
}

}  // namespace asyncrl::python
