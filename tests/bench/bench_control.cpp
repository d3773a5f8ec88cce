// Control-path benchmarks: AFTC and FTC update, one plant step (RK4, n = 2 and 3), and the whole
// Case 1 simulation as a real-time factor (30 s simulated / wall time).
#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>

#include "fixtures.hpp"
#include "teleop/config/scenario.hpp"
#include "teleop/control/aftc.hpp"
#include "teleop/control/ftc.hpp"
#include "teleop/dynamics/plant.hpp"
#include "teleop/side/side_step.hpp"
#include "teleop/sim/sim.hpp"

namespace {

using namespace teleop;

template <int N>
dynamics::ArmParams<N> arm() {
  return testing::sample_arm<N>();
}

template <int N>
control::ControllerInput<N> input() {
  return testing::sample_input<N>();
}

template <int N>
void BM_AftcUpdate(benchmark::State& state) {
  control::Aftc<N> c;
  c.configure(control::AftcParams{}, arm<N>(), 0.001);
  control::ControllerInput<N> in = input<N>();
  control::ControllerOutput<N> out;
  for (auto _ : state) {
    in.q(0) += 1e-9;  // keep the compiler from hoisting anything
    c.update(in, out);
    benchmark::DoNotOptimize(out.F);
  }
}

template <int N>
void BM_FtcUpdate(benchmark::State& state) {
  control::Ftc<N> c;
  c.configure(control::FtcParams{}, arm<N>(), 0.001);
  control::ControllerInput<N> in = input<N>();
  control::ControllerOutput<N> out;
  for (auto _ : state) {
    in.q(0) += 1e-9;
    c.update(in, out);
    benchmark::DoNotOptimize(out.F);
  }
}

template <int N>
void BM_PlantRk4Step(benchmark::State& state) {
  dynamics::Disturbance<N> d;
  d.amplitude_nm.fill(0.2);
  d.omega_rad_s.fill(1.0);
  dynamics::Plant<N> p(arm<N>(), d, dynamics::Integrator::kRk4);
  p.set_state(Vec<N>::Constant(0.3), Vec<N>::Zero());
  double t = 0.0;
  for (auto _ : state) {
    p.step(t, 0.001, Vec<N>::Constant(1.0), dynamics::Contact{});
    t += 0.001;
    benchmark::DoNotOptimize(p.q());
  }
}

void BM_SimCase1(benchmark::State& state) {
  const config::Scenario sc =
      config::load_scenario(TELEOP_SOURCE_DIR "/deploy/scenarios/case1_free_motion.pbtxt");
  sim::SimOptions opt;
  opt.out_dir = (std::filesystem::temp_directory_path() / "teleop-bench-sim").string();
  double wall = 0.0;
  for (auto _ : state) {
    const sim::SimResult r = sim::run(sc, opt);
    wall = r.wall_s;
    benchmark::DoNotOptimize(r.metrics.rms_error_late_rad);
  }
  state.counters["real_time_factor"] = sc.simulation.duration_s / wall;
  std::filesystem::remove_all(opt.out_dir);
}

// The master's whole step (law, supervisor, external torque, RK4), without and with a console's
// coupling (deploy/scenarios/drive.pbtxt: the coupling, its fade and the device's gravity).
void BM_MasterStep(benchmark::State& state, const char* file) {
  const config::Scenario sc =
      config::load_scenario(std::string(TELEOP_SOURCE_DIR "/deploy/scenarios/") + file);
  side::SideStep<2> m;
  m.configure(sc, Side::kMaster);
  side::Sample<2> remote = m.initial();
  recording::SideRecord rec;
  scenario::ConsoleInput<2> in;
  in.received = true;
  in.engaged = true;
  in.age_s = 0.005;
  double t = 0.0;
  for (auto _ : state) {
    in.q_ref(0) = 0.5 + 0.3 * std::sin(t);
    m.set_console_input(in);
    benchmark::DoNotOptimize(m.step(t, remote, 0.3, false, rec));
    remote.t = t;
    t += 0.001;
  }
}
BENCHMARK_CAPTURE(BM_MasterStep, case1, "case1_free_motion.pbtxt");
BENCHMARK_CAPTURE(BM_MasterStep, drive_console, "drive.pbtxt");

BENCHMARK(BM_AftcUpdate<2>);
BENCHMARK(BM_AftcUpdate<3>);
BENCHMARK(BM_FtcUpdate<2>);
BENCHMARK(BM_FtcUpdate<3>);
BENCHMARK(BM_PlantRk4Step<2>);
BENCHMARK(BM_PlantRk4Step<3>);
BENCHMARK(BM_SimCase1)->Unit(benchmark::kMillisecond)->Iterations(10);

}  // namespace

BENCHMARK_MAIN();
