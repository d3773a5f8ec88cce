// The QoS and participant set-up every participant of this project uses: the sides' Endpoint and
// the read-only Observer (teleop-monitor). Private to teleop_transport (DDS types appear here).
#pragma once

#include <array>
#include <cstdint>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/rtps/common/GuidPrefix_t.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "teleop/transport/endpoint.hpp"
#include "teleop/transport/sample.hpp"

namespace eprosima::fastdds::dds {
class DomainParticipant;
}

namespace teleop {
class JointState;
class SessionInfo;
}  // namespace teleop

namespace teleop::transport::detail {

inline constexpr const char* kMasterTopic = "teleop_master_state";
inline constexpr const char* kSlaveTopic = "teleop_slave_state";
inline constexpr const char* kSessionTopic = "teleop_session";

/// A participant QoS named `name` with unicast discovery towards `peers` (IPv4 addresses).
/// The transport (UDPv4 only: through the shim for a side, plain for an observer) is set by the
/// caller.
eprosima::fastdds::dds::DomainParticipantQos participant_qos(const std::string& name,
                                                             const std::vector<std::string>& peers);

/// `p`, or std::runtime_error("DDS: <what> failed") when a creation returned null.
template <typename T>
T* require(T* p, const char* what) {
  if (!p) throw std::runtime_error(std::string("DDS: ") + what + " failed");
  return p;
}

/// Creates the participant on `domain` and registers the IDL types (JointState, SessionInfo, OperatorInput);
/// throws std::runtime_error naming the step that failed.
eprosima::fastdds::dds::DomainParticipant* create_participant(
    int domain, const eprosima::fastdds::dds::DomainParticipantQos& qos);

/// UDPv4 only, restricted to `interfaces` (empty: all); no shared memory. For a participant that
/// has no netem shim (an observer).
void udpv4_only(eprosima::fastdds::dds::DomainParticipantQos& qos,
                const std::vector<std::string>& interfaces);

/// State topics: BEST_EFFORT, KEEP_LAST 1, data sharing off (it would bypass the shim). A writer
/// offers, a reader requests, deadline and an AUTOMATIC liveliness lease of `deadline_s` (0: none;
/// a reader that requests none matches every writer).
eprosima::fastdds::dds::DataWriterQos state_writer_qos(double deadline_s);
eprosima::fastdds::dds::DataReaderQos state_reader_qos(double deadline_s);

/// Session topic: RELIABLE, TRANSIENT_LOCAL, KEEP_LAST (a late joiner still gets the digest).
eprosima::fastdds::dds::DataWriterQos session_writer_qos();
eprosima::fastdds::dds::DataReaderQos session_reader_qos();

/// An RTPS GUID prefix (a participant) as the bytes SessionDigest::participant holds.
inline std::array<std::uint8_t, 12> to_bytes(const eprosima::fastrtps::rtps::GuidPrefix_t& p) {
  std::array<std::uint8_t, 12> b{};
  for (std::size_t k = 0; k < b.size(); ++k) b[k] = p.value[k];
  return b;
}

/// The wire's JointState as plain data (no receiver stamps).
StateSample from_idl(const teleop::JointState& js);
/// The wire's SessionInfo as a digest (SessionDigest::participant not filled in).
SessionDigest from_idl(const teleop::SessionInfo& s);

}  // namespace teleop::transport::detail
