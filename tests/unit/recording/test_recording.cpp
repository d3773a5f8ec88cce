// Recording round trip, and a truncated tail read back up to the last whole record.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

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

TEST(Recording, RoundTrip) {
  const std::string path = temp_path("rec-roundtrip");
  {
    Writer w(path, header());
    StepRecord s;
    s.resize(2);
    for (int k = 0; k < 100; ++k) {
      s.t = k * 0.001;
      s.qm[1] = k;
      s.fe[0] = -k;
      s.dtm = 0.5;
      w.write(s);
    }
  }
  const Contents c = read(path);
  EXPECT_TRUE(c.complete);
  EXPECT_FALSE(c.truncated);
  EXPECT_EQ(c.header.seed, 42u);
  EXPECT_EQ(c.header.dof, 2);
  EXPECT_EQ(c.header.scenario_text, "dof: 2");
  ASSERT_EQ(c.steps.size(), 100u);
  EXPECT_EQ(c.steps[57].qm[1], 57.0);
  EXPECT_EQ(c.steps[57].fe[0], -57.0);
  EXPECT_EQ(c.steps[99].dtm, 0.5);
  std::filesystem::remove(path);
}

TEST(Recording, TruncatedTailIsReportedAndThePrefixRead) {
  const std::string path = temp_path("rec-trunc");
  {
    Writer w(path, header());
    StepRecord s;
    s.resize(2);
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

TEST(Recording, NotARecordingIsAnError) {
  const std::string path = temp_path("rec-bad");
  std::ofstream(path) << "hello";
  EXPECT_THROW(read(path), std::runtime_error);
  EXPECT_THROW(read(path + ".missing"), std::runtime_error);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace teleop::recording
