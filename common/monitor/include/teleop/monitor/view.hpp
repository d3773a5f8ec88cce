// What teleop-monitor knows about a running session, and the JSON frame it sends each display
// tick: the newest sample of each side, the session digest, the delays of both directions from
// the sides' own echo fields, rates and loss per direction, the safety modes and DDS health.
// Fed by the DDS listener threads, read by the network thread; pure otherwise (no I/O, no clock:
// the caller passes the times), so that tests can drive it sample by sample.
#pragma once

#include <array>
#include <cstdint>
#include <deque>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "teleop/transport/clock_sync.hpp"
#include "teleop/transport/endpoint.hpp"
#include "teleop/transport/observer.hpp"
#include "teleop/transport/sample.hpp"

namespace teleop::monitor {

using transport::Side;

/// Settings of the view.
struct ViewOptions {
  /// A side with no sample for this long is shown as "no data" [s].
  double silence_s = 0.5;
  /// Rates and loss are averaged over this window [s].
  double rate_window_s = 1.0;
  /// The |e| tolerance drawn on the page (metrics' settle_tol_rad default, docs/metrics.md) [rad].
  double settle_tol_rad = 0.02;
  /// Used for t_s until a digest gives the period [ns].
  std::int64_t default_period_ns = 1'000'000;
};

/// The drive panel's state as the server knows it (teleop-monitor --drive, docs/monitor.md
/// "Driving the master"): the same for every client but `driving`, which the server sets per
/// client (drive_json()).
struct DriveStatus {
  bool enabled = false;         ///< --drive: the server takes page input
  bool driver = false;          ///< some page is the driver now
  std::uint64_t published = 0;  ///< inputs the console writer published so far
  std::uint64_t accepted = 0;   ///< drive messages from the driver handed on
  std::uint64_t ignored = 0;    ///< messages not taken because drive is off
  std::uint64_t invalid = 0;    ///< malformed: not JSON, wrong dof, not finite, |q| > 1e3, ...
  std::uint64_t refused = 0;    ///< valid, but from a page other than the driver
  std::uint64_t foreign_origin = 0;  ///< from a page of another site (its Origin is not ours)
};

/// Outside facts for one frame (the network thread's, not the view's).
struct FrameExtras {
  std::array<transport::ObserverHealth, 2> health{};  ///< master, slave
  int clients = 0;                                    ///< WebSocket clients connected
  std::uint64_t dropped = 0;                          ///< frames dropped for slow clients so far
  int foxglove_clients = 0;                           ///< Foxglove-protocol clients connected
  std::uint64_t foxglove_dropped = 0;  ///< messages dropped for slow Foxglove clients so far
  DriveStatus drive;
};

/// The frame's "drive" object for one client: `driving` true for the driving page's copy.
/// frame() ends with drive_json(extras.drive, false), so the server makes the driver's copy by
/// replacing that tail.
std::string drive_json(const DriveStatus& d, bool driving);

/// Thread-safe: on_state / on_session from the DDS threads, frame() from the network thread.
class SessionView final : public transport::ObserverSink {
 public:
  explicit SessionView(const ViewOptions& options = {});

  void on_state(Side side, const transport::StateSample& s,
                const std::array<std::uint8_t, 12>& writer) override;
  void on_session(const transport::SessionDigest& d) override;

  /// One frame: a JSON object (see docs/monitor.md) of the newest state at `now_mono_ns`
  /// (CLOCK_MONOTONIC) and `now_unix_ns`. Also advances the rate windows, so call it once per
  /// display tick (frames are decimated to the tick rate: each carries the newest samples).
  std::string frame(std::int64_t now_mono_ns, std::int64_t now_unix_ns, const FrameExtras& extras);

  /// Samples refused so far (not finite, wrong DOF, absurd magnitude or time).
  std::uint64_t rejected() const;

  /// The joints a drive input must have: the master's digest's dof, else its newest sample's;
  /// 0 while neither is known (no input is valid then).
  std::uint32_t drive_dof() const;

  /// Every accepted sample since the last take_samples(), per side in arrival order, and the
  /// newest digests: what the monitor passes on to Foxglove clients.
  struct Taken {
    std::array<std::vector<transport::StateSample>, 2> samples;  ///< master, slave
    std::array<std::optional<transport::SessionDigest>, 2> digest;
    std::uint64_t dropped = 0;  ///< samples not kept so far (more than `capacity` between takes)
  };
  /// From now on keeps the accepted samples for take_samples(), at most `capacity` per side
  /// between two takes (beyond: the oldest go, counted); 0 keeps none (the default).
  void keep_samples(std::size_t capacity);
  /// Moves the kept samples into `out` (its vectors' capacity is reused) and copies the digests.
  void take_samples(Taken& out);

 private:
  struct SideData {
    bool have = false;
    transport::StateSample s;
    std::array<std::uint8_t, 12> writer{};
    std::uint64_t received = 0;  ///< samples taken from DDS and accepted
    std::optional<transport::SessionDigest> digest;
  };
  struct Tick {
    std::int64_t mono_ns;
    std::array<std::uint64_t, 2> received, seq;
    // The receivers' own counts of their incoming direction (from their newest samples): samples
    // their link dropped, samples their reader accepted.
    std::array<std::uint64_t, 2> in_dropped, in_accepted;
  };
  SideData& data(Side side) { return side == Side::kMaster ? master_ : slave_; }
  // Adds this display tick's counts to the rate window and drops what fell out of it.
  void advance_window(std::int64_t now_mono_ns);
  struct FrameBuilder;  // the parts of one frame (view.cpp)

  ViewOptions opt_;
  mutable std::mutex mu_;
  SideData master_, slave_;
  // From the master's point of view: remote = slave, theta = slave clock - master clock.
  transport::ClockSync sync_;
  transport::ClockMode mode_ = transport::ClockMode::kAssumeSynchronized;
  std::deque<Tick> ticks_;
  // The slave's recent samples: its send time and the echo it carried (t_send, t1, t2), so that
  // the master's echo of one of them (t3 = its t_send, t4) completes a round trip.
  struct Echo {
    std::int64_t t_send_ns, t1_ns, t2_ns;
  };
  std::deque<Echo> slave_echoes_;
  std::int64_t last_master_echo_ns_ = 0;
  // Input -> master latency (docs/monitor.md "Driving the master"): one figure per operator input
  // the master took up (its op_echo_t_send_ns changed), the last kLatencyKeep for the median.
  static constexpr std::size_t kLatencyKeep = 101;
  std::int64_t last_op_echo_ns_ = 0;
  std::deque<double> op_latency_ms_;
  std::uint64_t op_latency_n_ = 0;
  std::uint64_t frames_ = 0, rejected_ = 0;
  // Kept for take_samples(): a deque each, bounded by keep_cap_.
  std::array<std::deque<transport::StateSample>, 2> kept_;
  std::size_t keep_cap_ = 0;
  std::uint64_t kept_dropped_ = 0;
};

/// The safety mode a sample's flags say: "plain", "hold", "resuming" or "stopping".
const char* mode_name(std::uint32_t flags) noexcept;

}  // namespace teleop::monitor
