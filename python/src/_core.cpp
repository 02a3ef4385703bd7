// devcomp._core: the thin pybind11 layer over cpp/devcomp. Python (devcomp.sim)
// shapes inputs and sets defaults; the core checks sizes and values itself.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "devcomp/config.hpp"
#include "devcomp/mujoco_episode.hpp"
#include "devcomp/parallel.hpp"
#include "devcomp/robot.hpp"
#include "devcomp/simulate.hpp"

namespace py = pybind11;
using namespace devcomp;

namespace {

using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;
using IntArray = py::array_t<int, py::array::c_style | py::array::forcecast>;

// A shape as Python prints it: "(5, 8)", "(3,)"; -1 (any length) as N.
template <typename Lengths>
std::string shape_text(const Lengths& lengths) {
  std::string text = "(";
  for (std::size_t d = 0; d < lengths.size(); ++d) {
    text += d ? ", " : "";
    text += lengths[d] < 0 ? "N" : std::to_string(lengths[d]);
  }
  return text + (lengths.size() == 1 ? ",)" : ")");
}

// The same wording as devcomp.sim's own check: "base must have shape (5, 8), got (5, 7)".
void require_shape(const py::array& array, const char* name, const std::vector<py::ssize_t>& shape) {
  bool ok = array.ndim() == static_cast<py::ssize_t>(shape.size());
  for (std::size_t d = 0; ok && d < shape.size(); ++d) ok = shape[d] < 0 || array.shape(d) == shape[d];
  if (ok) return;
  const std::vector<py::ssize_t> got(array.shape(), array.shape() + array.ndim());
  throw std::invalid_argument(std::string(name) + " must have shape " + shape_text(shape) + ", got " +
                              shape_text(got));
}

// Moves a finished trace into a numpy array of the given shape without copying.
py::array to_numpy(std::vector<double>&& values, std::vector<py::ssize_t> shape) {
  auto* owned = new std::vector<double>(std::move(values));
  py::capsule free_when_done(owned, [](void* p) { delete static_cast<std::vector<double>*>(p); });
  return py::array_t<double>(shape, owned->data(), free_when_done);
}

py::dict recording_to_dict(Recording&& r) {
  const auto t = static_cast<py::ssize_t>(r.light.size());
  py::dict arrays;
  arrays["light"] = to_numpy(std::move(r.light), {t});
  arrays["touch"] = to_numpy(std::move(r.touch), {t, kTouchSensors});
  arrays["position"] = to_numpy(std::move(r.position), {t, 3});
  arrays["joint_angles"] = to_numpy(std::move(r.joint_angles), {t, kMotors});
  arrays["motors"] = to_numpy(std::move(r.motors), {t, kMotors});
  arrays["body_positions"] = to_numpy(std::move(r.body_positions), {t, kBodies, 3});
  arrays["body_quaternions"] = to_numpy(std::move(r.body_quaternions), {t, kBodies, 4});
  return arrays;
}

// A native batch's stop check: runs Python's signal handlers (the main thread's; elsewhere none
// run). A handler that raised (KeyboardInterrupt, or devcomp.interrupt's SIGTERM) stops the batch
// within 64 steps of each running simulation, its exception left set for the caller to raise.
bool python_signal_arrived() {
  py::gil_scoped_acquire hold;
  return PyErr_CheckSignals() != 0;
}

// Runs a native batch (with the GIL released) so that a signal stops it within 64 steps of each
// running simulation: its results are then dropped and the signal handler's exception is raised here.
template <typename Batch>
void run_stoppable(Batch&& batch) {
  bool stopped = false;
  {
    py::gil_scoped_release release;
    const StopCheckScope scope(&python_signal_arrived);
    try {
      batch();
    } catch (const BatchStopped&) {
      stopped = true;
    }
  }
  if (stopped) throw py::error_already_set();
}

// The data of an optional array, nullptr for None.
const double* data_or_null(const std::optional<DoubleArray>& array) {
  return array ? array->data() : nullptr;
}

py::tuple evaluate(const DoubleArray& base, const DoubleArray& target, int env, const SimConfig& config,
                   bool record, const std::optional<DoubleArray>& timing) {
  require_shape(base, "base", {kSensors, kMotors});
  require_shape(target, "target", {kSensors, kMotors});
  if (timing) require_shape(*timing, "timing", {kSensors, kMotors});
  Recording recording;
  Outcome outcome;
  {
    // The arrays stay alive and unchanged in this frame; no Python object is touched.
    py::gil_scoped_release release;
    outcome = simulate(base.data(), target.data(), env, config, record ? &recording : nullptr,
                       data_or_null(timing));
  }
  py::object fault = outcome.fault.empty() ? py::object(py::none()) : py::object(py::str(outcome.fault));
  py::object arrays = record ? py::object(recording_to_dict(std::move(recording))) : py::object(py::none());
  return py::make_tuple(outcome.fitness, fault, arrays);
}

py::tuple evaluate_batch(const DoubleArray& bases, const DoubleArray& targets, const IntArray& envs,
                         const SimConfig& config, int threads, const std::optional<DoubleArray>& timings) {
  require_shape(bases, "bases", {-1, kSensors, kMotors});
  const py::ssize_t n = bases.shape(0);
  require_shape(targets, "targets", {n, kSensors, kMotors});
  require_shape(envs, "envs", {n});
  if (timings) require_shape(*timings, "timings", {n, kSensors, kMotors});
  py::array_t<double> fitness(n);
  py::array_t<bool> faults(n);
  double* fitness_out = fitness.mutable_data();
  bool* faults_out = faults.mutable_data();
  // Inputs are validated inside simulate_batch before any thread starts; its
  // exceptions become ValueError once the GIL is back.
  run_stoppable([&] {
    simulate_batch(static_cast<std::size_t>(n), bases.data(), targets.data(), envs.data(), config, threads,
                   fitness_out, faults_out, data_or_null(timings));
  });
  return py::make_tuple(fitness, faults);
}

py::array weights_of_every_step(const DoubleArray& base, const DoubleArray& target, const SimConfig& config,
                                const std::optional<DoubleArray>& timing,
                                const std::optional<std::pair<int, int>>& shape) {
  const ControllerShape size = shape ? ControllerShape{shape->first, shape->second} : ControllerShape{};
  if (size.inputs < 1 || size.outputs < 1) throw std::invalid_argument("a controller shape must be positive");
  require_shape(base, "base", {size.inputs, size.outputs});
  require_shape(target, "target", {size.inputs, size.outputs});
  if (timing) require_shape(*timing, "timing", {size.inputs, size.outputs});
  config.validate();  // before config.steps sizes the result
  py::array_t<double> weights({static_cast<py::ssize_t>(config.steps), static_cast<py::ssize_t>(size.inputs),
                               static_cast<py::ssize_t>(size.outputs)});
  weight_schedule(base.data(), target.data(), config, data_or_null(timing), weights.mutable_data(), size);
  return weights;
}

py::dict schedules() {
  py::dict table;
  for (const ScheduleEntry& entry : kSchedules) {
    py::list names;
    if (entry.takes.onset) names.append("onset");
    if (entry.takes.steepness) names.append("steepness");
    if (entry.takes.exponent) names.append("exponent");
    table[entry.name] = py::tuple(names);
  }
  return table;
}

// --- MuJoCo episodes (devcomp/tasks/mujoco.py gives the addresses and checks them) ---

template <typename T>
T* address(std::uintptr_t value) {
  return reinterpret_cast<T*>(value);
}

MujocoFunction function_at(std::uintptr_t value) { return reinterpret_cast<MujocoFunction>(value); }

void require_controller(const py::array& array, const char* name, py::ssize_t n, ControllerShape shape) {
  if (n < 0)
    require_shape(array, name, {shape.inputs, shape.outputs});
  else
    require_shape(array, name, {n, shape.inputs, shape.outputs});
}

py::dict mujoco_recording_to_dict(MujocoRecording&& r, const MujocoBody& body) {
  const auto t = static_cast<py::ssize_t>(r.rewards.size());
  py::dict arrays;
  arrays["qpos"] = to_numpy(std::move(r.qpos), {t, body.nq});
  arrays["qvel"] = to_numpy(std::move(r.qvel), {t, body.nv});
  arrays["sensors"] = to_numpy(std::move(r.sensors), {t, body.shape().inputs});
  arrays["motors"] = to_numpy(std::move(r.motors), {t, body.nu});
  arrays["controls"] = to_numpy(std::move(r.controls), {t, body.frame_skip * body.nu});
  arrays["rewards"] = to_numpy(std::move(r.rewards), {t});
  arrays["torso_xy"] = to_numpy(std::move(r.torso_xy), {t, 2});
  return arrays;
}

py::tuple mujoco_evaluate(const MujocoBody& body, const MujocoData& data, const DoubleArray& base,
                          const DoubleArray& target, int env, const SimConfig& config, bool record,
                          const std::optional<DoubleArray>& timing) {
  body.validate();  // before its shape is used
  const ControllerShape shape = body.shape();
  require_controller(base, "base", -1, shape);
  require_controller(target, "target", -1, shape);
  if (timing) require_controller(*timing, "timing", -1, shape);
  MujocoRecording recording;
  MujocoOutcome outcome;
  {
    // The arrays and the MjData stay alive in the caller (which holds the task's
    // lock, so no other call uses this MjData); no Python object is touched.
    py::gil_scoped_release release;
    outcome = simulate_mujoco(body, data, base.data(), target.data(), env, config,
                              record ? &recording : nullptr, data_or_null(timing));
  }
  py::object fault = outcome.fault.empty() ? py::object(py::none()) : py::object(py::str(outcome.fault));
  py::object arrays =
      record ? py::object(mujoco_recording_to_dict(std::move(recording), body)) : py::object(py::none());
  return py::make_tuple(outcome.fitness, outcome.steps, outcome.ended, fault, arrays);
}

py::tuple mujoco_evaluate_batch(const MujocoBody& body, const std::vector<MujocoData>& data,
                                const DoubleArray& bases, const DoubleArray& targets, const IntArray& envs,
                                const SimConfig& config, const std::optional<DoubleArray>& timings) {
  body.validate();
  const ControllerShape shape = body.shape();
  require_shape(bases, "bases", {-1, shape.inputs, shape.outputs});
  const py::ssize_t n = bases.shape(0);
  require_controller(targets, "targets", n, shape);
  require_shape(envs, "envs", {n});
  if (timings) require_controller(*timings, "timings", n, shape);
  py::array_t<double> fitness(n);
  py::array_t<bool> faults(n);
  double* fitness_out = fitness.mutable_data();
  bool* faults_out = faults.mutable_data();
  // As in mujoco_evaluate; one thread per MjData, all sharing the const mjModel.
  // MuJoCo's warning callback (set by devcomp.tasks.mujoco) takes the GIL itself.
  run_stoppable([&] {
    simulate_mujoco_batch(body, data, static_cast<std::size_t>(n), bases.data(), targets.data(), envs.data(),
                          config, fitness_out, faults_out, data_or_null(timings));
  });
  return py::make_tuple(fitness, faults);
}

void bind_mujoco(py::module_& m) {
  py::class_<MujocoRange>(m, "MujocoRange")
      .def(py::init([](int first, int count, double low, double high, bool strict) {
             return MujocoRange{first, count, low, high, strict};
           }),
           py::arg("first"), py::arg("count"), py::arg("low"), py::arg("high"), py::arg("strict"))
      .def_readonly("first", &MujocoRange::first)
      .def_readonly("count", &MujocoRange::count)
      .def_readonly("low", &MujocoRange::low)
      .def_readonly("high", &MujocoRange::high)
      .def_readonly("strict", &MujocoRange::strict);

  py::enum_<MujocoMotor>(m, "MujocoMotor")
      .value("torque", MujocoMotor::torque)
      .value("servo", MujocoMotor::servo);

  py::class_<MujocoServo>(m, "MujocoServo")
      .def(py::init([](int qpos, int dof, double low, double rest, double high, double kp, double kd,
                       double ctrl_low, double ctrl_high) {
             return MujocoServo{qpos, dof, low, rest, high, kp, kd, ctrl_low, ctrl_high};
           }),
           py::arg("qpos"), py::arg("dof"), py::arg("low"), py::arg("rest"), py::arg("high"), py::arg("kp"),
           py::arg("kd"), py::arg("ctrl_low"), py::arg("ctrl_high"))
      .def_readonly("qpos", &MujocoServo::qpos)
      .def_readonly("dof", &MujocoServo::dof)
      .def_readonly("low", &MujocoServo::low)
      .def_readonly("rest", &MujocoServo::rest)
      .def_readonly("high", &MujocoServo::high)
      .def_readonly("kp", &MujocoServo::kp)
      .def_readonly("kd", &MujocoServo::kd)
      .def_readonly("ctrl_low", &MujocoServo::ctrl_low)
      .def_readonly("ctrl_high", &MujocoServo::ctrl_high);

  py::class_<MujocoBody>(m, "MujocoBody")
      .def(py::init<>())
      .def_property(
          "model", [](const MujocoBody& b) { return reinterpret_cast<std::uintptr_t>(b.model); },
          [](MujocoBody& b, std::uintptr_t a) { b.model = address<const void>(a); })
      .def(
          "set_functions",
          [](MujocoBody& b, std::uintptr_t step, std::uintptr_t forward, std::uintptr_t reset_data,
             std::uintptr_t rne_post_constraint) {
            b.mujoco = {function_at(step), function_at(forward), function_at(reset_data),
                        function_at(rne_post_constraint)};
          },
          py::arg("step"), py::arg("forward"), py::arg("reset_data"), py::arg("rne_post_constraint"))
      .def_readwrite("nq", &MujocoBody::nq)
      .def_readwrite("nv", &MujocoBody::nv)
      .def_readwrite("nu", &MujocoBody::nu)
      .def_readwrite("nbody", &MujocoBody::nbody)
      .def_readwrite("frame_skip", &MujocoBody::frame_skip)
      .def_readwrite("dt", &MujocoBody::dt)
      .def_readwrite("observed_qpos_from", &MujocoBody::observed_qpos_from)
      .def_readwrite("init_qpos", &MujocoBody::init_qpos)
      .def_readwrite("init_qvel", &MujocoBody::init_qvel)
      .def_readwrite("velocity_body", &MujocoBody::velocity_body)
      .def_readwrite("velocity_qpos", &MujocoBody::velocity_qpos)
      .def_readwrite("ctrl_cost_weight", &MujocoBody::ctrl_cost_weight)
      .def_readwrite("torso", &MujocoBody::torso)
      .def_readwrite("healthy_finite", &MujocoBody::healthy_finite)
      .def_readwrite("healthy_ranges", &MujocoBody::healthy_ranges)
      .def_readwrite("healthy_reward", &MujocoBody::healthy_reward)
      .def_readwrite("observed_qvel_limit", &MujocoBody::observed_qvel_limit)
      .def_readwrite("contact_cost_weight", &MujocoBody::contact_cost_weight)
      .def_readwrite("contact_force_low", &MujocoBody::contact_force_low)
      .def_readwrite("contact_force_high", &MujocoBody::contact_force_high)
      .def_readwrite("terminate_when_unhealthy", &MujocoBody::terminate_when_unhealthy)
      .def_readwrite("motor", &MujocoBody::motor)
      .def_readwrite("servos", &MujocoBody::servos)
      .def_readwrite("observation_centre", &MujocoBody::observation_centre)
      .def_readwrite("observation_scale", &MujocoBody::observation_scale)
      .def_readwrite("observation_clip", &MujocoBody::observation_clip)
      .def_readwrite("fault_warnings", &MujocoBody::fault_warnings)
      .def_readwrite("fault_warning_names", &MujocoBody::fault_warning_names)
      .def(
          "set_directions",
          [](MujocoBody& b, const std::vector<std::tuple<int, double, std::vector<double>>>& directions) {
            b.directions.clear();
            for (const auto& [axis, sign, cue] : directions) b.directions.push_back({axis, sign, cue});
          },
          py::arg("directions"), "Each environment as (axis 0 x / 1 y, sign +1 / -1, cue values).")
      .def_property_readonly("shape",
                             [](const MujocoBody& b) {
                               const ControllerShape s = b.shape();
                               return py::make_tuple(s.inputs, s.outputs);
                             })
      .def("validate", &MujocoBody::validate);

  py::class_<MujocoData>(m, "MujocoData")
      .def(py::init([](std::uintptr_t data, std::uintptr_t qpos, std::uintptr_t qvel, std::uintptr_t ctrl,
                       std::uintptr_t xpos, std::uintptr_t cfrc_ext, std::uintptr_t warning_number,
                       int warning_stride) {
             MujocoData d;
             d.data = address<void>(data);
             d.qpos = address<double>(qpos);
             d.qvel = address<double>(qvel);
             d.ctrl = address<double>(ctrl);
             d.xpos = address<const double>(xpos);
             d.cfrc_ext = address<const double>(cfrc_ext);
             d.warning_number = address<int>(warning_number);
             d.warning_stride = warning_stride;
             return d;
           }),
           py::arg("data"), py::arg("qpos"), py::arg("qvel"), py::arg("ctrl"), py::arg("xpos"),
           py::arg("cfrc_ext"), py::arg("warning_number"), py::arg("warning_stride"),
           "Addresses into one mjData (checked by the caller); warning_stride in ints.");

  m.def(
      "mujoco_evaluate", &mujoco_evaluate, py::arg("body"), py::arg("data"), py::arg("base"),
      py::arg("target"), py::arg("env"), py::arg("config"), py::arg("record"), py::arg("timing"),
      "One MuJoCo episode: (fitness, steps scored, ended, fault or None, dict of per-step arrays or None).");
  m.def("mujoco_evaluate_batch", &mujoco_evaluate_batch, py::arg("body"), py::arg("data"), py::arg("bases"),
        py::arg("targets"), py::arg("envs"), py::arg("config"), py::arg("timings"),
        "n MuJoCo episodes, one thread per MjData in `data`, GIL released: (fitness (n,), faults (n,)).");
}

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() = "Native core of devcomp: the published quadruped over ODE, its network and the batch runner.";
  m.attr("N_SENSORS") = kSensors;
  m.attr("N_MOTORS") = kMotors;
  m.attr("N_BODIES") = kBodies;

