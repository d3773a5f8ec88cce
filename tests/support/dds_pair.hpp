// Two real Fast DDS participants in one process over UDPv4 on loopback (no shared memory, no data
// sharing): a sender and a receiver whose transport may go through a netem shim. For tests and
// benchmarks of the shim.
#pragma once

#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <fastrtps/xmlparser/XMLProfileManager.h>
#include <time.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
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
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include "teleop/core/time.hpp"
#include "dds_env.hpp"
#include "teleop/netem/shim.hpp"
#include "teleopPubSubTypes.h"

namespace teleop::testing {

namespace dds = eprosima::fastdds::dds;

using teleop::realtime_ns;

/// A sample as the receiving test saw it.
struct Received {
  std::uint64_t seq = 0;        ///< JointState.seq
  std::uint64_t writer_sn = 0;  ///< RTPS sequence number (SampleInfo)
  std::int64_t t_send_ns = 0;   ///< sender's CLOCK_REALTIME
  std::int64_t t_recv_ns = 0;   ///< receiver's CLOCK_REALTIME in on_data_available
};

class DdsPair {
 public:
  /// `shim` (may be null) goes into the receiver's participant. Unique topic per pair.
  DdsPair(int domain, const std::string& topic, netem::Shim* shim) {
    wlistener_.self = this;
    rlistener_.self = this;
    // Two participants in one process: without this Fast DDS hands samples over in memory and no
    // transport (hence no shim) sees them.
    disable_intraprocess();
    auto* factory = dds::DomainParticipantFactory::get_instance();
    sender_ = factory->create_participant(domain, qos(nullptr, 0));
    receiver_ = factory->create_participant(domain, qos(shim, 1));
    if (!sender_ || !receiver_) throw std::runtime_error("create_participant failed");
    for (dds::DomainParticipant* p : {sender_, receiver_}) {
      dds::TypeSupport type(new JointStatePubSubType());
      if (type.register_type(p) != ReturnCode_t::RETCODE_OK)
        throw std::runtime_error("register_type");
    }
    dds::Topic* tw = sender_->create_topic(topic, "teleop::JointState", dds::TOPIC_QOS_DEFAULT);
    dds::Topic* tr = receiver_->create_topic(topic, "teleop::JointState", dds::TOPIC_QOS_DEFAULT);
    if (!tw || !tr) throw std::runtime_error("create_topic failed");
    dds::Publisher* pub = sender_->create_publisher(dds::PUBLISHER_QOS_DEFAULT);
    dds::Subscriber* sub = receiver_->create_subscriber(dds::SUBSCRIBER_QOS_DEFAULT);
    dds::DataWriterQos wq = dds::DATAWRITER_QOS_DEFAULT;
    wq.reliability().kind = dds::BEST_EFFORT_RELIABILITY_QOS;
    wq.history().kind = dds::KEEP_LAST_HISTORY_QOS;
    wq.history().depth = 1;
    wq.data_sharing().off();
    dds::DataReaderQos rq = dds::DATAREADER_QOS_DEFAULT;
    rq.reliability().kind = dds::BEST_EFFORT_RELIABILITY_QOS;
    rq.history().kind = dds::KEEP_LAST_HISTORY_QOS;
    rq.history().depth = 1;
    rq.data_sharing().off();
    writer_ = pub->create_datawriter(tw, wq, &wlistener_);
    reader_ = sub->create_datareader(tr, rq, &rlistener_);
    if (!writer_ || !reader_) throw std::runtime_error("create endpoint failed");
  }

  ~DdsPair() {
    for (dds::DomainParticipant* p : {sender_, receiver_}) {
      if (!p) continue;
      p->delete_contained_entities();
      dds::DomainParticipantFactory::get_instance()->delete_participant(p);
    }
  }

  /// Waits for the writer and the reader to match (discovery goes through the shim too, so its
  /// delay applies when the scope is kAll). False on timeout.
  bool wait_matched(std::chrono::seconds timeout) {
    std::unique_lock<std::mutex> lock(mu_);
    return cv_.wait_for(lock, timeout,
                        [&] { return wlistener_.matched > 0 && rlistener_.matched > 0; });
  }

