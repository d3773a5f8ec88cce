// The one record of a control step and the one table of its fields (docs/metrics.md#glossary).
// Every output of a step is written from this table: the recording's step message (its protobuf
// schema is built from the table), the columns of trajectory.csv, the report's reader and the
// simulator's copy. Adding a field is one line in kFields plus the code that computes it.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <string>

#include "teleop/core/side.hpp"

namespace teleop::recording {

inline constexpr int kMaxJoints = 8;  ///< as the wire's arrays (idl/teleop.idl)
using Joints = std::array<double, kMaxJoints>;

/// One side's step: its own state, torques and errors, the safety layer, and the sample it used
/// from the other side (the incoming direction: forward for the slave, backward for the master).
/// Trivially copyable: the control thread hands it to the recorder through a lock-free queue.
struct SideRecord {
  Joints q{}, dq{}, ddq{}, e{}, de{}, S{}, tau{}, tau_ext{};
  Joints wave{}, wave_in{}, energy{}, energy_obs{},
      energy_diss{};        ///< the laws' own (docs/controllers/)
  double age = NAN;         ///< incoming sample's age at use, t - t_send [s]
  double delay = NAN;       ///< its transport delay, t_recv - t_send [s] (ground truth)
  double delay_est = NAN;   ///< the receiver's estimate of that delay [s]
  double w_norm = 0.0;      ///< ||W_hat||_F (AFTC), 0 (FTC)
  double lateness = NAN;    ///< the control loop's wake-up lateness [s] (networked sides)
  double offset_est = NAN;  ///< clock-offset estimate, remote - local [s] (networked sides)
  double remote_seq = -1;   ///< seq of the sample in use; -1 before the first one
  double mode = 0;          ///< control::SafetyMode: 0 normal, 1 safe hold, 2 resuming
  double limits = 0;        ///< control::LimitBit: 1 torque, 2 velocity, 4 position
  // The operator at a console (master; docs/controller.md#the-operator-at-a-console):
  Joints op_in{};         ///< the newest console input's joint reference, as received [rad]
  Joints q_ref{};         ///< the coupling's reference in effect (re-anchored at engage) [rad]
  double op_flags = 0;    ///< scenario::ConsoleBits: 1 fresh, 2 engaged, 4 stop pressed, ...
  double op_age = NAN;    ///< seconds since the newest console input arrived
  double op_scale = 0;    ///< the coupling's fade s in [0, 1]
};

/// One control step of both sides. A side's own recording holds only that side; a merged
/// networked run marks the steps a side has no record of as absent.
struct StepRecord {
  double t = 0.0;
  std::array<SideRecord, 2> side{};  ///< [Side::kMaster], [Side::kSlave]
  std::array<bool, 2> present{true, true};
  SideRecord& of(Side s) noexcept { return side[static_cast<int>(s)]; }
  const SideRecord& of(Side s) const noexcept { return side[static_cast<int>(s)]; }
  bool has(Side s) const noexcept { return present[static_cast<int>(s)]; }
};

/// How a field is laid out and named in the outputs.
enum class Shape {
  kJoints,    ///< per side and joint: `q_m` (repeated), columns `q_m_1`, `q_m_2`, ...
  kScalar,    ///< per side: `mode_m`, `mode_s`
  kIncoming,  ///< per side, named by the direction it receives: the slave's `age_fwd`
};

struct Field {
  const char* name;
  const char* unit;  ///< "" for a count or a code
  Shape shape;
  const char* description;
  Joints SideRecord::*joints;
  double SideRecord::*scalar;
};

constexpr Field joints(const char* n, const char* u, const char* d, Joints SideRecord::*m) {
  return {n, u, Shape::kJoints, d, m, nullptr};
}
constexpr Field scalar(const char* n, const char* u, const char* d, double SideRecord::*m) {
  return {n, u, Shape::kScalar, d, nullptr, m};
}
constexpr Field incoming(const char* n, const char* u, const char* d, double SideRecord::*m) {
  return {n, u, Shape::kIncoming, d, nullptr, m};
}

// The table. Its order is the order of the CSV columns (after t) and of the schema's fields.
inline constexpr Field kFields[] = {
    joints("q", "rad", "joint position", &SideRecord::q),
    joints("dq", "rad/s", "joint velocity", &SideRecord::dq),
    joints("ddq", "rad/s^2", "joint acceleration of the step, as sent", &SideRecord::ddq),
    joints("e", "rad", "position error as the controller computed it", &SideRecord::e),
    joints("de", "rad/s", "velocity error as the controller computed it", &SideRecord::de),
    joints("S", "rad/s", "sliding variable, eq. (23) or (54)", &SideRecord::S),
    joints("tau", "N m", "control torque that acted (after the safe hold and the limits)",
           &SideRecord::tau),
    joints("tau_ext", "N m",
           "external torque: the operator's F_h (master), the environment's F_e (slave)",
           &SideRecord::tau_ext),
    joints("wave", "sqrt(W)", "wave sent: u (master), v (slave); wave variables only",
           &SideRecord::wave),
    joints("wave_in", "sqrt(W)", "incoming wave as used (zero without new data, corrected)",
           &SideRecord::wave_in),
    joints("energy", "J", "energy into the channel at this port, cumulative, sent (TDPA)",
           &SideRecord::energy),
    joints("energy_obs", "J", "passivity observer after the passivity controller (TDPA)",
           &SideRecord::energy_obs),
    joints("energy_diss", "J", "energy the passivity controller dissipated, cumulative (TDPA)",
           &SideRecord::energy_diss),
    incoming("age", "s", "age at use of the sample in use, t - t_send (the paper's dT(t))",
             &SideRecord::age),
    incoming("delay", "s", "transport delay of the sample in use, t_recv - t_send",
             &SideRecord::delay),
    incoming("delay_est", "s", "the receiver's estimate of that transport delay",
             &SideRecord::delay_est),
    scalar("mode", "", "safety mode: 0 normal, 1 safe hold, 2 resuming", &SideRecord::mode),
    scalar("limits", "", "limits that acted: bits 1 torque, 2 velocity, 4 position",
           &SideRecord::limits),
    scalar("w_norm", "", "Frobenius norm of the network's weights (AFTC; 0 otherwise)",
           &SideRecord::w_norm),
    scalar("lateness", "s", "control loop wake-up lateness", &SideRecord::lateness),
    scalar("offset_est", "s", "clock-offset estimate, remote - local", &SideRecord::offset_est),
    scalar("remote_seq", "", "sequence number of the sample in use, -1 before one",
           &SideRecord::remote_seq),
    joints("op_in", "rad", "the newest console input's joint reference, as received (master)",
           &SideRecord::op_in),
    joints("q_ref", "rad", "the console coupling's reference in effect, re-anchored at engage",
           &SideRecord::q_ref),
    scalar("op_flags", "",
           "console: bits 1 fresh, 2 engaged, 4 stop pressed, 8 stop latched, 16 coupling acts",
           &SideRecord::op_flags),
    scalar("op_age", "s", "console: time since its newest input arrived", &SideRecord::op_age),
    scalar("op_scale", "", "console: the coupling's fade, 0 to 1", &SideRecord::op_scale),
};

inline constexpr Side kSides[] = {Side::kMaster, Side::kSlave};

/// "m" or "s".
inline const char* side_suffix(Side s) noexcept { return s == Side::kMaster ? "m" : "s"; }
/// The direction a side receives: "bwd" for the master, "fwd" for the slave.
inline const char* incoming_direction(Side s) noexcept {
  return s == Side::kMaster ? "bwd" : "fwd";
}

/// A field's name for one side in the recording: `q_m`, `mode_s`, `age_fwd`.
inline std::string field_name(const Field& f, Side s) {
  return std::string(f.name) + "_" +
         (f.shape == Shape::kIncoming ? incoming_direction(s) : side_suffix(s));
}

/// A CSV column: field_name, and `_j` (1-based) for a per-joint field.
inline std::string column_name(const Field& f, Side s, int j) {
  return f.shape == Shape::kJoints ? field_name(f, s) + "_" + std::to_string(j + 1)
                                   : field_name(f, s);
}

/// Value j of field f (j ignored for a scalar).
inline double value(const SideRecord& r, const Field& f, int j) noexcept {
  return f.joints ? (r.*f.joints)[static_cast<std::size_t>(j)] : r.*f.scalar;
}
inline double& value(SideRecord& r, const Field& f, int j) noexcept {
  return f.joints ? (r.*f.joints)[static_cast<std::size_t>(j)] : r.*f.scalar;
}
/// Values per field: dof for a per-joint field, 1 otherwise.
inline int width(const Field& f, int dof) noexcept { return f.joints ? dof : 1; }

/// A side with no record of a step: every value NaN.
inline SideRecord absent_side() noexcept {
  SideRecord r;
  for (const Field& f : kFields)
    for (int j = 0; j < kMaxJoints; ++j) value(r, f, j) = NAN;
  return r;
}

}  // namespace teleop::recording
