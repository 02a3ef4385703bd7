// Developmental schedules: their parameters, their exact ends and steps, and
// the invariants the fitness must keep (weights that never act cannot matter).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "devcomp/development.hpp"
#include "devcomp/simulate.hpp"

using namespace devcomp;

namespace {

std::vector<double> uniform_matrix(unsigned seed, double low, double high) {
  std::mt19937_64 engine(seed);
  std::uniform_real_distribution<double> uniform(low, high);
  std::vector<double> m(kWeights);
  for (double& x : m) x = uniform(engine);
  return m;
}
std::vector<double> random_weights(unsigned seed) { return uniform_matrix(seed, -1.0, 1.0); }

SimConfig with_schedule(Schedule schedule, std::optional<double> onset = {},
                        std::optional<double> steepness = {}, std::optional<double> exponent = {}) {
  SimConfig config;
  config.schedule = schedule;
  config.onset = onset;
  config.steepness = steepness;
  config.exponent = exponent;
  return config;
}

// Every step's weights as the simulation computes them, T x 40.
std::vector<double> schedule_of(const std::vector<double>& w0, const std::vector<double>& we,
                                const SimConfig& config, const double* timing = nullptr) {
  std::vector<double> out(static_cast<size_t>(config.steps) * kWeights);
  weight_schedule(w0.data(), we.data(), config, timing, out.data());
  return out;
}

bool same_bits(const double* a, const double* b, int n = kWeights) {
  return std::memcmp(a, b, n * sizeof(double)) == 0;
}

std::string message_of(const SimConfig& config) {
  try {
    config.validate();
  } catch (const std::invalid_argument& error) {
    return error.what();
  }
  return "";
}

const SimConfig kSigmoid = with_schedule(Schedule::sigmoid, 0.5, 10.0);
const SimConfig kPower = with_schedule(Schedule::power, {}, {}, 2.5);

}  // namespace

TEST(ScheduleConfig, NamesRoundTripAndUnknownNamesAreRefused) {
  for (std::size_t i = 0; i < kSchedules.size(); ++i) {
    const ScheduleEntry& entry = kSchedules[i];
    EXPECT_EQ(static_cast<std::size_t>(entry.schedule), i) << entry.name << ": the table is in enum order";
    EXPECT_EQ(parse_schedule(entry.name), entry.schedule);
    EXPECT_STREQ(schedule_name(entry.schedule), entry.name);
  }
  EXPECT_THROW(parse_schedule("cubic"), std::invalid_argument);
}

TEST(ScheduleConfig, BadParametersNameTheFieldAndValue) {
  EXPECT_EQ(message_of(with_schedule(Schedule::linear, 0.5)),
            "SimConfig.onset = 0.5 is invalid: schedule 'linear' takes no onset");
  EXPECT_EQ(message_of(with_schedule(Schedule::step)), "SimConfig.onset is required by schedule 'step'");
  EXPECT_EQ(message_of(with_schedule(Schedule::step, 1.5)),
            "SimConfig.onset = 1.5 is invalid: must be in [0, 1]");
  EXPECT_EQ(message_of(with_schedule(Schedule::step, NAN)),
            "SimConfig.onset = nan is invalid: must be in [0, 1]");
  EXPECT_EQ(message_of(with_schedule(Schedule::sigmoid, 0.5, 0.0)),
            "SimConfig.steepness = 0 is invalid: must be a positive finite number");
  EXPECT_NE(message_of(with_schedule(Schedule::sigmoid, 0.5, 1e-300)).find("steepness = 1e-300"),
            std::string::npos);
  EXPECT_EQ(message_of(with_schedule(Schedule::power, {}, {}, -1.0)),
            "SimConfig.exponent = -1 is invalid: must be a positive finite number");
  EXPECT_EQ(message_of(with_schedule(Schedule::power, {}, 3.0, 2.0)),
            "SimConfig.steepness = 3 is invalid: schedule 'power' takes no steepness");
  EXPECT_EQ(message_of(with_schedule(Schedule::timed, {}, {}, 2.0)),
            "SimConfig.exponent = 2 is invalid: schedule 'timed' takes no exponent");
  EXPECT_EQ(message_of(kSigmoid), "");
  EXPECT_EQ(message_of(kPower), "");
}

