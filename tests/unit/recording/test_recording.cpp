// Recording round trip of every field of the table, a side's own file, format 1 files, and a
// truncated tail read back up to the last whole record.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <vector>

#include "foxglove/FrameTransforms.pb.h"
#include "teleop/channels/channels.hpp"
#include "teleop/channels/channels.pb.h"
#include "teleop/mcap/mcap.hpp"
#include "teleop/recording/recording.hpp"

namespace teleop::recording {
namespace {

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          (name + "-" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "-" +
           std::to_string(reinterpret_cast<std::uintptr_t>(&name))))
      .string();
}

HeaderInfo header() {
  HeaderInfo h;
  h.producer = "test";
  h.scenario_text = "dof: 2";
  h.controller = "aftc";
  h.dof = 2;
  h.step_s = 0.001;
  h.seed = 42;
  return h;
}

// A value per field, side and joint that no other one has.
double probe(std::size_t field, Side side, int j) {
  return 1000.0 * static_cast<double>(field) + 100.0 * static_cast<int>(side) + j + 0.25;
}

StepRecord probe_record(double t) {
  StepRecord s;
  s.t = t;
  for (const Side side : kSides)
    for (std::size_t i = 0; i < std::size(kFields); ++i)
      for (int j = 0; j < width(kFields[i], 2); ++j)
        value(s.of(side), kFields[i], j) = probe(i, side, j) + t;
  return s;
}

// Both files round-trip every field: recording.mcap (Writer, format 3) and the older
// recording.pb (LegacyWriter, format 2), which read() tells apart by the magic.
template <class W>
void every_field_round_trips(int format) {
  const std::string path = temp_path("rec-roundtrip");
  {
    W w(path, header());
    for (int k = 0; k < 100; ++k) w.write(probe_record(k * 0.001));
  }
  const Contents c = read(path);
  EXPECT_TRUE(c.complete) << c.status;
  EXPECT_FALSE(c.truncated);
  EXPECT_EQ(c.header.seed, 42u);
  EXPECT_EQ(c.header.dof, 2);
  EXPECT_EQ(c.header.format_version, format);
  EXPECT_EQ(c.header.scenario_text, "dof: 2");
  ASSERT_EQ(c.steps.size(), 100u);
  for (const int k : {0, 57, 99}) {
    const StepRecord want = probe_record(k * 0.001);
    EXPECT_EQ(c.steps[k].t, want.t);
    for (const Side side : kSides) {
      ASSERT_TRUE(c.steps[k].has(side));
      for (std::size_t i = 0; i < std::size(kFields); ++i)
        for (int j = 0; j < width(kFields[i], 2); ++j)
          EXPECT_EQ(value(c.steps[k].of(side), kFields[i], j), value(want.of(side), kFields[i], j))
              << column_name(kFields[i], side, j) << " at step " << k;
    }
  }
  std::filesystem::remove(path);
}

TEST(Recording, EveryFieldOfTheTableRoundTrips) { every_field_round_trips<Writer>(3); }
TEST(Recording, EveryFieldOfTheTableRoundTripsInTheOldFormat) {
  every_field_round_trips<LegacyWriter>(2);
}

TEST(Recording, ASidesOwnFileHoldsThatSideOnly) {
  const std::string path = temp_path("rec-side");
  HeaderInfo h = header();
  h.producer = "teleop-slave";
  h.has_master = false;
  {
    Writer w(path, h);
    w.write(probe_record(0.0));
  }
  const Contents c = read(path);
  ASSERT_EQ(c.steps.size(), 1u);
  EXPECT_FALSE(c.header.has_master);
  EXPECT_FALSE(c.steps[0].has(Side::kMaster));
  EXPECT_TRUE(c.steps[0].has(Side::kSlave));
  EXPECT_TRUE(std::isnan(c.steps[0].of(Side::kMaster).q[0]));
  std::size_t age = 0;
  while (std::string(kFields[age].name) != "age") ++age;
  EXPECT_EQ(c.steps[0].of(Side::kSlave).age, probe(age, Side::kSlave, 0));
  std::filesystem::remove(path);
}

