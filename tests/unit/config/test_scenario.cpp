// Scenario loading: the shipped files load with the values of docs/controller.md#the-cases; every
// kind of bad input is reported with its field path, value and range, all at once.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "teleop/config/scenario.hpp"
#include "teleop/core/math.hpp"

namespace teleop::config {
namespace {

const std::string kDir = TELEOP_SOURCE_DIR "/deploy/scenarios/";

// A minimal valid 2-DOF scenario; tests append or replace lines.
const std::string kBase = R"(
dof: 2
master {
  plant   { mass_kg: [1.2, 1.1] length_m: [1.0, 2.0] }
  nominal { mass_kg: [1.0, 1.0] length_m: [1.0, 2.0] }
  q0_rad: [0.5, 0.5]
  @M@
}
slave {
  plant   { mass_kg: [1.3, 1.2] length_m: [1.0, 2.0] }
  nominal { mass_kg: [1.0, 1.0] length_m: [1.0, 2.0] }
  q0_rad: [0, 0]
  @S@
}
@T@
)";

// kBase with text placed in the master block (@M@), the slave block (@S@) or the top level (@T@);
// `replace` swaps one line of the base instead, for fields that may appear only once.
std::string compose(const std::string& m, const std::string& s, const std::string& t,
                    const std::string& from = "", const std::string& to = "") {
  std::string out = kBase;
  auto put = [&](const std::string& key, const std::string& value) {
    out.replace(out.find(key), key.size(), value);
  };
  put("@M@", m);
  put("@S@", s);
  put("@T@", t);
  if (!from.empty()) out.replace(out.rfind(from), from.size(), to);  // the last occurrence
  return out;
}

std::string error_text(const std::string& text) {
  try {
    parse_scenario(text, "test.pbtxt");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(Scenario, ShippedFilesLoadWithTheSpecValues) {
  const Scenario c1 = load_scenario(kDir + "case1_free_motion.pbtxt");
  EXPECT_EQ(c1.dof, 2);
  EXPECT_DOUBLE_EQ(c1.simulation.duration_s, 30.0);
  EXPECT_NEAR(c1.master.q0_rad[0], kPi / 6, 1e-15);
  EXPECT_DOUBLE_EQ(c1.master.aftc.a1, 0.3);
  EXPECT_DOUBLE_EQ(c1.master.aftc.k1, 1.2);
  EXPECT_DOUBLE_EQ(c1.master.aftc.delta, 0.01);
  EXPECT_DOUBLE_EQ(c1.master.aftc.gamma, 20.0);
  EXPECT_DOUBLE_EQ(c1.slave.ftc.gamma, 1.5);
  EXPECT_EQ(c1.network.forward.link.delay.kind, netem::DelayModelConfig::Kind::kPaperJitter);
  EXPECT_DOUBLE_EQ(c1.network.forward.link.delay.base_s, 0.4);
  EXPECT_DOUBLE_EQ(c1.network.backward.link.delay.omega_rad_s, 3.0);
  EXPECT_DOUBLE_EQ(c1.network.backward.link.delay.noise_variance_s2, 0.02);
  EXPECT_DOUBLE_EQ(c1.network.forward.link.delay.min_s, 0.001);  // defaults to h
  EXPECT_EQ(c1.network.forward.link.seed, 1u);
  EXPECT_EQ(c1.network.backward.link.seed, 2u);

  const Scenario c2 = load_scenario(kDir + "case2_human_operator.pbtxt");
  ASSERT_EQ(c2.op.torque.size(), 1u);
  EXPECT_DOUBLE_EQ(c2.op.torque[0].t_start_s, 15.0);
  EXPECT_NEAR(c2.op.torque[0].torque_nm[0].at(c2.op.torque[0].local_time(17.5)), 4.0, 1e-12);

  const Scenario c3 = load_scenario(kDir + "case3_environment_contact.pbtxt");
  ASSERT_EQ(c3.environment.passive.size(), 1u);
  EXPECT_DOUBLE_EQ(c3.environment.passive[0].stiffness_n_m, 50.0);
  ASSERT_EQ(c3.environment.torque.size(), 1u);
  EXPECT_FALSE(c3.environment.torque[0].window_time);

  const Scenario e3 = load_scenario(kDir + "experiment_3dof.pbtxt");
  EXPECT_EQ(e3.dof, 3);
  EXPECT_EQ(e3.op.impedance.size(), 1u);
  // The 3-DOF master device carries its own weight and the slave's AFTC compensates its own
  // (docs/results.md); the paper's Cases keep neither.
  EXPECT_TRUE(e3.master.device_gravity_compensation);
  EXPECT_TRUE(e3.slave.aftc.gravity_ff);
  for (const Scenario* c : {&c1, &c2, &c3}) {
    EXPECT_FALSE(c->master.device_gravity_compensation);
    EXPECT_FALSE(c->master.aftc.gravity_ff);
    EXPECT_FALSE(c->slave.aftc.gravity_ff);
  }
}

TEST(Scenario, DefaultsFillOmittedGainsAndNetwork) {
  const Scenario s = parse_scenario(compose("", "", ""), "base");
  EXPECT_DOUBLE_EQ(s.master.aftc.c1, 10.0);
  EXPECT_DOUBLE_EQ(s.master.aftc.phi, 0.01);
  EXPECT_EQ(s.master.aftc.cheb_order, 3);
  EXPECT_DOUBLE_EQ(s.slave.ftc.K, 5.0);
  EXPECT_DOUBLE_EQ(s.network.backward.link.delay.base_s, 0.3);  // the paper's backward channel
  EXPECT_DOUBLE_EQ(s.master.plant.gravity_mps2, 9.81);
  EXPECT_EQ(s.master.dq0_rad_s, std::vector<double>({0.0, 0.0}));
  EXPECT_FALSE(s.master.device_gravity_compensation);  // off: the paper's Cases
  EXPECT_FALSE(s.slave.device_gravity_compensation);
  EXPECT_TRUE(parse_scenario(compose("device_gravity_compensation: true", "", ""), "on")
                  .master.device_gravity_compensation);
}

TEST(Scenario, SharedNoiseCopiesTheSeed) {
  const Scenario s =
      parse_scenario(compose("", "", "network { shared_noise: true forward { seed: 7 } }"), "x");
  EXPECT_EQ(s.network.backward.link.delay.seed, 7u);
}

TEST(ScenarioErrors, MissingFile) {
  try {
    load_scenario("/nonexistent/file.pbtxt");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()),
              "/nonexistent/file.pbtxt: cannot open the scenario file (No such file or directory)");
  }
  // A directory opens but does not read: the reason is given too.
  try {
    load_scenario(kDir);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("(Is a directory)"), std::string::npos) << e.what();
  }
}

