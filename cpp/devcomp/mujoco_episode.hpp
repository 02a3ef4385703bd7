// One MuJoCo episode in one call: Gymnasium's reset, then per step the paper's
// network on the observation and a direction cue, frame_skip physics steps and
// Gymnasium's reward, bit for bit; and a batch of episodes over per-thread MjData.
//
// The core does not link MuJoCo (it builds without it). MuJoCo's functions come
// as pointers from the libmujoco that the `mujoco` Python package has loaded, and
// the mjModel, the mjData and the mjData arrays as raw addresses from its objects
// (devcomp/tasks/mujoco.py takes them and checks their sizes and strides). So
// this file knows no MuJoCo struct: only the arrays it reads and writes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "devcomp/config.hpp"
#include "devcomp/simulate.hpp"

namespace devcomp {

// mj_step, mj_forward, mj_resetData and mj_rnePostConstraint all have this type:
// void f(const mjModel*, mjData*).
using MujocoFunction = void (*)(const void* model, void* data);

struct MujocoFunctions {
  MujocoFunction step = nullptr, forward = nullptr, reset_data = nullptr, rne_post_constraint = nullptr;
};

// One mjData and the addresses of the arrays the episode uses, each C-contiguous
// float64 of the model's size (warning_number: mjData.warning[i].number, an int
// every warning_stride ints). One thread at a time may use it.
struct MujocoData {
  void* data = nullptr;
  double* qpos = nullptr;            // nq
  double* qvel = nullptr;            // nv
  double* ctrl = nullptr;            // nu
  const double* xpos = nullptr;      // nbody x 3
  const double* cfrc_ext = nullptr;  // nbody x 6
  int* warning_number = nullptr;
  int warning_stride = 2;  // mjWarningStat is {int lastinfo; int number;}
};

// A range that a healthy state keeps: low <= x <= high (strict: low < x < high) for every
// x = state[first], ..., state[first + count - 1], the state being qpos then qvel.
struct MujocoRange {
  int first = 0, count = 1;
  double low = 0.0, high = 0.0;
  bool strict = false;
};

// What the network's motor value m in (-1, 1) drives.
enum class MujocoMotor {
  // m is the actuator's control (data.ctrl), as Gymnasium's env.step(m) sets it
  torque,
  // m sets a joint-angle target, and a servo inside each physics step turns the target
  // into the control (MujocoServo): the analogue of the quadruped's motor
  servo,
};

// The servo of one actuator on its hinge or slide joint. The target of m is
//   rest + m * (high - rest) for m >= 0, rest + m * (rest - low) for m < 0,
// so m = 0 holds the rest angle and m -> +-1 approaches the joint's limits; before
// every mj_step the control is
//   ctrl = clip(kp * (target - qpos[qpos]) - kd * qvel[dof], ctrl_low, ctrl_high).
struct MujocoServo {
  int qpos = 0, dof = 0;  // the joint's qpos and dof addresses
  double low = -1.0, rest = 0.0, high = 1.0;
  double kp = 0.0, kd = 0.0;
  double ctrl_low = -1.0, ctrl_high = 1.0;
};

// One environment: the direction the body must go and the cue it senses.
struct MujocoDirection {
  int axis = 0;             // 0 x, 1 y
  double sign = 1.0;        // +1 or -1; the forward_reward_weight of HalfCheetah
  std::vector<double> cue;  // appended to the observation; the same length in every environment
};

// A body and its environments: the model, its sizes and Gymnasium's constants.
struct MujocoBody {
  const void* model = nullptr;  // const mjModel*, shared by every thread
  MujocoFunctions mujoco;
  int nq = 0, nv = 0, nu = 0, nbody = 0;
  int frame_skip = 1;
  double dt = 0.0;             // Gymnasium's env.dt = timestep * frame_skip
  int observed_qpos_from = 0;  // the observation is qpos[from:], then qvel
  std::vector<double> init_qpos, init_qvel;
  // A step's reward, from Gymnasium v5's terms, each present or not:
  //   (velocity + healthy) - (control + contact)
  // velocity: sign * (p after - p before) / dt, p = xpos[velocity_body] along the
  //   environment's axis, or qpos[velocity_qpos] (velocity_body = -1; axis x only);
  // healthy: healthy_reward when every healthy_range holds (and qpos and qvel are
  //   finite, with healthy_finite), else 0; present when either is asked;
  // control: ctrl_cost_weight * sum(a^2);
  // contact: contact_cost_weight * sum(clip(cfrc_ext, low, high)^2) over every body,
  //   present when the weight is not 0.
  // With terminate_when_unhealthy the episode ends after the first unhealthy step.
  int velocity_body = -1, velocity_qpos = 0;
  int torso = 1;  // the body whose xpos the record's torso_xy holds
  bool healthy_finite = false;
  std::vector<MujocoRange> healthy_ranges;
  double healthy_reward = 0.0;
  bool terminate_when_unhealthy = false;
  double ctrl_cost_weight = 0.0;
  double contact_cost_weight = 0.0, contact_force_low = -1.0, contact_force_high = 1.0;
  // the observation's qvel part is clip(qvel, -limit, limit) (Hopper's, Walker2d's 10)
  double observed_qvel_limit = std::numeric_limits<double>::infinity();
  bool scores_health() const { return healthy_finite || !healthy_ranges.empty(); }
  // Under the servo the control cost is ctrl_cost_weight * (the sum over the step's
  // frame_skip mj_steps of sum(ctrl^2)) / frame_skip: Gymnasium's term on the controls applied.
  MujocoMotor motor = MujocoMotor::torque;
  std::vector<MujocoServo> servos;  // nu, in actuator order, for MujocoMotor::servo
  // The observation as the network senses it: clip((o - centre) / scale, -clip, clip)
  // element by element; empty: the raw observation. The cue is never scaled.
  std::vector<double> observation_centre, observation_scale;
  double observation_clip = 1.0;
  // mjtWarning indices whose counter, nonzero after a step, is a fault
  std::vector<int> fault_warnings;
  std::vector<std::string> fault_warning_names;  // "mjWARN_BADQVEL", ..., for the fault message
  std::vector<MujocoDirection> directions;

