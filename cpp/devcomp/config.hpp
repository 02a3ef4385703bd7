// The simulator's parameters and fixed layout. Defaults are the published robot
// (docs/simulation.md); every number the physics uses comes from here.
#pragma once

#include <array>
#include <cmath>

namespace devcomp {

inline constexpr int kSensors = 5;       // 4 touch + 1 light
inline constexpr int kTouchSensors = 4;
inline constexpr int kMotors = 8;        // one per hinge
inline constexpr int kWeights = kSensors * kMotors;
inline constexpr int kRobotBodies = 9;   // torso + 8 capsules
inline constexpr int kBodies = kRobotBodies + 1;  // + the light box
inline constexpr int kEnvironments = 4;
inline constexpr double kPi = 3.14159265358979323846;

struct SimConfig {
  double dt = static_cast<double>(0.05f);  // the published simulator kept dt as a C float
  double gravity = -0.5;                   // z component
  int steps = 1000;
  double tau = 0.3;                        // motor neuron input gain
  double joint_range = kPi / 4;            // hinge stops and motor target scale
  double motor_speed = 1.0;                // proportional gain of the velocity servo
  double motor_force = 10.0;               // dParamFMax
  bool signed_touch = false;               // false: touch 0/1 (published); true: -1/+1 (paper prose)
  double light_clip = INFINITY;            // cap on 1/d^2; infinity: unclipped (published)
  double slip = 0.01;                      // contact slip1 = slip2
  int max_contacts = 10;                   // per colliding pair
  // Fault detection: a body farther than this from the origin (metres), or a
  // non-finite state, stops the simulation and scores it fault_fitness.
  double max_extent = 100.0;
  double fault_fitness = 0.0;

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