TEST(ScenarioErrors, ATypoGetsTheNearestFieldOrValue) {
  struct Case {
    std::string t, expect;
  };
  const std::vector<Case> cases = {
      {"network { forward { unifrom { lo_s: 0.1 hi_s: 0.2 } } }",
       "has no field named \"unifrom\"; did you mean \"uniform\"?"},
      {"network { forward { paper_jiter { } } }", "did you mean \"paper_jitter\"?"},
      {"metrics { setle_tol_rad: 0.02 }", "did you mean \"settle_tol_rad\"?"},
      {"simulation { duration: 3 }", "did you mean \"duration_s\"?"},
      {"network { channel: PAKET }", "did you mean \"PACKET\"?"},
      {"network { forward { reorder: FIFOO } }", "did you mean \"FIFO\"?"},
  };
  for (const Case& c : cases) {
    const std::string w = error_text(compose("", "", c.t));
    EXPECT_NE(w.find(c.expect), std::string::npos) << "for " << c.t << "\ngot: " << w;
  }
  // Nothing near: no guess.
  const std::string w = error_text(compose("", "", "simulation { completely_else: 3 }"));
  EXPECT_NE(w.find("has no field named \"completely_else\""), std::string::npos) << w;
  EXPECT_EQ(w.find("did you mean"), std::string::npos) << w;
}

