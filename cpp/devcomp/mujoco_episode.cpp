#include "devcomp/mujoco_episode.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "devcomp/network.hpp"
#include "devcomp/parallel.hpp"

namespace devcomp {

double numpy_sum(const double* a, std::size_t n) {
  if (n < 8) {
    double sum = 0.0;
    for (std::size_t i = 0; i < n; ++i) sum += a[i];
    return sum;
  }
  if (n <= 128) {
    double r[8];
    std::copy(a, a + 8, r);
    std::size_t i = 8;
    for (; i < n - n % 8; i += 8)
      for (int j = 0; j < 8; ++j) r[j] += a[i + j];
    double sum = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
    for (; i < n; ++i) sum += a[i];
    return sum;
  }
  std::size_t half = n / 2;
  half -= half % 8;
  return numpy_sum(a, half) + numpy_sum(a + half, n - half);
}

void MujocoBody::validate() const {
  auto refuse = [](const std::string& what) { throw std::invalid_argument("MuJoCo body: " + what); };
  if (!model) refuse("no model");
  if (!mujoco.step || !mujoco.forward || !mujoco.reset_data || !mujoco.rne_post_constraint)
    refuse("a MuJoCo function pointer is missing");
  if (nq < 1 || nv < 1 || nu < 1 || nbody < 1) refuse("nq, nv, nu and nbody must be positive");
  if (frame_skip < 1) refuse("frame_skip = " + std::to_string(frame_skip) + " must be at least 1");
  if (!(dt > 0.0) || !std::isfinite(dt)) refuse("dt = " + shortest(dt) + " must be positive");
  if (observed_qpos_from < 0 || observed_qpos_from > nq) refuse("observed_qpos_from is outside qpos");
  if (init_qpos.size() != static_cast<std::size_t>(nq) || init_qvel.size() != static_cast<std::size_t>(nv))
    refuse("init_qpos and init_qvel must have nq and nv values");
  if (torso < 0 || torso >= nbody) refuse("torso = " + std::to_string(torso) + " is not a body");
  if (velocity_body < -1 || velocity_body >= nbody)
    refuse("velocity_body = " + std::to_string(velocity_body) + " is not a body (or -1: qpos)");
  if (velocity_body < 0 && (velocity_qpos < 0 || velocity_qpos >= nq))
    refuse("velocity_qpos = " + std::to_string(velocity_qpos) + " is outside qpos");
  for (const MujocoRange& r : healthy_ranges)
    if (r.first < 0 || r.count < 1 || r.first + r.count > nq + nv)
      refuse("a healthy range is outside the state");
  if (!(observed_qvel_limit > 0.0)) refuse("observed_qvel_limit must be positive");
  if (fault_warning_names.size() != fault_warnings.size()) refuse("every fault warning needs its name");
  if (motor == MujocoMotor::servo) {
    if (servos.size() != static_cast<std::size_t>(nu)) refuse("a servo motor needs one servo per actuator");
    for (const MujocoServo& s : servos) {
      if (s.qpos < 0 || s.qpos >= nq || s.dof < 0 || s.dof >= nv)
        refuse("a servo's joint is outside qpos or qvel");
      if (!(s.low <= s.rest && s.rest <= s.high))
        refuse("a servo's rest angle must lie in its joint's range");
      if (!(s.kp >= 0.0 && s.kd >= 0.0 && std::isfinite(s.kp) && std::isfinite(s.kd)))
        refuse("a servo's gains must be finite and not negative");
      if (!(s.ctrl_low <= s.ctrl_high)) refuse("a servo's control range is empty");
    }
  }
  if (observation_centre.size() != observation_scale.size() ||
      (!observation_centre.empty() && observation_centre.size() != static_cast<std::size_t>(observations())))
    refuse("the observation's centre and scale need one value per observation element, or none");
  for (double scale : observation_scale)
    if (!(scale > 0.0) || !std::isfinite(scale)) refuse("an observation scale must be positive");
  if (!(observation_clip > 0.0)) refuse("observation_clip must be positive");
  if (directions.empty()) refuse("no environments");
  for (const MujocoDirection& d : directions) {
    if (d.axis != 0 && d.axis != 1) refuse("a direction's axis must be 0 (x) or 1 (y)");
    if (velocity_body < 0 && d.axis != 0)
      refuse("a velocity of qpos goes along x only: a y direction needs a body");
    if (d.cue.size() != directions[0].cue.size()) refuse("every environment's cue must have one length");
  }
}

namespace {

void check_data(const MujocoData& d) {
  if (!d.data || !d.qpos || !d.qvel || !d.ctrl || !d.xpos || !d.cfrc_ext || !d.warning_number ||
      d.warning_stride < 1)
    throw std::invalid_argument("MuJoCo data: an array address is missing");
}

void check_environment_of(const MujocoBody& body, int environment, const char* name, long index) {
  const int count = static_cast<int>(body.directions.size());
  if (environment >= 0 && environment < count) return;
  std::ostringstream message;
  message << name;
  if (index >= 0) message << "[" << index << "]";
  message << " = " << environment << " is not an environment (0 to " << count - 1 << ")";
  throw std::invalid_argument(message.str());
}

// Gymnasium's reset with reset_noise_scale = 0: mj_resetData, qpos and qvel set
// to init_qpos and init_qvel, mj_forward. It also zeroes the warning counters.
void reset(const MujocoBody& body, const MujocoData& d) {
  body.mujoco.reset_data(body.model, d.data);
  std::copy(body.init_qpos.begin(), body.init_qpos.end(), d.qpos);
  std::copy(body.init_qvel.begin(), body.init_qvel.end(), d.qvel);
  body.mujoco.forward(body.model, d.data);
}

bool finite(const double* values, int n) {
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(values[i])) return false;
  return true;
}

// Gymnasium's is_healthy from the body's terms (NaN fails every range, as in numpy).
bool healthy_state(const MujocoBody& body, const MujocoData& d) {
  if (body.healthy_finite && !(finite(d.qpos, body.nq) && finite(d.qvel, body.nv))) return false;
  for (const MujocoRange& r : body.healthy_ranges) {
    for (int k = r.first; k < r.first + r.count; ++k) {
      const double x = k < body.nq ? d.qpos[k] : d.qvel[k - body.nq];
      if (!(r.strict ? (r.low < x && x < r.high) : (r.low <= x && x <= r.high))) return false;
    }
  }
  return true;
}

// The position in body.fault_warnings of the first counter that is nonzero, or -1.
int first_fault(const MujocoBody& body, const MujocoData& d) {
  for (std::size_t w = 0; w < body.fault_warnings.size(); ++w)
    if (d.warning_number[static_cast<std::ptrdiff_t>(body.fault_warnings[w]) * d.warning_stride] != 0)
      return static_cast<int>(w);
  return -1;
}

// Keeps the first `steps` rows of every array.
void truncate(MujocoRecording& r, int steps, const MujocoBody& body) {
  const auto t = static_cast<std::size_t>(steps);
  r.qpos.resize(t * body.nq);
  r.qvel.resize(t * body.nv);
  r.sensors.resize(t * body.shape().inputs);
  r.motors.resize(t * body.nu);
  r.controls.resize(t * body.frame_skip * body.nu);
  r.rewards.resize(t);
  r.torso_xy.resize(t * 2);
}

void append(std::vector<double>& to, const double* values, std::size_t n) {
  to.insert(to.end(), values, values + n);
}

// Episodes for validated inputs. Every operation on floats is in the order of
// Gymnasium's step() (gymnasium/envs/mujoco/{half_cheetah,ant}_v5.py) and numpy's
// sums, so each step's reward is bit-identical to env.step's.
MujocoOutcome run(const MujocoBody& body, const MujocoData& d, const double* w0, const double* we,
                  const double* timing, int environment, const SimConfig& config,
                  MujocoRecording* recording) {
  const ControllerShape shape = body.shape();
  const MujocoDirection& direction = body.directions[static_cast<std::size_t>(environment)];
  Network network(shape.inputs, shape.outputs, w0, we, config, timing);
  const int observed_qpos = body.nq - body.observed_qpos_from;
  const double* torso = d.xpos + 3 * body.torso;
  const double* position = body.velocity_body >= 0 ? d.xpos + 3 * body.velocity_body + direction.axis
                                                   : d.qpos + body.velocity_qpos;
  const bool health = body.scores_health();
  const bool contact = body.contact_cost_weight != 0.0;
  const bool qvel_limited = std::isfinite(body.observed_qvel_limit);
  const std::size_t contact_values = static_cast<std::size_t>(body.nbody) * 6;
  const int observations = body.observations();
  const bool scaled = !body.observation_centre.empty();
  const bool servo = body.motor == MujocoMotor::servo;
  std::vector<double> targets(servo ? static_cast<std::size_t>(body.nu) : 0);
  std::vector<double> sensors(static_cast<std::size_t>(shape.inputs));
  std::vector<double> squares(std::max<std::size_t>(static_cast<std::size_t>(body.nu), contact_values));
  std::copy(direction.cue.begin(), direction.cue.end(), sensors.begin() + body.observations());
  if (recording) {
    *recording = MujocoRecording{};
    const auto t = static_cast<std::size_t>(config.steps);
    recording->qpos.reserve(t * body.nq);
    recording->qvel.reserve(t * body.nv);
    recording->sensors.reserve(t * shape.inputs);
    recording->motors.reserve(t * body.nu);
    recording->controls.reserve(t * body.frame_skip * body.nu);
    recording->rewards.reserve(t);
    recording->torso_xy.reserve(t * 2);
  }

  reset(body, d);
  MujocoOutcome outcome;
  for (int t = 0; t < config.steps; ++t) {
    std::copy(d.qpos + body.observed_qpos_from, d.qpos + body.nq, sensors.begin());
    std::copy(d.qvel, d.qvel + body.nv, sensors.begin() + observed_qpos);
    if (qvel_limited) {
      for (int i = observed_qpos; i < observations; ++i)
        sensors[i] = std::min(std::max(sensors[i], -body.observed_qvel_limit), body.observed_qvel_limit);
    }
    if (scaled) {
      for (int i = 0; i < observations; ++i) {
        const double o = (sensors[i] - body.observation_centre[i]) / body.observation_scale[i];
        sensors[i] = std::min(std::max(o, -body.observation_clip), body.observation_clip);
      }
    }
    network.update(t, sensors.data());
    const std::vector<double>& action = network.motors();
    if (recording) {
      append(recording->qpos, d.qpos, static_cast<std::size_t>(body.nq));
      append(recording->qvel, d.qvel, static_cast<std::size_t>(body.nv));
      append(recording->sensors, sensors.data(), sensors.size());
      append(recording->motors, action.data(), action.size());
      append(recording->torso_xy, torso, 2);
    }

    const double before = *position;
    double control_squares = 0.0;  // sum over the step's mj_steps of sum(ctrl^2)
    if (servo) {
      for (int i = 0; i < body.nu; ++i) {
        const MujocoServo& s = body.servos[static_cast<std::size_t>(i)];
        const double m = action[i];
        targets[i] = m >= 0.0 ? s.rest + m * (s.high - s.rest) : s.rest + m * (s.rest - s.low);
      }
      for (int k = 0; k < body.frame_skip; ++k) {
        for (int i = 0; i < body.nu; ++i) {
          const MujocoServo& s = body.servos[static_cast<std::size_t>(i)];
          const double control = s.kp * (targets[i] - d.qpos[s.qpos]) - s.kd * d.qvel[s.dof];
          d.ctrl[i] = std::min(std::max(control, s.ctrl_low), s.ctrl_high);
          squares[i] = d.ctrl[i] * d.ctrl[i];
        }
        control_squares += numpy_sum(squares.data(), static_cast<std::size_t>(body.nu));
        if (recording) append(recording->controls, d.ctrl, static_cast<std::size_t>(body.nu));
        body.mujoco.step(body.model, d.data);
      }
    } else {
      std::copy(action.begin(), action.end(), d.ctrl);
      for (int k = 0; k < body.frame_skip; ++k) {
        if (recording) append(recording->controls, d.ctrl, static_cast<std::size_t>(body.nu));
        body.mujoco.step(body.model, d.data);
      }
    }
    if (contact) body.mujoco.rne_post_constraint(body.model, d.data);  // fills cfrc_ext
    stop_if_batch_stopped(t);

    // MuJoCo resets the data itself when it finds a bad state, and then the step's
    // reward is a spurious number from the jump back to the start: not scored.
    const int bad = first_fault(body, d);
    if (bad >= 0) {
      std::ostringstream fault;
      fault << "MuJoCo found an unstable state in step " << t << " (" << body.fault_warning_names[bad]
            << ") and reset it; the episode scores the " << t << " steps before it";
      outcome.fault = fault.str();
      if (recording) truncate(*recording, t, body);
      break;
    }

    double ctrl_cost;
    if (servo) {
      ctrl_cost = body.ctrl_cost_weight * (control_squares / body.frame_skip);
    } else {
      for (int i = 0; i < body.nu; ++i) squares[i] = action[i] * action[i];
      ctrl_cost = body.ctrl_cost_weight * numpy_sum(squares.data(), static_cast<std::size_t>(body.nu));
    }
    // Gymnasium's order: rewards = forward + healthy, costs = control + contact, rewards - costs
    const double velocity = (*position - before) / body.dt;
    double rewards = direction.sign * velocity;
    const bool healthy = !health || healthy_state(body, d);
    if (health) rewards = rewards + (healthy ? body.healthy_reward : 0.0);
    double costs = ctrl_cost;
    if (contact) {
      for (std::size_t i = 0; i < contact_values; ++i) {
        // np.clip: NaN stays NaN, as it does here
        const double c = std::min(std::max(d.cfrc_ext[i], body.contact_force_low), body.contact_force_high);
        squares[i] = c * c;
      }
      costs = costs + body.contact_cost_weight * numpy_sum(squares.data(), contact_values);
    }
    const double reward = rewards - costs;
    outcome.fitness += reward;
    outcome.steps = t + 1;
    if (recording) recording->rewards.push_back(reward);
    if (!healthy && body.terminate_when_unhealthy) {
      outcome.ended = true;
      break;
    }
  }
  return outcome;
}

void check_inputs(const MujocoBody& body, std::size_t n, const double* bases, const double* targets,
                  const int* environments, const SimConfig& config, const double* timings, bool batch) {
  config.validate();
  body.validate();
  const ControllerShape shape = body.shape();
  const std::size_t size = static_cast<std::size_t>(shape.weights());
  check_timing_given(config, timings != nullptr, batch ? "timings" : "timing", shape);
  for (std::size_t k = 0; k < n; ++k) {
    const long index = batch ? static_cast<long>(k) : -1;
    check_weights(bases + k * size, batch ? "bases" : "base", index, shape);
    check_weights(targets + k * size, batch ? "targets" : "target", index, shape);
    check_environment_of(body, environments[k], batch ? "envs" : "env", index);
    if (timings) check_timing(timings + k * size, batch ? "timings" : "timing", index, shape);
  }
}

}  // namespace

