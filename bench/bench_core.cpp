// devcomp_bench: what our code costs on top of ODE's own step.
//
// Times, interleaved in one run, the full simulation (network, sensors, fault
// checks) against a bare world with the same bodies, joints and contacts,
// stepped with the motor commands recorded from that full simulation and no
// network or sensors. Both follow the same trajectory (checked bit for bit), so
// the ratio is the price of everything of ours on top of the physics.
//
//   devcomp_bench [genomes=8] [repeats=5]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

#include "devcomp/robot.hpp"
#include "devcomp/simulate.hpp"

using namespace devcomp;
using Clock = std::chrono::steady_clock;

namespace {

// The floor: collide, actuate from recorded motors, step. Returns the torso's x
// at each sensing time so the caller can check the trajectory.
void bare_world(int env, const SimConfig& config, const std::vector<double>& motors, std::vector<double>* torso_x) {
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
    std::printf("ratio full / bare      %10.4f  (smoke run: %zu timed pair(s) cannot measure it against the "
                "goal <= 1.05; run devcomp_bench without arguments for that)\n",
                ratio, ratios.size());
  } else {
    std::printf("ratio full / bare      %10.4f  (median of paired ratios; goal <= 1.05: %s)\n", ratio,
                ratio <= 1.05 ? "met" : "missed");
  }
  std::printf("same trajectory        %10s\n", same_trajectory ? "yes" : "NO");
  return same_trajectory ? 0 : 1;
}
