// The participant set-up and QoS shared by the Endpoint and the Observer (see qos.hpp).
#include "qos.hpp"

#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

#include <cmath>
#include <cstdint>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <memory>

#include "teleopPubSubTypes.h"

namespace teleop::transport::detail {

namespace dds = eprosima::fastdds::dds;

namespace {

eprosima::fastrtps::Duration_t duration(double s) {
  return eprosima::fastrtps::Duration_t(static_cast<std::int32_t>(std::floor(s)),
                                        static_cast<std::uint32_t>((s - std::floor(s)) * 1e9));
}

}  // namespace

dds::DomainParticipantQos participant_qos(const std::string& name,
                                          const std::vector<std::string>& peers) {
  dds::DomainParticipantQos pq = dds::PARTICIPANT_QOS_DEFAULT;
  pq.name(name);
  for (const std::string& peer : peers) {
    eprosima::fastrtps::rtps::Locator_t loc;
    eprosima::fastrtps::rtps::IPLocator::setIPv4(loc, peer);
    pq.wire_protocol().builtin.initialPeersList.push_back(loc);
  }
  return pq;
}

dds::DomainParticipant* create_participant(int domain, const dds::DomainParticipantQos& qos) {
  dds::DomainParticipant* p =
      require(dds::DomainParticipantFactory::get_instance()->create_participant(domain, qos),
              "create_participant");
  for (dds::TypeSupport type : {dds::TypeSupport(new teleop::JointStatePubSubType()),
                                dds::TypeSupport(new teleop::SessionInfoPubSubType()),
                                dds::TypeSupport(new teleop::OperatorInputPubSubType())}) {
    if (type.register_type(p) != ReturnCode_t::RETCODE_OK) {
      dds::DomainParticipantFactory::get_instance()->delete_participant(p);
      throw std::runtime_error("DDS: register_type failed");
    }
  }
  return p;
}

void udpv4_only(dds::DomainParticipantQos& qos, const std::vector<std::string>& interfaces) {
  auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
  udp->interfaceWhiteList = interfaces;
  qos.transport().use_builtin_transports = false;
  qos.transport().user_transports.push_back(udp);
}

dds::DataWriterQos state_writer_qos(double deadline_s) {
  dds::DataWriterQos wq = dds::DATAWRITER_QOS_DEFAULT;
  wq.reliability().kind = dds::BEST_EFFORT_RELIABILITY_QOS;
  wq.history().kind = dds::KEEP_LAST_HISTORY_QOS;
  wq.history().depth = 1;
  wq.data_sharing().off();
  if (deadline_s > 0) {
    wq.deadline().period = duration(deadline_s);
    wq.liveliness().kind = dds::AUTOMATIC_LIVELINESS_QOS;
    wq.liveliness().lease_duration = duration(deadline_s);
    wq.liveliness().announcement_period = duration(deadline_s / 4);
  }
  return wq;
}

dds::DataReaderQos state_reader_qos(double deadline_s) {
  dds::DataReaderQos rq = dds::DATAREADER_QOS_DEFAULT;
  rq.reliability().kind = dds::BEST_EFFORT_RELIABILITY_QOS;
  rq.history().kind = dds::KEEP_LAST_HISTORY_QOS;
  rq.history().depth = 1;
  rq.data_sharing().off();
  if (deadline_s > 0) {
    rq.deadline().period = duration(deadline_s);
    rq.liveliness().kind = dds::AUTOMATIC_LIVELINESS_QOS;
    rq.liveliness().lease_duration = duration(deadline_s);
  }
  return rq;
}

dds::DataWriterQos session_writer_qos() {
  dds::DataWriterQos sw = dds::DATAWRITER_QOS_DEFAULT;
  sw.reliability().kind = dds::RELIABLE_RELIABILITY_QOS;
  sw.durability().kind = dds::TRANSIENT_LOCAL_DURABILITY_QOS;
  sw.history().kind = dds::KEEP_LAST_HISTORY_QOS;
  sw.history().depth = 1;
  sw.data_sharing().off();
  return sw;
}

dds::DataReaderQos session_reader_qos() {
  dds::DataReaderQos sr = dds::DATAREADER_QOS_DEFAULT;
  sr.reliability().kind = dds::RELIABLE_RELIABILITY_QOS;
  sr.durability().kind = dds::TRANSIENT_LOCAL_DURABILITY_QOS;
  sr.history().kind = dds::KEEP_LAST_HISTORY_QOS;
  sr.history().depth = 2;
  sr.data_sharing().off();
  return sr;
}

StateSample from_idl(const teleop::JointState& js) {
  StateSample s;
  s.seq = js.seq();
  s.t_send_ns = js.t_send_ns();
  s.echo_t_send_ns = js.echo_t_send_ns();
  s.echo_t_recv_ns = js.echo_t_recv_ns();
  s.flags = js.flags();
  s.dof = js.dof();
  for (int k = 0; k < kMaxJoints; ++k) {
    s.q[k] = js.q()[k];
    s.dq[k] = js.dq()[k];
    s.ddq[k] = js.ddq()[k];
    s.tau[k] = js.tau()[k];
    s.wave[k] = js.wave()[k];
    s.energy[k] = js.energy()[k];
    s.tau_ext[k] = js.tau_ext()[k];
  }
  s.in_dropped = js.in_dropped();
  s.in_accepted = js.in_accepted();
  s.op_echo_t_send_ns = js.op_echo_t_send_ns();
  return s;
}

SessionDigest from_idl(const teleop::SessionInfo& s) {
  SessionDigest d;
  d.side = s.side();
  d.dof = s.dof();
  d.controller = s.controller();
  d.scenario_hash = s.scenario_hash();
  d.scenario_name = s.scenario_name();
  d.software_version = s.software_version();
  d.start_unix_ns = s.start_unix_ns();
  d.clock_mode = s.clock_mode();
  d.period_ns = s.period_ns();
  for (std::size_t k = 0; k < d.link_length_m.size(); ++k)
    d.link_length_m[k] = s.link_length_m()[k];
  return d;
}

}  // namespace teleop::transport::detail
