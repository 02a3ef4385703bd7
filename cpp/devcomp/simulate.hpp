// One whole evaluation in one call, and a batch of them on a thread pool.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "devcomp/config.hpp"

namespace devcomp {

// Per-step traces, filled only when asked for. Row-major, T rows.
struct Recording {
  std::vector<double> light;             // T
  std::vector<double> touch;             // T x 4, the sensor values
  std::vector<double> position;          // T x 3, torso centre at sensing time
  std::vector<double> joint_angles;      // T x 8, at actuation time
  std::vector<double> motors;            // T x 8, m(t)
  std::vector<double> body_positions;    // T x 10 x 3, bodies 0..8 and the light box
  std::vector<double> body_quaternions;  // T x 10 x 4, (w, x, y, z)
};

struct Outcome {
  double fitness = 0.0;
  std::string fault;  // empty: no fault
};

// A controller's size: sensor neurons x motor neurons (the quadruped's 5 x 8).
struct ControllerShape {
  int inputs = kSensors, outputs = kMotors;
  int weights() const { return inputs * outputs; }
};

// Checks a weight matrix of `shape` (5x8 unless given): every value finite and
// in [-1, 1]. The message names it as `name`, or `name[index]` for an element of
// a batch (index >= 0), and the element.
void check_weights(const double* weights, const char* name, long index = -1, ControllerShape shape = {});
void check_environment(int environment, const char* name, long index = -1);
// Checks the per-synapse onsets of Schedule::timed: a matrix of `shape`, each
// finite and in [0, 1]. A timing is required for Schedule::timed and refused for
// the others: check_timing_given throws unless `given` matches config.schedule.
void check_timing(const double* timing, const char* name, long index = -1, ControllerShape shape = {});
void check_timing_given(const SimConfig& config, bool given, const char* name, ControllerShape shape = {});

// Simulates config.steps steps with weights developing from w0 to we (row-major
// 5x8; pass the same matrix twice for static weights) in one environment, on
// config.schedule (`timing`: the 5x8 onsets of Schedule::timed, else nullptr).
// fitness = mean light; a simulation whose state goes non-finite or beyond
// max_extent stops there, scores config.fault_fitness and names the fault.
Outcome simulate(const double* w0, const double* we, int environment, const SimConfig& config,
                 Recording* recording = nullptr, const double* timing = nullptr);

// n simulations; bases/targets (and timings, for Schedule::timed; else nullptr)
// are n consecutive 5x8 matrices. Runs on `threads` threads (each simulation
// owns its world), so results are bit-identical to n calls of simulate()
// whatever the thread count. Validates everything first.
void simulate_batch(std::size_t n, const double* bases, const double* targets, const int* environments,
                    const SimConfig& config, int threads, double* fitness, bool* faults,
                    const double* timings = nullptr);

// The weights the network uses at every step, T x inputs x outputs row-major into
// `out` (config.steps * shape.weights() values), by the simulation's own code; the
// quadruped's 5x8 unless `shape` is given. Validates like simulate().
void weight_schedule(const double* w0, const double* we, const SimConfig& config, const double* timing,
                     double* out, ControllerShape shape = {});

}  // namespace devcomp
