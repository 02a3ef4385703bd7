// The controller at any shape (Development, Network), numpy's summation order,
// and the MuJoCo episode loop driven by a toy physics through the same function
// pointers MuJoCo's would take (so this runs without MuJoCo installed).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include "devcomp/development.hpp"
#include "devcomp/mujoco_episode.hpp"
#include "devcomp/network.hpp"

using namespace devcomp;

namespace {

std::vector<double> uniform(std::size_t n, unsigned seed, double low = -1.0, double high = 1.0) {
  std::mt19937_64 engine(seed);
  std::uniform_real_distribution<double> u(low, high);
  std::vector<double> v(n);
  for (double& x : v) x = u(engine);
  return v;
}

SimConfig schedule_config(Schedule schedule, int steps = 50) {
  SimConfig config;
  config.steps = steps;
  config.schedule = schedule;
  if (schedule == Schedule::step || schedule == Schedule::sigmoid) config.onset = 0.4;
  if (schedule == Schedule::sigmoid) config.steepness = 8.0;
  if (schedule == Schedule::power) config.exponent = 2.5;
  return config;
}

}  // namespace

// Every schedule develops each synapse on its own: a sheet of any shape gives, weight
// by weight, what a one-weight Development of that synapse gives.
TEST(Shapes, EachSynapseDevelopsTheSameWhateverTheSheetsShape) {
  for (const ScheduleEntry& entry : kSchedules) {
    const SimConfig config = schedule_config(entry.schedule);
    const std::size_t n = 18 * 6;
    const std::vector<double> w0 = uniform(n, 1), we = uniform(n, 2), timing = uniform(n, 3, 0.0, 1.0);
    const bool timed = entry.schedule == Schedule::timed;
    const Development sheet(n, w0.data(), we.data(), timed ? timing.data() : nullptr, config);
    std::vector<double> all(n);
    double one = 0.0;
    for (int t = 0; t < config.steps; ++t) {
      sheet.weights_at(t, all.data());
      for (std::size_t k = 0; k < n; k += 7) {
        const Development single(1, &w0[k], &we[k], timed ? &timing[k] : nullptr, config);
        single.weights_at(t, &one);
        ASSERT_EQ(all[k], one) << entry.name << " t " << t << " k " << k;
      }
    }
    sheet.weights_at(0, all.data());
    EXPECT_EQ(all, w0) << entry.name;
    sheet.weights_at(config.steps - 1, all.data());
    EXPECT_EQ(all, we) << entry.name;
  }
}

TEST(Shapes, NetworkOfAnyShapeFollowsTheTanhUpdateExactly) {
  const int inputs = 3, outputs = 2;
  const std::vector<double> w0 = uniform(6, 4), we = uniform(6, 5);
  const SimConfig config = schedule_config(Schedule::linear, 20);
  Network network(inputs, outputs, w0.data(), we.data(), config);
  const Development development(6, w0.data(), we.data(), nullptr, config);
  std::vector<double> m(outputs, 0.0), w(6);
  for (int t = 0; t < config.steps; ++t) {
    const std::vector<double> s = uniform(inputs, 100 + t);
    network.update(t, s.data());
    development.weights_at(t, w.data());
    for (int o = 0; o < outputs; ++o) {
      double sum = 0.0;
      for (int i = 0; i < inputs; ++i) sum += w[i * outputs + o] * s[i];
      m[o] = std::tanh(m[o] + config.tau * sum);
    }
    ASSERT_EQ(network.motors(), m) << "t " << t;
    ASSERT_EQ(network.weights(), w);
  }
}

TEST(Shapes, TheQuadrupedsNetworkIsTheGenericOneAtFiveByEight) {
  const std::vector<double> w0 = uniform(kWeights, 6), we = uniform(kWeights, 7);
  const SimConfig config = schedule_config(Schedule::sigmoid, 30);
  Network quadruped(w0.data(), we.data(), config);
  Network generic(kSensors, kMotors, w0.data(), we.data(), config);
  for (int t = 0; t < config.steps; ++t) {
    const std::vector<double> s = uniform(kSensors, 200 + t, 0.0, 2.0);
    quadruped.update(t, s.data());
    generic.update(t, s.data());
    ASSERT_EQ(quadruped.motors(), generic.motors());
  }
  EXPECT_EQ(quadruped.motors().size(), static_cast<std::size_t>(kMotors));
}

