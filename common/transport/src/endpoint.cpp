// The Endpoint's public side: the session handshake (digests, pinning the peer, the waits), the
// state writer, and the counters and estimates the readers keep (endpoint_reader.cpp). The
// set-up is in endpoint_setup.cpp; these are the only files where the IDL types appear.
#include "teleop/transport/endpoint.hpp"

#include <time.h>

#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <mutex>

#include "endpoint_impl.hpp"
#include "teleop/core/time.hpp"
#include "teleopPubSubTypes.h"

namespace teleop::transport {

const char* to_string(PeerGone g) noexcept {
  switch (g) {
    case PeerGone::kNone:
      return "none";
    case PeerGone::kShutdown:
      return "shutdown announced";
    case PeerGone::kUnmatched:
      return "writer unmatched";
    case PeerGone::kLiveliness:
      return "liveliness lost";
  }
  return "unknown";
}

static_assert(teleop::kFlagShuttingDown == kFlagShuttingDown &&
                  teleop::kFlagSafeHold == kFlagSafeHold && teleop::kFlagResuming == kFlagResuming &&
                  teleop::kFlagEmergencyStop == kFlagEmergencyStop &&
                  teleop::kFlagEngaged == kFlagEngaged &&
                  teleop::kFlagInputStale == kFlagInputStale &&
                  teleop::kInputEngaged == kInputEngaged && teleop::kInputStop == kInputStop,
              "sample.hpp's flags are the IDL's");

std::uint64_t EndpointCounters::rejected_total() const noexcept {
  std::uint64_t n = 0;
  for (std::size_t k = 1; k < rejected.size(); ++k) n += rejected[k];
  return n;
}

std::uint64_t hash_text(const std::string& text) noexcept {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

namespace {

void to_idl(const SessionDigest& d, teleop::SessionInfo& s) {
  s.side(d.side);
  s.dof(d.dof);
  s.controller(d.controller);
  s.scenario_hash(d.scenario_hash);
  s.scenario_name(d.scenario_name.substr(0, 64));
  s.software_version(d.software_version.substr(0, 32));
  s.start_unix_ns(d.start_unix_ns);
  s.clock_mode(d.clock_mode.substr(0, 24));
  s.period_ns(d.period_ns);
  for (std::size_t k = 0; k < d.link_length_m.size(); ++k)
    s.link_length_m()[k] = d.link_length_m[k];
}

}  // namespace

void Endpoint::update_session(const SessionDigest& mine) {
  {
    std::lock_guard<std::mutex> lock(impl_->mu);
    impl_->mine = mine;
  }
  teleop::SessionInfo s;
  to_idl(mine, s);
  impl_->session_writer->write(&s);
}

void Endpoint::pin_peer(const SessionDigest& peer) {
  Impl& m = *impl_;
  std::lock_guard<std::mutex> lock(m.mu);
  for (std::size_t k = 0; k < 12; ++k) m.peer_prefix.value[k] = peer.participant[k];
  m.pinned = true;
  m.have_writer = false;
  m.have_last = false;
  m.last_heard_mono = clock_ns(CLOCK_MONOTONIC);
  m.peer = peer;
}

void Endpoint::set_session_clock(std::int64_t start_mono_ns, std::int64_t period_ns) {
  impl_->session_start_mono.store(start_mono_ns);
  impl_->session_period.store(period_ns);
}

void Endpoint::announce_shutdown(StateSample last) {
  if (!impl_->state_writer) return;
  last.seq += 1;
  last.flags |= kFlagShuttingDown;
  publish(last);
  impl_->publisher->delete_datawriter(impl_->state_writer);
  impl_->state_writer = nullptr;
}

std::optional<SessionDigest> Endpoint::wait_for_peer(std::chrono::milliseconds timeout,
                                                     const std::atomic<bool>& stop,
                                                     bool with_start) {
  Impl& m = *impl_;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  std::unique_lock<std::mutex> lock(m.mu);
  while (!stop.load()) {
    if (m.peer && (!with_start || m.peer->start_unix_ns > 0)) return m.peer;
    if (m.cv.wait_until(lock, std::min(deadline, std::chrono::steady_clock::now() +
                                                     std::chrono::milliseconds(100))) ==
            std::cv_status::timeout &&
        std::chrono::steady_clock::now() >= deadline) {
      break;
    }
  }
  return std::nullopt;
}

void Endpoint::flush_session(std::chrono::milliseconds timeout) {
  Impl& m = *impl_;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  dds::PublicationMatchedStatus st;
  while (std::chrono::steady_clock::now() < deadline) {
    m.session_writer->get_publication_matched_status(st);
    if (st.current_count > 0) break;
    std::unique_lock<std::mutex> lock(m.mu);
    m.cv.wait_for(lock, std::chrono::milliseconds(50));
  }
  const auto left = std::chrono::duration_cast<std::chrono::nanoseconds>(
      deadline - std::chrono::steady_clock::now());
  if (left.count() <= 0) return;
  m.session_writer->wait_for_acknowledgments(
      eprosima::fastrtps::Duration_t(static_cast<std::int32_t>(left.count() / 1000000000),
                                     static_cast<std::uint32_t>(left.count() % 1000000000)));
}

bool Endpoint::wait_for_peer_start(std::int64_t start_unix_ns, std::chrono::milliseconds timeout,
                                   const std::atomic<bool>& stop) {
  Impl& m = *impl_;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  std::unique_lock<std::mutex> lock(m.mu);
  while (!stop.load() && std::chrono::steady_clock::now() < deadline) {
    if (m.peer && m.peer->start_unix_ns == start_unix_ns) return true;
    m.cv.wait_until(
        lock, std::min(deadline, std::chrono::steady_clock::now() + std::chrono::milliseconds(20)));
  }
  return false;
}

bool Endpoint::wait_matched(std::chrono::milliseconds timeout, const std::atomic<bool>& stop) {
  Impl& m = *impl_;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  std::unique_lock<std::mutex> lock(m.mu);
  while (!stop.load() && std::chrono::steady_clock::now() < deadline) {
    if (m.writer_matched.load() && m.reader_matched.load()) return true;
    m.cv.wait_for(lock, std::chrono::milliseconds(100));
  }
  return false;
}

void Endpoint::publish(StateSample& s) {
  if (!impl_->state_writer) return;  // after announce_shutdown
  teleop::JointState js;
  js.seq(s.seq);
  s.t_send_ns = impl_->clock.now_ns();
  js.t_send_ns(s.t_send_ns);
  js.echo_t_send_ns(s.echo_t_send_ns);
  js.echo_t_recv_ns(s.echo_t_recv_ns);
  js.flags(s.flags);
  js.dof(s.dof);
  for (int k = 0; k < kMaxJoints; ++k) {
    js.q()[k] = s.q[k];
    js.dq()[k] = s.dq[k];
    js.ddq()[k] = s.ddq[k];
    js.tau()[k] = s.tau[k];
    js.wave()[k] = s.wave[k];
    js.energy()[k] = s.energy[k];
    js.tau_ext()[k] = s.tau_ext[k];
  }
  js.op_echo_t_send_ns(s.op_echo_t_send_ns);
  // For observers: how the incoming direction fared (lost on the link vs accepted here).
  s.in_dropped = impl_->shim->stats().dropped;
  s.in_accepted = impl_->accepted.load(std::memory_order_relaxed);
  js.in_dropped(s.in_dropped);
  js.in_accepted(s.in_accepted);
  impl_->state_writer->write(&js);
}

Mailbox<StateSample>& Endpoint::inbox() noexcept { return impl_->inbox; }

EndpointCounters Endpoint::counters() const noexcept {
  EndpointCounters c;
  c.received = impl_->received.load();
  c.accepted = impl_->accepted.load();
  for (std::size_t k = 0; k < c.rejected.size(); ++k) c.rejected[k] = impl_->rejected[k].load();
  c.deadline_missed = impl_->deadline_missed.load();
  c.liveliness_lost = impl_->liveliness_lost.load();
  c.foreign_sessions = impl_->foreign_sessions.load();
  c.peer_adoptions = impl_->peer_adoptions.load();
  return c;
}

ClockSyncEstimate Endpoint::clock_estimate() const noexcept {
  ClockSyncEstimate e{};
  e.valid = impl_->clock_valid.load();
  e.offset_ns = impl_->offset_ns.load();
  e.round_trip_ns = impl_->round_trip_ns.load();
  e.asymmetry_bound_ns = impl_->bound_ns.load();
  e.samples = impl_->clock_samples.load();
  return e;
}

const RealtimeClock& Endpoint::clock() const noexcept { return impl_->clock; }
netem::Shim& Endpoint::shim() noexcept { return *impl_->shim; }
bool Endpoint::peer_alive() const noexcept {
  return impl_->reader_matched.load() && impl_->gone_reason.load() == 0;
}
bool Endpoint::peer_lost() const noexcept {
  return impl_->deadline_flag.load(std::memory_order_relaxed) ||
         impl_->gone_reason.load(std::memory_order_relaxed) != 0;
}
PeerGoneNotice Endpoint::first_peer_gone() const noexcept {
  PeerGoneNotice n;
  n.reason = static_cast<PeerGone>(impl_->first_gone_reason.load());
  n.mono_ns = impl_->first_gone_mono.load();
  n.unix_ns = impl_->first_gone_unix.load();
  return n;
}

}  // namespace teleop::transport