TEST(ScenarioErrors, RangeErrorsNameTheFieldAsWritten) {
  struct Case {
    std::string t, expect;
  };
  const std::string packet = " channel: PACKET }";
  const std::vector<Case> cases = {
      {"network { forward { uniform { lo_s: 0.3 hi_s: 0.1 } } }",
       "network.forward.uniform.hi_s = 0.1: must be >= uniform.lo_s = 0.3"},
      {"network { forward { constant { delay_s: -0.1 } } }",
       "network.forward.constant.delay_s = -0.1"},
      {"network { backward { paper_jitter { noise_variance_s2: -1 } } }",
       "network.backward.paper_jitter.noise_variance_s2 = -1"},
      {"network { backward { normal { mean_s: 0.1 stddev_s: -1 } } }",
       "network.backward.normal.stddev_s = -1"},
      {"network { forward { pareto { scale_s: 0 shape: 2 offset_s: -1 } } }",
       "network.forward.pareto.scale_s = 0"},
      {"network { forward { pareto { scale_s: 0 shape: 2 offset_s: -1 } } }",
       "network.forward.pareto.offset_s = -1"},
      {"network { forward { min_s: 0.5 max_s: 0.1 } }", "network.forward.max_s = 0.1"},
      {"network { forward { regimes { delay { uniform { lo_s: 2 hi_s: 1 } } } } }",
       "network.forward.regimes[0].delay.uniform.hi_s = 1: must be >= uniform.lo_s = 2"},
      {"network { forward { loss { bernoulli: 1.5 } }" + packet,
       "network.forward.loss.bernoulli = 1.5"},
      {"network { forward { loss { gilbert_elliott { p_bad_to_good: 2 } } }" + packet,
       "network.forward.loss.gilbert_elliott.p_bad_to_good = 2"},
  };
  for (const Case& c : cases) {
    const std::string w = error_text(compose("", "", c.t));
    EXPECT_NE(w.find(c.expect), std::string::npos) << "for " << c.t << "\ngot: " << w;
    EXPECT_EQ(w.find("delay.uniform_"), std::string::npos) << w;
  }
  EXPECT_NE(error_text(compose("", "ftc { k: -1 }", "")).find("slave.ftc.k = -1"),
            std::string::npos);
}

TEST(ScenarioErrors, SyntaxErrorHasLineAndColumn) {
  const std::string w = error_text("dof: 2\nmaster {\n  q0_rad: [0.5, \n}\n");
  EXPECT_NE(w.find("test.pbtxt: line 4:1"), std::string::npos) << w;
}

TEST(ScenarioErrors, UnknownFieldIsNamed) {
  // At the name itself (column 14), not at the ':' after it where the parser noticed.
  const std::string w = error_text(compose("", "", "simulation { duration: 3 }"));
  EXPECT_NE(w.find("test.pbtxt: line 15:14: Message type \"teleop.config.pb.Simulation\" has no "
                   "field named \"duration\""),
            std::string::npos)
      << w;
}

// The parser reports a bad value only at the token after it, here the "}" of the next line: the
// problem is reported on the value's own line and column.
TEST(ScenarioErrors, ABadValueIsReportedWhereItIs) {
  // Line 15 of kBase is @T@.
  const std::string w = error_text(compose("", "", "network {\n  channel: PAKET\n}"));
  EXPECT_NE(w.find("test.pbtxt: line 16:12: Unknown enumeration value of \"PAKET\" for field "
                   "\"channel\"; did you mean \"PACKET\"?"),
            std::string::npos)
      << w;
  const std::string b = error_text(compose("", "", "network {\n  shared_noise: maybe\n}"));
  EXPECT_NE(b.find("test.pbtxt: line 16:17: Invalid value for boolean field \"shared_noise\""),
            std::string::npos)
      << b;
  const std::string d =
      error_text(compose("", "", "network {\n  channel: PAPER\n  channel: PACKET\n}"));
  EXPECT_NE(d.find("test.pbtxt: line 17:3: Non-repeated field \"channel\" is specified multiple "
                   "times."),
            std::string::npos)
      << d;
}