// The scenario as resolved at the run's start (its name and windows) round-trips; a header
// written without it reads as such, so that the report knows to fall back.
TEST(Recording, TheScenarioSummaryRoundTripsAndItsAbsenceIsKnown) {
  const std::string path = temp_path("rec-summary");
  HeaderInfo h = header();
  h.has_scenario_summary = true;
  h.scenario_name = "case3_environment_contact";
  h.scenario_windows = {{2.0, 8.0, "contact (passive)"}, {40.0, 48.0, "contact (non-passive)"}};
  {
    Writer w(path, h);
    w.write(probe_record(0.0));
  }
  Contents c = read(path);
  EXPECT_TRUE(c.header.has_scenario_summary);
  EXPECT_EQ(c.header.scenario_name, "case3_environment_contact");
  ASSERT_EQ(c.header.scenario_windows.size(), 2u);
  EXPECT_EQ(c.header.scenario_windows[1].t_start_s, 40.0);
  EXPECT_EQ(c.header.scenario_windows[1].t_end_s, 48.0);
  EXPECT_EQ(c.header.scenario_windows[1].kind, "contact (non-passive)");

  // A scenario with no windows still has its (empty) summary.
  h.scenario_windows.clear();
  { Writer w(path, h); }
  c = read(path);
  EXPECT_TRUE(c.header.has_scenario_summary);
  EXPECT_TRUE(c.header.scenario_windows.empty());

  // Written without one (as before the header carried it): none.
  { Writer w(path, header()); }
  c = read(path);
  EXPECT_FALSE(c.header.has_scenario_summary);
  EXPECT_TRUE(c.header.scenario_name.empty());
  std::filesystem::remove(path);
}

// A recording made before the field table (format 1, old field names: qm, fh, dtm, ...) reads
// into the same records; its values are those of the trajectory.csv written with it.
TEST(Recording, Format1RecordingsStillRead) {
  const std::string dir = TELEOP_SOURCE_DIR "/tests/data/format1/";
  const Contents c = read(dir + "recording.pb");
  EXPECT_EQ(c.header.format_version, 1);
  EXPECT_FALSE(c.header.has_scenario_summary);
  EXPECT_TRUE(c.complete);
  ASSERT_EQ(c.steps.size(), 50u);
  std::ifstream csv(dir + "trajectory.csv");
  std::string line;
  std::getline(csv, line);
  std::vector<std::string> names;
  for (std::stringstream hs(line); std::getline(hs, line, ',');) names.push_back(line);
  auto col = [&](const std::string& n) {
    return static_cast<std::size_t>(std::find(names.begin(), names.end(), n) - names.begin());
  };
  int rows = 0;
  for (std::size_t k = 0; std::getline(csv, line); k += 10, ++rows) {
    std::vector<double> v;
    for (std::stringstream rs(line); std::getline(rs, line, ',');) v.push_back(std::stod(line));
    const StepRecord& r = c.steps[k];
    const SideRecord& m = r.of(Side::kMaster);
    const SideRecord& s = r.of(Side::kSlave);
    EXPECT_NEAR(r.t, v[col("t")], 1e-9);
    EXPECT_NEAR(m.q[1], v[col("qm_2")], 1e-8 * (1 + std::abs(m.q[1])));
    EXPECT_NEAR(s.e[0], v[col("es_1")], 1e-8 * (1 + std::abs(s.e[0])));
    EXPECT_NEAR(m.tau[0], v[col("Fm_1")], 1e-8 * (1 + std::abs(m.tau[0])));
    EXPECT_NEAR(s.tau_ext[1], v[col("Fe_2")], 1e-8 * (1 + std::abs(s.tau_ext[1])));
    EXPECT_NEAR(s.age, v[col("dTm")], 1e-9);
    EXPECT_NEAR(m.delay, v[col("dTs_transport")], 1e-9);
    EXPECT_EQ(m.mode, v[col("mode_m")]);
    EXPECT_TRUE(std::isnan(m.delay_est));  // teleop-sim had none
  }
  EXPECT_EQ(rows, 5);
}

