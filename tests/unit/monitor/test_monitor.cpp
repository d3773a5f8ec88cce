// teleop-monitor's pieces without DDS: the JSON frame against the samples that made it,
// decimation to the display tick, the delays from the echo fields, lost vs superseded samples from
// the receivers' counts, each side's link lengths from its digest, the per-client queue's
// dropping, the page's test hook, and (over a real socket) the backfill a new client gets first;
// the drive panel's pieces: the operator's state and the input latency in the frame, the drive
// message's checks, and (over real sockets) one driver at a time, the others refused, malformed
// messages counted, the driver's release when its socket closes.
#include <gtest/gtest.h>

#include <atomic>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <cmath>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "teleop/core/json.hpp"
#include "teleop/monitor/frame_queue.hpp"
#include "teleop/monitor/server.hpp"
#include "teleop/monitor/view.hpp"

namespace {

using teleop::json::Json;
using teleop::monitor::Frame;
using teleop::monitor::FrameExtras;
using teleop::monitor::FrameQueue;
using teleop::monitor::SessionView;
using teleop::transport::Side;
using teleop::transport::StateSample;

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kUnix0 = 1'700'000'000'000'000'000;  // some CLOCK_REALTIME [ns]
constexpr std::int64_t kMono0 = 5'000'000'000;

// A side's sample at step k (1 ms steps): q = (0.001 k, -0.002 k), sent at k ms, received
// `delay` later; its echo names the other side's step k - 1 as received at k - 1 + echo_delay.
StateSample sample(std::uint64_t k, std::int64_t delay_ns, std::int64_t echo_delay_ns) {
  StateSample s;
  s.seq = k;
  s.dof = 2;
  s.q[0] = 0.001 * static_cast<double>(k);
  s.q[1] = -0.002 * static_cast<double>(k);
  s.t_send_ns = kUnix0 + static_cast<std::int64_t>(k) * kMs;
  s.t_recv_ns = s.t_send_ns + delay_ns;
  s.t_recv_mono_ns = kMono0 + static_cast<std::int64_t>(k) * kMs + delay_ns;
  if (k > 0) {
    s.echo_t_send_ns = kUnix0 + static_cast<std::int64_t>(k - 1) * kMs - echo_delay_ns;
    s.echo_t_recv_ns = s.echo_t_send_ns + echo_delay_ns;
  }
  return s;
}

const std::array<std::uint8_t, 12> kWriter{1};

teleop::transport::SessionDigest digest(const char* side) {
  teleop::transport::SessionDigest d;
  d.side = side;
  d.dof = 2;
  d.controller = "aftc";
  d.scenario_name = "case1_free_motion";
  d.clock_mode = "assume_synchronized";
  d.period_ns = 1'000'000;
  return d;
}

Json frame_at(SessionView& v, std::int64_t mono, FrameExtras ex = {}) {
  return teleop::json::parse_json(v.frame(mono, kUnix0 + mono - kMono0, ex));
}

TEST(MonitorFrame, NoDataBeforeAnySample) {
  SessionView v;
  const Json f = frame_at(v, kMono0);
  EXPECT_EQ(f["type"].str, "frame");
  EXPECT_EQ(f["t_s"].type, Json::Type::kNull);
  EXPECT_EQ(f["session"].type, Json::Type::kNull);
  for (const char* side : {"master", "slave"}) {
    EXPECT_FALSE(f[side]["data"].b) << side;
    EXPECT_EQ(f[side]["q"].type, Json::Type::kNull) << side;
  }
  EXPECT_EQ(f["delay_est_fwd_ms"].type, Json::Type::kNull);
}

TEST(MonitorFrame, CarriesTheNewestSamplesAndTheSession) {
  SessionView v;
  v.on_session(digest("master"));
  v.on_session(digest("slave"));
  // Forward 40 ms (the slave's echo of master samples), backward 25 ms.
  for (std::uint64_t k = 0; k <= 2000; ++k) {
    v.on_state(Side::kMaster, sample(k, 0, 25 * kMs), kWriter);
    v.on_state(Side::kSlave, sample(k, 0, 40 * kMs), kWriter);
  }
  const Json f = frame_at(v, kMono0 + 2000 * kMs + 10 * kMs);
  EXPECT_NEAR(f["t_s"].num(), 2.0, 1e-9);
  EXPECT_EQ(f["session"]["scenario"].str, "case1_free_motion");
  EXPECT_EQ(f["session"]["controller"].str, "aftc");
  EXPECT_EQ(f["session"]["clock_mode"].str, "assume_synchronized");
  EXPECT_EQ(f["master"]["seq"].num(), 2000);
  EXPECT_EQ(f["master"]["mode"].str, "plain");
  EXPECT_TRUE(f["slave"]["data"].b);
  const std::vector<double> qs = f["slave"]["q"].numbers();
  ASSERT_EQ(qs.size(), 2u);
  EXPECT_NEAR(qs[0], 2.0, 1e-9);
  EXPECT_NEAR(qs[1], -4.0, 1e-9);
  EXPECT_NEAR(f["slave"]["age_ms"].num(), 10.0, 1e-6);
  EXPECT_NEAR(f["delay_est_fwd_ms"].num(), 40.0, 1e-6);
  EXPECT_NEAR(f["delay_est_bwd_ms"].num(), 25.0, 1e-6);
  EXPECT_NEAR(f["e_rad"][0].num(), 0.0, 1e-12);
  EXPECT_NEAR(f["settle_tol_rad"].num(), 0.02, 1e-12);
}

TEST(MonitorFrame, EstimateModeTakesTheClockOffsetOut) {
  // True time: the master's clock; the slave's runs theta = 300 ms ahead. Delays: 40 ms
  // forward, 25 ms backward; each side echoes the newest sample it has received.
  const std::int64_t theta = 300 * kMs, fwd = 40 * kMs, bwd = 25 * kMs;
  SessionView v;
  auto d = digest("master");
  d.clock_mode = "estimate";
  v.on_session(d);
  for (std::int64_t k = 100; k <= 1100; ++k) {
    StateSample m = sample(static_cast<std::uint64_t>(k), 0, 0);
    StateSample s = sample(static_cast<std::uint64_t>(k), 0, 0);
    s.t_send_ns = kUnix0 + k * kMs + theta;
    s.t_recv_ns = s.t_send_ns;
    s.echo_t_send_ns = kUnix0 + k * kMs - fwd;          // master clock
    s.echo_t_recv_ns = kUnix0 + k * kMs + theta;        // slave clock
    m.echo_t_send_ns = kUnix0 + k * kMs - bwd + theta;  // the slave sample of step k - 25
    m.echo_t_recv_ns = kUnix0 + k * kMs;
    v.on_state(Side::kSlave, s, kWriter);
    v.on_state(Side::kMaster, m, kWriter);
  }
  const Json f = frame_at(v, kMono0 + 1100 * kMs);
  EXPECT_EQ(f["clock"]["mode"].str, "estimate");
  ASSERT_TRUE(f["clock"]["valid"].b);
  // NTP: the offset is off by half the asymmetry, (40 - 25) / 2 ms; the round trip is exact.
  EXPECT_NEAR(f["clock"]["offset_ms"].num(), 300.0 + 7.5, 1e-6);
  EXPECT_NEAR(f["delay_est_fwd_ms"].num(), 32.5, 1e-6);
  EXPECT_NEAR(f["delay_est_bwd_ms"].num(), 32.5, 1e-6);
  EXPECT_NEAR(f["clock"]["bound_ms"].num(), 32.5, 1e-6);
}

TEST(MonitorFrame, AssumeSynchronizedShowsTheRawDelays) {
  const std::int64_t theta = 300 * kMs;
  SessionView v;
  v.on_session(digest("master"));
  StateSample s = sample(10, 0, 0);
  s.echo_t_send_ns = kUnix0;
  s.echo_t_recv_ns = kUnix0 + 40 * kMs + theta;
  v.on_state(Side::kSlave, s, kWriter);
  // No master yet.
  EXPECT_EQ(frame_at(v, s.t_recv_mono_ns)["delay_est_fwd_ms"].type, Json::Type::kNull);
  v.on_state(Side::kMaster, sample(10, 0, 0), kWriter);
  const Json f = frame_at(v, s.t_recv_mono_ns);
  // The offset is in it, as the sides see it.
  EXPECT_NEAR(f["delay_est_fwd_ms"].num(), 340.0, 1e-6);
  // Nobody estimates an offset in this mode: none is shown (the echoes' one would be half the
  // links' asymmetry, read as a clock fault).
  EXPECT_EQ(f["clock"]["mode"].str, "assume_synchronized");
  EXPECT_EQ(f["clock"]["offset_ms"].type, Json::Type::kNull);
  EXPECT_EQ(f["clock"]["bound_ms"].type, Json::Type::kNull);
}

TEST(MonitorFrame, EachSidesLinkLengthsFromItsDigest) {
  SessionView v;
  // Before any digest: not known (the page then draws equal links).
  v.on_state(Side::kMaster, sample(1, 0, 0), kWriter);
  EXPECT_EQ(frame_at(v, kMono0 + kMs)["master"]["link_length_m"].type, Json::Type::kNull);
  auto m = digest("master");
  m.link_length_m[0] = 1.0;
  m.link_length_m[1] = 2.0;
  m.link_length_m[2] = 9.0;  // beyond its dof: not shown
  auto s = digest("slave");
  s.dof = 3;
  s.link_length_m[0] = 1.0;
  s.link_length_m[1] = 1.0;
  s.link_length_m[2] = 0.5;
  v.on_session(m);
  v.on_session(s);
  const Json f = frame_at(v, kMono0 + kMs);
  EXPECT_EQ(f["master"]["link_length_m"].numbers(), (std::vector<double>{1.0, 2.0}));
  EXPECT_EQ(f["slave"]["link_length_m"].numbers(), (std::vector<double>{1.0, 1.0, 0.5}));
  // A digest from an older side carries none.
  v.on_session(digest("master"));
  EXPECT_EQ(frame_at(v, kMono0 + kMs)["master"]["link_length_m"].type, Json::Type::kNull);
}

TEST(MonitorFrame, SafetyModesAndSilence) {
  SessionView v;
  StateSample m = sample(10, 0, kMs);
  m.flags = teleop::transport::kFlagSafeHold;
  v.on_state(Side::kMaster, m, kWriter);
  StateSample s = sample(10, 0, kMs);
  s.flags = teleop::transport::kFlagResuming;
  v.on_state(Side::kSlave, s, kWriter);
  Json f = frame_at(v, m.t_recv_mono_ns + 100 * kMs);
  EXPECT_EQ(f["master"]["mode"].str, "hold");
  EXPECT_EQ(f["slave"]["mode"].str, "resuming");
  EXPECT_TRUE(f["master"]["data"].b);
  // Past the silence (0.5 s): no data, the last values kept for the drawing.
  f = frame_at(v, m.t_recv_mono_ns + 600 * kMs);
  EXPECT_FALSE(f["master"]["data"].b);
  EXPECT_FALSE(f["slave"]["data"].b);
  EXPECT_EQ(f["master"]["seq"].num(), 10);
  EXPECT_EQ(f["delay_est_fwd_ms"].type, Json::Type::kNull);
  EXPECT_EQ(teleop::monitor::mode_name(teleop::transport::kFlagShuttingDown),
            std::string("stopping"));
}

TEST(MonitorFrame, RejectsImplausibleSamples) {
  SessionView v;
  StateSample bad = sample(5, 0, kMs);
  bad.q[1] = NAN;
  v.on_state(Side::kMaster, bad, kWriter);
  StateSample wide = sample(5, 0, kMs);
  wide.dof = 9;
  v.on_state(Side::kMaster, wide, kWriter);
  EXPECT_EQ(v.rejected(), 2u);
  EXPECT_FALSE(frame_at(v, kMono0 + 6 * kMs)["master"]["data"].b);
}

TEST(MonitorFrame, ScenarioTextIsEscaped) {
  SessionView v;
  auto d = digest("slave");
  d.scenario_name = "a\"b\\c\x01";
  v.on_session(d);
  const Json f = frame_at(v, kMono0);
  EXPECT_EQ(f["session"]["scenario"].str, "a\"b\\c");
}

// 1 kHz samples, frames at 50 Hz: each frame carries the newest sample; rates, lost and
// superseded shares from the window.
TEST(MonitorDecimation, OneFramePerTickWithTheNewestSample) {
  SessionView v;
  int frames = 0;
  std::uint64_t last_seq = 0;
  for (std::uint64_t k = 0; k < 3000; ++k) {
    // Of the master's samples the slave's link drops one in ten and its reader accepts two in
    // five (the rest arrived after newer ones): forward lost 0.1, superseded 0.5. The master
    // accepts every slave sample.
    StateSample m = sample(k, 0, kMs), s = sample(k, 0, kMs);
    s.in_dropped = k / 10;
    s.in_accepted = k * 2 / 5;
    m.in_accepted = k;
    v.on_state(Side::kMaster, m, kWriter);
    v.on_state(Side::kSlave, s, kWriter);
    if (k % 20 == 19) {
      const Json f = frame_at(v, kMono0 + static_cast<std::int64_t>(k) * kMs);
      ++frames;
      EXPECT_EQ(f["slave"]["seq"].num(), static_cast<double>(k));
      EXPECT_GT(f["slave"]["seq"].num(), static_cast<double>(last_seq));
      last_seq = k;
      EXPECT_EQ(f["n"].num(), frames);
      if (k > 1100) {
        EXPECT_NEAR(f["master"]["rate_hz"].num(), 1000.0, 1.0);
        EXPECT_NEAR(f["fwd"]["loss"].num(), 0.1, 0.01);
        EXPECT_NEAR(f["fwd"]["superseded"].num(), 0.5, 0.01);
        EXPECT_NEAR(f["bwd"]["loss"].num(), 0.0, 0.01);
        EXPECT_NEAR(f["bwd"]["superseded"].num(), 0.0, 0.01);
        EXPECT_NEAR(f["fwd"]["rate_hz"].num(), 400.0, 1.0);
        EXPECT_NEAR(f["fwd"]["sent_hz"].num(), 1000.0, 1.0);
      }
    }
  }
  EXPECT_EQ(frames, 150);
}

// Lost and superseded are unknown, not 100 %, where the receiver's counts say nothing: it sends
// none (an older side), or it restarted within the window (its counts began again).
TEST(MonitorFrame, LostAndSupersededUnknownWithoutTheReceiversCounts) {
  SessionView v;
  const auto run = [&](std::uint64_t from, std::uint64_t to, bool counts, std::uint64_t base) {
    Json f;
    for (std::uint64_t k = from; k < to; ++k) {
      StateSample m = sample(k, 0, kMs), s = sample(k, 0, kMs);
      if (counts) s.in_accepted = k - base;
      v.on_state(Side::kMaster, m, kWriter);
      v.on_state(Side::kSlave, s, kWriter);
      if (k % 20 == 19) f = frame_at(v, kMono0 + static_cast<std::int64_t>(k) * kMs);
    }
    return f;
  };
  Json f = run(0, 1500, false, 0);
  EXPECT_EQ(f["fwd"]["loss"].type, Json::Type::kNull);
  EXPECT_EQ(f["fwd"]["superseded"].type, Json::Type::kNull);
  EXPECT_NEAR(f["fwd"]["sent_hz"].num(), 1000.0, 1.0);
  f = run(1500, 3000, true, 0);
  EXPECT_NEAR(f["fwd"]["loss"].num(), 0.0, 1e-9);
  EXPECT_NEAR(f["fwd"]["superseded"].num(), 0.0, 0.01);
  // The slave restarts: its counts start from 0 again.
  f = run(3000, 3500, true, 3000);
  EXPECT_EQ(f["fwd"]["superseded"].type, Json::Type::kNull);
  f = run(3500, 5000, true, 3000);
  EXPECT_NEAR(f["fwd"]["superseded"].num(), 0.0, 0.01);
}

TEST(MonitorFrame, ExtrasAreShown) {
  SessionView v;
  FrameExtras ex;
  ex.clients = 5;
  ex.dropped = 42;
  ex.foxglove_clients = 2;
  ex.foxglove_dropped = 7;
  ex.health[0].writers = 1;
  ex.health[1].liveliness_lost = 3;
  const Json f = frame_at(v, kMono0, ex);
  EXPECT_EQ(f["monitor"]["clients"].num(), 5);
  EXPECT_EQ(f["monitor"]["dropped"].num(), 42);
  EXPECT_EQ(f["monitor"]["foxglove_clients"].num(), 2);
  EXPECT_EQ(f["monitor"]["foxglove_dropped"].num(), 7);
  EXPECT_EQ(f["master"]["writers"].num(), 1);
  EXPECT_EQ(f["slave"]["liveliness_lost"].num(), 3);
}

Frame frame(int k) { return std::make_shared<const std::string>(std::to_string(k)); }

TEST(FrameQueue, DropsTheOldestWhenFull) {
  FrameQueue q(3);
  for (int k = 0; k < 3; ++k) EXPECT_TRUE(q.push(frame(k)));
  EXPECT_FALSE(q.push(frame(3)));
  EXPECT_FALSE(q.push(frame(4)));
  EXPECT_EQ(q.size(), 3u);
  EXPECT_EQ(q.dropped(), 2u);
  // The newest survive, in order.
  EXPECT_EQ(*q.pop(), "2");
  EXPECT_EQ(*q.pop(), "3");
  EXPECT_EQ(*q.pop(), "4");
  EXPECT_EQ(q.pop(), nullptr);
}

TEST(FrameQueue, AtLeastOneSlot) {
  FrameQueue q(0);
  EXPECT_EQ(q.capacity(), 1u);
  q.push(frame(1));
  q.push(frame(2));
  EXPECT_EQ(*q.pop(), "2");
  EXPECT_EQ(q.dropped(), 1u);
}

// A real server on a loopback socket: a client that connects after the ring has filled gets the
// last backfill_s of frames first, oldest first and without a gap, in one "backfill" message,
// then the live frames from the next one on; the ring stays at rate x backfill_s frames.
TEST(MonitorServer, ANewClientGetsTheWindowFirst) {
  namespace net = boost::asio;
  namespace websocket = boost::beast::websocket;
  SessionView v;
  teleop::monitor::ServerOptions o;
  o.listen_port = 0;
  o.rate_hz = 100;
  o.backfill_s = 0.5;  // 50 frames
  o.handle_signals = false;
  teleop::monitor::Server server(o, v, nullptr);
  std::thread net_thread([&] { server.run(); });
  // 1.5 s of frames: three times the window.
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  Json backfill, next;
  try {
    net::io_context ioc;
    websocket::stream<net::ip::tcp::socket> ws(ioc);
    ws.next_layer().connect({net::ip::make_address("127.0.0.1"), server.port()});
    ws.handshake("127.0.0.1", "/ws");
    boost::beast::flat_buffer buf;
    ws.read(buf);
    backfill = teleop::json::parse_json(boost::beast::buffers_to_string(buf.data()));
    buf.consume(buf.size());
    ws.read(buf);
    next = teleop::json::parse_json(boost::beast::buffers_to_string(buf.data()));
    ws.next_layer().close();
  } catch (const std::exception& e) {
    ADD_FAILURE() << e.what();
  }
  server.stop();
  net_thread.join();
  ASSERT_EQ(backfill["type"].str, "backfill");
  const auto& fs = backfill["frames"].array;
  ASSERT_EQ(fs.size(), 50u);
  EXPECT_GT(fs.front()["n"].num(), 1.0);  // not the first frames: the ring wrapped
  for (std::size_t k = 1; k < fs.size(); ++k) {
    EXPECT_EQ(fs[k]["type"].str, "frame");
    EXPECT_EQ(fs[k]["n"].num(), fs[k - 1]["n"].num() + 1) << k;
  }
  EXPECT_EQ(next["type"].str, "frame");
  EXPECT_EQ(next["n"].num(), fs.back()["n"].num() + 1);
}

// --- The drive panel -------------------------------------------------------------------------

TEST(MonitorFrame, TauExtAndTheOperatorsState) {
  SessionView v;
  Json f = frame_at(v, kMono0);
  EXPECT_EQ(f["operator"]["state"].type, Json::Type::kNull);
  EXPECT_EQ(f["operator"]["latency_ms"].type, Json::Type::kNull);
  EXPECT_EQ(f["master"]["tau_ext"].type, Json::Type::kNull);
  EXPECT_FALSE(f["drive"]["enabled"].b);
  StateSample m = sample(10, 0, kMs), s = sample(10, 0, kMs);
  m.tau_ext[0] = 1.5;
  m.tau_ext[1] = -0.25;
  s.tau_ext[1] = 7.0;
  m.flags = teleop::transport::kFlagEngaged;
  v.on_state(Side::kMaster, m, kWriter);
  v.on_state(Side::kSlave, s, kWriter);
  f = frame_at(v, m.t_recv_mono_ns);
  EXPECT_EQ(f["master"]["tau_ext"].numbers(), (std::vector<double>{1.5, -0.25}));
  EXPECT_EQ(f["slave"]["tau_ext"].numbers(), (std::vector<double>{0.0, 7.0}));
  EXPECT_EQ(f["operator"]["state"].str, "engaged");
  EXPECT_TRUE(f["operator"]["engaged"].b);
  EXPECT_FALSE(f["operator"]["stopped"].b);
  const auto state_of = [&](std::uint32_t flags) {
    m.flags = flags;
    v.on_state(Side::kMaster, m, kWriter);
    return frame_at(v, m.t_recv_mono_ns)["operator"];
  };
  EXPECT_EQ(state_of(0)["state"].str, "disengaged");
  EXPECT_EQ(state_of(teleop::transport::kFlagInputStale)["state"].str, "input stale");
  const Json op =
      state_of(teleop::transport::kFlagEmergencyStop | teleop::transport::kFlagInputStale);
  EXPECT_EQ(op["state"].str, "STOPPED");  // a latched stop says so first
  EXPECT_TRUE(op["stopped"].b);
  EXPECT_TRUE(op["stale"].b);
}

TEST(MonitorFrame, InputLatencyFromTheMastersEcho) {
  SessionView v;
  // 1 kHz master samples; a new input every 10 ms, taken up by the master and back here 7 ms
  // after it was published (every 5th: 9 ms). The first echo seen is not counted (it may be an
  // input taken long before the monitor started).
  std::int64_t input_t = 0;
  for (std::uint64_t k = 0; k < 500; ++k) {
    StateSample m = sample(k, 0, kMs);
    const std::int64_t slot = static_cast<std::int64_t>(k / 10);
    const std::int64_t lat = (slot % 5 == 4 ? 9 : 7) * kMs;
    if (k % 10 == 0) input_t = m.t_recv_ns - lat;
    m.op_echo_t_send_ns = input_t;
    v.on_state(Side::kMaster, m, kWriter);
  }
  const Json op = frame_at(v, kMono0 + 500 * kMs)["operator"];
  EXPECT_EQ(op["latency_n"].num(), 49);
  EXPECT_NEAR(op["latency_ms"].num(), 9.0, 1e-6);  // slot 49
  EXPECT_NEAR(op["latency_p50_ms"].num(), 7.0, 1e-6);
}

TEST(MonitorDrive, ParsesAndChecksTheMessage) {
  using teleop::monitor::DriveParse;
  using teleop::monitor::parse_drive;
  const auto ok = [](const std::string& t, std::uint32_t dof = 2) {
    return parse_drive(t, dof).kind == DriveParse::Kind::kDrive;
  };
  DriveParse p = parse_drive(R"({"drive":{"q_ref":[0.5,-1.25],"engaged":true,"stop":false}})", 2);
  ASSERT_EQ(p.kind, DriveParse::Kind::kDrive) << p.error;
  EXPECT_EQ(p.input.dof, 2u);
  EXPECT_EQ(p.input.q_ref[0], 0.5);
  EXPECT_EQ(p.input.q_ref[1], -1.25);
  EXPECT_TRUE(p.input.engaged);
  EXPECT_FALSE(p.input.stop);
  p = parse_drive(R"({"drive":{"q_ref":[1,2,3],"stop":true},"extra":1})", 3);
  ASSERT_EQ(p.kind, DriveParse::Kind::kDrive) << p.error;
  EXPECT_FALSE(p.input.engaged);  // absent: not engaged
  EXPECT_TRUE(p.input.stop);
  EXPECT_TRUE(ok(R"({"drive":{"q_ref":[1000,-1000]}})"));
  for (const char* bad : {
           "", "hello", "{", "[]", "null", "{\"drive\":1}", "{\"drive\":{}}",
           R"({"drive":{"q_ref":[1]}})",         // dof 1 for a 2-joint session
           R"({"drive":{"q_ref":[1,2,3]}})",     // dof 3
           R"({"drive":{"q_ref":[nan,0]}})",     // not finite (strtod reads it)
           R"({"drive":{"q_ref":[1e999,0]}})",   // inf
           R"({"drive":{"q_ref":[1000.5,0]}})",  // beyond 1e3 rad
           R"({"drive":{"q_ref":["1",0]}})",     // not a number
           R"({"drive":{"q_ref":[1,0],"engaged":1}})", R"({"drive":{"q_ref":[1,0]}} trailing)",
           R"({"drive":{"q_ref":[[[[[[1]]]]],0]}})",  // nested too deeply
       }) {
    EXPECT_FALSE(ok(bad)) << bad;
  }
  EXPECT_FALSE(ok(std::string(3000, '['))) << "deep nesting";
  EXPECT_FALSE(ok(R"({"drive":{"q_ref":[0,0]}})", 0)) << "no session dof yet";
  EXPECT_FALSE(ok(R"({"drive":{"q_ref":[0,0,0,0,0,0,0,0,0]}})", 9));
}

// A sink that records what the server hands it (on the network thread; read by the test's).
struct RecordingSink final : teleop::monitor::DriveSink {
  void on_input(const teleop::monitor::DriveInput& in) override {
    std::lock_guard<std::mutex> lock(mu);
    inputs.push_back(in);
  }
  void on_release() override { ++releases; }
  std::uint64_t published() const override { return 77; }
  std::size_t count() {
    std::lock_guard<std::mutex> lock(mu);
    return inputs.size();
  }
  teleop::monitor::DriveInput back() {
    std::lock_guard<std::mutex> lock(mu);
    return inputs.back();
  }
  std::mutex mu;
  std::vector<teleop::monitor::DriveInput> inputs;
  std::atomic<int> releases{0};
};

// A /ws client for the drive tests: sends text, reads frames until one passes a test.
struct WsClient {
  boost::asio::io_context ioc;
  boost::beast::websocket::stream<boost::asio::ip::tcp::socket> ws{ioc};
  /// `origin`: the Origin header a browser would send (none: not a browser).
  explicit WsClient(std::uint16_t port, const std::string& origin = "") {
    ws.next_layer().connect({boost::asio::ip::make_address("127.0.0.1"), port});
    if (!origin.empty()) {
      ws.set_option(boost::beast::websocket::stream_base::decorator(
          [origin](boost::beast::websocket::request_type& req) {
            req.set(boost::beast::http::field::origin, origin);
          }));
    }
    ws.handshake("127.0.0.1:" + std::to_string(port), "/ws");
  }
  void send(const std::string& text) {
    ws.text(true);
    ws.write(boost::asio::buffer(text));
  }
  // The first live frame (not the backfill) for which `want` holds, within `max_frames` (the
  // server sends 100 a second, so this is bounded in time too); null Json when none did.
  Json until(const std::function<bool(const Json&)>& want, int max_frames = 300) {
    for (int k = 0; k < max_frames; ++k) {
      boost::beast::flat_buffer buf;
      ws.read(buf);
      const Json f = teleop::json::parse_json(boost::beast::buffers_to_string(buf.data()));
      if (f["type"].str == "frame" && want(f)) return f;
    }
    return Json{};
  }
};

struct DriveServer {
  SessionView v;
  RecordingSink sink;
  std::optional<teleop::monitor::Server> server;
  std::thread net;
  explicit DriveServer(bool with_sink) {
    auto d = digest("master");
    v.on_session(d);
    teleop::monitor::ServerOptions o;
    o.listen_port = 0;
    o.rate_hz = 100;
    o.backfill_s = 0;
    o.handle_signals = false;
    server.emplace(o, v, nullptr, nullptr, with_sink ? &sink : nullptr);
    net = std::thread([this] { server->run(); });
  }
  ~DriveServer() {
    server->stop();
    net.join();
  }
};

const std::string kDriveMsg = R"({"drive":{"q_ref":[0.25,-0.5],"engaged":true,"stop":false}})";

TEST(MonitorServer, WithoutDriveEveryMessageIsIgnoredAndCounted) {
  DriveServer s(false);
  try {
    WsClient c(s.server->port());
    for (int k = 0; k < 3; ++k) c.send(kDriveMsg);
    c.send("not json at all");
    const Json f = c.until([](const Json& fr) { return fr["drive"]["ignored"].num() >= 4; });
    ASSERT_EQ(f.type, Json::Type::kObject) << "never counted";
    EXPECT_FALSE(f["drive"]["enabled"].b);
    EXPECT_FALSE(f["drive"]["driving"].b);
    EXPECT_EQ(f["drive"]["ignored"].num(), 4);
    EXPECT_EQ(f["drive"]["accepted"].num(), 0);
  } catch (const std::exception& e) {
    ADD_FAILURE() << e.what();
  }
  EXPECT_EQ(s.sink.count(), 0u);
}

TEST(MonitorServer, OneDriverAtATimeMalformedCountedReleasedOnClose) {
  DriveServer s(true);
  try {
    WsClient a(s.server->port()), b(s.server->port());
    a.send(kDriveMsg);
    Json fa = a.until([](const Json& fr) { return fr["drive"]["driving"].b; });
    ASSERT_EQ(fa.type, Json::Type::kObject) << "a never became the driver";
    EXPECT_TRUE(fa["drive"]["enabled"].b);
    EXPECT_EQ(fa["drive"]["message"].str, "this page is driving");
    EXPECT_EQ(fa["drive"]["published"].num(), 77);
    ASSERT_EQ(s.sink.count(), 1u);
    EXPECT_EQ(s.sink.back().q_ref[1], -0.5);
    EXPECT_TRUE(s.sink.back().engaged);
    // b is told, and its input refused.
    b.send(R"({"drive":{"q_ref":[1,1],"engaged":true}})");
    Json fb = b.until([](const Json& fr) { return fr["drive"]["refused"].num() >= 1; });
    ASSERT_EQ(fb.type, Json::Type::kObject) << "b's input never refused";
    EXPECT_FALSE(fb["drive"]["driving"].b);
    EXPECT_TRUE(fb["drive"]["others"].b);
    EXPECT_EQ(fb["drive"]["message"].str, "another page is driving");
    EXPECT_EQ(s.sink.count(), 1u);
    // Malformed messages from the driver: counted, not handed on, the server goes on.
    for (const char* bad :
         {"{", R"({"drive":{"q_ref":[1]}})", R"({"drive":{"q_ref":[nan,1]}})",
          R"({"drive":{"q_ref":[5000,1]}})", "[[[[[[[[[[[[[[[[[[[[1]]]]]]]]]]]]]]]]]]]]"}) {
      a.send(bad);
    }
    a.send(R"({"drive":{"q_ref":[0.5,0.5],"stop":true}})");
    fa = a.until([](const Json& fr) { return fr["drive"]["accepted"].num() >= 2; });
    ASSERT_EQ(fa.type, Json::Type::kObject);
    EXPECT_EQ(fa["drive"]["invalid"].num(), 5);
    EXPECT_TRUE(fa["drive"]["driving"].b);
    ASSERT_EQ(s.sink.count(), 2u);
    EXPECT_TRUE(s.sink.back().stop);
    EXPECT_FALSE(s.sink.back().engaged);
    // The driver's page goes: released; b may drive now.
    a.ws.next_layer().close();
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    while (s.sink.releases == 0 && std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    EXPECT_EQ(s.sink.releases, 1);
    fb = b.until([](const Json& fr) { return !fr["drive"]["others"].b; });
    ASSERT_EQ(fb.type, Json::Type::kObject);
    EXPECT_EQ(fb["drive"]["message"].str, "nobody is driving");
    b.send(R"({"drive":{"q_ref":[1,1],"engaged":true}})");
    fb = b.until([](const Json& fr) { return fr["drive"]["driving"].b; });
    ASSERT_EQ(fb.type, Json::Type::kObject) << "b never took over";
    EXPECT_EQ(s.sink.count(), 3u);
    EXPECT_EQ(s.sink.back().q_ref[0], 1.0);
  } catch (const std::exception& e) {
    ADD_FAILURE() << e.what();
  }
}

// Only the monitor's own page may drive: another site open in the operator's browser can open
// the WebSocket too (browsers allow it), but its Origin is its own.
TEST(MonitorServer, APageFromAnotherSiteCannotDrive) {
  DriveServer s(true);
  try {
    const std::uint16_t port = s.server->port();
    WsClient evil(port, "http://evil.example"), own(port, "http://127.0.0.1:" + std::to_string(port));
    evil.send(kDriveMsg);
    Json fe = evil.until([](const Json& fr) { return fr["drive"]["foreign_origin"].num() >= 1; });
    ASSERT_EQ(fe.type, Json::Type::kObject) << "the other site's input was not refused";
    EXPECT_FALSE(fe["drive"]["driving"].b);
    EXPECT_EQ(s.sink.count(), 0u);
    own.send(kDriveMsg);
    ASSERT_EQ(own.until([](const Json& fr) { return fr["drive"]["driving"].b; }).type,
              Json::Type::kObject);
    EXPECT_EQ(s.sink.count(), 1u);
  } catch (const std::exception& e) {
    ADD_FAILURE() << e.what();
  }
}

TEST(MonitorServer, ASilentDriverGivesWay) {
  DriveServer s(true);
  try {
    WsClient a(s.server->port()), b(s.server->port());
    a.send(kDriveMsg);
    ASSERT_EQ(a.until([](const Json& fr) { return fr["drive"]["driving"].b; }).type,
              Json::Type::kObject);
    // a stays connected but sends nothing (its panel closed): after kDriverTakeoverS, b drives.
    const auto t0 = std::chrono::steady_clock::now();
    Json fb;
    while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(5)) {
      b.send(kDriveMsg);
      fb = b.until([](const Json&) { return true; });
      if (fb["drive"]["driving"].b) break;
    }
    EXPECT_TRUE(fb["drive"]["driving"].b);
    EXPECT_GE(std::chrono::steady_clock::now() - t0,
              std::chrono::milliseconds(static_cast<int>(teleop::monitor::kDriverTakeoverS * 900)));
    EXPECT_EQ(s.sink.releases, 0);  // handed over, never let go
  } catch (const std::exception& e) {
    ADD_FAILURE() << e.what();
  }
}

TEST(MonitorPage, HasTheDrivePanelsHooks) {
  const std::string& p = teleop::monitor::page_html();
  for (const char* id : {"id=\"drive\"", "id=\"drive-engage\"", "id=\"drive-stop\"",
                         "id=\"drive-release\"", "id=\"drive-sliders\"", "id=\"drive-state\"",
                         "id=\"drive-latency\"", "window.teleopDrive", "getGamepads"}) {
    EXPECT_NE(p.find(id), std::string::npos) << id;
  }
}

TEST(MonitorPage, IsSelfContainedAndHasTheHook) {
  const std::string& p = teleop::monitor::page_html();
  EXPECT_NE(p.find("<!DOCTYPE html>"), std::string::npos);
  EXPECT_NE(p.find("id=\"teleop-state\""), std::string::npos);
  EXPECT_NE(p.find("/ws"), std::string::npos);
  // Nothing fetched from elsewhere.
  for (const char* ext : {"http://", "https://", "src=\"//", "@import"}) {
    EXPECT_EQ(p.find(ext), std::string::npos) << ext;
  }
}

}  // namespace