// A missing or an extra "}" is said to be one, at the brace, not as the parser's "has no field
// named" for the field it then meets in the wrong block.
TEST(ScenarioErrors, UnbalancedBracesAreSaidToBe) {
  struct Case {
    std::string t, expect;
  };
  const std::vector<Case> cases = {
      // forward's "}" missing: backward is read inside forward.
      {"network {\n  forward { seed: 1\n  backward { seed: 2 }\n}",
       "test.pbtxt: line 16:11: `forward {` is never closed (unbalanced braces: 1 more `{` than "
       "`}`), so `backward` on line 17:3 was read as a field of it"},
      // The last "}" missing: the file ends inside the block.
      {"metrics { late_from_s: 10",
       "test.pbtxt: line 15:9: `metrics {` is never closed (unbalanced braces: 1 more `{` than "
       "`}`): the file ends inside it"},
      // One "}" too many at the end: it closes nothing.
      {"metrics { late_from_s: 10 } }",
       "test.pbtxt: line 15:29: this `}` closes no block (unbalanced braces: 1 more `}` than `{`)"},
      // One "}" too many inside: network is closed before backward.
      {"network {\n  forward { seed: 1 } }\n  backward { seed: 2 }\n}",
       "test.pbtxt: line 16:23: this `}` closes `network {` of line 15 (unbalanced braces: 1 more "
       "`}` than `{`), so `backward` on line 17:3 is outside it"},
  };
  for (const Case& c : cases) {
    const std::string w = error_text(compose("", "", c.t));
    EXPECT_NE(w.find(c.expect), std::string::npos) << "for " << c.t << "\ngot: " << w;
    EXPECT_EQ(w.find("has no field named"), std::string::npos) << w;
    EXPECT_EQ(std::count(w.begin(), w.end(), '\n'), 0) << "one line: " << w;
  }
  // Braces in a comment or a string do not count; a typo with balanced braces stays a typo.
  const std::string w =
      error_text(compose("", "", "# a { here\nnetwork { forward { trace_file: \"{\" sed: 1 } }"));
  EXPECT_NE(w.find("line 16:37: Message type \"teleop.config.pb.Link\" has no field named \"sed\""),
            std::string::npos)
      << w;
  EXPECT_EQ(w.find("unbalanced"), std::string::npos) << w;
}