// recording.mcap cut inside a chunk (the writer killed): the chunks before it read, and the
// reader says what it recovered.
TEST(Recording, TruncatedMcapReadsItsCompleteChunks) {
  const std::string path = temp_path("rec-trunc-mcap");
  std::uint64_t cut = 0;
  {
    Writer w(path, header());
    for (int k = 0; k < 50; ++k) {
      w.write(probe_record(k * 0.001));
      if (k % 10 == 9) w.flush();                  // as the recorder does: a chunk per flush
      if (k == 39) cut = w.bytes_written() + 100;  // into the chunk of steps 40..49
    }
  }
  std::filesystem::resize_file(path, cut);
  const Contents c = read(path);
  EXPECT_FALSE(c.complete);
  EXPECT_TRUE(c.truncated);
  ASSERT_EQ(c.steps.size(), 40u) << c.status;
  EXPECT_NE(c.status.find("recovered"), std::string::npos) << c.status;
  EXPECT_NE(c.status.find("40 steps"), std::string::npos) << c.status;
  for (size_t k = 0; k < c.steps.size(); ++k) {
    const double t = static_cast<double>(k) * 0.001;
    EXPECT_EQ(c.steps[k].t, t);
    EXPECT_EQ(c.steps[k].of(Side::kSlave).q[1], probe_record(t).of(Side::kSlave).q[1]);
  }
  // Cut before the first step's chunk: the header alone (flushed when the file was created).
  std::filesystem::resize_file(path, 2000);
  const Contents h = read(path);
  EXPECT_TRUE(h.truncated);
  EXPECT_EQ(h.header.dof, 2);
  EXPECT_TRUE(h.steps.empty());
  std::filesystem::remove(path);
}

TEST(Recording, TruncatedTailIsReportedAndThePrefixRead) {
  const std::string path = temp_path("rec-trunc");
  {
    LegacyWriter w(path, header());
    StepRecord s;
    for (int k = 0; k < 50; ++k) {
      s.t = k;
      w.write(s);
    }
  }
  const auto size = std::filesystem::file_size(path);
  std::filesystem::resize_file(path, size - 40);  // cut into the last records (and the footer)
  const Contents c = read(path);
  EXPECT_FALSE(c.complete);
  EXPECT_TRUE(c.truncated);
  ASSERT_GE(c.steps.size(), 45u);
  ASSERT_LT(c.steps.size(), 50u);
  for (size_t k = 0; k < c.steps.size(); ++k) EXPECT_EQ(c.steps[k].t, static_cast<double>(k));
  std::filesystem::remove(path);
}

