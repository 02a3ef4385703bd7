#include "devcomp/config.hpp"

#include <sstream>
#include <stdexcept>
#include <string>

namespace devcomp {

const std::array<Environment, kEnvironments> kEnvironmentTable = {{
    {"front", {0.0, 3.0, 0.05}, {0.2, 0.2, 0.2}},
    {"back", {0.0, -3.0, 0.05}, {0.2, 0.2, 0.2}},
    {"right", {3.0, 0.0, 0.05}, {0.2, 0.1, 0.1}},
    {"left", {-3.0, 0.0, 0.05}, {0.2, 0.1, 0.1}},
}};

namespace {

template <typename T>
void require(bool ok, const char* field, T value, const char* rule) {
  if (ok) return;
  std::ostringstream message;
  message.precision(17);
  message << "SimConfig." << field << " = " << value << " is invalid: " << rule;
  throw std::invalid_argument(message.str());
}

bool positive_finite(double x) { return std::isfinite(x) && x > 0; }

}  // namespace

void SimConfig::validate() const {
  require(positive_finite(dt), "dt", dt, "must be a positive finite number");
  require(std::isfinite(gravity), "gravity", gravity, "must be finite");
  require(steps >= 2, "steps", steps, "must be at least 2 (the schedule divides by steps - 1)");
  require(std::isfinite(tau), "tau", tau, "must be finite");
  require(positive_finite(joint_range) && joint_range <= kPi, "joint_range", joint_range,
          "must be in (0, pi]");
  require(std::isfinite(motor_speed) && motor_speed >= 0, "motor_speed", motor_speed,
          "must be finite and >= 0");
  require(std::isfinite(motor_force) && motor_force >= 0, "motor_force", motor_force,
          "must be finite and >= 0");
  require(!std::isnan(light_clip) && light_clip > 0, "light_clip", light_clip,
          "must be positive (infinity: unclipped)");
  require(std::isfinite(slip) && slip >= 0, "slip", slip, "must be finite and >= 0");
  require(max_contacts >= 1 && max_contacts <= 64, "max_contacts", max_contacts, "must be in 1..64");
  require(positive_finite(max_extent), "max_extent", max_extent, "must be a positive finite number");
  require(std::isfinite(fault_fitness), "fault_fitness", fault_fitness, "must be finite");
}

}  // namespace devcomp
