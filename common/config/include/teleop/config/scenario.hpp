// The validated scenario as plain C++ structs: what the loader hands to sim, control and netem.
#pragma once

#include "teleop/core/side.hpp"

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "teleop/control/controller_io.hpp"
#include "teleop/control/params.hpp"
#include "teleop/control/supervisor.hpp"
#include "teleop/netem/delay_model.hpp"
#include "teleop/netem/link.hpp"

namespace teleop::config {

/// offset + amplitude sin(omega t + phase).
struct Sinusoid {
  double amplitude = 0.0, omega_rad_s = 0.0, phase_rad = 0.0, offset = 0.0;
  double at(double t) const noexcept {
    return offset + amplitude * std::sin(omega_rad_s * t + phase_rad);
  }
};

struct ArmConfig {
  std::vector<double> mass_kg, length_m;
  double gravity_mps2 = 9.81;
};

using control::ControllerKind;
enum class ChannelSemantics { kPaper, kPacket };
enum class IntegratorKind { kRk4, kSemiImplicitEuler };

struct SideConfig {
  ArmConfig plant, nominal;
  std::vector<double> q0_rad, dq0_rad_s;
  std::vector<Sinusoid> disturbance_nm;  ///< one per joint, or empty
  control::AftcParams aftc;
  control::FtcParams ftc;
  control::PdParams pd;
  control::WaveParams wave;
  control::TdpaParams tdpa;
  control::LimitParams limits;  ///< enforced after the controller; empty lists = off
  /// The master device's own gravity compensation: g0(q) of `nominal` added to the torque that
  /// acts; the law and the safe hold then see the master without gravity. Master only.
  bool device_gravity_compensation = false;
};

/// A time window [t_start_s, t_end_s]; with `window_time` its sinusoids see t - t_start_s.
struct Window {
  double t_start_s = 0.0, t_end_s = 0.0;
  bool window_time = true;
  bool contains(double t) const noexcept { return t >= t_start_s && t <= t_end_s; }
  double local_time(double t) const noexcept { return window_time ? t - t_start_s : t; }
};

/// A joint torque, one sinusoid per joint.
struct TorqueWindow : Window {
  std::vector<Sinusoid> torque_nm;
};

/// An operator's spring-damper hand towards a moving reference.
struct ImpedanceWindow : Window {
  double stiffness_nm_rad = 20.0, damping_nms_rad = 2.0;
  std::vector<Sinusoid> reference_rad;
};

/// The operator at a console (scenario `operator.console`): the master's virtual coupling.
struct ConsoleConfig {
  bool enabled = false;  ///< the block is present: the master reads a console
  double stiffness_nm_rad = 100.0, damping_nms_rad = 3.0;
  double stale_after_s = 0.1, ramp_s = 0.05;
  double max_torque_nm = 40.0;  ///< |F_h| per joint at most
};

struct OperatorConfig {
  std::vector<TorqueWindow> torque;
  std::vector<ImpedanceWindow> impedance;
  ConsoleConfig console;
};

struct PassiveContactConfig {
  double t_start_s = 0.0, t_end_s = 0.0;
  double mass_kg = 0.5, damping_ns_m = 5.0, stiffness_n_m = 50.0;
  bool contains(double t) const noexcept { return t >= t_start_s && t <= t_end_s; }
};

struct EnvironmentConfig {
  std::vector<PassiveContactConfig> passive;
  std::vector<TorqueWindow> torque;
};

/// A link with only the delay model (no loss): the paper's channel.
inline netem::LinkConfig paper_link(const netem::DelayModelConfig& delay) {
  netem::LinkConfig l;
  l.delay = delay;
  l.seed = delay.seed;
  return l;
}

/// One direction: the link model and whether the shim delays all traffic (discovery too).
struct DirectionConfig {
  netem::LinkConfig link;
  bool all_traffic = false;
};

struct NetworkConfig {
  DirectionConfig forward{paper_link(netem::DelayModelConfig::paper_forward()), false};    ///< dT_m
  DirectionConfig backward{paper_link(netem::DelayModelConfig::paper_backward()), false};  ///< dT_s
  ChannelSemantics channel = ChannelSemantics::kPaper;
  bool shared_noise = false;  ///< both directions use the forward seed
};

struct SimulationConfig {
  double duration_s = 30.0, step_s = 0.001, log_period_s = 0.01;
  IntegratorKind integrator = IntegratorKind::kRk4;
};

struct MetricsConfig {
  double late_from_s = 10.0, settle_tol_rad = 0.02, bound_limit = 1e6;
};

/// DDS-Security: the credentials of deploy/security/make-pki.sh.
struct SecurityConfig {
  bool enabled = false;
  std::string dir;  ///< resolved against the scenario file's directory
};

struct Scenario {
  std::string name;
  int dof = 2;
  ControllerKind controller = ControllerKind::kAftc;
  SimulationConfig simulation;
  SideConfig master, slave;
  OperatorConfig op;
  EnvironmentConfig environment;
  NetworkConfig network;
  MetricsConfig metrics;
  control::SafetyParams safety;  ///< watchdog_age_s 0 = auto (see safety_for)
  SecurityConfig security;
  std::string source_path;  ///< the file it came from
  std::string text;         ///< the file's text, canonical form (goes into recordings)
};

const char* to_string(ControllerKind kind) noexcept;

/// The margin the automatic watchdog age adds to the incoming link's delay bound [s]: a sample
/// older than the link can make it is stale once it has aged this much more (covers lost
/// samples and a late loop).
inline constexpr double kWatchdogMarginS = 0.5;
/// One side's safety settings, the automatic watchdog age (safety.watchdog_age_s 0) resolved:
/// the incoming link's netem::watchdog_delay_bound() plus kWatchdogMarginS (the master receives
/// the backward link, the slave the forward one). docs/safety.md#the-watchdogs-age.
control::SafetyParams safety_for(const Scenario& sc, Side side);
/// How safety_for() got the side's watchdog age, for side.json and the docs: "given in the
/// scenario (safety.watchdog_age_s)" or, e.g., "automatic: the forward link's uniform upper end
/// 0.2 s + 0.5 s margin".
std::string watchdog_age_source(const Scenario& sc, Side side);
/// The scenario's configuration of one side.
inline const SideConfig& side_config(const Scenario& sc, Side side) {
  return side == Side::kMaster ? sc.master : sc.slave;
}
/// Records what a network's links cannot do under its channel semantics. Under the paper
/// channel (the receiver reads the sender's history at t - dT(t), with no per-packet fate): loss,
/// duplication and outages (path "network.forward", ...) and a trace with a drop row (path
/// "network.forward.trace_file", naming the file and the first drop row's line). Nothing under
/// the packet channel.
void check_channel(const NetworkConfig& network, Problems& problems);
/// "aftc", "ftc", "pd", "wave" or "tdpa" -> kind; false on anything else.
bool parse_controller(const std::string& text, ControllerKind& kind) noexcept;
/// What the configured law's stability condition says of these gains and the links' largest
/// delays, one line per condition that does not hold (P+d: docs/controllers/pd.md#stability).
/// Empty when every condition holds or the law has none to check.
std::vector<std::string> law_warnings(const Scenario& sc);
/// The laws' names, in parse_controller's spelling.
std::vector<std::string> controller_names();

/// Reads and validates a scenario file (Protobuf text format, scenario.proto). Throws ConfigError
/// with one line per problem (syntax errors with line:column, unknown fields, every violated
/// range with its field path) when anything is wrong.
Scenario load_scenario(const std::string& path);

/// Same, from text; `source` names it in error lines.
Scenario parse_scenario(const std::string& text, const std::string& source);

/// A replacement for a scenario's `network` block (the `--network FILE` option): Protobuf text
/// holding one `network { ... }` block, written as in a scenario file, and nothing else.
struct NetworkOverride {
  std::string text;
  /// The file's path: names it in error lines; a relative `trace_file` resolves against its
  /// directory.
  std::string source;
};

/// Reads a network override file. Throws ConfigError when it cannot be opened.
NetworkOverride load_network_override(const std::string& path);

/// load_scenario with the scenario's network block replaced by the override's before validation:
/// problems in the network block are reported with the override's path, the others with the
/// scenario's, all at once. Scenario::text (the canonical text that recordings hold and the
/// session digest hashes) carries the override's block, so two sides given different overrides
/// refuse each other. An empty `network_path` is plain load_scenario.
Scenario load_scenario(const std::string& path, const std::string& network_path);

/// Same, from text.
Scenario parse_scenario(const std::string& text, const std::string& source,
                        const NetworkOverride& network);

}  // namespace teleop::config