// The channels besides the step records, read back with the MCAP reader alone: a slave's file
// (its own channels and /link/forward), the state as sent, the frames every 10 ms from q and the
// link lengths, a safety event per change of mode, a link sample per new sample in use.
TEST(Recording, McapChannelsOfASide) {
  const std::string path = temp_path("rec-channels");
  HeaderInfo h = header();
  h.producer = "teleop-slave";
  h.has_master = false;
  h.master_length_m = {0.5, 0.5};
  h.slave_length_m = {0.4, 0.3};
  {
    Writer w(path, h);
    for (int k = 0; k < 100; ++k) {
      StepRecord s = probe_record(k * 0.001);
      SideRecord& r = s.of(Side::kSlave);
      r.q[0] = 0.01 * k;
      r.q[1] = -0.02 * k;
      r.mode = k >= 40 && k < 60 ? 1.0 : k >= 60 && k < 70 ? 2.0 : 0.0;  // hold, resume, normal
      r.remote_seq = k < 5 ? -1.0 : static_cast<double>(k / 3);          // a new sample every 3
      r.age = k < 5 ? NAN : 0.0105;  // no sample yet: no age (nor a link sample)
      r.delay = k < 5 ? NAN : 0.01;
      w.write(s);
    }
  }
  const mcap::Contents m = mcap::Reader::read(path);
  ASSERT_TRUE(m.complete) << m.status;
  std::map<std::string, std::uint16_t> id;
  std::map<std::uint16_t, std::vector<const mcap::Message*>> on;
  for (const mcap::Channel& c : m.channels) {
    id[c.topic] = c.id;
    EXPECT_EQ(c.message_encoding, "protobuf");
  }
  for (const mcap::Message& msg : m.messages) on[msg.channel_id].push_back(&msg);
  const std::set<std::string> topics = {"/session/header", "/slave/step",   "/slave/state",
                                        "/slave/tf",       "/slave/safety", "/link/forward"};
  std::set<std::string> got;
  for (const auto& [t, i] : id) got.insert(t);
  EXPECT_EQ(got, topics);
  EXPECT_EQ(on[id["/slave/step"]].size(), 100u);
  ASSERT_EQ(on[id["/slave/state"]].size(), 100u);
  ASSERT_EQ(on[id["/slave/tf"]].size(), 10u);  // every 10 ms
  ASSERT_EQ(on[id["/slave/safety"]].size(), 3u);
  EXPECT_EQ(on[id["/link/forward"]].size(), 33u);  // seq 1 (k = 5) ... 33

  channels::JointState st;
  ASSERT_TRUE(st.ParseFromString(on[id["/slave/state"]][50]->data));
  EXPECT_EQ(on[id["/slave/state"]][50]->log_time_ns, 50'000'000u);
  EXPECT_EQ(st.seq(), 50u);
  EXPECT_EQ(st.flags(), 1u);  // safe hold
  ASSERT_EQ(st.q_size(), 2);
  EXPECT_DOUBLE_EQ(st.q(1), -1.0);

  foxglove::FrameTransforms tf;
  ASSERT_TRUE(tf.ParseFromString(on[id["/slave/tf"]][3]->data));
  EXPECT_EQ(on[id["/slave/tf"]][3]->log_time_ns, 30'000'000u);
  ASSERT_EQ(tf.transforms_size(), 4);
  EXPECT_EQ(tf.transforms(2).child_frame_id(), "slave/link2");
  EXPECT_NEAR(2 * std::atan2(tf.transforms(2).rotation().z(), tf.transforms(2).rotation().w()),
              -0.6, 1e-12);
  EXPECT_DOUBLE_EQ(tf.transforms(2).translation().x(), 0.4);

  channels::SafetyEvent ev;
  const std::uint32_t modes[3] = {1, 2, 0};
  const double at[3] = {0.040, 0.060, 0.070};
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(ev.ParseFromString(on[id["/slave/safety"]][i]->data));
    EXPECT_EQ(ev.mode(), modes[i]);
    EXPECT_DOUBLE_EQ(ev.t(), at[i]);
    EXPECT_EQ(ev.side(), "slave");
  }
  channels::LinkSample l;
  ASSERT_TRUE(l.ParseFromString(on[id["/link/forward"]][0]->data));
  EXPECT_EQ(l.direction(), "forward");
  EXPECT_EQ(l.seq(), 1u);
  EXPECT_DOUBLE_EQ(l.t(), 0.005);
  EXPECT_NEAR(l.t_send(), 0.005 - 0.0105, 1e-15);
  EXPECT_NEAR(l.t_recv(), l.t_send() + 0.01, 1e-15);
  std::filesystem::remove(path);
}

TEST(Recording, NotARecordingIsAnError) {
  const std::string path = temp_path("rec-bad");
  std::ofstream(path) << "hello";
  EXPECT_THROW(read(path), std::runtime_error);
  EXPECT_THROW(read(path + ".missing"), std::runtime_error);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace teleop::recording