  int observations() const { return nq - observed_qpos_from + nv; }
  ControllerShape shape() const {
    return {observations() + static_cast<int>(directions.empty() ? 0 : directions[0].cue.size()), nu};
  }
  // Throws std::invalid_argument naming what is inconsistent.
  void validate() const;
};

// Per-step arrays of one episode, T rows (the steps taken), row-major.
struct MujocoRecording {
  std::vector<double> qpos;      // T x nq, at sensing time (row 0: the reset state)
  std::vector<double> qvel;      // T x nv, at sensing time
  std::vector<double> sensors;   // T x inputs: observation and cue
  std::vector<double> motors;    // T x nu: m(t), the network's motor values
  std::vector<double> controls;  // T x (frame_skip * nu): data.ctrl at each mj_step of the step
  std::vector<double> rewards;   // T
  std::vector<double> torso_xy;  // T x 2: xpos[torso] at sensing time
};

struct MujocoOutcome {
  double fitness = 0.0;
  int steps = 0;       // steps scored
  bool ended = false;  // unhealthy, with terminate_when_unhealthy
  std::string fault;   // empty: no fault
};

// One episode of config.steps steps (fewer if it ends or faults) in environment
// `environment`, the weights developing from w0 to we (row-major body.shape()) on
// config.schedule (`timing`: the onsets of Schedule::timed, else nullptr).
// fitness = the left-to-right sum of the scored steps' rewards. A step after which
// a fault_warnings counter is nonzero (MuJoCo found a bad state and reset the
// data) is not scored: the episode stops there, its fitness is the return of the
// steps before it, and `fault` says what happened. Validates its inputs.
MujocoOutcome simulate_mujoco(const MujocoBody& body, const MujocoData& data, const double* w0,
                              const double* we, int environment, const SimConfig& config,
                              MujocoRecording* recording = nullptr, const double* timing = nullptr);

// n episodes on data.size() threads, thread k using data[k] only; results are
// bit-identical to n calls of simulate_mujoco() whatever the number of threads.
// Validates everything before any thread starts.
void simulate_mujoco_batch(const MujocoBody& body, const std::vector<MujocoData>& data, std::size_t n,
                           const double* bases, const double* targets, const int* environments,
                           const SimConfig& config, double* fitness, bool* faults,
                           const double* timings = nullptr);

// numpy's sum of n float64 (np.sum, np.add.reduce): pairwise, with eight running
// sums in blocks of up to 128 values, so that the rewards equal Gymnasium's bit for bit.
double numpy_sum(const double* values, std::size_t n);

}  // namespace devcomp