TEST(ScenarioErrors, EachConstraintOfSection12) {
  struct Case {
    std::string m, s, t, from, to, expect;
  };
  const std::string mp = "mass_kg: [1.2, 1.1] length_m: [1.0, 2.0]";
  const std::string sn = "nominal { mass_kg: [1.0, 1.0] length_m: [1.0, 2.0] }";
  const std::vector<Case> cases = {
      {"aftc { p3: 1.0 }", "", "", "", "", "master.aftc.p3 = 1: must be in (0, 1)"},
      {"", "device_gravity_compensation: true", "", "", "",
       "slave.device_gravity_compensation = true: must be false"},
      {"aftc { p3: 0 }", "", "", "", "", "master.aftc.p3 = 0: must be in (0, 1)"},
      {"aftc { p4: 1.0 }", "", "", "", "", "master.aftc.p4 = 1: must be > 1"},
      {"", "aftc { k1: 1.0 p1: 1.0 }", "", "", "", "slave.aftc.k1*p1 = 1: must be < 1"},
      {"", "aftc { k1: 1.2 p2: 0.8 }", "", "", "", "slave.aftc.k1*p2 = 0.96: must be > 1"},
      {"aftc { k1: 2.0 }", "", "", "", "", "master.aftc.k1 = 2: must be in (0, 2)"},
      {"aftc { a1: -0.3 }", "", "", "", "", "master.aftc.a1 = -0.3: must be > 0"},
      {"aftc { delta: 0 }", "", "", "", "", "master.aftc.delta = 0: must be > 0"},
      {"aftc { mu: 0 }", "", "", "", "", "master.aftc.mu = 0: must be > 0"},
      {"aftc { cheb_order: 0 }", "", "", "", "", "master.aftc.cheb_order = 0: must be in [1, 8]"},
      {"", "ftc { gamma: 2.5 }", "", "", "", "slave.ftc.gamma = 2.5: must be in (1, 2)"},
      {"pd { stiffness_nm_rad: 0 }", "", "", "", "",
       "master.pd.stiffness_nm_rad = 0: must be > 0"},
      {"", "pd { damping_nms_rad: -1 }", "", "", "", "slave.pd.damping_nms_rad = -1: must be > 0"},
      {"", "wave { impedance_nms_rad: 0 }", "", "", "",
       "slave.wave.impedance_nms_rad = 0: must be > 0"},
      {"wave { max_tv_gain: 0.5 }", "", "", "", "", "master.wave.max_tv_gain = 0.5: must be >= 1"},
      {"", "wave { drift_gain_per_s: -1 }", "", "", "",
       "slave.wave.drift_gain_per_s = -1: must be >= 0"},
      {"tdpa { velocity_floor_rad_s: 0 }", "", "", "", "",
       "master.tdpa.velocity_floor_rad_s = 0: must be > 0"},
      {"", "tdpa { local_damping_nms_rad: -0.5 }", "", "", "",
       "slave.tdpa.local_damping_nms_rad = -0.5: must be >= 0"},
      {"", "", "", mp, "mass_kg: [1.2, -1] length_m: [1.0, 2.0]",
       "master.plant.mass_kg[1] = -1: must be > 0"},
      {"", "", "", sn, "nominal { mass_kg: [1, 1] length_m: [0, 2] }",
       "slave.nominal.length_m[0] = 0: must be > 0"},
      {"", "", "", "q0_rad: [0.5, 0.5]", "q0_rad: [0.1]",
       "master.q0_rad: has 1 values, expected 2"},
      {"", "", "", "dof: 2", "dof: 3", "master.plant.mass_kg: has 2 values, expected 3"},
      {"", "", "", "dof: 2", "dof: 3", "slave.q0_rad: has 2 values, expected 3"},
      {"", "", "", "dof: 2", "dof: 4", "dof = 4: must be 2 or 3"},
      {"", "", "simulation { step_s: 0 }", "", "", "simulation.step_s = 0: must be in (0, 0.1)"},
      {"", "", "network { forward { constant { delay_s: -0.1 } } }", "", "",
       "network.forward.constant.delay_s = -0.1"},
      {"", "", "network { backward { paper_jitter { noise_variance_s2: -1 } } }", "", "",
       "network.backward.paper_jitter.noise_variance_s2 = -1"},
      {"", "", "operator { torque { t_start_s: 5 t_end_s: 4 torque_nm {} torque_nm {} } }", "", "",
       "operator.torque[0].t_end_s = 4: must be >= t_start_s = 5"},
      {"", "", "operator { torque { t_start_s: 1 t_end_s: 4 torque_nm {} } }", "", "",
       "operator.torque[0].torque_nm: has 1 values, expected 2"},
      {"", "", "environment { passive { t_start_s: 1 t_end_s: 2 stiffness_n_m: -5 } }", "", "",
       "environment.passive[0].stiffness_n_m = -5"},
  };
  for (const Case& c : cases) {
    const std::string w = error_text(compose(c.m, c.s, c.t, c.from, c.to));
    EXPECT_NE(w.find(c.expect), std::string::npos) << "for " << c.expect << "\ngot: " << w;
    EXPECT_EQ(w.rfind("test.pbtxt: ", 0), 0u) << w;
  }
}

TEST(ScenarioErrors, AllProblemsAreReportedAtOnce) {
  const std::string w =
      error_text(compose("aftc { p3: 2 p4: 0.5 }", "ftc { k: -1 }", "simulation { duration_s: -3 }",
                         "q0_rad: [0, 0]", "q0_rad: [1]"));
  std::istringstream lines(w);
  std::string line;
  int n = 0;
  while (std::getline(lines, line)) {
    ++n;
    EXPECT_EQ(line.rfind("test.pbtxt: ", 0), 0u) << line;
  }
  EXPECT_EQ(n, 5) << w;
  for (const char* part :
       {"simulation.duration_s = -3", "master.aftc.p3 = 2", "master.aftc.p4 = 0.5",
        "slave.q0_rad: has 1 values", "slave.ftc.k = -1"}) {
    EXPECT_NE(w.find(part), std::string::npos) << part << "\n" << w;
  }
}

