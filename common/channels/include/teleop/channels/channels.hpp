// The channels the recorder (recording.mcap) and the live monitor publish: their topic names,
// their schemas (protobuf, each a FileDescriptorSet) and the arms' frames as foxglove
// FrameTransforms, so the Foxglove app's 3D panel draws both arms and its plot panel picks joint
// states. One definition for both, so a layout made on a recording works live and back.
//
// Topics (each with its message type):
//   /session/header   teleop.recording.pb.Header   once, at the start (the recording's header)
//   /<side>/step      teleop.recording.Step        every step (the field table's dynamic schema)
//   /<side>/state     teleop.channels.JointState   every step, the state as the side sends it
//   /<side>/tf        foxglove.FrameTransforms     the arm's frames (the recorder: every 10 ms)
//   /<side>/safety    teleop.channels.SafetyEvent  on each change of the safety mode
//   /<side>/external  teleop.channels.ExternalInput  the operator's torque (recorded: master)
//   /link/forward     teleop.channels.LinkSample   master -> slave
//   /link/backward    teleop.channels.LinkSample   slave -> master
// <side> is "master" or "slave".
//
// Frames (arm_transforms): "world" -> "<side>/base" -> "<side>/link1" -> ... -> "<side>/link<N>"
// -> "<side>/tip". The plant is a planar arm in its base's x-y plane (joint j turns about z by
// q_j; link j lies along its frame's x, of length l_j; q = 0 is horizontal, gravity along -y).
// Its base is placed in the world with the arm's plane vertical (base y is world z, up: a
// rotation of +90 degrees about world x) and the two bases apart along world y: the master at
// y = +kBaseOffsetM, the slave at y = -kBaseOffsetM, so the two arms sit in parallel vertical
// planes 2 kBaseOffsetM apart and never overlap, whatever their lengths.
//
// Not for the real-time thread: everything here allocates.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "teleop/core/side.hpp"

namespace google::protobuf {
class Descriptor;
}
namespace foxglove {
class FrameTransforms;
}

namespace teleop::channels {

/// Message encoding and schema encoding of every channel.
inline constexpr const char* kEncoding = "protobuf";

inline constexpr const char* kSessionHeaderTopic = "/session/header";
inline constexpr const char* kLinkForwardTopic = "/link/forward";
inline constexpr const char* kLinkBackwardTopic = "/link/backward";

/// A side's streams.
enum class Stream { kStep, kState, kTf, kSafety, kExternal };

/// "/master/state", "/slave/tf", ...
std::string topic(Side side, Stream stream);
/// The direction a side sends: forward for the master, backward for the slave.
inline const char* link_topic_sent_by(Side side) noexcept {
  return side == Side::kMaster ? kLinkForwardTopic : kLinkBackwardTopic;
}
/// The direction a side receives: backward for the master, forward for the slave.
inline const char* link_topic_received_by(Side side) noexcept {
  return side == Side::kMaster ? kLinkBackwardTopic : kLinkForwardTopic;
}
/// "forward" / "backward" as in LinkSample.direction.
inline const char* direction_received_by(Side side) noexcept {
  return side == Side::kMaster ? "backward" : "forward";
}

/// Schema names ("foxglove.FrameTransforms", ...), the messages' full names.
inline constexpr const char* kFrameTransformsSchema = "foxglove.FrameTransforms";
inline constexpr const char* kJointStateSchema = "teleop.channels.JointState";
inline constexpr const char* kSafetyEventSchema = "teleop.channels.SafetyEvent";
inline constexpr const char* kLinkSampleSchema = "teleop.channels.LinkSample";
inline constexpr const char* kExternalInputSchema = "teleop.channels.ExternalInput";

/// A serialized google.protobuf.FileDescriptorSet holding the message's file and every file it
/// depends on, transitively, each once, dependencies before the files that import them (as MCAP
/// and the Foxglove WebSocket protocol want a "protobuf" schema).
std::string descriptor_set(const google::protobuf::Descriptor* message);

/// The distance of each arm's base from the world origin along world y [m].
inline constexpr double kBaseOffsetM = 0.5;
/// The frame names: "world", "master/base", "master/link1", ..., "master/tip".
inline constexpr const char* kWorldFrame = "world";
std::string frame_id(Side side, std::string_view name);

/// Fills `out` (cleared first) with the arm's dof + 2 transforms at `stamp_ns` (nanoseconds, the
/// session clock): world -> base, base -> link1 (rotation q_1 about z), link_{j-1} -> link_j
/// (translation l_{j-1} along x, rotation q_j about z), link_N -> tip (translation l_N along x).
/// `q` and `length_m` hold dof values.
void arm_transforms(Side side, int dof, const double* q, const double* length_m,
                    std::uint64_t stamp_ns, foxglove::FrameTransforms* out);

}  // namespace teleop::channels