TEST(Shapes, WeightChecksNameTheElementOfTheGivenShape) {
  std::vector<double> w(18 * 6, 0.0);
  w[7 * 6 + 5] = 1.5;
  try {
    check_weights(w.data(), "bases", 2, {18, 6});
    FAIL() << "no error";
  } catch (const std::invalid_argument& error) {
    EXPECT_STREQ(error.what(), "bases[2][7, 5] = 1.5 is outside [-1, 1]");
  }
}

// numpy's pairwise order: left to right below 8 values, eight running sums up to 128.
TEST(NumpySum, FollowsNumpysOrder) {
  const std::vector<double> a = uniform(84, 8);
  double r[8] = {};
  for (int j = 0; j < 8; ++j) r[j] = a[j];
  for (int i = 8; i < 80; i += 8)
    for (int j = 0; j < 8; ++j) r[j] += a[i + j];
  double expected = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
  for (int i = 80; i < 84; ++i) expected += a[i];
  EXPECT_EQ(numpy_sum(a.data(), 84), expected);
  double left = 0.0;
  for (int i = 0; i < 6; ++i) left += a[i];
  EXPECT_EQ(numpy_sum(a.data(), 6), left);
  EXPECT_EQ(numpy_sum(a.data(), 0), 0.0);
  const std::vector<double> big = uniform(300, 9);
  EXPECT_EQ(numpy_sum(big.data(), 300), numpy_sum(big.data(), 144) + numpy_sum(big.data() + 144, 156));
}

namespace {

// A toy body for the episode loop: one free coordinate x = qpos[0] and a height
// z = qpos[2], driven by ctrl[0] and ctrl[1]; "unstable" when x passes 1e3, where it
// raises warning 4 and resets itself, as MuJoCo does.
struct ToyData {
  std::vector<double> qpos = std::vector<double>(3, 0.0), qvel = std::vector<double>(2, 0.0);
  std::vector<double> ctrl = std::vector<double>(2, 0.0);
  std::vector<double> xpos = std::vector<double>(6, 0.0), cfrc = std::vector<double>(12, 0.0);
  std::vector<int> warnings = std::vector<int>(16, 0);  // {lastinfo, number} x 8
  double gain = 1.0;
};

void toy_step(const void*, void* d) {
  auto& data = *static_cast<ToyData*>(d);
  data.qvel[0] = data.gain * data.ctrl[0];
  data.qpos[0] += 0.01 * data.qvel[0];
  data.qpos[2] += 0.01 * data.ctrl[1];
  data.xpos[3] = data.qpos[0];  // body 1, the torso
  data.cfrc[6] = 3.0 * data.ctrl[1];
  if (std::abs(data.qpos[0]) > 1e3) {
    std::fill(data.qpos.begin(), data.qpos.end(), 0.0);
    data.warnings[2 * 4 + 1] += 1;
  }
}
void toy_reset(const void*, void* d) {
  auto& data = *static_cast<ToyData*>(d);  // in place: the episode holds pointers into it
  for (std::vector<double>* v : {&data.qpos, &data.qvel, &data.ctrl, &data.xpos, &data.cfrc})
    std::fill(v->begin(), v->end(), 0.0);
  std::fill(data.warnings.begin(), data.warnings.end(), 0);
}
void nothing(const void*, void*) {}

MujocoData pointers(ToyData& d) {
  return {
      &d, d.qpos.data(), d.qvel.data(), d.ctrl.data(), d.xpos.data(), d.cfrc.data(), d.warnings.data() + 1,
      2};
}

// planar: Ant's terms (velocity of the torso body, healthy by finiteness and a z range,
// contact cost, termination); else HalfCheetah's (velocity of qpos[0], control cost).
MujocoBody toy_body(bool planar) {
  static const int model = 0;
  MujocoBody body;
  body.model = &model;
  body.mujoco = {toy_step, nothing, toy_reset, nothing};
  body.nq = 3, body.nv = 2, body.nu = 2, body.nbody = 2;
  body.frame_skip = 2;
  body.dt = 0.02;
  body.observed_qpos_from = 1;
  body.init_qpos = {0.0, 0.0, 0.5};
  body.init_qvel = {0.0, 0.0};
  body.ctrl_cost_weight = 0.1;
  if (planar) {
    body.velocity_body = 1;
    body.healthy_finite = true;
    body.healthy_ranges = {{2, 1, 0.2, 1.0, false}};
    body.healthy_reward = 1.0;
    body.contact_cost_weight = 5e-4;
    body.terminate_when_unhealthy = true;
  }
  body.fault_warnings = {4};
  body.fault_warning_names = {"toy BADQVEL"};
  body.directions = {{0, 1.0, {1.0}}, {0, -1.0, {-1.0}}};
  return body;
}

}  // namespace

