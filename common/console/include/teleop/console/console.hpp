// The operator's console (docs/design.md#the-operator): a source of the operator's joint reference
// (a game controller, a CSV script), the master's state as the console sees it, and the loop that
// publishes the input to the master at a fixed rate and rumbles the pad with the coupling torque.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "teleop/gamepad/gamepad.hpp"
#include "teleop/transport/console.hpp"
#include "teleop/transport/observer.hpp"

namespace teleop::console {

/// What the console sends at one instant; present = false sends nothing (a hand off the console).
struct Input {
  std::array<double, transport::kMaxJoints> q_ref{};
  bool present = true, engaged = false, stop = false;
};

/// The master as the console sees it (its newest state sample and its session digest).
struct MasterView {
  bool have_state = false, have_session = false;
  int dof = 0;
  std::array<double, transport::kMaxJoints> q{}, tau_ext{};
  std::uint32_t flags = 0;
  std::int64_t start_unix_ns = 0;  ///< the session's step 0 (CLOCK_REALTIME), 0 before it is set
  std::int64_t t_recv_ns = 0;
  std::uint64_t samples = 0;
};

/// Reads the master's state topic and the session topic (a read-only Observer with the console's
/// identity). Thread-safe snapshot.
class MasterFeed : public transport::ObserverSink {
 public:
  void on_state(transport::Side side, const transport::StateSample& s,
                const std::array<std::uint8_t, 12>& writer) override;
  void on_session(const transport::SessionDigest& d) override;
  MasterView snapshot() const;

 private:
  mutable std::mutex mu_;
  MasterView v_;
};

/// A scripted reference: a CSV with a header `t,q_1,...,q_n` and optional columns `engaged`,
/// `stop`, `present` (0 or 1; defaults 1, 0, 1). t is the session's time [s] (step 0 is t = 0);
/// q is linear between rows, the flags are the last row's at or before t. Before the first row
/// nothing is sent; after the last the script is over.
class CsvScript {
 public:
  /// The joints are the columns q_1 .. q_n there are (1 to 8). Throws std::runtime_error naming
  /// the file, the row and the problem.
  static CsvScript load(const std::string& path);
  int dof() const noexcept { return dof_; }
  Input at(double t) const;
  double end_s() const noexcept { return rows_.empty() ? 0.0 : rows_.back().t; }
  double start_s() const noexcept { return rows_.empty() ? 0.0 : rows_.front().t; }

 private:
  struct Row {
    double t;
    std::array<double, transport::kMaxJoints> q;
    bool engaged, stop, present;
  };
  std::vector<Row> rows_;
  int dof_ = 0;
};

/// The game controller's reference: the sticks move it from the master's pose (taken when the
/// first master sample arrives, and again at each engage), A toggles engage, B stops (and
/// disengages) until Back releases it.
class PadDriver {
 public:
  explicit PadDriver(gamepad::Mapping m = {}) : map_(m) {}
  Input update(const gamepad::PadState& s, const MasterView& master, double dt) noexcept;

 private:
  gamepad::Mapping map_;
  Input in_;
  bool anchored_ = false;
};

struct LoopOptions {
  double rate_hz = 100.0;
  double duration_s = 0.0;             ///< 0: until stopped (or the script's end)
  double rumble_full_scale_nm = 5.0;   ///< |F_h| that rumbles at full amplitude
  std::function<void(const std::string&)> status;  ///< a line at 2 Hz (none: quiet)
};

/// Figures of a loop, for the caller's last line and for tests.
struct LoopResult {
  std::uint64_t published = 0, ticks = 0;
  double last_rumble = 0.0;      ///< the last amplitude asked of the pad
  double max_rumble = 0.0;
  std::uint64_t rumbles = 0;     ///< rumble calls made with a non-zero amplitude
};

/// Where one tick's input comes from: the pad, the script, or a test.
using Source = std::function<Input(double t_session, const MasterView& master, double dt)>;

/// Publishes `source`'s input at rate_hz (absolute deadlines) until `stop`, the duration, or a
/// source that says the end (returns present = false after its end: see run_script). With `pad`
/// the pad rumbles at min(1, |F_h| / rumble_full_scale_nm) from the master's tau_ext.
LoopResult run(transport::ConsoleWriter& writer, const MasterFeed& feed, const Source& source,
               const LoopOptions& options, const std::atomic<bool>& stop,
               gamepad::Gamepad* pad = nullptr, const std::function<bool()>& done = {});

/// |v| over the first dof entries.
double norm(const std::array<double, transport::kMaxJoints>& v, int dof) noexcept;

}  // namespace teleop::console
