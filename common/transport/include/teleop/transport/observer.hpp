// A read-only DDS participant on a running session (teleop-monitor): subscribes to both state
// topics and the session topic with the sides' own QoS, never writes, and hands every sample to a
// sink as plain data. It has no netem shim (it is not on a link) and no effect on the pair: its
// readers request no deadline or liveliness, so they match the sides' writers whatever those
// offer, and the sides' readers have nothing of it to match.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "teleop/core/side.hpp"
#include "teleop/transport/endpoint.hpp"
#include "teleop/transport/sample.hpp"
#include "teleop/transport/security.hpp"

namespace teleop::transport {

struct ObserverOptions {
  int domain = 0;
  std::vector<std::string> peers;       ///< IPv4 addresses of the sides (unicast discovery)
  std::vector<std::string> interfaces;  ///< local IPv4 addresses to use (empty: all)
  /// DDS-Security: its own identity (default "monitor", deploy/security/make-pki.sh), whose
  /// permissions allow subscribing only.
  SecurityOptions security;
};

/// Receives what the observer reads; called on the DDS listener threads (one call at a time per
/// reader, both readers possibly at once): keep it short and thread-safe.
class ObserverSink {
 public:
  virtual ~ObserverSink() = default;
  /// A state sample of `side`, with t_recv_ns (CLOCK_REALTIME) and t_recv_mono_ns stamped at
  /// take(); `writer` is the RTPS GUID prefix of the participant that wrote it. Not validated
  /// beyond what DDS guarantees: the sink decides what it trusts.
  virtual void on_state(Side side, const StateSample& s,
                        const std::array<std::uint8_t, 12>& writer) = 0;
  /// A side's session digest (SessionDigest::participant filled in).
  virtual void on_session(const SessionDigest& d) = 0;
};

/// The observer's view of DDS, per side.
struct ObserverHealth {
  int writers = 0;                    ///< state writers of that side currently matched
  std::uint64_t liveliness_lost = 0;  ///< writers whose liveliness lease expired
};

class Observer {
 public:
  /// Creates the participant and its three readers; throws std::runtime_error naming the step
  /// that failed (and, for DDS-Security, the missing file).
  Observer(const ObserverOptions& options, ObserverSink& sink);
  ~Observer();
  Observer(const Observer&) = delete;
  Observer& operator=(const Observer&) = delete;

  ObserverHealth health(Side side) const noexcept;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace teleop::transport
