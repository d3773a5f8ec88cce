// The operator's path, both ends (see console.hpp): the console's writer and the master's reader,
// each on a participant of its own over plain UDPv4 (no netem shim: the input does not cross the
// teleoperation link).
#include "teleop/transport/console.hpp"

#include <time.h>

#include <atomic>
#include <cmath>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <mutex>

#include "qos.hpp"
#include "teleop/core/time.hpp"
#include "teleopPubSubTypes.h"

namespace teleop::transport {

namespace dds = eprosima::fastdds::dds;
using detail::require;

namespace {

dds::DomainParticipant* console_participant(const ConsoleOptions& o, const char* name,
                                            const char* identity) {
  dds::DomainParticipantQos pq = detail::participant_qos(name, o.peers);
  detail::udpv4_only(pq, o.interfaces);
  SecurityOptions sec = o.security;
  if (sec.identity.empty()) sec.identity = identity;
  apply_security(sec, identity, pq);
  return detail::create_participant(o.domain, pq);
}

dds::Topic* operator_topic(dds::DomainParticipant* p) {
  return require(p->create_topic(kOperatorTopic, "teleop::OperatorInput", dds::TOPIC_QOS_DEFAULT),
                 "create_topic (operator)");
}

// With DDS-Security, Fast DDS's local access control refuses the entity when the identity's grant
// does not cover teleop_operator: say which identity and what make-pki.sh grants, rather than
// only "create_datawriter failed".
template <class T>
T* require_allowed(T* entity, const char* what, const SecurityOptions& sec, const char* identity,
                   const char* needed) {
  if (entity || !sec.enabled) return require(entity, what);
  const std::string id = sec.identity.empty() ? identity : sec.identity;
  throw std::runtime_error(
      std::string("DDS: ") + what + " failed: the permissions of identity '" + id + "' in " +
      sec.dir + " do not allow " + needed + " " + kOperatorTopic +
      " (deploy/security/make-pki.sh " +
      "grants publishing it to the operator identity only, subscribing to the master; " +
      "permissions made before it knew the topic need it run again: docs/security.md)");
}

void delete_participant(dds::DomainParticipant* p) {
  if (!p) return;
  p->delete_contained_entities();
  dds::DomainParticipantFactory::get_instance()->delete_participant(p);
}

}  // namespace

// ---- the console's writer ----

struct ConsoleWriter::Impl : dds::DataWriterListener {
  dds::DomainParticipant* participant = nullptr;
  dds::DataWriter* writer = nullptr;
  std::mutex mu;  // publish() from any thread: one seq sequence
  std::uint64_t seq = 0;
  std::atomic<std::uint64_t> published{0};
  std::atomic<int> matched{0};

  void on_publication_matched(dds::DataWriter*, const dds::PublicationMatchedStatus& st) override {
    matched.store(st.current_count);
  }
  ~Impl() override { delete_participant(participant); }
};

ConsoleWriter::ConsoleWriter(const ConsoleOptions& options) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.participant = console_participant(options, "teleop-console", "operator");
  dds::Publisher* pub =
      require(m.participant->create_publisher(dds::PUBLISHER_QOS_DEFAULT), "create_publisher");
  m.writer = require_allowed(pub->create_datawriter(operator_topic(m.participant),
                                                    detail::state_writer_qos(0.0), &m),
                             "create_datawriter (operator)", options.security, "operator",
                             "publishing");
}

ConsoleWriter::~ConsoleWriter() = default;

void ConsoleWriter::publish(const double* q_ref, int dof, std::uint32_t flags) {
  teleop::OperatorInput in;
  std::lock_guard<std::mutex> lock(impl_->mu);
  in.seq(impl_->seq++);
  in.t_send_ns(clock_ns(CLOCK_REALTIME));
  in.flags(flags);
  in.dof(static_cast<std::uint32_t>(dof));
  for (int k = 0; k < dof && k < kMaxJoints; ++k) in.q_ref()[static_cast<std::size_t>(k)] = q_ref[k];
  impl_->writer->write(&in);
  impl_->published.fetch_add(1);
}

int ConsoleWriter::matched() const noexcept { return impl_->matched.load(); }
std::uint64_t ConsoleWriter::published() const noexcept { return impl_->published.load(); }

// ---- the master's reader ----

struct ConsoleReader::Impl : dds::DataReaderListener {
  dds::DomainParticipant* participant = nullptr;
  Mailbox<OperatorSample> inbox;
  std::uint32_t dof = 2;
  double max_abs_q = 1e3;
  // Listener state: one call at a time for one reader, and the mutex for the matched callback.
  std::mutex mu;
  bool pinned = false;
  eprosima::fastrtps::rtps::GUID_t pinned_writer;
  bool have_last = false;
  std::uint64_t last_seq = 0;
  OperatorSample last;                  // the pinned console's newest accepted input
  std::int64_t last_pinned_mono = 0;    // when it arrived
  std::atomic<std::uint64_t> received{0}, accepted{0}, foreign{0}, invalid{0};
  std::atomic<std::uint64_t> foreign_stops{0}, pins{0};
  std::atomic<int> writers{0};
  std::atomic<bool> pinned_now{false};

