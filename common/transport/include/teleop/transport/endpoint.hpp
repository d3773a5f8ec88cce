// One side's DDS endpoint: participant (UDPv4 through the netem shim, shared memory and data
// sharing off, initial peers), its state writer, the remote state reader with validation,
// clock-offset estimation and the mailbox, and the session topic with the configuration digest.
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "teleop/netem/shim.hpp"
#include "teleop/transport/clock.hpp"
#include "teleop/transport/clock_sync.hpp"
#include "teleop/transport/mailbox.hpp"
#include "teleop/transport/sample.hpp"
#include "teleop/transport/security.hpp"

namespace teleop::transport {

enum class Side { kMaster, kSlave };
const char* to_string(Side s) noexcept;

/// What each side tells the other; mismatched sides refuse each other.
struct SessionDigest {
  std::string side;  ///< "master" | "slave"
  std::uint32_t dof = 0;
  std::string controller;
  std::uint64_t scenario_hash = 0;
  std::string scenario_name;
  std::string software_version;
  /// The session's loop start (CLOCK_REALTIME): 0 not yet known, -1 (slave) ready for the
  /// master's proposal, > 0 the agreed start (a restarted side rejoins at it).
  std::int64_t start_unix_ns = 0;
};

struct EndpointOptions {
  int domain = 0;
  Side side = Side::kMaster;
  std::vector<std::string> peers;       ///< IPv4 addresses of the other side (unicast discovery)
  std::vector<std::string> interfaces;  ///< local IPv4 addresses to use (empty: all)
  netem::ShimOptions shim;              ///< the incoming direction's link
  SampleLimits limits;
  ClockSyncOptions clock;
  std::int64_t inject_clock_offset_ns = 0;  ///< shifts this process's stamps (tests)
  SecurityOptions security;                 ///< DDS-Security (off: isolated by domain id only)
  /// DDS deadline and liveliness (AUTOMATIC lease) periods [s] of the state topics; 0 = off.
  /// `in` is requested by this side's reader (its watchdog age), `out` offered by its writer
  /// (the other side's watchdog age: an offer must not be longer than the request).
  double deadline_in_s = 0.0, deadline_out_s = 0.0;
};

/// Counters the status line and metrics.json show.
struct EndpointCounters {
  std::uint64_t received = 0, accepted = 0;
  std::array<std::uint64_t, kRejectKinds> rejected{};
  std::uint64_t deadline_missed = 0, liveliness_lost = 0;  ///< DDS reports on the state reader
  std::uint64_t rejected_total() const noexcept;
};

class Endpoint {
 public:
  /// Creates everything; throws std::runtime_error naming the step that failed.
  Endpoint(const EndpointOptions& options, const SessionDigest& mine);
  ~Endpoint();
  Endpoint(const Endpoint&) = delete;
  Endpoint& operator=(const Endpoint&) = delete;

  /// Waits for the other side's session digest (the newest one it published); with `with_start`,
  /// for one that carries a start time. Empty on timeout or when `stop` becomes true.
  std::optional<SessionDigest> wait_for_peer(std::chrono::milliseconds timeout,
                                             const std::atomic<bool>& stop,
                                             bool with_start = false);
  /// Waits until the other side's digest carries `start_unix_ns` (it adopted this side's
  /// proposed start). False on timeout or stop.
  bool wait_for_peer_start(std::int64_t start_unix_ns, std::chrono::milliseconds timeout,
                           const std::atomic<bool>& stop);
  /// Waits until the state writer and reader are matched with the other side's, both ways.
  bool wait_matched(std::chrono::milliseconds timeout, const std::atomic<bool>& stop);
  /// Waits (bounded) until the other side has acknowledged this side's digest, so that it learns
  /// why this side leaves (a refused mismatch).
  void flush_session(std::chrono::milliseconds timeout);
  /// Re-publishes this side's digest (e.g. with the agreed start time).
  void update_session(const SessionDigest& mine);

  /// Publishes one state sample (stamps t_send_ns now). Not for the real-time thread: DDS takes
  /// locks; the side's publisher thread calls it.
  void publish(StateSample& s);

  /// The newest accepted remote sample (reader: the control thread).
  Mailbox<StateSample>& inbox() noexcept;
  EndpointCounters counters() const noexcept;
  ClockSyncEstimate clock_estimate() const noexcept;
  const RealtimeClock& clock() const noexcept;
  netem::Shim& shim() noexcept;
  /// Whether the remote state writer is currently matched (false after the peer died).
  bool peer_alive() const noexcept;
  /// DDS's verdict for the watchdog: the requested deadline was missed since the last accepted
  /// sample, or the remote writer's liveliness is lost. Real-time safe (one atomic load).
  bool peer_lost() const noexcept;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

/// FNV-1a of a text (the scenario's canonical text for the digest).
std::uint64_t hash_text(const std::string& text) noexcept;

}  // namespace teleop::transport
