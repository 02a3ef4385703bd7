// The controller: 5 sensor neurons -> 8 motor neurons, no hidden layer, no bias,
// with weights developing linearly from W0 at t = 0 to We at t = T-1.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cmath>

#include "devcomp/config.hpp"

namespace devcomp {

// W(i, o): sensor neuron i to the motor of joint o; row-major, as numpy passes it.
using Weights = Eigen::Matrix<double, kSensors, kMotors, Eigen::RowMajor>;
using WeightsView = Eigen::Map<const Weights>;

// The two coefficients of the developmental schedule at step t, computed as the
// published simulator did: a = 1 - t/(T-1), b = 1 - (T-1-t)/(T-1). At t = 0 they
// are exactly (1, 0) and at t = T-1 exactly (0, 1).
struct Schedule {
  double a, b;
};
inline Schedule schedule_at(int t, int steps) {
  const double last = steps - 1;
  return {1.0 - t / last, 1.0 - (last - t) / last};
}

inline double developed_weight(double w0, double we, Schedule s) { return s.a * w0 + s.b * we; }

class Network {
 public:
  Network(const double* w0, const double* we, const SimConfig& config)
      : steps_(config.steps), tau_(config.tau), w0_(WeightsView(w0)), we_(WeightsView(we)) {}

  // m_o(t) = tanh(m_o(t-1) + tau * sum_i w_io(t) s_i(t)), the sum over i = 0..4 from 0.0.
  // A static synapse (w0 = we) goes through the same arithmetic, so static and
  // developing networks with equal ends give identical traces.
  void update(int t, const double* sensors) {
    const Schedule s = schedule_at(t, steps_);
    for (int o = 0; o < kMotors; ++o) {
      double sum = 0.0;
      for (int i = 0; i < kSensors; ++i) sum += developed_weight(w0_(i, o), we_(i, o), s) * sensors[i];
      motors_[o] = std::tanh(motors_[o] + tau_ * sum);
    }
  }

  const std::array<double, kMotors>& motors() const { return motors_; }

 private:
  int steps_;
  double tau_;
  Weights w0_, we_;
  std::array<double, kMotors> motors_{};
};

}  // namespace devcomp
