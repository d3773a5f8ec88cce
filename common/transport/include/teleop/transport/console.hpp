// The operator's path (docs/design.md#the-operator): a console (teleop-console, teleop-monitor
// --drive) publishes OperatorInput on topic teleop_operator; the master reads it on a participant
// of its own, plain UDPv4 without the netem shim (the operator sits at the master: the input does
// not cross the link), pins the first console writer whose input it accepts, as it pins its peer
// (another takes over when it goes, or after 1 s of its silence; a new console's first input
// reads as disengaged, so an engaged coupling re-anchors), passes on any console's emergency
// stop, and hands the newest input to the control thread through a mailbox.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "teleop/core/mailbox.hpp"
#include "teleop/transport/sample.hpp"
#include "teleop/transport/security.hpp"

namespace teleop::transport {

inline constexpr const char* kOperatorTopic = "teleop_operator";

/// Where a console participant (either end) lives.
struct ConsoleOptions {
  int domain = 0;
  std::vector<std::string> peers;       ///< IPv4 addresses to discover (unicast)
  std::vector<std::string> interfaces;  ///< local IPv4 addresses to use (empty: all)
  /// DDS-Security: the writer's identity is "operator", the master's reader uses "master".
  SecurityOptions security;
};

/// The console's end: one writer on teleop_operator (BEST_EFFORT, KEEP_LAST 1, no data sharing).
class ConsoleWriter {
 public:
  /// Throws std::runtime_error naming the DDS step that failed.
  explicit ConsoleWriter(const ConsoleOptions& options);
  ~ConsoleWriter();
  ConsoleWriter(const ConsoleWriter&) = delete;
  ConsoleWriter& operator=(const ConsoleWriter&) = delete;

  /// Publishes one input: the joint reference (`dof` values) and the flags (kInputEngaged,
  /// kInputStop). seq counts from 0; t_send_ns is stamped here (CLOCK_REALTIME). Thread-safe.
  void publish(const double* q_ref, int dof, std::uint32_t flags);
  /// Readers (masters) matched now.
  int matched() const noexcept;
  /// Inputs published so far.
  std::uint64_t published() const noexcept;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

/// Why the master's console reader dropped an input.
struct ConsoleCounters {
  std::uint64_t received = 0;  ///< every input that reached the reader
  std::uint64_t accepted = 0;  ///< into the mailbox
  std::uint64_t foreign = 0;   ///< from a writer other than the pinned console's
  std::uint64_t invalid = 0;   ///< wrong dof, not finite, |q_ref| beyond limits, old seq
  /// Emergency stops from a console other than the pinned one, passed on (any console's stop
  /// counts; its release is the pinned console's).
  std::uint64_t foreign_stops = 0;
  std::uint64_t pins = 0;      ///< consoles pinned so far (a takeover adds one)
  int writers = 0;             ///< console writers matched now
  bool pinned = false;         ///< a console's writer is pinned
};

/// The master's end: its own participant (no shim) and a reader on teleop_operator.
class ConsoleReader {
 public:
  /// `dof`: the master's joints; inputs of another dof are invalid. Throws std::runtime_error.
  ConsoleReader(const ConsoleOptions& options, std::uint32_t dof, double max_abs_q_rad = 1e3);
  ~ConsoleReader();
  ConsoleReader(const ConsoleReader&) = delete;
  ConsoleReader& operator=(const ConsoleReader&) = delete;

  /// The newest accepted input (the control thread reads it; lock-free).
  Mailbox<OperatorSample>& inbox() noexcept;
  ConsoleCounters counters() const noexcept;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace teleop::transport
