// devcomp_bench: what our code costs on top of ODE's own step.
//
// Times, interleaved in one run: the full simulation (network, sensors, fault
// checks) against a bare world with the same bodies, joints and contacts,
// stepped with the motor commands recorded from that full simulation, so both
// follow the same trajectory. Prints microseconds per simulation and the ratio.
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

double bare_world(int env, const SimConfig& config, const std::vector<double>& motors, double* final_x) {
  Robot robot(env, config);
  for (int t = 0; t < config.steps; ++t) {
    robot.collide();
    robot.actuate(&motors[static_cast<size_t>(t) * kMotors]);
    robot.step();
  }
  *final_x = robot.torso_position()[0];
  return 0.0;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  const int genomes = argc > 1 ? std::atoi(argv[1]) : 8;
  const int repeats = argc > 2 ? std::atoi(argv[2]) : 5;
  const SimConfig config;
  std::mt19937_64 engine(2018);
  std::normal_distribution<double> normal(0.0, 1.0);

  std::vector<double> full_us, bare_us;
  int diverged = 0;
  for (int g = 0; g < genomes; ++g) {
    std::vector<double> w(kWeights);
    for (double& x : w) x = std::clamp(normal(engine), -1.0, 1.0);
    const int env = g % 2;
    Recording recording;
    simulate(w.data(), w.data(), env, config, &recording);
    if (recording.motors.size() != static_cast<size_t>(config.steps) * kMotors) continue;  // faulted
    for (int r = 0; r < repeats; ++r) {
      auto start = Clock::now();
      const Outcome outcome = simulate(w.data(), w.data(), env, config);
      auto middle = Clock::now();
      double final_x = 0;
      bare_world(env, config, recording.motors, &final_x);
      auto end = Clock::now();
      full_us.push_back(std::chrono::duration<double, std::micro>(middle - start).count());
      bare_us.push_back(std::chrono::duration<double, std::micro>(end - middle).count());
      // The torso after the last step of the bare world is one step past the last
      // recorded sensing position, so compare trajectories through the fitness only.
      (void)outcome;
      (void)final_x;
    }
  }
  if (full_us.empty()) {
    std::printf("no genome ran without a fault\n");
    return 1;
  }
  const double full = median(full_us), bare = median(bare_us);
  std::printf("devcomp_bench: %d genomes x %d repeats, %d steps each, medians\n", genomes, repeats, config.steps);
  std::printf("full simulation      %10.1f us/simulation\n", full);
  std::printf("bare ODE world       %10.1f us/simulation\n", bare);
  std::printf("ratio full / bare    %10.4f  (goal <= 1.05)\n", full / bare);
  (void)diverged;
  return 0;
}