TEST(Schedules, LinearIsThePublishedArithmetic) {
  // The published program, written out here: a = 1 - t/(T-1), b = 1 - (T-1-t)/(T-1), w = a w0 + b we.
  const std::vector<double> w0 = random_weights(1), we = random_weights(2);
  const SimConfig config;
  ASSERT_EQ(config.steps, 1000);
  const std::vector<double> w = schedule_of(w0, we, config);
  for (int t = 0; t < 1000; ++t)
    for (int k = 0; k < kWeights; ++k) {
      const double a = 1.0 - t / 999.0, b = 1.0 - (999.0 - t) / 999.0;
      const double expected = a * w0[k] + b * we[k];
      ASSERT_TRUE(same_bits(&w[t * kWeights + k], &expected, 1)) << "t " << t << " synapse " << k;
    }
  EXPECT_TRUE(same_bits(&w[0], w0.data()));
  EXPECT_TRUE(same_bits(&w[999 * kWeights], we.data()));
  // Values worked out by hand, exact in binary: T = 5, t = 1 is (0.75, 0.25); T = 3, t = 1 is (0.5, 0.5).
  const std::vector<double> ones(kWeights, 1.0), minus(kWeights, -1.0), quarter(kWeights, 0.25);
  SimConfig five = config, three = config;
  five.steps = 5;
  three.steps = 3;
  const std::vector<double> w5 = schedule_of(ones, minus, five), w3 = schedule_of(ones, quarter, three);
  for (int k = 0; k < kWeights; ++k) {
    EXPECT_EQ(w5[1 * kWeights + k], 0.5);
    EXPECT_EQ(w5[2 * kWeights + k], 0.0);
    EXPECT_EQ(w5[3 * kWeights + k], -0.5);
    EXPECT_EQ(w3[1 * kWeights + k], 0.625);
  }
}

TEST(Schedules, SigmoidAndPowerEndExactlyAtW0AndWeAndAreMonotone) {
  for (const SimConfig& config :
       {kSigmoid, with_schedule(Schedule::sigmoid, 0.0, 1.0), with_schedule(Schedule::sigmoid, 1.0, 200.0),
        with_schedule(Schedule::sigmoid, 0.3, 1e6), kPower, with_schedule(Schedule::power, {}, {}, 1e-9),
        with_schedule(Schedule::power, {}, {}, 300.0)}) {
    for (unsigned seed = 0; seed < 4; ++seed) {
      const std::vector<double> w0 = random_weights(10 + seed), we = random_weights(20 + seed);
      const std::vector<double> w = schedule_of(w0, we, config);
      const int last = config.steps - 1;
      EXPECT_TRUE(same_bits(&w[0], w0.data()));
      EXPECT_TRUE(same_bits(&w[last * kWeights], we.data()));
      for (int k = 0; k < kWeights; ++k) {
        const double direction = we[k] >= w0[k] ? 1.0 : -1.0;
        for (int t = 1; t <= last; ++t)
          ASSERT_GE(direction * (w[t * kWeights + k] - w[(t - 1) * kWeights + k]), 0.0)
              << schedule_name(config.schedule) << " t " << t << " synapse " << k;
      }
    }
  }
}

TEST(Schedules, RampIsZeroThenOneAtTheEndsAndRisesInBetween) {
  for (const SimConfig& config : {kSigmoid, kPower}) {
    const std::vector<double> s = ramp(config);
    EXPECT_EQ(s.front(), 0.0);
    EXPECT_EQ(s.back(), 1.0);
    for (size_t t = 1; t < s.size(); ++t) EXPECT_GE(s[t], s[t - 1]);
    EXPECT_GT(s[s.size() / 2], 0.0);
    EXPECT_LT(s[s.size() / 2], 1.0);
  }
  // The sigmoid is centred at its onset: onset 0.5 is half way at the middle step.
  SimConfig odd = kSigmoid;
  odd.steps = 1001;
  EXPECT_NEAR(ramp(odd)[500], 0.5, 1e-15);
}

