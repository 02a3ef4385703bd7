// Native core tests: sensing at t = 0, standing still, the developmental
// schedule, determinism. The golden case and the batch API are tested from Python.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <random>
#include <thread>
#include <vector>

#include "devcomp/network.hpp"
#include "devcomp/parallel.hpp"
#include "devcomp/robot.hpp"
#include "devcomp/simulate.hpp"

using namespace devcomp;

namespace {

std::vector<double> random_weights(unsigned seed) {
  std::mt19937_64 engine(seed);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  std::vector<double> w(kWeights);
  for (double& x : w) x = uniform(engine);
  return w;
}

Recording record(const std::vector<double>& w0, const std::vector<double>& we, int env,
                 const SimConfig& config = {}) {
  Recording r;
  simulate(w0.data(), we.data(), env, config, &r);
  return r;
}

}  // namespace

TEST(Sensors, AtTimeZeroEveryFootTouchesAndTheLightIsOneOverDSquared) {
  const std::vector<double> zeros(kWeights, 0.0);
  for (int env = 0; env < kEnvironments; ++env) {
    const Recording r = record(zeros, zeros, env);
    for (int k = 0; k < kTouchSensors; ++k) EXPECT_EQ(r.touch[k], 1.0) << "env " << env << " sensor " << k;
    EXPECT_NEAR(r.light[0], 0.1110506502, 1e-10) << "env " << env;
    EXPECT_NEAR(r.light[0], 1.0 / (9.0 + 0.07 * 0.07), 1e-7);
  }
}

TEST(Sensors, SignedTouchReadsPlusOneWhenTouching) {
  SimConfig config;
  config.signed_touch = true;
  const std::vector<double> zeros(kWeights, 0.0);
  const Recording r = record(zeros, zeros, 0, config);
  for (int k = 0; k < kTouchSensors; ++k) EXPECT_EQ(r.touch[k], 1.0);
  for (double v : r.touch) EXPECT_TRUE(v == 1.0 || v == -1.0);
}

TEST(Robot, ZeroWeightsStandStillAtTheStartingLightLevel) {
  const std::vector<double> zeros(kWeights, 0.0);
  for (int env = 0; env < kEnvironments; ++env) {
    const Outcome outcome = simulate(zeros.data(), zeros.data(), env, SimConfig{});
    EXPECT_TRUE(outcome.fault.empty()) << outcome.fault;
    EXPECT_NEAR(outcome.fitness, 0.111, 0.001) << "env " << env;
  }
}

TEST(Robot, FeetStartOnTheGroundAndTheTorsoAtItsHeight) {
  Robot robot(0, SimConfig{});
  EXPECT_DOUBLE_EQ(robot.torso_position()[2], 0.12);
  for (int leg = 5; leg <= 8; ++leg)
    EXPECT_NEAR(dBodyGetPosition(robot.body(leg))[2] - 0.05 - 0.02, 0.0, 1e-15);
  robot.collide();
  for (bool touched : robot.touched()) EXPECT_TRUE(touched);
}

TEST(Schedule, IsExactlyW0AtTheFirstStepAndWeAtTheLast) {
  for (int steps : {2, 10, 1000, 1001}) {
    const LinearCoefficients first = linear_coefficients(0, steps);
    const LinearCoefficients last = linear_coefficients(steps - 1, steps);
    EXPECT_EQ(first.a, 1.0);
    EXPECT_EQ(first.b, 0.0);
    EXPECT_EQ(last.a, 0.0);
    EXPECT_EQ(last.b, 1.0);
  }
  const std::vector<double> w0 = random_weights(1), we = random_weights(2);
  for (int k = 0; k < kWeights; ++k) {
    EXPECT_EQ(developed_weight(w0[k], we[k], linear_coefficients(0, 1000)), w0[k]);
    EXPECT_EQ(developed_weight(w0[k], we[k], linear_coefficients(999, 1000)), we[k]);
  }
  // Halfway, the weight is the midpoint to rounding.
  EXPECT_NEAR(developed_weight(-1.0, 1.0, linear_coefficients(500, 1001)), 0.0, 1e-15);
}

TEST(Network, DevelopingSynapseWithEqualEndsTracesLikeAStaticOne) {
  const std::vector<double> w = random_weights(3);
  const std::vector<double> copy = w;  // a distinct matrix with the same values
  for (int env = 0; env < 2; ++env) {
    const Recording developing = record(w, copy, env);
    const Recording fixed = record(w, w, env);
    EXPECT_EQ(developing.light, fixed.light);
    EXPECT_EQ(developing.motors, fixed.motors);
    EXPECT_EQ(developing.body_positions, fixed.body_positions);
  }
}

TEST(Network, DevelopmentChangesTheTraceWhenTheEndsDiffer) {
  const std::vector<double> w0 = random_weights(4), we = random_weights(5);
  const Recording developing = record(w0, we, 0);
  const Recording fixed = record(w0, w0, 0);
  // Identical at t = 0 (same weights), different later.
  for (int o = 0; o < kMotors; ++o) EXPECT_EQ(developing.motors[o], fixed.motors[o]);
  EXPECT_NE(developing.motors, fixed.motors);
}

TEST(Network, MotorsFollowTheTanhUpdate) {
  const std::vector<double> w = random_weights(6);
  const Recording r = record(w, w, 0);
  SimConfig config;
  for (int t = 1; t < 50; ++t) {
    for (int o = 0; o < kMotors; ++o) {
      double sum = 0.0;
      for (int i = 0; i < kTouchSensors; ++i) sum += w[i * kMotors + o] * r.touch[t * kTouchSensors + i];
      sum += w[4 * kMotors + o] * r.light[t];
      const double expected = std::tanh(r.motors[(t - 1) * kMotors + o] + config.tau * sum);
      EXPECT_NEAR(r.motors[t * kMotors + o], expected, 1e-15) << "t " << t << " motor " << o;
    }
  }
}

