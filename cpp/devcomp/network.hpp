// The controller: sensor neurons -> motor neurons, no hidden layer, no bias,
// with weights developing from W0 at t = 0 to We at t = T-1 (development.hpp).
// Its shape is set at run time: the quadruped's 5 x 8, a MuJoCo body's
// (observation + cue) x actuators.
#pragma once

#include <cmath>
#include <vector>

#include "devcomp/config.hpp"
#include "devcomp/development.hpp"

namespace devcomp {

class Network {
 public:
  // W(i, o) = w[i * outputs + o]: sensor neuron i to motor o; row-major, as numpy
  // passes it. timing: the per-synapse onsets of Schedule::timed, else nullptr.
  Network(int inputs, int outputs, const double* w0, const double* we, const SimConfig& config,
          const double* timing = nullptr)
      : inputs_(inputs),
        outputs_(outputs),
        tau_(config.tau),
        development_(static_cast<std::size_t>(inputs) * outputs, w0, we, timing, config),
        weights_(development_.size(), 0.0),
        motors_(static_cast<std::size_t>(outputs), 0.0) {}

  // The published quadruped's 5 x 8.
  Network(const double* w0, const double* we, const SimConfig& config, const double* timing = nullptr)
      : Network(kSensors, kMotors, w0, we, config, timing) {}

  // m_o(t) = tanh(m_o(t-1) + tau * sum_i w_io(t) s_i(t)), the sum over i = 0..inputs-1
  // from 0.0. A static synapse (w0 = we) goes through the same arithmetic, so static
  // and developing networks with equal ends give identical traces.
  void update(int t, const double* sensors) {
    development_.weights_at(t, weights_.data());
    for (int o = 0; o < outputs_; ++o) {
      double sum = 0.0;
      for (int i = 0; i < inputs_; ++i) sum += weights_[i * outputs_ + o] * sensors[i];
      motors_[o] = std::tanh(motors_[o] + tau_ * sum);
    }
  }

  int inputs() const { return inputs_; }
  int outputs() const { return outputs_; }
  // m(t) of the last update(), outputs() values.
  const std::vector<double>& motors() const { return motors_; }
  // The weights of the last update(), row-major inputs x outputs.
  const std::vector<double>& weights() const { return weights_; }

 private:
  int inputs_, outputs_;
  double tau_;
  Development development_;
  std::vector<double> weights_;
  std::vector<double> motors_;
};

}  // namespace devcomp