TEST(Schedules, StepSwitchesAtOnsetTimesTMinusOne) {
  const std::vector<double> w0 = random_weights(3), we = random_weights(4);
  for (double onset : {0.0, 1.0 / 3.0, 0.5, 0.999, 1.0}) {
    const SimConfig config = with_schedule(Schedule::step, onset);
    const std::vector<double> w = schedule_of(w0, we, config);
    for (int t = 0; t < config.steps; ++t) {
      const bool before = t < onset * (config.steps - 1);
      ASSERT_TRUE(same_bits(&w[t * kWeights], before ? w0.data() : we.data()))
          << "onset " << onset << " t " << t;
    }
  }
  EXPECT_EQ(switch_step(1.0, 1000), 999);
  EXPECT_EQ(switch_step(0.0, 1000), 0);
  EXPECT_EQ(switch_step(0.5, 1000), 500);  // 499.5 rounds up
  EXPECT_EQ(switch_step(0.5, 1001), 500);  // exactly 500: w0 before, we from it
}

TEST(Schedules, TimedSwitchesEachSynapseAtItsOwnOnset) {
  const std::vector<double> w0 = random_weights(5), we = random_weights(6);
  std::vector<double> timing = uniform_matrix(7, 0.0, 1.0);
  timing[0] = 0.0;
  timing[1] = 1.0;
  const SimConfig config = with_schedule(Schedule::timed);
  const std::vector<double> w = schedule_of(w0, we, config, timing.data());
  for (int t = 0; t < config.steps; ++t)
    for (int k = 0; k < kWeights; ++k) {
      const double expected = t < timing[k] * (config.steps - 1) ? w0[k] : we[k];
      ASSERT_TRUE(same_bits(&w[t * kWeights + k], &expected, 1)) << "t " << t << " synapse " << k;
    }
}

TEST(Schedules, StaticWeightsStayExactlyTheSameOnEveryNonLinearSchedule) {
  const std::vector<double> w = random_weights(8);
  const std::vector<double> timing = uniform_matrix(9, 0.0, 1.0);
  for (const SimConfig& config :
       {with_schedule(Schedule::step, 0.4), kSigmoid, kPower, with_schedule(Schedule::timed)}) {
    const std::vector<double> all =
        schedule_of(w, w, config, config.schedule == Schedule::timed ? timing.data() : nullptr);
    for (int t = 0; t < config.steps; ++t)
      ASSERT_TRUE(same_bits(&all[t * kWeights], w.data())) << schedule_name(config.schedule) << " t " << t;
  }
}

// Weights that never act cannot change the fitness: at onset 0 W0 is never
// used; at onset 1 We is used only at t = T-1, after the last light reading.
TEST(Invariants, WeightsThatNeverActDoNotChangeTheFitness) {
  const std::vector<double> zeros(kWeights, 0.0), ones(kWeights, 1.0);
  const SimConfig timed = with_schedule(Schedule::timed);
  for (unsigned pair = 0; pair < 3; ++pair) {
    const std::vector<double> a = random_weights(100 + pair), b = random_weights(200 + pair);
    const std::vector<double> c = random_weights(300 + pair);
    const int env = static_cast<int>(pair);
    // (a -> b) against (c -> b): only W0 differs.
    const double first = simulate(a.data(), b.data(), env, with_schedule(Schedule::step, 0.0)).fitness;
    EXPECT_EQ(first, simulate(c.data(), b.data(), env, with_schedule(Schedule::step, 0.0)).fitness);
    EXPECT_EQ(first, simulate(a.data(), b.data(), env, timed, nullptr, zeros.data()).fitness);
    EXPECT_EQ(first, simulate(c.data(), b.data(), env, timed, nullptr, zeros.data()).fitness);
    // (a -> b) against (a -> c): only We differs.
    Recording with_b, with_c;
    const double last =
        simulate(a.data(), b.data(), env, with_schedule(Schedule::step, 1.0), &with_b).fitness;
    EXPECT_EQ(last, simulate(a.data(), c.data(), env, with_schedule(Schedule::step, 1.0), &with_c).fitness);
    EXPECT_EQ(last, simulate(a.data(), b.data(), env, timed, nullptr, ones.data()).fitness);
    EXPECT_EQ(last, simulate(a.data(), c.data(), env, timed, nullptr, ones.data()).fitness);
    // ... and it equals the static W0 run's: We acts only on the last motor command.
    Recording fixed;
    EXPECT_EQ(last, simulate(a.data(), a.data(), env, with_schedule(Schedule::step, 0.5), &fixed).fitness);
    EXPECT_EQ(with_b.light, with_c.light);
    const size_t final_motors = static_cast<size_t>(SimConfig{}.steps - 1) * kMotors;
    EXPECT_TRUE(
        std::equal(with_b.motors.begin(), with_b.motors.begin() + final_motors, with_c.motors.begin()));
    EXPECT_NE(with_b.motors, with_c.motors);  // the last step did use We
  }
}

