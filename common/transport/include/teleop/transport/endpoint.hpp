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

#include "teleop/core/mailbox.hpp"
#include "teleop/core/side.hpp"
#include "teleop/netem/shim.hpp"
#include "teleop/transport/clock.hpp"
#include "teleop/transport/clock_sync.hpp"
#include "teleop/transport/sample.hpp"
#include "teleop/transport/security.hpp"

namespace teleop::transport {

using teleop::Side;
using teleop::to_string;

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
  /// For observers (teleop-monitor), not compared: the clock mode's name and the control period.
  std::string clock_mode{};
  std::uint64_t period_ns = 0;
  /// For observers, not compared: this side's plant's link lengths [m] (the first `dof`; 0: not
  /// known, a digest made without them).
  std::array<double, kMaxJoints> link_length_m{};
  /// Who published it (received digests only): the RTPS GUID prefix of its participant.
  std::array<std::uint8_t, 12> participant{};
};

/// Why this side holds on the peer at once, before the age watchdog (docs/design.md#the-wire).
enum class PeerGone : std::uint8_t {
  kNone,
  kShutdown,    ///< its last sample said it is stopping
  kUnmatched,   ///< its state writer went away (a clean exit, or its participant was deleted)
  kLiveliness,  ///< its writer's liveliness lease expired (a crash, a cut link)
};
const char* to_string(PeerGone g) noexcept;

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

/// One IPv4 address of this host and its interface's name ("127.0.0.1", "lo").
struct LocalAddress {
  std::string address, interface;
};
/// This host's IPv4 addresses (getifaddrs), in the system's order; empty when it cannot list them.
std::vector<LocalAddress> local_ipv4_addresses();

/// Counters the status line and metrics.json show.
struct EndpointCounters {
  std::uint64_t received = 0, accepted = 0;
  std::array<std::uint64_t, kRejectKinds> rejected{};
  std::uint64_t deadline_missed = 0, liveliness_lost = 0;  ///< DDS reports on the state reader
  /// Session digests from participants other than the pinned peer, after the handshake (ignored).
  std::uint64_t foreign_sessions = 0;
  std::uint64_t peer_adoptions = 0;  ///< a restarted peer taken on through the rejoin handshake
  std::uint64_t rejected_total() const noexcept;
};

/// When this side first saw the pinned peer go in this run (PeerGone::kNone: never).
struct PeerGoneNotice {
  PeerGone reason = PeerGone::kNone;
  std::int64_t mono_ns = 0;  ///< CLOCK_MONOTONIC when this side learnt it
  std::int64_t unix_ns = 0;  ///< CLOCK_REALTIME then (this process's clock, no injected offset)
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

  /// Pins the peer: from now on state samples are accepted only from the state writer of the
  /// participant that published `peer` (a digest wait_for_peer returned), and session digests
  /// of other participants change nothing. A restarted peer replaces it only through the rejoin
  /// handshake: a digest that matches this side's and carries the agreed start, taken only once
  /// the pinned peer is gone (it announced its shutdown, its writer unmatched or lost liveliness,
  /// or it has been silent for longer than the watchdog age).
  void pin_peer(const SessionDigest& peer);
  /// The session clock for the seq bound: step 0 at `start_mono_ns` (CLOCK_MONOTONIC), one step
  /// per `period_ns`. A sample whose seq is beyond the current step plus limits.max_future_ns is
  /// rejected (seq_ahead). Call once the start is agreed.
  void set_session_clock(std::int64_t start_mono_ns, std::int64_t period_ns);

  /// Publishes one state sample (stamps t_send_ns now). Not for the real-time thread: DDS takes
  /// locks; the side's publisher thread calls it.
  void publish(StateSample& s);
  /// Stops publishing state: publishes `last` once more with kFlagShuttingDown (a higher seq),
  /// then deletes the state writer, so the peer holds at once instead of on the age watchdog.
  void announce_shutdown(StateSample last);

  /// The newest accepted remote sample (reader: the control thread).
  Mailbox<StateSample>& inbox() noexcept;
  EndpointCounters counters() const noexcept;
  ClockSyncEstimate clock_estimate() const noexcept;
  const RealtimeClock& clock() const noexcept;
  netem::Shim& shim() noexcept;
  /// Whether the pinned peer's state writer is matched and has not said it is going.
  bool peer_alive() const noexcept;
  /// The watchdog's DDS verdict: the requested deadline was missed since the last accepted
  /// sample, or the pinned peer is gone (PeerGone). Real-time safe (atomic loads).
  bool peer_lost() const noexcept;
  PeerGoneNotice first_peer_gone() const noexcept;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

/// FNV-1a of a text (the scenario's canonical text for the digest).
std::uint64_t hash_text(const std::string& text) noexcept;

}  // namespace teleop::transport
