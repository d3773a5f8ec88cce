// The netem shim: a Fast DDS ChainingTransport over UDPv4 that holds every incoming user-data
// datagram until a due time from a seeded Link model (delay, loss, duplication, outage,
// reordering), then hands it to Fast DDS from its own Boost.Asio thread. Root-free, in-process.
//
// Placement: on the receiving side. The participant that receives a direction's samples carries
// that direction's model (the slave's shim imposes dT_m, the master's dT_s), and its ground-truth
// log and clock are the receiver's own.
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "teleop/netem/link.hpp"

namespace eprosima::fastdds::dds {
class DomainParticipantQos;
}

namespace teleop::netem {

/// Which datagrams the shim delays. Everything else passes through at once.
enum class Scope { kUserData, kAll };

/// What sets t = 0 of the link model. kFirstDatagram: the first datagram in the scope (as sample 0
/// is t = 0 in teleop-sim). kExplicit: only Shim::set_epoch(); until it is called, datagrams in the
/// scope pass at once, undelayed and unlogged (counted in passed_through): the model describes a
/// session from its start, and the handshake that agrees on that start is not part of it.
enum class EpochMode { kFirstDatagram, kExplicit };

struct ShimOptions {
  LinkConfig link;
  Scope scope = Scope::kUserData;
  EpochMode epoch_mode = EpochMode::kFirstDatagram;
  std::size_t slot_bytes = 2048;       ///< largest datagram held; larger ones pass (counted)
  std::size_t slots = 8192;            ///< datagrams in flight at most (> 4 s at 1 kHz)
  std::size_t log_capacity = 1 << 16;  ///< ground-truth records kept until drained
  /// UDPv4 interfaces to use (empty: all); e.g. {"127.0.0.1"} or a namespace's address.
  std::vector<std::string> interfaces;
  void validate(Problems& problems) const;
};

/// One user-data datagram's ground truth (times on the receiver's CLOCK_MONOTONIC, ns since the
/// shim's epoch; CLOCK_REALTIME of the arrival for matching with sample timestamps).
struct GroundTruth {
  std::uint64_t index = 0;      ///< datagram number (the Link model's index)
  std::uint64_t writer_sn = 0;  ///< RTPS sequence number of the first user sample in it
  std::uint32_t writer_entity = 0;
  std::uint32_t size = 0;
  std::int64_t arrival_ns = 0;  ///< when the shim got it
  std::int64_t due_ns = 0;      ///< arrival + model delay (0 when dropped)
  std::int64_t release_ns = 0;  ///< when it was handed to Fast DDS (0 when dropped)
  std::int64_t arrival_realtime_ns = 0;
  DropReason drop = DropReason::kNone;
  bool duplicate = false;   ///< this record is the second copy
  bool queue_full = false;  ///< dropped because every slot was in use
};

/// Counters (monotonic) and the release-lateness histogram.
struct ShimStats {
  std::uint64_t user_datagrams = 0;  ///< datagrams in the scope (each gets a model decision)
  std::uint64_t passed_through = 0;  ///< outside the scope, oversize, or before the epoch (kExplicit)
  std::uint64_t oversize = 0;
  std::uint64_t dropped = 0;  ///< by the model (loss, outage, trace)
  std::uint64_t dropped_queue_full = 0;
  std::uint64_t duplicated = 0;
  std::uint64_t released = 0;       ///< handed to Fast DDS (queued or, when due at once, inline)
  std::uint64_t released_late = 0;  ///< lateness above 1 ms
  std::uint64_t log_overflow = 0;   ///< ground-truth records lost (log not drained)
  std::uint64_t queue_high_water = 0;
  std::uint64_t thread_cpu_ns = 0;    ///< CPU time of the release thread so far
  std::uint64_t delivery_cpu_ns = 0;  ///< of which inside Fast DDS's processing of the datagrams
  /// Lateness (release - due) histogram: bucket k counts [2^k, 2^(k+1)) microseconds, k = 0
  /// also holds < 1 us.
  std::array<std::uint64_t, 24> lateness_us_log2{};
  /// Quantile q in [0, 1] of the lateness histogram [us] (upper bucket edge).
  double lateness_quantile_us(double q) const noexcept;
};

class ShimCore;

/// The shim of one participant. Create it, attach it to the participant's QoS, create the
/// participant; the transport Fast DDS builds from the QoS uses this shim's queue and thread.
class Shim {
 public:
  /// Validates the options (throws ConfigError) and starts the release thread.
  explicit Shim(const ShimOptions& options);
  ~Shim();
  Shim(const Shim&) = delete;
  Shim& operator=(const Shim&) = delete;

  /// Makes the QoS use only UDPv4 through this shim (builtin transports, hence shared memory,
  /// off). Data sharing is a reader/writer QoS: turn it off there (see disable_data_sharing).
  void attach(eprosima::fastdds::dds::DomainParticipantQos& qos);

  /// Moves up to `max` ground-truth records into `out`; the owner calls it periodically.
  std::size_t drain(GroundTruth* out, std::size_t max) noexcept;
  ShimStats stats() const noexcept;
  /// t = 0 of the Link model and of the ground-truth times (steady clock): the arrival of the
  /// first user datagram (teleop-sim's sample 0 is t = 0 too) or what set_epoch() set (see
  /// EpochMode). Meaningless before that.
  std::chrono::steady_clock::time_point epoch() const noexcept;
  /// Sets t = 0 explicitly (e.g. the run's common start); earlier datagrams get negative times.
  /// Under EpochMode::kExplicit, the shim delays nothing until this is called.
  void set_epoch(std::chrono::steady_clock::time_point t);

 private:
  std::shared_ptr<ShimCore> core_;
  std::vector<std::string> interfaces_;
};

}  // namespace teleop::netem