TEST(MujocoEpisode, ScoresGymnasiumsCheetahRewardStepByStep) {
  const MujocoBody body = toy_body(false);
  ASSERT_EQ(body.shape().inputs, 2 + 2 + 1);
  ToyData d;
  const std::vector<double> w0 = uniform(10, 10), we = uniform(10, 11);
  MujocoRecording r;
  const MujocoOutcome out =
      simulate_mujoco(body, pointers(d), w0.data(), we.data(), 1, schedule_config(Schedule::linear), &r);
  ASSERT_TRUE(out.fault.empty());
  ASSERT_EQ(out.steps, 50);
  double sum = 0.0;
  for (int t = 0; t < out.steps; ++t) {
    const double* a = &r.motors[t * 2];
    const double x0 = r.qpos[t * 3], x1 = t + 1 < out.steps ? r.qpos[(t + 1) * 3] : d.qpos[0];
    const double expected = -1.0 * ((x1 - x0) / 0.02) - 0.1 * (0.0 + a[0] * a[0] + a[1] * a[1]);
    ASSERT_EQ(r.rewards[t], expected) << "t " << t;
    ASSERT_EQ(r.sensors[t * 5 + 4], -1.0);  // the cue of environment 1
    sum += r.rewards[t];
  }
  EXPECT_EQ(out.fitness, sum);
}

TEST(MujocoEpisode, ScoresAntsRewardTermByTerm) {
  const MujocoBody body = toy_body(true);
  ToyData d;
  const std::vector<double> w0 = uniform(10, 20, -0.3, 0.3), we = uniform(10, 21, -0.3, 0.3);
  MujocoRecording r;
  const MujocoOutcome out =
      simulate_mujoco(body, pointers(d), w0.data(), we.data(), 1, schedule_config(Schedule::linear), &r);
  ASSERT_TRUE(out.fault.empty());
  ASSERT_GT(out.steps, 10);
  int unhealthy = 0;
  for (int t = 0; t < out.steps; ++t) {
    const double* a = &r.motors[t * 2];
    const bool last = t + 1 == out.steps;
    // the torso's x before and after the step, z after it
    const double x0 = r.torso_xy[t * 2], x1 = last ? d.xpos[3] : r.torso_xy[(t + 1) * 2];
    const double z1 = last ? d.qpos[2] : r.qpos[(t + 1) * 3 + 2];
    const double velocity = -1.0 * ((x1 - x0) / 0.02);  // environment 1 goes -x
    const bool healthy = 0.2 <= z1 && z1 <= 1.0;
    unhealthy += !healthy;
    const double c = std::min(std::max(3.0 * a[1], -1.0), 1.0);  // the toy's one contact force
    const double control = 0.1 * (0.0 + a[0] * a[0] + a[1] * a[1]);
    const double contact = 5e-4 * (c * c);
    const double expected = (velocity + (healthy ? 1.0 : 0.0)) - (control + contact);
    ASSERT_EQ(r.rewards[t], expected) << "t " << t;
  }
  EXPECT_EQ(unhealthy, out.ended ? 1 : 0);  // only the last step may be unhealthy
}

