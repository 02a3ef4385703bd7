// The simulator's parameters and fixed layout. Defaults are the published robot
// (docs/simulation.md); every number the physics uses comes from here.
#pragma once

#include <array>
#include <cmath>
#include <optional>
#include <string>

namespace devcomp {

inline constexpr int kSensors = 5;  // 4 touch + 1 light
inline constexpr int kTouchSensors = 4;
inline constexpr int kMotors = 8;  // one per hinge
inline constexpr int kWeights = kSensors * kMotors;
inline constexpr int kRobotBodies = 9;            // torso + 8 capsules
inline constexpr int kBodies = kRobotBodies + 1;  // + the light box
inline constexpr int kEnvironments = 4;
inline constexpr double kPi = 3.14159265358979323846;

// How the weights develop from W0 (t = 0) to We (t = T-1); docs/simulation.md.
//   linear  a*w0 + b*we, a = 1 - t/(T-1), b = 1 - (T-1-t)/(T-1): the published schedule
//   step    w0 while t < onset*(T-1), then we
//   sigmoid a logistic ramp in x = t/(T-1), centred at onset, slope steepness, normalised
//           so that it is exactly w0 at t = 0 and we at t = T-1
//   power   w0 + (we - w0) * x^exponent
//   timed   per synapse: w0 while t < timing[i, o]*(T-1), then we (the timing is an input)
//
// The one list of schedules: X(name, takes onset, takes steepness, takes exponent).
// The enum, the names, the parameters each takes and the binding's SCHEDULES are
// all made from it, so a new schedule is one line here and its weights in
// development.hpp/.cpp.
#define DEVCOMP_SCHEDULES(X)     \
  X(linear, false, false, false) \
  X(step, true, false, false)    \
  X(sigmoid, true, true, false)  \
  X(power, false, false, true)   \
  X(timed, false, false, false)

#define DEVCOMP_SCHEDULE_ENUMERATOR(name, onset, steepness, exponent) name,
enum class Schedule { DEVCOMP_SCHEDULES(DEVCOMP_SCHEDULE_ENUMERATOR) };
#undef DEVCOMP_SCHEDULE_ENUMERATOR

// Which of onset, steepness, exponent a schedule takes (the others must be unset).
struct ScheduleParameters {
  bool onset, steepness, exponent;
};

struct ScheduleEntry {
  Schedule schedule;
  const char* name;
  ScheduleParameters takes;
};

#define DEVCOMP_SCHEDULE_ENTRY(name, onset, steepness, exponent) \
  ScheduleEntry{Schedule::name, #name, {onset, steepness, exponent}},
// Every schedule in enum order: kSchedules[static_cast<int>(s)].schedule == s.
inline constexpr std::array kSchedules = {DEVCOMP_SCHEDULES(DEVCOMP_SCHEDULE_ENTRY)};
#undef DEVCOMP_SCHEDULE_ENTRY

// The shortest text that reads back as x ("0.1", "-2", "nan", "inf"): how error
// messages show a value, as Python's repr would.
std::string shortest(double x);

// The schedule's name ("linear", ...), and back; an unknown name throws
// std::invalid_argument naming it.
const char* schedule_name(Schedule schedule);
Schedule parse_schedule(const std::string& name);

// The parameters a schedule takes (none for a value outside the enum).
ScheduleParameters schedule_parameters(Schedule schedule);

// The sigmoid schedule's logistic in x = t/(T-1): 1 / (1 + exp(-steepness (x - onset))).
// SimConfig::validate refuses a steepness that leaves it flat over the run.
double logistic(double x, double onset, double steepness);

struct SimConfig {
  double dt = static_cast<double>(0.05f);  // the published simulator kept dt as a C float
  double gravity = -0.5;                   // z component
  int steps = 1000;
  double tau = 0.3;              // motor neuron input gain
  double joint_range = kPi / 4;  // hinge stops and motor target scale
  double motor_speed = 1.0;      // proportional gain of the velocity servo
  double motor_force = 10.0;     // dParamFMax
  bool signed_touch = false;     // false: touch 0/1 (published); true: -1/+1 (paper prose)
  double light_clip = INFINITY;  // cap on 1/d^2; infinity: unclipped (published)
  double slip = 0.01;            // contact slip1 = slip2
  int max_contacts = 10;         // per colliding pair
  // Fault detection: a body farther than this from the origin (metres), or a
  // non-finite state, stops the simulation and scores it fault_fitness.
  double max_extent = 100.0;
  double fault_fitness = 0.0;

  Schedule schedule = Schedule::linear;
  // The schedule's parameters: set exactly those it takes, no defaults here.
  std::optional<double> onset;      // step, sigmoid: in [0, 1], a fraction of T-1
  std::optional<double> steepness;  // sigmoid: > 0, logistic slope per unit of t/(T-1)
  std::optional<double> exponent;   // power: > 0

  // Throws std::invalid_argument naming the offending field and value.
  void validate() const;
};

struct Environment {
  const char* name;
  std::array<double, 3> light_centre;
  std::array<double, 3> light_size;
};

// front (+y), back (-y), right (+x), left (-x); E environments use the first E.
extern const std::array<Environment, kEnvironments> kEnvironmentTable;

}  // namespace devcomp
