// The developmental schedule: the 40 weights of every step t = 0..T-1, from W0
// at t = 0 to We at t = T-1, for each SimConfig::schedule (config.hpp).
//
// Everything that depends on the schedule is decided once per simulation, when
// the Development is made (a coefficient table, or a switch step per synapse);
// weights_at() is then one switch per step and a few operations per synapse.
#pragma once

#include <array>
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

// A weight the fraction s in [0, 1] of the way from w0 to we. Exactly w0 at
// s = 0 and exactly we at s = 1 (w0 + 1.0 * (we - w0) need not be we); in
// between it is clamped to the interval of the ends, so it is monotone in s and
// never overshoots we by a rounding.
inline double blend(double w0, double we, double s) {
  if (s == 0.0) return w0;
  if (s == 1.0) return we;
  const double w = w0 + s * (we - w0);
  const double low = w0 < we ? w0 : we, high = w0 < we ? we : w0;
  return w < low ? low : (w > high ? high : w);
}

// The sigmoid schedule's logistic in x = t/(T-1): 1 / (1 + exp(-steepness (x - onset))).
double logistic(double x, double onset, double steepness);

// The fraction s(t), t = 0..T-1, of the uniform sigmoid and power schedules:
// s(0) = 0 and s(T-1) = 1 exactly, in [0, 1] and non-decreasing in between.
// config must be valid and its schedule sigmoid or power.
std::vector<double> ramp(const SimConfig& config);

// The first step t with t >= onset*(T-1): a synapse with this onset holds w0
// before it and we from it on. onset 1 switches at t = T-1.
int switch_step(double onset, int steps);

class Development {
 public:
  // w0, we: row-major 5x8; timing: the 5x8 onsets for Schedule::timed, else
  // nullptr. Everything already validated (simulate() does it).
  Development(const double* w0, const double* we, const double* timing, const SimConfig& config);

  // The weights of step t (0 <= t < T), row-major 5x8, written to w.
  void weights_at(int t, double* w) const {
    switch (schedule_) {
      case Schedule::linear: {
        const LinearCoefficients c = linear_coefficients(t, steps_);
        for (int k = 0; k < kWeights; ++k) w[k] = developed_weight(w0_[k], we_[k], c);
        return;
      }
      case Schedule::step:
      case Schedule::timed:
        for (int k = 0; k < kWeights; ++k) w[k] = t < switch_[k] ? w0_[k] : we_[k];
        return;
      case Schedule::sigmoid:
      case Schedule::power: {
        const double s = ramp_[static_cast<std::size_t>(t)];
        for (int k = 0; k < kWeights; ++k) w[k] = blend(w0_[k], we_[k], s);
        return;
      }
    }
  }

 private:
  Schedule schedule_;
  int steps_;
  std::array<double, kWeights> w0_, we_;
  std::array<int, kWeights> switch_{};  // step, timed
  std::vector<double> ramp_;            // sigmoid, power
};

}  // namespace devcomp
