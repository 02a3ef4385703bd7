#include "devcomp/simulate.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "devcomp/development.hpp"
#include "devcomp/network.hpp"
#include "devcomp/ode_runtime.hpp"
#include "devcomp/parallel.hpp"
#include "devcomp/robot.hpp"

namespace devcomp {

namespace {

// "bases[3]" for an element of a batch, "base" for a single matrix; built only for an error.
std::string describe(const char* name, long index) {
  return index < 0 ? std::string(name) : std::string(name) + "[" + std::to_string(index) + "]";
}

}  // namespace

namespace {

// Every value of an inputs x outputs matrix in [low, high]; the message names the element.
void check_matrix(const double* values, double low, double high, const char* interval, const char* name,
                  long index, ControllerShape shape) {
  for (int k = 0; k < shape.weights(); ++k) {
    const double w = values[k];
    if (w >= low && w <= high) continue;  // false for NaN too
    throw std::invalid_argument(describe(name, index) + "[" + std::to_string(k / shape.outputs) + ", " +
                                std::to_string(k % shape.outputs) + "] = " + shortest(w) +
                                (std::isnan(w) ? " is NaN" : std::string(" is outside ") + interval));
  }
}

}  // namespace

void check_weights(const double* weights, const char* name, long index, ControllerShape shape) {
  check_matrix(weights, -1.0, 1.0, "[-1, 1]", name, index, shape);
}

void check_timing(const double* timing, const char* name, long index, ControllerShape shape) {
  check_matrix(timing, 0.0, 1.0, "[0, 1]", name, index, shape);
}

void check_timing_given(const SimConfig& config, bool given, const char* name, ControllerShape shape) {
  const bool timed = config.schedule == Schedule::timed;
  if (timed && !given)
    throw std::invalid_argument(std::string("schedule 'timed' needs ") + name + ": the " +
                                std::to_string(shape.inputs) + "x" + std::to_string(shape.outputs) +
                                " onsets in [0, 1] of every synapse");
  if (!timed && given)
    throw std::invalid_argument(std::string(name) + " is only for schedule 'timed', not '" +
                                schedule_name(config.schedule) + "'");
}

void check_environment(int environment, const char* name, long index) {
  if (environment >= 0 && environment < kEnvironments) return;
  std::ostringstream message;
  message << describe(name, index) << " = " << environment
          << " is not an environment (0 front, 1 back, 2 right, 3 left)";
  throw std::invalid_argument(message.str());
}

namespace {

void start_recording(Recording& r, int steps) {
  const auto t = static_cast<size_t>(steps);
  r.light.assign(t, 0.0);
  r.touch.assign(t * kTouchSensors, 0.0);
  r.position.assign(t * 3, 0.0);
  r.joint_angles.assign(t * kMotors, 0.0);
  r.motors.assign(t * kMotors, 0.0);
  r.body_positions.assign(t * kBodies * 3, 0.0);
  r.body_quaternions.assign(t * kBodies * 4, 0.0);
}

void record_step(Recording& r, int t, const Robot& robot, const double* sensors, double light,
                 const std::vector<double>& motors) {
  const auto s = static_cast<size_t>(t);
  r.light[s] = light;
  std::copy(sensors, sensors + kTouchSensors, &r.touch[s * kTouchSensors]);
  const dReal* torso = robot.torso_position();
  std::copy(torso, torso + 3, &r.position[s * 3]);
  for (int j = 0; j < kMotors; ++j) r.joint_angles[s * kMotors + j] = robot.joint_angle(j);
  std::copy(motors.begin(), motors.end(), &r.motors[s * kMotors]);
  for (int b = 0; b < kBodies; ++b) {
    const dReal* p = dBodyGetPosition(robot.body(b));
    const dReal* q = dBodyGetQuaternion(robot.body(b));
    std::copy(p, p + 3, &r.body_positions[(s * kBodies + b) * 3]);
    std::copy(q, q + 4, &r.body_quaternions[(s * kBodies + b) * 4]);
  }
}

void finish_recording(Recording& r, int steps_run) {
  const auto t = static_cast<size_t>(steps_run);
  r.light.resize(t);
  r.touch.resize(t * kTouchSensors);
  r.position.resize(t * 3);
  r.joint_angles.resize(t * kMotors);
  r.motors.resize(t * kMotors);
  r.body_positions.resize(t * kBodies * 3);
  r.body_quaternions.resize(t * kBodies * 4);
}

Outcome run(const double* w0, const double* we, const double* timing, int environment,
            const SimConfig& config, Recording* recording) {
  Robot robot(environment, config);
  Network network(w0, we, config, timing);
  const double touch_off = config.signed_touch ? -1.0 : 0.0;
  if (recording) start_recording(*recording, config.steps);

  double sensors[kSensors];
  double light_sum = 0.0;
  for (int t = 0; t < config.steps; ++t) {
    robot.collide();
    for (int k = 0; k < kTouchSensors; ++k) sensors[k] = robot.touched()[k] ? 1.0 : touch_off;
    const double light = std::min(robot.light(), config.light_clip);
    sensors[kSensors - 1] = light;
    light_sum += light;
    // Step t's weights act only on what comes after this step's light: those of
    // the last step (t = T-1) never reach the fitness, only the recorded motors.
    network.update(t, sensors);
    robot.actuate(network.motors().data());
    if (recording) record_step(*recording, t, robot, sensors, light, network.motors());
    robot.step();
    stop_if_batch_stopped(t);
    if (!robot.state_is_sound()) {
      if (recording) finish_recording(*recording, t + 1);
      std::ostringstream fault;
      fault << "physics blew up in step " << t << " (non-finite state or a body beyond " << config.max_extent
            << " m)";
      return {config.fault_fitness, fault.str()};
    }
  }
  return {light_sum / config.steps, {}};
}

// run() for inputs already validated, with ODE's fatal errors turned into a fault.
Outcome run_guarded(const double* w0, const double* we, const double* timing, int environment,
                    const SimConfig& config, Recording* recording) {
  try {
    return run(w0, we, timing, environment, config, recording);
  } catch (const OdeError& error) {
    if (recording) finish_recording(*recording, 0);
    return {config.fault_fitness, error.what()};
  }
}

}  // namespace

Outcome simulate(const double* w0, const double* we, int environment, const SimConfig& config,
                 Recording* recording, const double* timing) {
  config.validate();
  check_weights(w0, "base");
  check_weights(we, "target");
  check_environment(environment, "env");
  check_timing_given(config, timing != nullptr, "timing");
  if (timing) check_timing(timing, "timing");
  return run_guarded(w0, we, timing, environment, config, recording);
}

void simulate_batch(std::size_t n, const double* bases, const double* targets, const int* environments,
                    const SimConfig& config, int threads, double* fitness, bool* faults,
                    const double* timings) {
  config.validate();
  if (threads < 1)
    throw std::invalid_argument("threads = " + std::to_string(threads) + " must be at least 1");
  check_timing_given(config, timings != nullptr, "timings");
  for (std::size_t k = 0; k < n; ++k) {
    const long index = static_cast<long>(k);
    check_weights(bases + k * kWeights, "bases", index);
    check_weights(targets + k * kWeights, "targets", index);
    check_environment(environments[k], "envs", index);
    if (timings) check_timing(timings + k * kWeights, "timings", index);
  }

  parallel_for(n, static_cast<std::size_t>(threads), [&](std::size_t k, std::size_t) {
    const double* timing = timings ? timings + k * kWeights : nullptr;
    const Outcome outcome =
        run_guarded(bases + k * kWeights, targets + k * kWeights, timing, environments[k], config, nullptr);
    fitness[k] = outcome.fitness;
    faults[k] = !outcome.fault.empty();
  });
}

void weight_schedule(const double* w0, const double* we, const SimConfig& config, const double* timing,
                     double* out, ControllerShape shape) {
  config.validate();
  check_weights(w0, "base", -1, shape);
  check_weights(we, "target", -1, shape);
  check_timing_given(config, timing != nullptr, "timing", shape);
  if (timing) check_timing(timing, "timing", -1, shape);
  const auto size = static_cast<std::size_t>(shape.weights());
  const Development development(size, w0, we, timing, config);
  for (int t = 0; t < config.steps; ++t) development.weights_at(t, out + static_cast<std::size_t>(t) * size);
}

}  // namespace devcomp
