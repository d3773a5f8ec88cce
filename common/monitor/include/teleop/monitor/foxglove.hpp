// The Foxglove WebSocket protocol (subprotocol "foxglove.websocket.v1", the spec:
// github.com/foxglove/ws-protocol docs/spec.md) as far as teleop-monitor speaks it: the server's
// serverInfo and advertise (JSON text), the client's subscribe and unsubscribe, and binary Message
// Data frames (opcode 0x01, uint32 LE subscription id, uint64 LE receive time [ns], the payload).
// No client publishing, parameters, services or time messages (capabilities: none).
// Pure functions and one small table: no I/O, so that tests can check every byte.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace teleop::monitor::foxglove {

inline constexpr const char* kSubprotocol = "foxglove.websocket.v1";
inline constexpr std::uint8_t kOpMessageData = 0x01;
/// Bytes before the payload in a Message Data frame: opcode, subscription id, timestamp.
inline constexpr std::size_t kMessageHeaderBytes = 1 + 4 + 8;

/// True when a Sec-WebSocket-Protocol header value (a comma-separated list) offers kSubprotocol.
bool offers_subprotocol(std::string_view header);

/// One advertised channel. `schema` is the raw schema (for protobuf: a serialized
/// google.protobuf.FileDescriptorSet); advertise() base64-encodes it.
struct Channel {
  std::uint32_t id = 0;
  std::string topic;
  std::string encoding = "protobuf";
  std::string schema_name;  ///< e.g. "foxglove.FrameTransforms"
  std::string schema;
  std::string schema_encoding = "protobuf";
};

/// One message the server has for a channel: shared by every client subscribed to it.
struct Message {
  std::uint32_t channel_id = 0;
  std::uint64_t log_time_ns = 0;  ///< the frame's "receive timestamp"
  std::shared_ptr<const std::string> payload;
};

std::string base64(std::string_view bytes);

/// {"op":"serverInfo","name":...,"capabilities":[],"metadata":{...},"sessionId":...}
std::string server_info(const std::string& name, const std::string& session_id,
                        const std::map<std::string, std::string>& metadata);
/// {"op":"advertise","channels":[{id, topic, encoding, schemaName, schema (base64),
/// schemaEncoding}, ...]}
std::string advertise(const std::vector<Channel>& channels);
/// {"op":"status","level":L,"message":...}: 0 info, 1 warning, 2 error.
std::string status(int level, const std::string& message);
/// A binary Message Data frame.
std::string message_data(std::uint32_t subscription_id, std::uint64_t log_time_ns,
                         std::string_view payload);

/// What a client's text message asks for.
struct ClientRequest {
  enum class Kind { kSubscribe, kUnsubscribe, kUnsupported, kInvalid } kind = Kind::kInvalid;
  std::string op;  ///< as sent (kUnsupported: which one)
  struct Subscription {
    std::uint32_t id, channel_id;
  };
  std::vector<Subscription> subscribe;
  std::vector<std::uint32_t> unsubscribe;
  std::string error;  ///< kInvalid: why
};
/// Parses one text message from a client; never throws.
ClientRequest parse_client(const std::string& text);

/// One client's subscriptions: subscription id -> channel id. Applies requests and says what it
/// refused (as status messages to send back).
class Subscriptions {
 public:
  /// Applies `r` against the channels known; returns the problems (empty when none), each a
  /// status message's text.
  std::vector<std::string> apply(const ClientRequest& r, const std::vector<Channel>& channels);
  /// The subscription ids on `channel_id`, ascending (at most one by the spec, but a client may
  /// not keep to it: each gets its copy).
  std::vector<std::uint32_t> on_channel(std::uint32_t channel_id) const;
  std::size_t size() const noexcept { return by_id_.size(); }
  /// True while subscription `id` exists (a frame queued for it before an unsubscribe is not sent).
  bool has(std::uint32_t id) const noexcept { return by_id_.count(id) != 0; }

 private:
  std::map<std::uint32_t, std::uint32_t> by_id_;
};

}  // namespace teleop::monitor::foxglove
