// The Foxglove WebSocket protocol's messages (see foxglove.hpp).
#include "teleop/monitor/foxglove.hpp"

#include <cmath>
#include <exception>

#include "teleop/core/json.hpp"
#include "teleop/core/json_writer.hpp"

namespace teleop::monitor::foxglove {

namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

void put_le(std::string& out, std::size_t at, std::uint64_t v, int bytes) {
  for (int b = 0; b < bytes; ++b) out[at + b] = static_cast<char>((v >> (8 * b)) & 0xff);
}


// A JSON number that is a uint32 (ids): false otherwise.
bool as_u32(const json::Json& j, std::uint32_t& out) {
  if (j.type != json::Json::Type::kNumber) return false;
  const double v = j.number;
  if (!(v >= 0 && v <= 4294967295.0) || std::floor(v) != v) return false;
  out = static_cast<std::uint32_t>(v);
  return true;
}

}  // namespace

bool offers_subprotocol(std::string_view header) {
  while (!header.empty()) {
    const std::size_t comma = header.find(',');
    if (trim(header.substr(0, comma)) == kSubprotocol) return true;
    if (comma == std::string_view::npos) break;
    header.remove_prefix(comma + 1);
  }
  return false;
}

std::string base64(std::string_view bytes) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const std::uint32_t v = (static_cast<std::uint8_t>(bytes[i]) << 16) |
                            (static_cast<std::uint8_t>(bytes[i + 1]) << 8) |
                            static_cast<std::uint8_t>(bytes[i + 2]);
    for (int s = 18; s >= 0; s -= 6) out += kAlphabet[(v >> s) & 63];
  }
  if (const std::size_t rest = bytes.size() - i; rest > 0) {
    std::uint32_t v = static_cast<std::uint8_t>(bytes[i]) << 16;
    if (rest == 2) v |= static_cast<std::uint8_t>(bytes[i + 1]) << 8;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += rest == 2 ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

std::string server_info(const std::string& name, const std::string& session_id,
                        const std::map<std::string, std::string>& metadata) {
  json::Object meta;
  for (const auto& [k, v] : metadata) meta.str(k, v);
  json::Object o;
  o.str("op", "serverInfo")
      .str("name", name)
      .raw("capabilities", "[]")
      .object("metadata", meta)
      .str("sessionId", session_id);
  return o.text();
}

std::string advertise(const std::vector<Channel>& channels) {
  std::string list = "[";
  for (std::size_t k = 0; k < channels.size(); ++k) {
    const Channel& c = channels[k];
    json::Object o;
    o.uinteger("id", c.id)
        .str("topic", c.topic)
        .str("encoding", c.encoding)
        .str("schemaName", c.schema_name)
        .str("schema", base64(c.schema))
        .str("schemaEncoding", c.schema_encoding);
    list += (k ? "," : "") + o.text();
  }
  json::Object msg;
  msg.str("op", "advertise").raw("channels", list + "]");
  return msg.text();
}

std::string status(int level, const std::string& message) {
  json::Object o;
  o.str("op", "status").integer("level", level).str("message", message);
  return o.text();
}

std::string message_data(std::uint32_t subscription_id, std::uint64_t log_time_ns,
                         std::string_view payload) {
  std::string out(kMessageHeaderBytes, '\0');
  out[0] = static_cast<char>(kOpMessageData);
  put_le(out, 1, subscription_id, 4);
  put_le(out, 5, log_time_ns, 8);
  out.append(payload.data(), payload.size());
  return out;
}

ClientRequest parse_client(const std::string& text) {
  ClientRequest r;
  if (json::nesting(text) > 8) {
    r.error = "nested too deep";
    return r;
  }
  json::Json j;
  try {
    j = json::parse_json(text);
  } catch (const std::exception& e) {
    r.error = std::string("not JSON (") + e.what() + ")";
    return r;
  }
  if (j.type != json::Json::Type::kObject || !j.has("op") ||
      j["op"].type != json::Json::Type::kString) {
    r.error = "not an object with a string \"op\"";
    return r;
  }
  r.op = j["op"].str;
  if (r.op == "subscribe") {
    if (!j.has("subscriptions") || j["subscriptions"].type != json::Json::Type::kArray) {
      r.error = "subscribe without a \"subscriptions\" array";
      return r;
    }
    for (const json::Json& s : j["subscriptions"].array) {
      ClientRequest::Subscription sub{};
      if (s.type != json::Json::Type::kObject || !s.has("id") || !s.has("channelId") ||
          !as_u32(s["id"], sub.id) || !as_u32(s["channelId"], sub.channel_id)) {
        r.error = "a subscription without a uint32 \"id\" and \"channelId\"";
        r.subscribe.clear();
        return r;
      }
      r.subscribe.push_back(sub);
    }
    r.kind = ClientRequest::Kind::kSubscribe;
  } else if (r.op == "unsubscribe") {
    if (!j.has("subscriptionIds") || j["subscriptionIds"].type != json::Json::Type::kArray) {
      r.error = "unsubscribe without a \"subscriptionIds\" array";
      return r;
    }
    for (const json::Json& s : j["subscriptionIds"].array) {
      std::uint32_t id = 0;
      if (!as_u32(s, id)) {
        r.error = "a subscription id that is not a uint32";
        r.unsubscribe.clear();
        return r;
      }
      r.unsubscribe.push_back(id);
    }
    r.kind = ClientRequest::Kind::kUnsubscribe;
  } else {
    r.kind = ClientRequest::Kind::kUnsupported;
  }
  return r;
}

std::vector<std::string> Subscriptions::apply(const ClientRequest& r,
                                              const std::vector<Channel>& channels) {
  std::vector<std::string> problems;
  switch (r.kind) {
    case ClientRequest::Kind::kInvalid:
      problems.push_back("ignored a message: " + r.error);
      break;
    case ClientRequest::Kind::kUnsupported:
      problems.push_back("unsupported operation \"" + r.op +
                         "\" (this server only streams: subscribe, unsubscribe)");
      break;
    case ClientRequest::Kind::kSubscribe:
      for (const ClientRequest::Subscription& s : r.subscribe) {
        bool known = false;
        for (const Channel& c : channels) known = known || c.id == s.channel_id;
        if (!known) {
          problems.push_back("subscription " + std::to_string(s.id) + ": no channel " +
                             std::to_string(s.channel_id));
        } else if (by_id_.count(s.id)) {
          problems.push_back("subscription " + std::to_string(s.id) + ": id already in use");
        } else if (!on_channel(s.channel_id).empty()) {
          problems.push_back("subscription " + std::to_string(s.id) + ": channel " +
                             std::to_string(s.channel_id) + " is already subscribed");
        } else {
          by_id_[s.id] = s.channel_id;
        }
      }
      break;
    case ClientRequest::Kind::kUnsubscribe:
      for (std::uint32_t id : r.unsubscribe) {
        if (by_id_.erase(id) == 0) {
          problems.push_back("unsubscribe " + std::to_string(id) + ": no such subscription");
        }
      }
      break;
  }
  return problems;
}

std::vector<std::uint32_t> Subscriptions::on_channel(std::uint32_t channel_id) const {
  std::vector<std::uint32_t> ids;
  for (const auto& [id, ch] : by_id_) {
    if (ch == channel_id) ids.push_back(id);
  }
  return ids;
}

}  // namespace teleop::monitor::foxglove
