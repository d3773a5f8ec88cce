// Fuzz-style: thousands of mutated scenario and trace files through the loaders. Each must be
// accepted or rejected with ConfigError (the exit-2 path of every command); nothing else may
// escape, crash or hang. Seeded, so a failure reproduces.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "teleop/config/scenario.hpp"
#include "teleop/netem/link.hpp"

namespace teleop::config {
namespace {

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// One random edit: delete a span, insert a token, duplicate a line, truncate, or replace a
// number with an extreme value.
std::string mutate(std::string s, std::mt19937_64& rng) {
  static const char* kTokens[] = {"{", "}", ":", "[", "]", ",", "-", ".", "e", "\"", "#", "\n",
                                  " ", "nan", "inf", "-inf", "1e308", "-1e308", "0", "-0", "1e-320",
                                  "99999999999999999999", "dof: 3", "master {", "network {",
                                  "trace_file: \"x\"", "loss { bernoulli: 2 }", "regimes {}",
                                  "channel: PACKET", "q0_rad: [", "\xff\xfe"};
  if (s.empty()) return "x";
  std::uniform_int_distribution<std::size_t> pos(0, s.size() - 1);
  switch (rng() % 5) {
    case 0: {
      const std::size_t a = pos(rng);
      s.erase(a, std::min<std::size_t>(1 + rng() % 12, s.size() - a));
      break;
    }
    case 1:
      s.insert(pos(rng), kTokens[rng() % (sizeof kTokens / sizeof kTokens[0])]);
      break;
    case 2: {
      const std::size_t a = s.rfind('\n', pos(rng));
      const std::size_t start = a == std::string::npos ? 0 : a + 1;
      const std::size_t end = s.find('\n', start);
      s.insert(start, s.substr(start, (end == std::string::npos ? s.size() : end) - start) + "\n");
      break;
    }
    case 3:
      s.resize(pos(rng));
      break;
    default: {
      const std::size_t a = s.find_first_of("0123456789", pos(rng));
      if (a == std::string::npos) break;
      const std::size_t b = s.find_first_not_of("0123456789.e-", a);
      static const char* kExtreme[] = {"nan", "inf", "-1", "0", "1e300", "-1e300", "2", "0.9999999"};
      s.replace(a, (b == std::string::npos ? s.size() : b) - a, kExtreme[rng() % 8]);
      break;
    }
  }
  return s;
}

// Whether a problem's path names a field of the schema as a scenario file writes it: the path
// (indices dropped) as nested text, which the parser must not refuse for an unknown field.
// Combinations ("k1*p1") and syntax positions ("line 3:5") are not fields.
bool names_a_schema_field(const std::string& path) {
  if (path.rfind("line ", 0) == 0 || path == "syntax" || path.find('*') != std::string::npos)
    return true;
  std::string plain;
  for (std::size_t i = 0; i < path.size(); ++i) {
    if (path[i] == '[') {
      i = path.find(']', i);
      if (i == std::string::npos) return false;
      continue;
    }
    plain += path[i];
  }
  std::string text, close;
  std::size_t start = 0;
  for (std::size_t dot = plain.find('.'); dot != std::string::npos; dot = plain.find('.', start)) {
    text += plain.substr(start, dot - start) + " { ";
    close += " }";
    start = dot + 1;
  }
  text += plain.substr(start) + ": 1" + close;
  try {
    parse_scenario(text, "path");
  } catch (const ConfigError& e) {
    return std::string(e.what()).find("has no field named") == std::string::npos;
  }
  return true;
}

TEST(FuzzLoaders, MutatedScenariosAreAcceptedOrRejectedCleanly) {
  const std::string dir = TELEOP_SOURCE_DIR "/deploy/scenarios/";
  std::vector<std::string> bases;
  for (const char* f : {"case1_free_motion.pbtxt", "case2_human_operator.pbtxt",
                        "case3_environment_contact.pbtxt", "experiment_3dof.pbtxt"}) {
    bases.push_back(slurp(dir + f));
  }
  // The check itself tells a written path from an internal one.
  ASSERT_TRUE(names_a_schema_field("network.forward.uniform.hi_s"));
  ASSERT_TRUE(names_a_schema_field("master.limits.torque_nm[1]"));
  ASSERT_FALSE(names_a_schema_field("network.forward.delay.uniform_hi_s"));
  ASSERT_FALSE(names_a_schema_field("slave.ftc.K"));
  std::mt19937_64 rng(20261213);
  int accepted = 0, rejected = 0;
  for (int k = 0; k < 4000; ++k) {
    std::string text = bases[static_cast<std::size_t>(k) % bases.size()];
    const int edits = 1 + static_cast<int>(rng() % 4);
    for (int e = 0; e < edits; ++e) text = mutate(text, rng);
    try {
      const Scenario sc = parse_scenario(text, "fuzz");
      ++accepted;
      // What is accepted is usable: the per-joint vectors have the DOF's size.
      ASSERT_EQ(sc.master.q0_rad.size(), static_cast<std::size_t>(sc.dof)) << text;
      ASSERT_EQ(sc.slave.plant.mass_kg.size(), static_cast<std::size_t>(sc.dof)) << text;
    } catch (const ConfigError& e) {
      ++rejected;
      ASSERT_NE(std::string(e.what()).find("fuzz"), std::string::npos) << "error lines name the file";
      // Every problem names the field as the file writes it (not the struct's internal name).
      for (const Problem& p : e.problems())
        ASSERT_TRUE(names_a_schema_field(p.path)) << p.path << "\n" << e.what();
    }
    // Any other exception type fails the test by escaping.
  }
  EXPECT_GT(rejected, 1000);
  EXPECT_GT(accepted, 100);  // many edits land in comments or keep the file valid
  std::printf("scenarios: %d accepted, %d rejected\n", accepted, rejected);
}

TEST(FuzzLoaders, MutatedTracesAreAcceptedOrRejectedCleanly) {
  std::string base = "t_send_s,delay_s\n# a comment\n";
  for (int k = 0; k < 40; ++k) {
    base += std::to_string(0.05 * k) + "," + (k % 7 == 3 ? std::string("drop") : std::to_string(0.1 + 0.01 * k)) + "\n";
  }
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("fuzz_trace_" + std::to_string(::getpid()) + ".csv")).string();
  std::mt19937_64 rng(7);
  int accepted = 0, rejected = 0;
  for (int k = 0; k < 2000; ++k) {
    std::string text = base;
    for (int e = 0; e < 1 + static_cast<int>(rng() % 3); ++e) text = mutate(text, rng);
    std::ofstream(path, std::ios::trunc) << text;
    try {
      const std::vector<netem::TraceRow> rows = netem::load_trace(path);
      ++accepted;
      for (std::size_t i = 0; i < rows.size(); ++i) {
        ASSERT_TRUE(rows[i].drop || (std::isfinite(rows[i].delay_s) && rows[i].delay_s >= 0));
        if (i > 0) {
          ASSERT_GE(rows[i].t_send_s, rows[i - 1].t_send_s);
        }
      }
    } catch (const ConfigError& e) {
      ++rejected;
      ASSERT_NE(std::string(e.what()).find(path), std::string::npos);
    }
  }
  std::filesystem::remove(path);
  EXPECT_GT(rejected, 300);
  EXPECT_GT(accepted, 100);
  std::printf("traces: %d accepted, %d rejected\n", accepted, rejected);
}

}  // namespace
}  // namespace teleop::config