MujocoOutcome simulate_mujoco(const MujocoBody& body, const MujocoData& data, const double* w0,
                              const double* we, int environment, const SimConfig& config,
                              MujocoRecording* recording, const double* timing) {
  check_inputs(body, 1, w0, we, &environment, config, timing, false);
  check_data(data);
  return run(body, data, w0, we, timing, environment, config, recording);
}

void simulate_mujoco_batch(const MujocoBody& body, const std::vector<MujocoData>& data, std::size_t n,
                           const double* bases, const double* targets, const int* environments,
                           const SimConfig& config, double* fitness, bool* faults, const double* timings) {
  check_inputs(body, n, bases, targets, environments, config, timings, true);
  if (data.empty()) throw std::invalid_argument("MuJoCo data: at least one per thread, got none");
  for (const MujocoData& d : data) check_data(d);
  const std::size_t size = static_cast<std::size_t>(body.shape().weights());

  // Every episode starts from a full reset, so which mjData ran it cannot change its result.
  parallel_for(n, data.size(), [&](std::size_t k, std::size_t worker) {
    const double* timing = timings ? timings + k * size : nullptr;
    const MujocoOutcome outcome = run(body, data[worker], bases + k * size, targets + k * size, timing,
                                      environments[k], config, nullptr);
    fitness[k] = outcome.fitness;
    faults[k] = !outcome.fault.empty();
  });
}

}  // namespace devcomp
