// Pendulum-v1 against its published equations (pendulum.h), the registration, and the
// conformance checks asyncrl check-env runs. Exit 0 when every check holds.
#include "pendulum.h"

#include <asyncrl/env/check.h>
#include <asyncrl/env/registry.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

namespace {

int failures = 0;

void Expect(bool ok, const char* what, double got, double want) {
  if (ok) return;
  std::fprintf(stderr, "FAIL %s: got %.17g, want %.17g\n", what, got, want);
  ++failures;
}

void Near(const char* what, double got, double want, double tol = 1e-6) {
  Expect(std::abs(got - want) <= tol, what, got, want);
}

// one step from (th, thdot) with torque u, by hand from the equations
struct Expected {
  double theta, theta_dot, reward;
};
Expected ByHand(double th, double thdot, double u) {
  const double pi = std::numbers::pi;
  const double uc = std::fmin(std::fmax(u, -2.0), 2.0);
  double norm = std::fmod(th + pi, 2 * pi);
  if (norm < 0) norm += 2 * pi;
  norm -= pi;
  const double reward = -(norm * norm + 0.1 * thdot * thdot + 0.001 * uc * uc);
  double new_thdot = thdot + (3 * 10.0 / (2 * 1.0) * std::sin(th) + 3.0 / (1.0 * 1.0 * 1.0) * uc) * 0.05;
  new_thdot = std::fmin(std::fmax(new_thdot, -8.0), 8.0);
  return {th + new_thdot * 0.05, new_thdot, reward};
}

}  // namespace

int main() {
  custom_env::Pendulum env;
  std::vector<float> obs(3);
  env.Reset(7, obs);

  // the dynamics, including the clips of torque and speed and the angle wrap
  struct Case {
    double th, thdot, u;
  };
  for (const Case c : {Case{0.5, 0.0, 0.0}, Case{-3.0, 1.0, 1.5}, Case{3.5, -0.3, 5.0}, Case{1.0, 7.9, 2.0},
                       Case{-7.0, -7.95, -3.0}, Case{std::numbers::pi, 0.0, 0.0}}) {
    env.set_state(c.th, c.thdot);
    const float u = static_cast<float>(c.u);
    asyncrl::env::Action a;
    a.values = std::span<const float>(&u, 1);
    const asyncrl::env::StepResult r = env.Step(a, obs);
    const Expected e = ByHand(c.th, c.thdot, c.u);
    Near("theta", env.theta(), e.theta, 1e-12);
    Near("theta_dot", env.theta_dot(), e.theta_dot, 1e-12);
    Near("reward", r.reward, e.reward, 1e-12);
    Near("obs cos", obs[0], std::cos(e.theta));
    Near("obs sin", obs[1], std::sin(e.theta));
    Near("obs thdot", obs[2], e.theta_dot);
    Expect(!r.terminated && !r.truncated, "never terminates", r.terminated, 0);
  }
  // a hand-computed value: from (0.5, 0) with no torque, thdot' = 15 sin(0.5) 0.05
  env.set_state(0.5, 0.0);
  const float zero = 0.0f;
  asyncrl::env::Action a;
  a.values = std::span<const float>(&zero, 1);
  const double reward = env.Step(a, obs).reward;
  Near("thdot after one step from 0.5", env.theta_dot(), 0.35956915395315225, 1e-12);
  Near("reward from 0.5", reward, -0.25, 1e-12);

  // the start distribution: th in [-pi, pi], thdot in [-1, 1]
  for (int i = 0; i < 1000; ++i) {
    env.Reset(std::nullopt, obs);
    Expect(std::abs(env.theta()) <= std::numbers::pi && std::abs(env.theta_dot()) <= 1.0, "start state", env.theta(),
           env.theta_dot());
  }

  // registered with its 200-step limit, and conformant
  custom_env::RegisterPendulum();
  const asyncrl::env::EnvSpec spec = asyncrl::env::SpecOf("Pendulum-v1");
  Expect(spec.max_episode_steps == 200, "max_episode_steps", spec.max_episode_steps, 200);
  for (const asyncrl::env::CheckResult& r : asyncrl::env::CheckEnv("Pendulum-v1", {.steps = 1000})) {
    if (!r.passed) {
      std::fprintf(stderr, "FAIL check %s: %s\n", r.name.c_str(), r.detail.c_str());
      ++failures;
    }
  }
  std::printf("%s: %d failures\n", failures == 0 ? "pendulum_test passed" : "pendulum_test FAILED", failures);
  return failures == 0 ? 0 : 1;
}