  /// Publishes one sample stamped now.
  void publish(std::uint64_t seq) {
    JointState s;
    s.seq(seq);
    s.dof(2);
    s.t_send_ns(realtime_ns());
    writer_->write(&s);
  }

  /// Publishes `count` samples every `period` on an absolute schedule.
  void publish_paced(std::uint64_t count, std::chrono::nanoseconds period) {
    timespec next{};
    clock_gettime(CLOCK_MONOTONIC, &next);
    for (std::uint64_t k = 0; k < count; ++k) {
      publish(k);
      next.tv_nsec += static_cast<long>(period.count());
      while (next.tv_nsec >= 1000000000L) {
        next.tv_nsec -= 1000000000L;
        ++next.tv_sec;
      }
      clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
    }
  }

  /// Waits until `pred(received count)` holds or the timeout passes.
  template <typename Pred>
  bool wait_received(std::chrono::milliseconds timeout, Pred pred) {
    std::unique_lock<std::mutex> lock(mu_);
    return cv_.wait_for(lock, timeout, [&] { return pred(rlistener_.samples.size()); });
  }

  std::vector<Received> received() {
    std::lock_guard<std::mutex> lock(mu_);
    return rlistener_.samples;
  }

 private:
  // Explicit participant ids: Fast DDS numbers participants process-wide, and unicast discovery
  // through initial peers only probes the first few ids of a domain.
  dds::DomainParticipantQos qos(netem::Shim* shim, int participant_id) {
    dds::DomainParticipantQos q = dds::PARTICIPANT_QOS_DEFAULT;
    q.wire_protocol().participant_id = participant_id;
    eprosima::fastrtps::rtps::Locator_t peer;
    eprosima::fastrtps::rtps::IPLocator::setIPv4(peer, 127, 0, 0, 1);
    q.wire_protocol().builtin.initialPeersList.push_back(peer);
    if (shim) {
      shim->attach(q);
    } else {
      auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
      udp->interfaceWhiteList.push_back("127.0.0.1");
      q.transport().use_builtin_transports = false;
      q.transport().user_transports.push_back(udp);
    }
    return q;
  }

  struct WriterListener : dds::DataWriterListener {
    DdsPair* self = nullptr;
    int matched = 0;
    void on_publication_matched(dds::DataWriter*, const dds::PublicationMatchedStatus& s) override {
      std::lock_guard<std::mutex> lock(self->mu_);
      matched = s.current_count;
      self->cv_.notify_all();
    }
  };
  struct ReaderListener : dds::DataReaderListener {
    DdsPair* self = nullptr;
    int matched = 0;
    std::vector<Received> samples;
    void on_subscription_matched(dds::DataReader*,
                                 const dds::SubscriptionMatchedStatus& s) override {
      std::lock_guard<std::mutex> lock(self->mu_);
      matched = s.current_count;
      self->cv_.notify_all();
    }
    void on_data_available(dds::DataReader* reader) override {
      JointState s;
      dds::SampleInfo info;
      while (reader->take_next_sample(&s, &info) == ReturnCode_t::RETCODE_OK) {
        const std::int64_t now = realtime_ns();
        if (!info.valid_data) continue;
        std::lock_guard<std::mutex> lock(self->mu_);
        samples.push_back(
            {s.seq(), info.sample_identity.sequence_number().to64long(), s.t_send_ns(), now});
        self->cv_.notify_all();
      }
    }
  };

  std::mutex mu_;
  std::condition_variable cv_;
  WriterListener wlistener_;
  ReaderListener rlistener_;
  dds::DomainParticipant* sender_ = nullptr;
  dds::DomainParticipant* receiver_ = nullptr;
  dds::DataWriter* writer_ = nullptr;
  dds::DataReader* reader_ = nullptr;
};

}  // namespace teleop::testing
