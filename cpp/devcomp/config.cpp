#include "devcomp/config.hpp"

#include <charconv>
#include <cmath>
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

const ScheduleEntry* find_schedule(Schedule schedule) {
  const auto index = static_cast<std::size_t>(schedule);
  return index < kSchedules.size() ? &kSchedules[index] : nullptr;
}

}  // namespace

std::string shortest(double x) {
  char text[32];
  const std::to_chars_result end = std::to_chars(text, text + sizeof text, x);
  return std::string(text, end.ptr);
}

const char* schedule_name(Schedule schedule) {
  const ScheduleEntry* entry = find_schedule(schedule);
  return entry ? entry->name : "unknown";
}

Schedule parse_schedule(const std::string& name) {
  std::string names;
  for (const ScheduleEntry& entry : kSchedules) {
    if (name == entry.name) return entry.schedule;
    names += names.empty() ? "" : ", ";
    names += entry.name;
  }
  throw std::invalid_argument("SimConfig.schedule = '" + name + "' is invalid: must be one of " + names);
}

ScheduleParameters schedule_parameters(Schedule schedule) {
  const ScheduleEntry* entry = find_schedule(schedule);
  return entry ? entry->takes : ScheduleParameters{false, false, false};
}

double logistic(double x, double onset, double steepness) {
  return 1.0 / (1.0 + std::exp(-steepness * (x - onset)));
}

namespace {

std::string text(double x) { return shortest(x); }
std::string text(int x) { return std::to_string(x); }

template <typename T>
void require(bool ok, const char* field, T value, const char* rule) {
  if (ok) return;
  throw std::invalid_argument(std::string("SimConfig.") + field + " = " + text(value) +
                              " is invalid: " + rule);
}

bool positive_finite(double x) { return std::isfinite(x) && x > 0; }

// A schedule parameter must be set exactly when the schedule takes it, and then obey `ok`.
void check_parameter(Schedule schedule, const char* field, const std::optional<double>& value, bool takes,
                     bool (*ok)(double), const char* rule) {
  if (!takes && value)
    throw std::invalid_argument(std::string("SimConfig.") + field + " = " + shortest(*value) +
                                " is invalid: schedule '" + schedule_name(schedule) + "' takes no " + field);
  if (takes && !value)
    throw std::invalid_argument(std::string("SimConfig.") + field + " is required by schedule '" +
                                schedule_name(schedule) + "'");
  if (value) require(ok(*value), field, *value, rule);
}

bool unit_interval(double x) { return x >= 0 && x <= 1; }  // false for NaN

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

  require(find_schedule(schedule) != nullptr, "schedule", static_cast<int>(schedule), "is not a Schedule");
  const ScheduleParameters takes = schedule_parameters(schedule);
  check_parameter(schedule, "onset", onset, takes.onset, unit_interval, "must be in [0, 1]");
  check_parameter(schedule, "steepness", steepness, takes.steepness, positive_finite,
                  "must be a positive finite number");
  check_parameter(schedule, "exponent", exponent, takes.exponent, positive_finite,
                  "must be a positive finite number");
  if (schedule == Schedule::sigmoid)
    require(logistic(1.0, *onset, *steepness) > logistic(0.0, *onset, *steepness), "steepness", *steepness,
            "must be large enough that the logistic is not flat over the run in double precision");
}

}  // namespace devcomp
