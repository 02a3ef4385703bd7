// The developmental schedule: the weights of every step t = 0..T-1, from W0 at
// t = 0 to We at t = T-1, for each SimConfig::schedule (config.hpp). The same
// code serves every controller shape (the quadruped's 5x8, a MuJoCo body's
// inputs x actuators): a Development sees only a flat list of weights.
//
// Everything that depends on the schedule is decided once per simulation, when
// the Development is made (a coefficient table, or a switch step per synapse);
// weights_at() is then one switch per step and a few operations per synapse.
#pragma once

#include <algorithm>
#include <cstddef>
#include <vector>

#include "devcomp/config.hpp"

namespace devcomp {

// The published linear schedule at step t, computed as the published simulator
// did: a = 1 - t/(T-1), b = 1 - (T-1-t)/(T-1). At t = 0 they are exactly (1, 0)
// and at t = T-1 exactly (0, 1).
struct LinearCoefficients {
  double a, b;
};
inline LinearCoefficients linear_coefficients(int t, int steps) {
  const double last = steps - 1;
  return {1.0 - t / last, 1.0 - (last - t) / last};
}
inline double developed_weight(double w0, double we, LinearCoefficients c) { return c.a * w0 + c.b * we; }

// The fraction s(t), t = 0..T-1, of the uniform sigmoid and power schedules:
// s(0) = 0 and s(T-1) = 1 exactly, in [0, 1] and non-decreasing in between.
// config must be valid and its schedule sigmoid or power.
std::vector<double> ramp(const SimConfig& config);

// The first step t with t >= onset*(T-1): a synapse with this onset holds w0
// before it and we from it on. onset 1 switches at t = T-1.
int switch_step(double onset, int steps);

class Development {
 public:
  // w0, we: `weights` values each (a row-major inputs x outputs matrix); timing:
  // the `weights` onsets for Schedule::timed, else nullptr. Everything already
  // validated (simulate() does it).
  Development(std::size_t weights, const double* w0, const double* we, const double* timing,
              const SimConfig& config);

  std::size_t size() const { return w0_.size(); }

  // The weights of step t (0 <= t < T), size() values in w0's order, written to w.
  void weights_at(int t, double* w) const {
    const std::size_t n = w0_.size();
    switch (schedule_) {
      case Schedule::linear: {
        const LinearCoefficients c = linear_coefficients(t, steps_);
        for (std::size_t k = 0; k < n; ++k) w[k] = developed_weight(w0_[k], we_[k], c);
        return;
      }
      case Schedule::step:
      case Schedule::timed:
        for (std::size_t k = 0; k < n; ++k) w[k] = t < switch_[k] ? w0_[k] : we_[k];
        return;
      case Schedule::sigmoid:
      case Schedule::power: {
        // The fraction s of the way from w0 to we. The ends are w0 and we
        // themselves (w0 + 1.0 * (we - w0) need not be we); in between the weight
        // is clamped to the interval of the ends, so it is monotone in s and a
        // rounding never takes it past we.
        const double s = ramp_[static_cast<std::size_t>(t)];
        if (s == 0.0) {
          std::copy(w0_.begin(), w0_.end(), w);
        } else if (s == 1.0) {
          std::copy(we_.begin(), we_.end(), w);
        } else {
          for (std::size_t k = 0; k < n; ++k)
            w[k] = std::min(std::max(w0_[k] + s * span_[k], low_[k]), high_[k]);
        }
        return;
      }
    }
  }

 private:
  Schedule schedule_;
  int steps_;
  std::vector<double> w0_, we_;
  std::vector<int> switch_;                // step, timed
  std::vector<double> ramp_;               // sigmoid, power
  std::vector<double> span_, low_, high_;  // sigmoid, power: we - w0 and the ends in order
};

}  // namespace devcomp
