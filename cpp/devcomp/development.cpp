#include "devcomp/development.hpp"

#include <algorithm>
#include <cmath>

namespace devcomp {

std::vector<double> ramp(const SimConfig& config) {
  const int steps = config.steps;
  const double last = steps - 1;
  std::vector<double> s(static_cast<std::size_t>(steps));
  if (config.schedule == Schedule::sigmoid) {
    // Normalised so the ends are 0 and 1; validate() made sure L(1) > L(0).
    const double onset = *config.onset, steepness = *config.steepness;
    const double low = logistic(0.0, onset, steepness), high = logistic(1.0, onset, steepness);
    for (int t = 0; t < steps; ++t) s[t] = (logistic(t / last, onset, steepness) - low) / (high - low);
  } else {
    const double exponent = *config.exponent;
    for (int t = 0; t < steps; ++t) s[t] = std::pow(t / last, exponent);
  }
  // The formulas already give 0 and 1 at the ends and rise in between; this
  // makes it hold whatever the last bit of exp and pow.
  s.front() = 0.0;
  s.back() = 1.0;
  for (int t = 1; t < steps - 1; ++t) s[t] = std::clamp(std::max(s[t], s[t - 1]), 0.0, 1.0);
  return s;
}

int switch_step(double onset, int steps) {
  // t < onset*(T-1) for integer t is t < ceil(onset*(T-1)).
  return static_cast<int>(std::ceil(onset * (steps - 1)));
}

Development::Development(std::size_t weights, const double* w0, const double* we, const double* timing,
                         const SimConfig& config)
    : schedule_(config.schedule), steps_(config.steps), w0_(w0, w0 + weights), we_(we, we + weights) {
  switch (schedule_) {
    case Schedule::linear:
      break;
    case Schedule::step:
      switch_.assign(weights, switch_step(*config.onset, steps_));
      break;
    case Schedule::timed:
      switch_.resize(weights);
      for (std::size_t k = 0; k < weights; ++k) switch_[k] = switch_step(timing[k], steps_);
      break;
    case Schedule::sigmoid:
    case Schedule::power:
      ramp_ = ramp(config);
      span_.resize(weights);
      low_.resize(weights);
      high_.resize(weights);
      for (std::size_t k = 0; k < weights; ++k) {
        span_[k] = we_[k] - w0_[k];
        low_[k] = std::min(w0_[k], we_[k]);
        high_[k] = std::max(w0_[k], we_[k]);
      }
      break;
  }
}

}  // namespace devcomp
