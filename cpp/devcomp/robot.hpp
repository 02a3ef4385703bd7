// The published quadruped in one ODE world: torso, eight capsules, eight hinges,
// and the light box of one environment. It knows physics only: no network.
#pragma once

#include <ode/ode.h>

#include <array>
#include <vector>

#include "devcomp/config.hpp"

namespace devcomp {

// The robot's shape (spec section 2), public so that drawings use the same numbers.
inline constexpr std::array<double, 3> kTorsoSize = {0.1, 0.1, 0.04};
inline constexpr double kCapsuleRadius = 0.02;  // L / 5
inline constexpr double kCapsuleLength = 0.1;   // L, between the cap centres, along body z

// Hinge j joins body1 to body2 (spec section 3); its motor is motor neuron j.
struct Hinge {
  int body1, body2;
  double anchor[3];
  double axis[3];
};
inline constexpr Hinge kHinges[kMotors] = {
    {0, 3, {0, 0.05, 0.12}, {-1, 0, 0}},   // hip +y
    {3, 7, {0, 0.15, 0.12}, {-1, 0, 0}},   // knee +y
    {0, 4, {0, -0.05, 0.12}, {-1, 0, 0}},  // hip -y
    {4, 8, {0, -0.15, 0.12}, {-1, 0, 0}},  // knee -y
    {0, 1, {0.05, 0, 0.12}, {0, -1, 0}},   // hip +x
    {1, 5, {0.15, 0, 0.12}, {0, -1, 0}},   // knee +x
    {0, 2, {-0.05, 0, 0.12}, {0, -1, 0}},  // hip -x
    {2, 6, {-0.15, 0, 0.12}, {0, -1, 0}},  // knee -x
};

// Touch sensor k sits on lower-leg body kTouchBodies[k].
inline constexpr std::array<int, kTouchSensors> kTouchBodies = {7, 8, 5, 6};

class Robot {
 public:
  Robot(int environment, const SimConfig& config);
  ~Robot();
  Robot(const Robot&) = delete;
  Robot& operator=(const Robot&) = delete;

  // Broad phase + contacts for this step; sets touched() for this step.
  void collide();
  // Velocity servos toward motor values m in (-1, 1), scaled to the joint range.
  void actuate(const double* motors);
  // dWorldStep, then drop this step's contact joints.
  void step();

  // Touch sensor k (0..3) is on lower leg body 7, 8, 5, 6.
  const std::array<bool, kTouchSensors>& touched() const { return touched_; }
  // Unclipped 1/d^2 between the torso and light box centres.
  double light() const;
  const dReal* torso_position() const { return dBodyGetPosition(bodies_[0]); }
  double joint_angle(int joint) const { return dJointGetHingeAngle(joints_[joint]); }
  dBodyID body(int index) const { return bodies_[index]; }
  // True while every body is finite and within max_extent of the origin.
  bool state_is_sound() const;

 private:
  static void near_callback(void* data, dGeomID o1, dGeomID o2);
  void add_box(int index, const double* centre, const double* size);
  void add_capsule(int index, const double* centre, const double* axis);

  const SimConfig config_;  // a copy: a Robot may outlive the value it was made from
  dWorldID world_ = nullptr;
  dSpaceID space_ = nullptr;
  dJointGroupID contact_group_ = nullptr;
  dThreadingImplementationID threading_ = nullptr;
  std::array<dBodyID, kBodies> bodies_{};
  std::array<dJointID, kMotors> joints_{};
  // Geom data: a body's index; the ground keeps NULL data (that is how pairs are told apart).
  std::array<int, kBodies> body_tags_{};
  std::array<bool, kTouchSensors> touched_{};
  std::vector<dContact> contacts_;
};

}  // namespace devcomp
