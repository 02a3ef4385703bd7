// The controller: 5 sensor neurons -> 8 motor neurons, no hidden layer, no bias,
// with weights developing from W0 at t = 0 to We at t = T-1 (development.hpp).
#pragma once

#include <array>
#include <cmath>

#include "devcomp/config.hpp"
#include "devcomp/development.hpp"

namespace devcomp {

class Network {
 public:
  // W(i, o) = w[i * 8 + o]: sensor neuron i to the motor of joint o; row-major,
  // as numpy passes it. timing: the per-synapse onsets of Schedule::timed, else nullptr.
  Network(const double* w0, const double* we, const SimConfig& config, const double* timing = nullptr)
      : tau_(config.tau), development_(w0, we, timing, config) {}

  // m_o(t) = tanh(m_o(t-1) + tau * sum_i w_io(t) s_i(t)), the sum over i = 0..4 from 0.0.
  // A static synapse (w0 = we) goes through the same arithmetic, so static and
  // developing networks with equal ends give identical traces.
  void update(int t, const double* sensors) {
    development_.weights_at(t, weights_.data());
    for (int o = 0; o < kMotors; ++o) {
      double sum = 0.0;
      for (int i = 0; i < kSensors; ++i) sum += weights_[i * kMotors + o] * sensors[i];
      motors_[o] = std::tanh(motors_[o] + tau_ * sum);
    }
  }

  const std::array<double, kMotors>& motors() const { return motors_; }
  // The weights of the last update(), row-major 5x8.
  const std::array<double, kWeights>& weights() const { return weights_; }

 private:
  double tau_;
  Development development_;
  std::array<double, kWeights> weights_{};
  std::array<double, kMotors> motors_{};
};

}  // namespace devcomp