TEST(MujocoEpisode, AnUnhealthyPlanarBodyEndsItsEpisodeAfterScoringTheStep) {
  const MujocoBody body = toy_body(true);
  ToyData d;
  std::vector<double> w(10, 0.0);
  w[4 * 2 + 1] = 1.0;  // cue -> ctrl[1]: z climbs past 1.0
  MujocoRecording r;
  const MujocoOutcome out =
      simulate_mujoco(body, pointers(d), w.data(), w.data(), 0, schedule_config(Schedule::linear, 400), &r);
  EXPECT_TRUE(out.ended);
  EXPECT_LT(out.steps, 400);
  EXPECT_GT(d.qpos[2], 1.0);
  ASSERT_EQ(r.rewards.size(), static_cast<std::size_t>(out.steps));
  EXPECT_LT(r.rewards.back(), 0.0);  // no healthy reward in the last step
  EXPECT_GT(r.rewards.front(), 0.5);
}

TEST(MujocoEpisode, AWarningCounterIsAFaultAndTheEpisodeScoresTheStepsBeforeIt) {
  const MujocoBody body = toy_body(false);
  ToyData d;
  d.gain = 1e6;  // x passes 1e3 within a few steps
  std::vector<double> w(10, 0.0);
  w[4 * 2 + 0] = 1.0;
  MujocoRecording r;
  const MujocoOutcome out =
      simulate_mujoco(body, pointers(d), w.data(), w.data(), 0, schedule_config(Schedule::linear), &r);
  ASSERT_FALSE(out.fault.empty());
  EXPECT_NE(out.fault.find("toy BADQVEL"), std::string::npos) << out.fault;
  EXPECT_LT(out.steps, 50);
  ASSERT_EQ(r.rewards.size(), static_cast<std::size_t>(out.steps));
  double sum = 0.0;
  for (double x : r.rewards) sum += x;
  EXPECT_EQ(out.fitness, sum);
}

TEST(MujocoEpisode, ABatchIsBitIdenticalWhateverTheNumberOfData) {
  const MujocoBody body = toy_body(true);
  const std::size_t n = 9;
  const std::vector<double> bases = uniform(n * 10, 12), targets = uniform(n * 10, 13);
  std::vector<int> envs(n);
  for (std::size_t k = 0; k < n; ++k) envs[k] = static_cast<int>(k % 2);
  const SimConfig config = schedule_config(Schedule::power, 60);
  std::vector<double> expected(n);
  for (std::size_t k = 0; k < n; ++k) {
    ToyData d;
    expected[k] =
        simulate_mujoco(body, pointers(d), &bases[k * 10], &targets[k * 10], envs[k], config).fitness;
  }
  for (int threads : {1, 2, 3}) {
    std::vector<ToyData> data(static_cast<std::size_t>(threads));
    std::vector<MujocoData> views;
    for (ToyData& d : data) views.push_back(pointers(d));
    std::vector<double> fitness(n);
    std::unique_ptr<bool[]> faults(new bool[n]);
    simulate_mujoco_batch(body, views, n, bases.data(), targets.data(), envs.data(), config, fitness.data(),
                          faults.get());
    EXPECT_EQ(fitness, expected) << threads << " threads";
  }
}

TEST(MujocoEpisode, BadInputIsRefusedNamingIt) {
  const MujocoBody body = toy_body(false);
  ToyData d;
  std::vector<double> w(10, 0.0);
  EXPECT_THROW(simulate_mujoco(body, pointers(d), w.data(), w.data(), 2, SimConfig{}), std::invalid_argument);
  w[3] = std::nan("");
  EXPECT_THROW(simulate_mujoco(body, pointers(d), w.data(), w.data(), 0, SimConfig{}), std::invalid_argument);
  MujocoBody no_model = body;
  no_model.model = nullptr;
  EXPECT_THROW(no_model.validate(), std::invalid_argument);
}