TEST(ScenarioErrors, TraceWithDropRowsNeedsThePacketChannel) {
  // The paper's channel reads a delay at the receiver's time; a drop row has none (the link gives
  // NaN there), so such a trace is refused at load time, naming the file and the first drop line.
  const std::string trace =
      (std::filesystem::temp_directory_path() / ("drops_" + std::to_string(getpid()) + ".csv"))
          .string();
  std::ofstream(trace) << "t_send_s,delay_s\n0.0,0.3\n# a comment\n0.5,0.3\n0.6,drop\n"
                          "0.7,0.3\n0.8,drop\n";
  const std::string net = "network { forward { trace_file: \"" + trace + "\" } @C@ }";
  auto with_channel = [&](const std::string& channel) {
    std::string t = compose("", "", net);
    t.replace(t.find("@C@"), 3, channel);
    return t;
  };
  for (const std::string channel : {"", "channel: PAPER"}) {
    const std::string w = error_text(with_channel(channel));
    EXPECT_EQ(std::count(w.begin(), w.end(), '\n'), 0) << "one line:\n" << w;
    for (const std::string& part :
         {"test.pbtxt: network.forward.trace_file = " + trace + ": line 5 is a drop row",
          std::string("the paper's channel has no per-packet fate"),
          std::string("use network.channel: PACKET")}) {
      EXPECT_NE(w.find(part), std::string::npos) << part << "\n" << w;
    }
  }
  const Scenario ok = parse_scenario(with_channel("channel: PACKET"), "test.pbtxt");
  ASSERT_EQ(ok.network.forward.link.trace.size(), 5u);
  EXPECT_TRUE(ok.network.forward.link.trace[2].drop);
  EXPECT_EQ(ok.network.forward.link.trace[2].line, 5u);
  EXPECT_EQ(ok.network.forward.link.trace[4].line, 7u);
  // A trace without drop rows is fine under the paper's channel.
  std::ofstream(trace) << "t_send_s,delay_s\n0.0,0.3\n0.5,0.2\n";
  EXPECT_EQ(error_text(with_channel("channel: PAPER")), "");
  std::filesystem::remove(trace);
}

TEST(Controller, ParseNames) {
  ControllerKind k = ControllerKind::kAftc;
  EXPECT_TRUE(parse_controller("ftc", k));
  EXPECT_EQ(k, ControllerKind::kFtc);
  EXPECT_FALSE(parse_controller("pid", k));
  for (const std::string& name : controller_names()) {
    ASSERT_TRUE(parse_controller(name, k)) << name;
    EXPECT_EQ(to_string(k), name);
  }
  EXPECT_EQ(controller_names(), (std::vector<std::string>{"aftc", "ftc", "pd", "wave", "tdpa"}));
}

}  // namespace
}  // namespace teleop::config

namespace teleop::config {
namespace {
// operator.console: present turns the coupling on; every gain is checked, all problems at once.
TEST(Scenario, TheConsoleBlockIsValidated) {
  const Scenario none = parse_scenario(compose("", "", ""), "x");
  EXPECT_FALSE(none.op.console.enabled);
  const Scenario on = parse_scenario(compose("", "", "operator { console { } }"), "x");
  EXPECT_TRUE(on.op.console.enabled);
  EXPECT_DOUBLE_EQ(on.op.console.stiffness_nm_rad, 100.0);
  EXPECT_DOUBLE_EQ(on.op.console.ramp_s, 0.05);
  const std::string e = error_text(compose(
      "", "",
      "operator { console { stiffness_nm_rad: -1 damping_nms_rad: nan stale_after_s: 0.01 "
      "ramp_s: 2 max_torque_nm: 0 } }"));
  for (const char* f : {"operator.console.stiffness_nm_rad = -1", "operator.console.damping_nms_rad",
                        "operator.console.stale_after_s = 0.01", "operator.console.ramp_s = 2",
                        "operator.console.max_torque_nm = 0"})
    EXPECT_NE(e.find(f), std::string::npos) << f << " in: " << e;
}
}  // namespace
}  // namespace teleop::config
