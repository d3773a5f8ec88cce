// A game controller drives the master, end to end (docs/controller.md#the-operator-at-a-console):
// SDL's virtual game controller (no device: tests/support/virtual_pad.hpp) read by the console's
// own code in this process (gamepad::Gamepad, console::PadDriver, console::run: what
// teleop-console --pad runs), published over DDS to teleop-master and teleop-slave running as
// processes. The stick moves the reference, the master follows it, the slave the master; the pad
// rumbles with the master's coupling torque as its samples report it.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <thread>
#include <vector>

#include "pair_launcher.hpp"
#include "teleop/console/console.hpp"
#include "teleop/recording/recording.hpp"
#include "test_env.hpp"
#include "virtual_pad.hpp"

namespace {

namespace fs = std::filesystem;
using namespace teleop;
using namespace teleop::testing;

const std::string kDrive = TELEOP_SOURCE_DIR "/deploy/scenarios/drive.pbtxt";

// The master's record nearest to session time t.
const recording::SideRecord& at(const recording::Contents& c, Side side, double t) {
  const auto& st = c.steps;
  const long k = std::lround((t - st.front().t) / 0.001);
  return st[static_cast<std::size_t>(std::clamp<long>(k, 0, static_cast<long>(st.size()) - 1))]
      .of(side);
}

TEST(ConsolePad, TheStickMovesTheMasterAndThePadRumblesWithTheCouplingTorque) {
  VirtualPad pad;
  ASSERT_TRUE(pad.ok()) << pad.error();
  gamepad::Gamepad gp(pad.device_index());

  const fs::path dir = fresh_dir("system", "console_pad");
  const int domain = system_domain(1);
  const fs::path net = dir / "short.pbtxt";
  std::ofstream(net) << "network { channel: PACKET forward { constant { delay_s: 0.02 } } "
                        "backward { constant { delay_s: 0.02 } } }\n";
  const std::string extra = "--duration 10 --network " + net.string() + " --no-realtime -q";
  Process slave(side_args(TELEOP_SLAVE_BIN, kDrive, domain, dir / "slave", extra),
                dir / "slave.log");
  Process master(side_args(TELEOP_MASTER_BIN, kDrive, domain, dir / "master", extra),
                 dir / "master.log");

  console::MasterFeed feed;
  transport::ObserverOptions oo;
  oo.domain = domain;
  oo.peers = {"127.0.0.1"};
  oo.interfaces = {"127.0.0.1"};
  transport::Observer observer(oo, feed);
  transport::ConsoleOptions co;
  co.domain = domain;
  co.peers = {"127.0.0.1"};
  co.interfaces = {"127.0.0.1"};
  transport::ConsoleWriter writer(co);

  // The operator's hand, by session time: engage at 1 s, the left stick half right from 1.5 s to
  // 3.5 s (joint 1), let go, the emergency stop at 6 s; the script ends at 8 s.
  console::PadDriver driver;
  struct Seen {
    double expected = -1.0;  // the amplitude this tick's rumble asks for (from the same view)
    int rumble_checks = 0, rumble_mismatches = 0;
    double max_amp = 0.0;
  } seen;
  int engage_ticks = 0, stop_ticks = 0;
  const double fs_nm = 5.0;
  const console::Source source = [&](double t, const console::MasterView& mv, double dt) {
    // The previous tick's rumble, as the virtual device received it.
    if (seen.expected >= 0.0) {
      const double got = pad.last_rumble().low / 65535.0;
      ++seen.rumble_checks;
      if (std::abs(got - seen.expected) > 1.0 / 65535.0 + 1e-9) ++seen.rumble_mismatches;
      seen.max_amp = std::max(seen.max_amp, got);
    }
    if (std::isfinite(t)) {
      pad.press(SDL_CONTROLLER_BUTTON_A, t >= 1.0 && engage_ticks++ == 0);
      pad.press(SDL_CONTROLLER_BUTTON_B, t >= 6.0 && stop_ticks++ == 0);
      pad.set_axis(SDL_CONTROLLER_AXIS_LEFTX, t >= 1.5 && t < 3.5 ? 16384 : 0);
    }
    seen.expected = mv.have_state
                        ? gamepad::rumble_amplitude(console::norm(mv.tau_ext, mv.dof), fs_nm)
                        : 0.0;
    return driver.update(gp.poll(), mv, dt);
  };
  console::LoopOptions lo;
  lo.rumble_full_scale_nm = fs_nm;
  std::atomic<bool> stop{false};
  const console::LoopResult r = console::run(writer, feed, source, lo, stop, &gp, [&] {
    const console::MasterView v = feed.snapshot();
    return v.start_unix_ns > 0 && realtime_now_ns() - v.start_unix_ns > 8'000'000'000LL;
  });
  ASSERT_EQ(master.wait(std::chrono::seconds(60)), 0) << master.output();
  ASSERT_EQ(slave.wait(std::chrono::seconds(20)), 0) << slave.output();

  const recording::Contents m = recording::read((dir / "master/recording.mcap").string());
  const recording::Contents s = recording::read((dir / "slave/recording.mcap").string());
  // Stick: (16384 / 32767 - 0.1) / 0.9 of 1 rad/s for 2 s on joint 1's reference.
  const double expect = (16384.0 / 32767.0 - 0.1) / 0.9 * 2.0;
  const double d_in = at(m, Side::kMaster, 3.6).op_in[0] - at(m, Side::kMaster, 1.4).op_in[0];
  const double d_ref = at(m, Side::kMaster, 3.6).q_ref[0] - at(m, Side::kMaster, 1.4).q_ref[0];
  const double d_qm = at(m, Side::kMaster, 5.5).q[0] - at(m, Side::kMaster, 1.4).q[0];
  const double d_qs = at(s, Side::kSlave, 5.5).q[0] - at(s, Side::kSlave, 1.4).q[0];
  const double d_in2 = at(m, Side::kMaster, 3.6).op_in[1] - at(m, Side::kMaster, 1.4).op_in[1];
  const double err_end = at(m, Side::kMaster, 5.5).q_ref[0] - at(m, Side::kMaster, 5.5).q[0];
  std::printf("stick: joint 1 reference moved %.3f rad (expected %.3f), joint 2's %.4f; master "
              "moved %.3f, slave %.3f; master's error to the reference at 5.5 s %.4f rad\n",
              d_in, expect, d_in2, d_qm, d_qs, err_end);
  std::printf("rumble: %d ticks checked, %d mismatches, max amplitude %.3f, %llu non-zero calls\n",
              seen.rumble_checks, seen.rumble_mismatches, seen.max_amp,
              static_cast<unsigned long long>(r.rumbles));
  EXPECT_NEAR(d_in, expect, 0.05);
  EXPECT_NEAR(d_ref, d_in, 0.05);
  EXPECT_NEAR(d_in2, 0.0, 1e-9);
  // The master followed its reference (at rest again 2 s after the stick, within 0.1 rad of it),
  // the slave the master; both moved by about the stick's travel (the master also makes up what
  // it had sagged from its reference before the stick moved).
  const double err_slave = at(s, Side::kSlave, 5.5).q[0] - at(m, Side::kMaster, 5.5).q[0];
  std::printf("at 5.5 s: master to its reference %.4f rad, slave to the master %.4f rad\n",
              err_end, err_slave);
  EXPECT_NEAR(err_end, 0.0, 0.1);
  EXPECT_NEAR(err_slave, 0.0, 0.1);
  EXPECT_GT(d_qm, 0.7 * expect);
  EXPECT_GT(d_qs, 0.7 * expect);
  // The rumble: every tick's call carried the amplitude of the master's |F_h| it had seen, and
  // the coupling did push (the arm was moved).
  EXPECT_GT(seen.rumble_checks, 500);
  // A loop stalled past the rumble's 100 ms finds it run out (SDL stops it with 0): allow those.
  EXPECT_LE(seen.rumble_mismatches, seen.rumble_checks / 100);
  EXPECT_GT(seen.max_amp, 0.05);
  // B: the emergency stop reached the master (latched, holding).
  EXPECT_EQ(at(m, Side::kMaster, 6.5).mode, 1.0);
  EXPECT_EQ(at(s, Side::kSlave, 6.5).mode, 1.0);
}

}  // namespace