TEST(Determinism, TheSameCallTwiceIsBitIdentical) {
  const std::vector<double> w0 = random_weights(7), we = random_weights(8);
  for (int env = 0; env < kEnvironments; ++env) {
    const Recording a = record(w0, we, env), b = record(w0, we, env);
    EXPECT_EQ(a.light, b.light);
    EXPECT_EQ(a.body_positions, b.body_positions);
    EXPECT_EQ(a.body_quaternions, b.body_quaternions);
  }
}

TEST(Batch, ThreadsGiveTheSameBitsAsSingleCalls) {
  const int n = 12;
  std::vector<double> bases, targets;
  std::vector<int> envs;
  for (int k = 0; k < n; ++k) {
    const std::vector<double> b = random_weights(100 + k), t = random_weights(200 + k);
    bases.insert(bases.end(), b.begin(), b.end());
    targets.insert(targets.end(), t.begin(), t.end());
    envs.push_back(k % kEnvironments);
  }
  SimConfig config;
  config.steps = 200;
  std::vector<double> serial(n);
  for (int k = 0; k < n; ++k)
    serial[k] = simulate(&bases[k * kWeights], &targets[k * kWeights], envs[k], config).fitness;
  for (int threads : {1, 2, 4}) {
    std::vector<double> fitness(n, -1.0);
    bool faults[n];
    simulate_batch(n, bases.data(), targets.data(), envs.data(), config, threads, fitness.data(), faults);
    EXPECT_EQ(fitness, serial) << threads << " threads";
  }
}

TEST(Validation, RejectsBadWeightsEnvironmentsAndConfigs) {
  std::vector<double> w(kWeights, 0.0);
  w[13] = 1.5;
  EXPECT_THROW(simulate(w.data(), w.data(), 0, SimConfig{}), std::invalid_argument);
  w[13] = NAN;
  EXPECT_THROW(simulate(w.data(), w.data(), 0, SimConfig{}), std::invalid_argument);
  w[13] = 0.0;
  EXPECT_THROW(simulate(w.data(), w.data(), 4, SimConfig{}), std::invalid_argument);
  SimConfig short_run;
  short_run.steps = 1;
  EXPECT_THROW(simulate(w.data(), w.data(), 0, short_run), std::invalid_argument);
  double fitness;
  bool fault;
  int env = 0;
  EXPECT_THROW(simulate_batch(1, w.data(), w.data(), &env, SimConfig{}, 0, &fitness, &fault),
               std::invalid_argument);
}

TEST(Faults, ABlownUpSimulationIsFlaggedAndScoredWithTheFaultFitness) {
  // A max_extent smaller than the world (the light box is 3 m out) trips the
  // state check after the first step, exactly as a blown-up body would.
  SimConfig config;
  config.max_extent = 0.01;
  config.fault_fitness = -7.0;
  const std::vector<double> w = random_weights(9);
  const Outcome outcome = simulate(w.data(), w.data(), 0, config);
  EXPECT_NE(outcome.fault.find("step 0"), std::string::npos) << outcome.fault;
  EXPECT_EQ(outcome.fitness, -7.0);
}

namespace {

std::atomic<int> stop_asked{0};
bool stop_on_second_ask() { return ++stop_asked >= 2; }

}  // namespace

TEST(Batch, AStopCheckThatSaysStopEndsTheBatchBetweenJobs) {
  // 400 jobs of 5 ms on 2 workers take about a second; the check says stop at its second ask (20-40 ms)
  stop_asked = 0;
  std::atomic<int> ran{0};
  const StopCheckScope scope(&stop_on_second_ask);
  EXPECT_THROW(parallel_for(400, 2,
                            [&](std::size_t, std::size_t) {
                              std::this_thread::sleep_for(std::chrono::milliseconds(5));
                              ++ran;
                            }),
               BatchStopped);
  EXPECT_LT(ran.load(), 300) << "the workers went on after the stop";
  EXPECT_GE(stop_asked.load(), 2);
}

TEST(Batch, AStopEndsALongJobAtItsNextStopPoint) {
  // two jobs of 2000 x 64 steps at 1 ms a 64 (2 s each); the stop comes at 20-40 ms
  stop_asked = 0;
  std::atomic<int> finished{0};
  const StopCheckScope scope(&stop_on_second_ask);
  EXPECT_THROW(parallel_for(2, 2,
                            [&](std::size_t, std::size_t) {
                              for (int t = 0; t < 2000 * kStopEverySteps; ++t) {
                                if (t % kStopEverySteps == 0)
                                  std::this_thread::sleep_for(std::chrono::milliseconds(1));
                                stop_if_batch_stopped(t);
                              }
                              ++finished;
                            }),
               BatchStopped);
  EXPECT_EQ(finished.load(), 0) << "a job ran to its end after the stop";
}

TEST(Batch, OutsideAStoppableBatchAStopPointNeverThrows) {
  for (int t = 0; t < 4 * kStopEverySteps; ++t) EXPECT_NO_THROW(stop_if_batch_stopped(t));
  std::atomic<int> ran{0};
  parallel_for(4, 2, [&](std::size_t, std::size_t) {
    for (int t = 0; t < 4 * kStopEverySteps; ++t) stop_if_batch_stopped(t);
    ++ran;
  });
  EXPECT_EQ(ran.load(), 4);
}

TEST(Batch, WithoutAStopCheckEveryJobRuns) {
  std::atomic<int> ran{0};
  parallel_for(50, 3, [&](std::size_t, std::size_t) { ++ran; });
  EXPECT_EQ(ran.load(), 50);
}
