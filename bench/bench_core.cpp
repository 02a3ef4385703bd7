// devcomp_bench: what our code costs on top of ODE's own step.
//
// Times, interleaved in one run, the full simulation (network, sensors, fault
// checks) against a bare world with the same bodies, joints and contacts,
// stepped with the motor commands recorded from that full simulation and no
// network or sensors. Both follow the same trajectory (checked bit for bit), so
// the ratio is the price of everything of ours on top of the physics.
//
// Then the same for every developmental schedule, one developing genome pair
// (and random onsets for timed) each: each schedule's full simulation against a
// bare world replaying its own motor commands, so each pair follows one
// trajectory, and that ratio divided by linear's is what the schedule costs
// beyond the published one. Last, the schedule alone (a Development made and
// its weights taken for every step), in microseconds per simulation.
// Each schedule runs through its own instantiation of full<>() and bare<>(), so
// `valgrind --tool=callgrind` separates their instruction counts.
//
//   devcomp_bench [genomes=8] [repeats=5]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

#include "devcomp/development.hpp"
#include "devcomp/robot.hpp"
#include "devcomp/simulate.hpp"

using namespace devcomp;
using Clock = std::chrono::steady_clock;

namespace {

// The floor: collide, actuate from recorded motors, step. Returns the torso's x
// at each sensing time so the caller can check the trajectory.
void bare_world(int env, const SimConfig& config, const std::vector<double>& motors,
                std::vector<double>* torso_x) {
  Robot robot(env, config);
  for (int t = 0; t < config.steps; ++t) {
    robot.collide();
    if (torso_x) (*torso_x)[t] = robot.torso_position()[0];
    robot.actuate(&motors[static_cast<size_t>(t) * kMotors]);
    robot.step();
  }
}

// Fewer timed (full, bare) pairs than this are a smoke run, not a measurement.
constexpr size_t kFewestPairs = 20;

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double microseconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::micro>(b - a).count();
}

SimConfig schedule_config(Schedule schedule) {
  SimConfig config;
  config.schedule = schedule;
  if (schedule == Schedule::step || schedule == Schedule::sigmoid) config.onset = 0.5;
  if (schedule == Schedule::sigmoid) config.steepness = 10.0;
  if (schedule == Schedule::power) config.exponent = 2.0;
  return config;
}

// One instantiation per schedule, kept out of line, so a profile tells them apart.
template <Schedule S>
__attribute__((noinline)) double full(const double* w0, const double* we, const double* timing, int env,
                                      const SimConfig& config, Recording* recording = nullptr) {
  return simulate(w0, we, env, config, recording, S == Schedule::timed ? timing : nullptr).fitness;
}
template <Schedule S>
__attribute__((noinline)) void bare(int env, const SimConfig& config, const std::vector<double>& motors,
                                    std::vector<double>* torso_x = nullptr) {
  bare_world(env, config, motors, torso_x);
}

struct ScheduleRun {
  Schedule schedule;
  double (*full)(const double*, const double*, const double*, int, const SimConfig&, Recording*);
  void (*bare)(int, const SimConfig&, const std::vector<double>&, std::vector<double>*);
};
constexpr ScheduleRun kScheduleRuns[] = {
    {Schedule::linear, full<Schedule::linear>, bare<Schedule::linear>},
    {Schedule::step, full<Schedule::step>, bare<Schedule::step>},
    {Schedule::sigmoid, full<Schedule::sigmoid>, bare<Schedule::sigmoid>},
    {Schedule::power, full<Schedule::power>, bare<Schedule::power>},
    {Schedule::timed, full<Schedule::timed>, bare<Schedule::timed>},
};
constexpr int kScheduleCount = sizeof kScheduleRuns / sizeof kScheduleRuns[0];

// Microseconds to make a Development and take every step's weights, best of `rounds`.
double schedule_alone_us(const ScheduleRun& run, const double* w0, const double* we, const double* timing,
                         int rounds, double* checksum) {
  const SimConfig config = schedule_config(run.schedule);
  const double* t = run.schedule == Schedule::timed ? timing : nullptr;
  double best = 1e300;
  double w[kWeights];
  for (int r = 0; r < rounds; ++r) {
    const auto start = Clock::now();
    const Development development(kWeights, w0, we, t, config);
    for (int step = 0; step < config.steps; ++step) {
      development.weights_at(step, w);
      *checksum += w[step % kWeights];  // keeps the work observable
    }
    best = std::min(best, microseconds(start, Clock::now()));
  }
  return best;
}