  m.attr("TORSO_SIZE") = py::make_tuple(kTorsoSize[0], kTorsoSize[1], kTorsoSize[2]);
  m.attr("CAPSULE_RADIUS") = kCapsuleRadius;
  m.attr("CAPSULE_LENGTH") = kCapsuleLength;
  m.attr("TOUCH_BODIES") = py::make_tuple(kTouchBodies[0], kTouchBodies[1], kTouchBodies[2], kTouchBodies[3]);
  py::list hinges;
  for (const Hinge& h : kHinges) hinges.append(py::make_tuple(h.body1, h.body2));
  m.attr("HINGE_BODIES") = py::tuple(hinges);

  py::list environments;
  for (const Environment& e : kEnvironmentTable)
    environments.append(py::make_tuple(e.name, e.light_centre, e.light_size));
  m.attr("ENVIRONMENTS") = environments;

  py::class_<SimConfig>(m, "SimConfig")
      .def(py::init<>())
      .def_readwrite("dt", &SimConfig::dt)
      .def_readwrite("gravity", &SimConfig::gravity)
      .def_readwrite("steps", &SimConfig::steps)
      .def_readwrite("tau", &SimConfig::tau)
      .def_readwrite("joint_range", &SimConfig::joint_range)
      .def_readwrite("motor_speed", &SimConfig::motor_speed)
      .def_readwrite("motor_force", &SimConfig::motor_force)
      .def_readwrite("signed_touch", &SimConfig::signed_touch)
      .def_readwrite("light_clip", &SimConfig::light_clip)
      .def_readwrite("slip", &SimConfig::slip)
      .def_readwrite("max_contacts", &SimConfig::max_contacts)
      .def_readwrite("max_extent", &SimConfig::max_extent)
      .def_readwrite("fault_fitness", &SimConfig::fault_fitness)
      .def_property(
          "schedule", [](const SimConfig& c) { return std::string(schedule_name(c.schedule)); },
          [](SimConfig& c, const std::string& name) { c.schedule = parse_schedule(name); })
      .def_readwrite("onset", &SimConfig::onset)
      .def_readwrite("steepness", &SimConfig::steepness)
      .def_readwrite("exponent", &SimConfig::exponent)
      .def("validate", &SimConfig::validate);

  // Each schedule's name and the parameters it takes, in the core's order.
  m.attr("SCHEDULES") = schedules();

  m.def("evaluate", &evaluate, py::arg("base"), py::arg("target"), py::arg("env"), py::arg("config"),
        py::arg("record"), py::arg("timing"),
        "One simulation: (fitness, fault or None, dict of per-step arrays or None).");
  m.def("evaluate_batch", &evaluate_batch, py::arg("bases"), py::arg("targets"), py::arg("envs"),
        py::arg("config"), py::arg("threads"), py::arg("timings"),
        "n simulations on `threads` threads, GIL released: (fitness (n,), faults (n,)).");
  m.def("weight_schedule", &weights_of_every_step, py::arg("base"), py::arg("target"), py::arg("config"),
        py::arg("timing"), py::arg("shape") = py::none(),
        "The weights of every step as the simulation computes them, (T, inputs, outputs); 5x8 unless shape.");

  bind_mujoco(m);
}
