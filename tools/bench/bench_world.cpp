// Can the simulator hold its device rates in real time on one core? Simulates one second of
// the default scenario's world on one thread, every device at its rate (400 ticks of the
// arm, 80 endomicroscope frames, 25 stereo pairs), with the probe on the tissue and moving.
// The real-time factor is 1 s divided by the time per iteration.
#include "endoscan/sim/world.hpp"
#include "scenario.hpp"
#include "snapshot.hpp"

#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>

#include <cmath>

namespace {

using endoscan::sim::Pose;
using endoscan::sim::Vec3;
using endoscan::sim::World;
using endoscan::sim::WorldConfig;

WorldConfig default_world() {
  WorldConfig config;
  config.marker_file = std::string(ENDOSCAN_SOURCE_DIR) + "/config/marker/keydot.yaml";
  return config;
}

void simulate_one_second(World& world, std::uint64_t* frame_index) {
  constexpr int kTicks = 400;
  for (int tick = 1; tick <= kTicks; ++tick) {
    world.step(1.0 / kTicks);
    if (tick % 5 == 0) benchmark::DoNotOptimize(world.render_pcle(Vec3(0.001, 0, 0), (*frame_index)++));
    if (tick % 16 == 0) benchmark::DoNotOptimize(world.render_stereo(world.T_camera_tip()));
  }
}

void BM_SimulateOneSecondAllDevices(benchmark::State& state) {
  cv::setNumThreads(1);  // the claim is about one core
  World world(default_world());
  world.psm().state_command("home");
  for (int i = 0; i < 300; ++i) world.step(0.01);
  std::uint64_t frame_index = 0;
  for ([[maybe_unused]] auto _ : state) simulate_one_second(world, &frame_index);
  state.counters["real_time_factor"] = benchmark::Counter(
      static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SimulateOneSecondAllDevices)->Unit(benchmark::kMillisecond)->UseRealTime();

// The expensive case: the probe on the tissue, so every endomicroscope frame is textured.
void BM_SimulateOneSecondInContact(benchmark::State& state) {
  cv::setNumThreads(1);
  World world(default_world());
  const Pose on_tissue = endoscan::sim::probe_on_surface(world.surface(), 0.0, 0.0, 0.0);
  if (!endoscan::sim::move_tip_to(world, on_tissue)) {
    state.SkipWithError("could not place the probe on the tissue");
    return;
  }
  std::uint64_t frame_index = 0;
  for ([[maybe_unused]] auto _ : state) simulate_one_second(world, &frame_index);
  state.counters["in_contact"] = world.contact().in_contact ? 1.0 : 0.0;
  state.counters["real_time_factor"] = benchmark::Counter(
      static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SimulateOneSecondInContact)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_StereoPair(benchmark::State& state) {
  World world(default_world());
  for ([[maybe_unused]] auto _ : state) benchmark::DoNotOptimize(world.render_stereo(world.T_camera_tip()));
}
BENCHMARK(BM_StereoPair)->Unit(benchmark::kMillisecond);

void BM_PcleFrame(benchmark::State& state) {
  World world(default_world());
  std::uint64_t frame_index = 0;
  for ([[maybe_unused]] auto _ : state) benchmark::DoNotOptimize(world.render_pcle(Vec3::Zero(), frame_index++));
}
BENCHMARK(BM_PcleFrame)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