// The schedules section; returns false if a bare world left its schedule's trajectory.
bool bench_schedules(int genomes, int repeats, std::mt19937_64& engine) {
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<double> ratios[kScheduleCount], relative[kScheduleCount], full_us[kScheduleCount];
  double alone_us[kScheduleCount] = {};
  double checksum = 0;
  bool same_trajectory = true;
  for (int g = 0; g < genomes; ++g) {
    std::vector<double> w0(kWeights), we(kWeights), timing(kWeights);
    for (double& x : w0) x = std::clamp(normal(engine), -1.0, 1.0);
    for (double& x : we) x = std::clamp(normal(engine), -1.0, 1.0);
    for (double& x : timing) x = unit(engine);
    const int env = g % kEnvironments;
    std::vector<double> motors[kScheduleCount];
    bool sound = true;
    for (int k = 0; k < kScheduleCount && sound; ++k) {
      Recording recording;
      const SimConfig config = schedule_config(kScheduleRuns[k].schedule);
      sound = simulate(w0.data(), we.data(), env, config, &recording,
                       kScheduleRuns[k].schedule == Schedule::timed ? timing.data() : nullptr)
                  .fault.empty();
      std::vector<double> torso_x(config.steps);
      if (sound) bare_world(env, config, recording.motors, &torso_x);
      for (int t = 0; sound && t < config.steps; ++t)
        same_trajectory &= torso_x[t] == recording.position[t * 3];
      motors[k] = std::move(recording.motors);
    }
    if (!sound) continue;
    for (int k = 0; k < kScheduleCount; ++k)
      alone_us[k] += schedule_alone_us(kScheduleRuns[k], w0.data(), we.data(), timing.data(), 50, &checksum);
    for (int r = 0; r < repeats; ++r) {
      double ratio_of[kScheduleCount];
      // Rotate the schedules' order each repeat so none always runs first.
      for (int j = 0; j < kScheduleCount; ++j) {
        const int k = (j + r + g) % kScheduleCount;
        const SimConfig config = schedule_config(kScheduleRuns[k].schedule);
        double full = 0, bare = 0;
        for (int order = 0; order < 2; ++order) {
          const auto start = Clock::now();
          if ((order + r) % 2 == 0) {
            kScheduleRuns[k].full(w0.data(), we.data(), timing.data(), env, config, nullptr);
            full = microseconds(start, Clock::now());
          } else {
            kScheduleRuns[k].bare(env, config, motors[k], nullptr);
            bare = microseconds(start, Clock::now());
          }
        }
        full_us[k].push_back(full);
        ratio_of[k] = full / bare;
        ratios[k].push_back(ratio_of[k]);
      }
      for (int k = 0; k < kScheduleCount; ++k) relative[k].push_back(ratio_of[k] / ratio_of[0]);
    }
  }
  if (ratios[0].empty()) {
    std::printf("schedules: no genome ran without a fault\n");
    return true;
  }
  const double sims = static_cast<double>(ratios[0].size()) / repeats;  // genomes that ran
  std::printf("\nschedules: %zu paired samples each, full vs bare world on each schedule's own trajectory\n",
              ratios[0].size());
  std::printf("%-8s %12s %12s %18s %18s\n", "schedule", "full us/sim", "full/bare", "vs linear (goal<=1.01)",
              "schedule alone us");
  for (int k = 0; k < kScheduleCount; ++k)
    std::printf("%-8s %12.1f %12.4f %18.4f %18.2f\n", schedule_name(kScheduleRuns[k].schedule),
                median(full_us[k]), median(ratios[k]), median(relative[k]), alone_us[k] / sims);
  std::printf("same trajectories      %10s  (checksum %.3g)\n", same_trajectory ? "yes" : "NO", checksum);
  return same_trajectory;
}

}  // namespace

int main(int argc, char** argv) {
  const int genomes = argc > 1 ? std::atoi(argv[1]) : 8;
  const int repeats = argc > 2 ? std::atoi(argv[2]) : 5;
  if (genomes < 1 || repeats < 1) {
    std::fprintf(stderr, "usage: devcomp_bench [genomes>=1] [repeats>=1]\n");
    return 2;
  }
  const SimConfig config;
  std::mt19937_64 engine(2018);
  std::normal_distribution<double> normal(0.0, 1.0);

  std::vector<double> full_us, bare_us, ratios;
  bool same_trajectory = true;
  for (int g = 0; g < genomes; ++g) {
    std::vector<double> w(kWeights);
    for (double& x : w) x = std::clamp(normal(engine), -1.0, 1.0);
    const int env = g % kEnvironments;
    Recording recording;
    if (!simulate(w.data(), w.data(), env, config, &recording).fault.empty()) continue;

    std::vector<double> torso_x(config.steps);
    bare_world(env, config, recording.motors, &torso_x);
    for (int t = 0; t < config.steps; ++t) same_trajectory &= torso_x[t] == recording.position[t * 3];

    for (int r = 0; r < repeats; ++r) {
      // Alternate which runs first so neither always gets the warmer cache.
      double full = 0, bare = 0;
      for (int order = 0; order < 2; ++order) {
        const auto start = Clock::now();
        if ((order + r) % 2 == 0) {
          simulate(w.data(), w.data(), env, config);
          full = microseconds(start, Clock::now());
        } else {
          bare_world(env, config, recording.motors, nullptr);
          bare = microseconds(start, Clock::now());
        }
      }
      full_us.push_back(full);
      bare_us.push_back(bare);
      ratios.push_back(full / bare);
    }
  }
  if (full_us.empty()) {
    std::printf("no genome ran without a fault\n");
    return 1;
  }
  std::printf("devcomp_bench: %d genomes x %d repeats, %d steps per simulation, medians\n", genomes, repeats,
              config.steps);
  std::printf("full simulation        %10.1f us/simulation\n", median(full_us));
  std::printf("bare ODE world         %10.1f us/simulation\n", median(bare_us));
  // A few pairs (the test suite's smoke run) time too little to say anything about the goal.
  const double ratio = median(ratios);
  if (ratios.size() < kFewestPairs) {
    std::printf(
        "ratio full / bare      %10.4f  (smoke run: %zu timed pair(s) cannot measure it against the "
        "goal <= 1.05; run devcomp_bench without arguments for that)\n",
        ratio, ratios.size());
  } else {
    std::printf("ratio full / bare      %10.4f  (median of paired ratios; goal <= 1.05: %s)\n", ratio,
                ratio <= 1.05 ? "met" : "missed");
  }
  std::printf("same trajectory        %10s\n", same_trajectory ? "yes" : "NO");
  const bool schedules_ok = bench_schedules(genomes, repeats, engine);
  return same_trajectory && schedules_ok ? 0 : 1;
}
