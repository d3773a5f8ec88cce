// The read-only participant of teleop-monitor (see observer.hpp).
#include "teleop/transport/observer.hpp"

#include <time.h>

#include <atomic>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TopicDescription.hpp>
#include <stdexcept>

#include "qos.hpp"
#include "teleop/core/time.hpp"
#include "teleopPubSubTypes.h"

namespace teleop::transport {

namespace dds = eprosima::fastdds::dds;
using detail::require;

struct Observer::Impl : dds::DataReaderListener {
  ObserverSink* sink = nullptr;
  dds::DomainParticipant* participant = nullptr;
  std::array<std::atomic<int>, 2> writers{};
  std::array<std::atomic<std::uint64_t>, 2> liveliness_lost{};

  ~Impl() override {
    if (participant) {
      participant->delete_contained_entities();
      dds::DomainParticipantFactory::get_instance()->delete_participant(participant);
    }
  }

  // Readers are told apart by topic (a callback may come before create_datareader returned).
  static int topic_of(dds::DataReader* r) {
    const std::string& name = r->get_topicdescription()->get_name();
    if (name == detail::kMasterTopic) return 0;
    if (name == detail::kSlaveTopic) return 1;
    return 2;
  }

  void on_data_available(dds::DataReader* reader) override {
    dds::SampleInfo info;
    const int topic = topic_of(reader);
    if (topic == 2) {
      teleop::SessionInfo s;
      while (reader->take_next_sample(&s, &info) == ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data) continue;
        SessionDigest d = detail::from_idl(s);
        d.participant = detail::to_bytes(info.sample_identity.writer_guid().guidPrefix);
        sink->on_session(d);
      }
      return;
    }
    teleop::JointState js;
    while (reader->take_next_sample(&js, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      StateSample s = detail::from_idl(js);
      s.t_recv_ns = clock_ns(CLOCK_REALTIME);
      s.t_recv_mono_ns = clock_ns(CLOCK_MONOTONIC);
      s.writer_sn = info.sample_identity.sequence_number().to64long();
      sink->on_state(topic == 0 ? Side::kMaster : Side::kSlave, s,
                     detail::to_bytes(info.sample_identity.writer_guid().guidPrefix));
    }
  }

  void on_subscription_matched(dds::DataReader* reader,
                               const dds::SubscriptionMatchedStatus& st) override {
    const int topic = topic_of(reader);
    if (topic < 2) writers[static_cast<std::size_t>(topic)].store(st.current_count);
  }

  void on_liveliness_changed(dds::DataReader* reader,
                             const dds::LivelinessChangedStatus& st) override {
    const int topic = topic_of(reader);
    if (topic < 2 && st.not_alive_count_change > 0) {
      liveliness_lost[static_cast<std::size_t>(topic)].fetch_add(
          static_cast<std::uint64_t>(st.not_alive_count_change));
    }
  }
};

Observer::Observer(const ObserverOptions& options, ObserverSink& sink)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.sink = &sink;
  dds::DomainParticipantQos pq = detail::participant_qos("teleop-monitor", options.peers);
  detail::udpv4_only(pq, options.interfaces);
  apply_security(options.security, "monitor", pq);
  m.participant = detail::create_participant(options.domain, pq);
  dds::Subscriber* sub =
      require(m.participant->create_subscriber(dds::SUBSCRIBER_QOS_DEFAULT), "create_subscriber");
  // No deadline or liveliness requested: a reader that requests them refuses writers that do
  // not offer them, and the sides offer them only when their watchdog is on.
  const dds::DataReaderQos rq = detail::state_reader_qos(0.0);
  for (const char* name : {detail::kMasterTopic, detail::kSlaveTopic}) {
    dds::Topic* t =
        require(m.participant->create_topic(name, "teleop::JointState", dds::TOPIC_QOS_DEFAULT),
                "create_topic (state)");
    require(sub->create_datareader(t, rq, &m), "create_datareader (state)");
  }
  dds::Topic* session =
      require(m.participant->create_topic(detail::kSessionTopic, "teleop::SessionInfo",
                                          dds::TOPIC_QOS_DEFAULT),
              "create_topic (session)");
  require(sub->create_datareader(session, detail::session_reader_qos(), &m),
          "create_datareader (session)");
}

Observer::~Observer() = default;

ObserverHealth Observer::health(Side side) const noexcept {
  const std::size_t k = side == Side::kMaster ? 0 : 1;
  ObserverHealth h;
  h.writers = impl_->writers[k].load();
  h.liveliness_lost = impl_->liveliness_lost[k].load();
  return h;
}

}  // namespace teleop::transport
