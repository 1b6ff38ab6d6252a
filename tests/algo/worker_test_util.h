// What the algorithm tests drive a worker with: a scripted env whose trajectory is known in
// advance, and a WorkerContext that serves fixed parameters and records what the worker
// hands back. Shared by the A3C, ACER and DQN worker tests.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <optional>
#include <span>
#include <utility>
#include <vector>

#include "asyncrl/algo/worker.h"
#include "asyncrl/env/env.h"
#include "asyncrl/util/byte_io.h"

namespace asyncrl::algo::test_util {

// Observation [step * 0.1, 1], reward 1 per step, Discrete(2) actions (or, box_actions, a
// Box(1) action in [-1, 1], each one recorded in `received`) that change nothing; the
// episode ends after `length` steps, terminated or truncated as configured. Its state is
// the step counter.
class ScriptedEnv : public env::Env {
 public:
  ScriptedEnv(int length, bool terminate, bool box_actions = false)
      : length_(length), terminate_(terminate), box_actions_(box_actions) {
    spec_.id = "Scripted-v0";
    obs_space_ = env::Space::Box({2}, {-1e9f, -1e9f}, {1e9f, 1e9f});
    act_space_ = box_actions ? env::Space::Box({1}, {-1.0f}, {1.0f}) : env::Space::Discrete(2);
  }
  const env::EnvSpec& spec() const override { return spec_; }
  const env::Space& observation_space() const override { return obs_space_; }
  const env::Space& action_space() const override { return act_space_; }
  void Reset(std::optional<uint64_t>, std::span<float> obs) override {
    t_ = 0;
    Write(obs);
  }
  env::StepResult Step(const env::Action& a, std::span<float> obs) override {
    if (box_actions_) received.push_back(a.values[0]);
    ++t_;
    Write(obs);
    env::StepResult r;
    r.reward = 1.0;
    if (t_ == length_) (terminate_ ? r.terminated : r.truncated) = true;
    return r;
  }
  cv::Mat Render() const override { return cv::Mat(); }
  std::vector<uint8_t> SaveState() const override {
    ByteWriter w;
    w.WriteI32(t_);
    return w.Take();
  }
  void RestoreState(std::span<const uint8_t> b) override {
    ByteReader r(b, "scripted");
    t_ = r.ReadI32();
  }

  std::vector<float> received;  // box_actions: the actions the env was sent

 private:
  void Write(std::span<float> obs) const {
    obs[0] = static_cast<float>(t_) * 0.1f;
    obs[1] = 1.0f;
  }
  env::EnvSpec spec_;
  env::Space obs_space_, act_space_;
  int length_, t_ = 0;
  bool terminate_, box_actions_;
};

// A worker's SaveState bytes, and restoring them into another worker (all bytes read).
inline std::vector<uint8_t> SavedState(const Worker& worker) {
  ByteWriter w;
  worker.SaveState(w);
  return w.Take();
}
inline void RestoreState(Worker& worker, const std::vector<uint8_t>& bytes) {
  ByteReader r(bytes, "worker state");
  worker.RestoreState(r);
  r.ExpectEnd();
}

// Serves fixed parameters (also as the auxiliary network, unless has_aux is false: then a
// SyncAux is a test failure) and records every submission, step count and episode.
class RecordingContext : public WorkerContext {
 public:
  explicit RecordingContext(std::vector<float> params, bool has_aux = true)
      : params_(std::move(params)), has_aux_(has_aux) {}
  void SyncParams(float* dst) override { std::copy(params_.begin(), params_.end(), dst); }
  void SyncAux(float* dst) override {
    if (!has_aux_) ADD_FAILURE() << "this algorithm has no auxiliary network";
    ++aux_syncs;
    std::copy(params_.begin(), params_.end(), dst);
  }
  bool SubmitGradient(float* grad, int64_t env_steps, const LossStats& stats) override {
    t += env_steps;
    steps.push_back(env_steps);
    policy_losses.push_back(stats.policy_loss);
    value_losses.push_back(stats.value_loss);
    grads.emplace_back(grad, grad + params_.size());
    return true;
  }
  void AddSteps(int64_t env_steps) override {
    t += env_steps;
    added.push_back(env_steps);
  }
  void EpisodeFinished(double ret, int64_t length) override { episodes.emplace_back(ret, length); }
  int64_t GlobalSteps() override { return t; }

  int64_t t = 0;  // the global step count: submitted plus added steps
  int aux_syncs = 0;
  std::vector<int64_t> steps, added;  // env steps per submission, per AddSteps
  std::vector<double> policy_losses, value_losses;
  std::vector<std::vector<float>> grads;
  std::vector<std::pair<double, int64_t>> episodes;

 private:
  std::vector<float> params_;
  bool has_aux_;
};

}  // namespace asyncrl::algo::test_util