TEST(Batch, EverySchedulesBatchEqualsSingleCallsForAnyThreadCount) {
  const int n = 8;
  std::vector<double> bases, targets, timings;
  std::vector<int> envs;
  for (int k = 0; k < n; ++k) {
    const std::vector<double> b = random_weights(400 + k), t = random_weights(500 + k);
    const std::vector<double> on = uniform_matrix(600 + k, 0.0, 1.0);
    bases.insert(bases.end(), b.begin(), b.end());
    targets.insert(targets.end(), t.begin(), t.end());
    timings.insert(timings.end(), on.begin(), on.end());
    envs.push_back(k % kEnvironments);
  }
  for (SimConfig config :
       {with_schedule(Schedule::step, 0.3), kSigmoid, kPower, with_schedule(Schedule::timed)}) {
    config.steps = 150;
    const double* all_timings = config.schedule == Schedule::timed ? timings.data() : nullptr;
    std::vector<double> serial(n);
    for (int k = 0; k < n; ++k)
      serial[k] = simulate(&bases[k * kWeights], &targets[k * kWeights], envs[k], config, nullptr,
                           all_timings ? all_timings + k * kWeights : nullptr)
                      .fitness;
    for (int threads : {1, 2, 4}) {
      std::vector<double> fitness(n, -1.0);
      bool faults[n];
      simulate_batch(n, bases.data(), targets.data(), envs.data(), config, threads, fitness.data(), faults,
                     all_timings);
      EXPECT_EQ(fitness, serial) << schedule_name(config.schedule) << ", " << threads << " threads";
    }
  }
}

TEST(Validation, TimingIsCheckedRequiredForTimedAndRefusedOtherwise) {
  const std::vector<double> w(kWeights, 0.0);
  std::vector<double> timing(kWeights, 0.5);
  const SimConfig timed = with_schedule(Schedule::timed);
  auto message = [&](const SimConfig& config, const double* t) {
    try {
      simulate(w.data(), w.data(), 0, config, nullptr, t);
    } catch (const std::invalid_argument& error) {
      return std::string(error.what());
    }
    return std::string();
  };
  EXPECT_EQ(message(timed, timing.data()), "");
  EXPECT_NE(message(timed, nullptr).find("schedule 'timed' needs timing"), std::string::npos);
  EXPECT_EQ(message(SimConfig{}, timing.data()), "timing is only for schedule 'timed', not 'linear'");
  timing[11] = 1.25;
  EXPECT_EQ(message(timed, timing.data()), "timing[1, 3] = 1.25 is outside [0, 1]");
  timing[11] = NAN;
  EXPECT_EQ(message(timed, timing.data()), "timing[1, 3] = nan is NaN");
  std::vector<double> two(2 * kWeights, 0.0);
  two[kWeights + 39] = -0.5;
  const int envs[2] = {0, 1};
  double fitness[2];
  bool faults[2];
  try {
    simulate_batch(2, two.data(), two.data(), envs, timed, 1, fitness, faults, two.data());
    FAIL() << "no exception";
  } catch (const std::invalid_argument& error) {
    EXPECT_STREQ(error.what(), "timings[1][4, 7] = -0.5 is outside [0, 1]");
  }
}