  ~Impl() override { delete_participant(participant); }

  bool valid(const teleop::OperatorInput& in) const {
    if (in.dof() != dof) return false;
    if ((in.flags() & ~(kInputEngaged | kInputStop)) != 0) return false;
    for (std::uint32_t k = 0; k < dof; ++k) {
      const double v = in.q_ref()[k];
      if (!std::isfinite(v) || std::abs(v) > max_abs_q) return false;
    }
    return true;
  }

  // The pinned console's silence after which another console may take over [ns]: a console
  // that stopped sending but is still matched (a pad pulled out, a frozen host) must not lock
  // the others out until DDS's lease expires.
  static constexpr std::int64_t kPinSilenceNs = 1'000'000'000;

  OperatorSample to_sample(const teleop::OperatorInput& in) const {
    OperatorSample s;
    s.seq = in.seq();
    s.t_send_ns = in.t_send_ns();
    s.flags = in.flags();
    s.dof = in.dof();
    for (std::uint32_t k = 0; k < dof; ++k) s.q_ref[k] = in.q_ref()[k];
    s.t_recv_ns = clock_ns(CLOCK_REALTIME);
    s.t_recv_mono_ns = clock_ns(CLOCK_MONOTONIC);
    return s;
  }

  void on_data_available(dds::DataReader* reader) override {
    teleop::OperatorInput in;
    dds::SampleInfo info;
    while (reader->take_next_sample(&in, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      received.fetch_add(1);
      const auto& writer = info.sample_identity.writer_guid();
      std::lock_guard<std::mutex> lock(mu);
      const std::int64_t now = clock_ns(CLOCK_MONOTONIC);
      if (pinned && writer != pinned_writer && now - last_pinned_mono > kPinSilenceNs &&
          valid(in)) {
        pinned = false;  // the pinned console fell silent: this one takes over
        pinned_now.store(false);
      }
      if (pinned && writer != pinned_writer) {
        foreign.fetch_add(1);
        // Any authorised console's emergency stop counts: it reaches the coupling as the pinned
        // console's last input with the stop pressed (the release stays the pinned console's).
        if (valid(in) && (in.flags() & kInputStop) != 0 && have_last) {
          OperatorSample s = last;
          s.flags = (s.flags | kInputStop) & ~kInputEngaged;
          s.t_recv_ns = clock_ns(CLOCK_REALTIME);
          s.t_recv_mono_ns = now;
          inbox.write(s);
          foreign_stops.fetch_add(1);
        }
        continue;
      }
      if (!valid(in) || (pinned && have_last && in.seq() <= last_seq)) {
        invalid.fetch_add(1);
        continue;
      }
      OperatorSample s = to_sample(in);
      if (!pinned) {
        pinned = true;
        pinned_writer = writer;
        pinned_now.store(true);
        pins.fetch_add(1);
        // A new console's first input reads as disengaged: an engaged coupling re-anchors on
        // its next one instead of jumping to the new console's reference.
        s.flags &= ~kInputEngaged;
      }
      have_last = true;
      last_seq = in.seq();
      last = s;
      last_pinned_mono = now;
      inbox.write(s);
      accepted.fetch_add(1);
    }
  }

  void on_subscription_matched(dds::DataReader*,
                               const dds::SubscriptionMatchedStatus& st) override {
    writers.store(st.current_count);
    std::lock_guard<std::mutex> lock(mu);
    // The pinned console went: the next one may take over (its seq counts anew).
    if (st.current_count_change < 0 && pinned &&
        eprosima::fastrtps::rtps::iHandle2GUID(st.last_publication_handle) == pinned_writer) {
      pinned = false;
      have_last = false;
      pinned_now.store(false);
    }
  }
};

ConsoleReader::ConsoleReader(const ConsoleOptions& options, std::uint32_t dof,
                             double max_abs_q_rad)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.dof = dof;
  m.max_abs_q = max_abs_q_rad;
  m.participant = console_participant(options, "teleop-master-console", "master");
  dds::Subscriber* sub =
      require(m.participant->create_subscriber(dds::SUBSCRIBER_QOS_DEFAULT), "create_subscriber");
  require_allowed(
      sub->create_datareader(operator_topic(m.participant), detail::state_reader_qos(0.0), &m),
      "create_datareader (operator)", options.security, "master", "subscribing to");
}

ConsoleReader::~ConsoleReader() = default;

Mailbox<OperatorSample>& ConsoleReader::inbox() noexcept { return impl_->inbox; }

ConsoleCounters ConsoleReader::counters() const noexcept {
  ConsoleCounters c;
  c.received = impl_->received.load();
  c.accepted = impl_->accepted.load();
  c.foreign = impl_->foreign.load();
  c.invalid = impl_->invalid.load();
  c.foreign_stops = impl_->foreign_stops.load();
  c.pins = impl_->pins.load();
  c.writers = impl_->writers.load();
  c.pinned = impl_->pinned_now.load();
  return c;
}

}  // namespace teleop::transport
