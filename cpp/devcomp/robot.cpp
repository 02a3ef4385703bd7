#include "devcomp/robot.hpp"

#include <cmath>

#include "devcomp/ode_runtime.hpp"

namespace devcomp {

namespace {

constexpr double kMass = 1.0;  // every body, the light box included

// Body centres and axes exactly as the spec's tables write them (torso at
// z = L + R = 0.12, lower legs at 0.07 so the feet start touching z = 0).
constexpr double kTorsoCentre[3] = {0, 0, 0.12};

// Capsule bodies 1..8: centre and long axis.
struct CapsuleSpec {
  double centre[3];
  double axis[3];
};
constexpr CapsuleSpec kCapsules[8] = {
    {{0.1, 0, 0.12}, {1, 0, 0}},    // 1 upper leg +x
    {{-0.1, 0, 0.12}, {1, 0, 0}},   // 2 upper leg -x
    {{0, 0.1, 0.12}, {0, 1, 0}},    // 3 upper leg +y
    {{0, -0.1, 0.12}, {0, 1, 0}},   // 4 upper leg -y
    {{0.15, 0, 0.07}, {0, 0, 1}},   // 5 lower leg +x
    {{-0.15, 0, 0.07}, {0, 0, 1}},  // 6 lower leg -x
    {{0, 0.15, 0.07}, {0, 0, 1}},   // 7 lower leg +y
    {{0, -0.15, 0.07}, {0, 0, 1}},  // 8 lower leg -y
};

// The inverse of kTouchBodies: the touch sensor of each body, -1 for none.
constexpr std::array<int, kBodies> touch_sensor_of_body() {
  std::array<int, kBodies> sensor{};
  for (int& s : sensor) s = -1;
  for (int k = 0; k < kTouchSensors; ++k) sensor[kTouchBodies[k]] = k;
  return sensor;
}
constexpr std::array<int, kBodies> kTouchSensorOfBody = touch_sensor_of_body();

constexpr int kLightBox = kRobotBodies;

}  // namespace

Robot::Robot(int environment, const SimConfig& config)
    : config_(config), contacts_(static_cast<size_t>(config.max_contacts)) {
  ensure_ode_for_this_thread();
  for (int i = 0; i < kBodies; ++i) body_tags_[i] = i;

  // Creation order fixes the order of contacts and so the LCP: keep it as published.
  world_ = dWorldCreate();
  // Debian's ODE steps every world through one process-wide job list unless each
  // world has its own threading implementation; two threads stepping at once then
  // abort inside ODE. A self-threaded implementation per world keeps worlds apart
  // and changes no result.
  threading_ = dThreadingAllocateSelfThreadedImplementation();
  dWorldSetStepThreadingImplementation(world_, dThreadingImplementationGetFunctions(threading_), threading_);
  space_ = dHashSpaceCreate(nullptr);
  contact_group_ = dJointGroupCreate(0);
  dWorldSetGravity(world_, 0, 0, config_.gravity);
  dCreatePlane(space_, 0, 0, 1, 0);

  add_box(0, kTorsoCentre, kTorsoSize.data());
  for (int i = 0; i < 8; ++i) add_capsule(i + 1, kCapsules[i].centre, kCapsules[i].axis);

  for (int j = 0; j < kMotors; ++j) {
    const Hinge& h = kHinges[j];
    dJointID joint = dJointCreateHinge(world_, nullptr);
    dJointAttach(joint, bodies_[h.body1], bodies_[h.body2]);
    dJointSetHingeAnchor(joint, h.anchor[0], h.anchor[1], h.anchor[2]);
    dJointSetHingeAxis(joint, h.axis[0], h.axis[1], h.axis[2]);
    dJointSetHingeParam(joint, dParamLoStop, -config_.joint_range);
    dJointSetHingeParam(joint, dParamHiStop, config_.joint_range);
    // The published simulator set FMax on every step to this same value; once is equivalent.
    dJointSetHingeParam(joint, dParamFMax, config_.motor_force);
    joints_[j] = joint;
  }

  const Environment& env = kEnvironmentTable[environment];
  add_box(kLightBox, env.light_centre.data(), env.light_size.data());
}

Robot::~Robot() {
  dJointGroupDestroy(contact_group_);
  dSpaceDestroy(space_);  // destroys its geoms
  dWorldSetStepThreadingImplementation(world_, nullptr, nullptr);
  dThreadingFreeImplementation(threading_);
  dWorldDestroy(world_);  // destroys bodies and joints
}

void Robot::add_box(int index, const double* centre, const double* size) {
  dBodyID body = dBodyCreate(world_);
  dBodySetPosition(body, centre[0], centre[1], centre[2]);
  dMass mass;
  dMassSetBox(&mass, 1, size[0], size[1], size[2]);
  dMassAdjust(&mass, kMass);
  dBodySetMass(body, &mass);
  dGeomID geom = dCreateBox(space_, size[0], size[1], size[2]);
  dGeomSetBody(geom, body);
  dGeomSetData(geom, &body_tags_[index]);
  bodies_[index] = body;
}

void Robot::add_capsule(int index, const double* centre, const double* axis) {
  dBodyID body = dBodyCreate(world_);
  dBodySetPosition(body, centre[0], centre[1], centre[2]);
  dMatrix3 rotation;
  dRFromZAxis(rotation, axis[0], axis[1], axis[2]);
  dBodySetRotation(body, rotation);
  dMass mass;
  // Direction 1 (body x) while the geom lies along body z: the published inertia quirk, kept.
  dMassSetCapsule(&mass, 1, 1, kCapsuleRadius, kCapsuleLength);
  dMassAdjust(&mass, kMass);
  dBodySetMass(body, &mass);
  dGeomID geom = dCreateCapsule(space_, kCapsuleRadius, kCapsuleLength);
  dGeomSetBody(geom, body);
  dGeomSetData(geom, &body_tags_[index]);
  bodies_[index] = body;
}

void Robot::collide() {
  touched_.fill(false);
  dSpaceCollide(space_, this, &Robot::near_callback);
}

void Robot::near_callback(void* data, dGeomID o1, dGeomID o2) {
  Robot& robot = *static_cast<Robot*>(data);
  const int* tag1 = static_cast<const int*>(dGeomGetData(o1));
  const int* tag2 = static_cast<const int*>(dGeomGetData(o2));
  if (tag1 && tag2) return;  // body-body: no self-collision, and the robot passes through the light
  // A touch sensor fires when the broad phase pairs its leg with the ground,
  // before dCollide: bounding boxes overlapping is enough (the published rule).
  const int body = *(tag1 ? tag1 : tag2);
  const int sensor = kTouchSensorOfBody[body];
  if (sensor >= 0) robot.touched_[sensor] = true;

  dContact* contacts = robot.contacts_.data();
  const int n = dCollide(o1, o2, robot.config_.max_contacts, &contacts[0].geom, sizeof(dContact));
  for (int i = 0; i < n; ++i) {
    dSurfaceParameters& surface = contacts[i].surface;
    surface = dSurfaceParameters{};
    surface.mode = dContactSlip1 | dContactSlip2 | dContactApprox1;
    surface.mu = dInfinity;
    surface.slip1 = robot.config_.slip;
    surface.slip2 = robot.config_.slip;
    dJointID contact = dJointCreateContact(robot.world_, robot.contact_group_, &contacts[i]);
    dJointAttach(contact, dGeomGetBody(contacts[i].geom.g1), dGeomGetBody(contacts[i].geom.g2));
  }
}

void Robot::actuate(const double* motors) {
  for (int j = 0; j < kMotors; ++j) {
    const double target = motors[j] * config_.joint_range;
    const double angle = dJointGetHingeAngle(joints_[j]);
    dJointSetHingeParam(joints_[j], dParamVel, config_.motor_speed * (target - angle));
  }
}

void Robot::step() {
  dWorldStep(world_, config_.dt);
  dJointGroupEmpty(contact_group_);
}

double Robot::light() const {
  const dReal* a = dBodyGetPosition(bodies_[0]);
  const dReal* b = dBodyGetPosition(bodies_[kLightBox]);
  const double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
  return 1.0 / (dx * dx + dy * dy + dz * dz);
}

bool Robot::state_is_sound() const {
  for (dBodyID body : bodies_) {
    const dReal* p = dBodyGetPosition(body);
    const dReal* q = dBodyGetQuaternion(body);
    // Written so that NaN fails every comparison and so fails the check.
    for (int k = 0; k < 3; ++k)
      if (!(std::fabs(p[k]) <= config_.max_extent)) return false;
    for (int k = 0; k < 4; ++k)
      if (!(std::fabs(q[k]) <= 2.0)) return false;
  }
  return true;
}

}  // namespace devcomp
