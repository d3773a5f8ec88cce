// Hostile and broken samples from a separate participant never reach the controller: the
// slave's endpoint drops and counts them (NaN, infinity, wrong DOF, absurd magnitude, an old
// seq, a timestamp from the far future), and only the valid ones land in its mailbox.
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <fastrtps/xmlparser/XMLProfileManager.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <limits>
#include <thread>

#include "teleop/transport/endpoint.hpp"
#include "teleopPubSubTypes.h"

namespace teleop::transport {
namespace {

namespace dds = eprosima::fastdds::dds;

std::int64_t now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

TEST(Endpoint, BadSamplesAreDroppedCountedAndNeverDelivered) {
  eprosima::fastrtps::LibrarySettingsAttributes lib;
  lib.intraprocess_delivery = eprosima::fastrtps::INTRAPROCESS_OFF;
  eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings(lib);
  const int domain = static_cast<int>(getpid() % 100) + 120;

  EndpointOptions o;
  o.domain = domain;
  o.side = Side::kSlave;
  o.peers = {"127.0.0.1"};
  o.interfaces = {"127.0.0.1"};
  o.shim.link.delay.kind = netem::DelayModelConfig::Kind::kConstant;
  o.shim.link.delay.constant_s = 0.0;
  o.shim.link.delay.min_s = 0.0;
  o.limits.dof = 2;
  SessionDigest mine{"slave", 2, "aftc", 42, "test", "0.1.0", 0};
  Endpoint ep(o, mine);

  // The intruder: a plain participant writing teleop::JointState on the master's state topic.
  dds::DomainParticipantQos pq = dds::PARTICIPANT_QOS_DEFAULT;
  eprosima::fastrtps::rtps::Locator_t peer;
  eprosima::fastrtps::rtps::IPLocator::setIPv4(peer, 127, 0, 0, 1);
  pq.wire_protocol().builtin.initialPeersList.push_back(peer);
  auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
  udp->interfaceWhiteList.push_back("127.0.0.1");
  pq.transport().use_builtin_transports = false;
  pq.transport().user_transports.push_back(udp);
  dds::DomainParticipant* p =
      dds::DomainParticipantFactory::get_instance()->create_participant(domain, pq);
  ASSERT_NE(p, nullptr);
  dds::TypeSupport type(new JointStatePubSubType());
  type.register_type(p);
  dds::Topic* topic =
      p->create_topic("teleop_master_state", "teleop::JointState", dds::TOPIC_QOS_DEFAULT);
  dds::DataWriterQos wq = dds::DATAWRITER_QOS_DEFAULT;
  wq.reliability().kind = dds::BEST_EFFORT_RELIABILITY_QOS;
  wq.data_sharing().off();
  dds::DataWriter* w =
      p->create_publisher(dds::PUBLISHER_QOS_DEFAULT)->create_datawriter(topic, wq);
  ASSERT_NE(w, nullptr);
  // Explicit wait for the match (the endpoint's reader shows up in the writer's status).
  dds::PublicationMatchedStatus st;
  for (int i = 0; i < 200 && (w->get_publication_matched_status(st), st.current_count == 0); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_GT(st.current_count, 0);

  struct Case {
    const char* what;
    std::uint64_t seq;
    std::uint32_t dof;
    double q0, dq0;
    std::int64_t t_shift_ns;
    Reject expect;
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const Case cases[] = {
      {"valid", 10, 2, 0.5, 0.0, 0, Reject::kNone},
      {"NaN", 11, 2, nan, 0.0, 0, Reject::kNotFinite},
      {"infinity", 12, 2, 0.5, inf, 0, Reject::kNotFinite},
      {"wrong DOF", 13, 3, 0.5, 0.0, 0, Reject::kWrongDof},
      {"absurd magnitude", 14, 2, 1e9, 0.0, 0, Reject::kMagnitude},
      {"old seq", 5, 2, 0.7, 0.0, 0, Reject::kOldSeq},
      {"replayed seq", 10, 2, 0.7, 0.0, 0, Reject::kOldSeq},
      {"from the future", 15, 2, 0.7, 0.0, 3600'000'000'000LL, Reject::kTime},
      {"from the far past", 16, 2, 0.7, 0.0, -3600'000'000'000LL, Reject::kTime},
      {"valid again", 17, 2, 0.25, 0.1, 0, Reject::kNone},
  };
  std::uint64_t expected[kRejectKinds] = {};
  for (const Case& c : cases) {
    const std::uint64_t before = ep.counters().received;
    JointState js;
    js.seq(c.seq);
    js.dof(c.dof);
    js.t_send_ns(now_ns() + c.t_shift_ns);
    js.q()[0] = c.q0;
    js.dq()[0] = c.dq0;
    ASSERT_TRUE(w->write(&js)) << c.what;
    // Explicit wait: the endpoint has seen this sample.
    for (int i = 0; i < 400 && ep.counters().received == before; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    ASSERT_EQ(ep.counters().received, before + 1) << c.what << ": not received";
    ++expected[static_cast<int>(c.expect)];
    StateSample got;
    const bool delivered = ep.inbox().read(got);
    if (c.expect == Reject::kNone) {
      ASSERT_TRUE(delivered) << c.what;
      EXPECT_EQ(got.seq, c.seq);
      EXPECT_EQ(got.q[0], c.q0);
    } else {
      EXPECT_FALSE(delivered) << c.what << " reached the mailbox";
    }
  }
  const EndpointCounters n = ep.counters();
  for (int k = 0; k < kRejectKinds; ++k) {
    EXPECT_EQ(n.rejected[static_cast<size_t>(k)], expected[k]) << to_string(static_cast<Reject>(k));
  }
  EXPECT_EQ(n.accepted, 2u);
  EXPECT_EQ(n.rejected_total(), 8u);
  p->delete_contained_entities();
  dds::DomainParticipantFactory::get_instance()->delete_participant(p);
}

}  // namespace
}  // namespace teleop::transport
