// teleop-monitor's Foxglove WebSocket protocol
// (common/monitor/include/teleop/monitor/foxglove.hpp): the messages byte for byte, the client's
// requests, the subscriptions, and a real server on a loopback socket: the subprotocol answered,
// serverInfo and advertise first, binary Message Data frames only for what the client subscribed to
// (and nothing after it unsubscribes), errors as status messages, a slow client's messages dropped
// and counted while the JSON stream goes on.
#include <google/protobuf/descriptor.pb.h>
#include <gtest/gtest.h>

#include <atomic>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <cstring>
#include <set>
#include <string>
#include <thread>

#include "foxglove/FrameTransforms.pb.h"
#include "teleop/channels/channels.pb.h"
#include "teleop/core/json.hpp"
#include "teleop/monitor/channel_feed.hpp"
#include "teleop/monitor/foxglove.hpp"
#include "teleop/monitor/server.hpp"
#include "teleop/monitor/view.hpp"

namespace {

namespace fox = teleop::monitor::foxglove;
namespace net = boost::asio;
namespace beast = boost::beast;
namespace websocket = beast::websocket;
using teleop::json::Json;
using teleop::json::parse_json;

std::uint64_t le(const std::string& s, std::size_t at, int bytes) {
  std::uint64_t v = 0;
  for (int b = 0; b < bytes; ++b)
    v |= std::uint64_t{static_cast<std::uint8_t>(s[at + b])} << (8 * b);
  return v;
}

std::string unbase64(const std::string& in) {
  static const std::string a = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  std::uint32_t v = 0;
  int bits = 0;
  for (char c : in) {
    if (c == '=') break;
    v = (v << 6) | static_cast<std::uint32_t>(a.find(c));
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out += static_cast<char>((v >> bits) & 0xff);
    }
  }
  return out;
}

TEST(Foxglove, Base64) {
  EXPECT_EQ(fox::base64(""), "");
  EXPECT_EQ(fox::base64("f"), "Zg==");
  EXPECT_EQ(fox::base64("fo"), "Zm8=");
  EXPECT_EQ(fox::base64("foo"), "Zm9v");
  EXPECT_EQ(fox::base64("foob"), "Zm9vYg==");
  EXPECT_EQ(fox::base64("fooba"), "Zm9vYmE=");
  EXPECT_EQ(fox::base64("foobar"), "Zm9vYmFy");
  const std::string bin("\x00\xff\x10\x80\x7f", 5);
  EXPECT_EQ(unbase64(fox::base64(bin)), bin);
}

TEST(Foxglove, Subprotocol) {
  EXPECT_TRUE(fox::offers_subprotocol("foxglove.websocket.v1"));
  EXPECT_TRUE(fox::offers_subprotocol("foxglove.sdk.v1, foxglove.websocket.v1"));
  EXPECT_TRUE(fox::offers_subprotocol(" foxglove.websocket.v1 ,x"));
  EXPECT_FALSE(fox::offers_subprotocol(""));
  EXPECT_FALSE(fox::offers_subprotocol("foxglove.websocket.v10"));
  EXPECT_FALSE(fox::offers_subprotocol("chat, superchat"));
}

TEST(Foxglove, MessageDataFrame) {
  const std::string f = fox::message_data(0x01020304u, 0x1122334455667788ull, "abc");
  ASSERT_EQ(f.size(), 13u + 3u);
  EXPECT_EQ(static_cast<std::uint8_t>(f[0]), 0x01);
  EXPECT_EQ(static_cast<std::uint8_t>(f[1]), 0x04);  // little-endian
  EXPECT_EQ(le(f, 1, 4), 0x01020304u);
  EXPECT_EQ(static_cast<std::uint8_t>(f[5]), 0x88);
  EXPECT_EQ(le(f, 5, 8), 0x1122334455667788ull);
  EXPECT_EQ(f.substr(13), "abc");
}

TEST(Foxglove, ServerInfoAndAdvertise) {
  const Json info = parse_json(fox::server_info("teleop-monitor", "42", {{"scenario", "case1"}}));
  EXPECT_EQ(info["op"].str, "serverInfo");
  EXPECT_EQ(info["name"].str, "teleop-monitor");
  EXPECT_TRUE(info["capabilities"].array.empty());
  EXPECT_EQ(info["metadata"]["scenario"].str, "case1");
  EXPECT_EQ(info["sessionId"].str, "42");
  fox::Channel c;
  c.id = 3;
  c.topic = "/slave/state";
  c.schema_name = "teleop.channels.SideState";
  c.schema = std::string("\x0a\x00\x12", 3);
  const Json adv = parse_json(fox::advertise({c}));
  EXPECT_EQ(adv["op"].str, "advertise");
  ASSERT_EQ(adv["channels"].array.size(), 1u);
  const Json& ch = adv["channels"][0];
  EXPECT_EQ(ch["id"].num(), 3);
  EXPECT_EQ(ch["topic"].str, "/slave/state");
  EXPECT_EQ(ch["encoding"].str, "protobuf");
  EXPECT_EQ(ch["schemaName"].str, "teleop.channels.SideState");
  EXPECT_EQ(ch["schemaEncoding"].str, "protobuf");
  EXPECT_EQ(unbase64(ch["schema"].str), c.schema);
  const Json st = parse_json(fox::status(2, "no \"channel\" 9"));
  EXPECT_EQ(st["op"].str, "status");
  EXPECT_EQ(st["level"].num(), 2);
  EXPECT_EQ(st["message"].str, "no \"channel\" 9");
}

TEST(Foxglove, ClientRequests) {
  using Kind = fox::ClientRequest::Kind;
  fox::ClientRequest r = fox::parse_client(
      R"({"op":"subscribe","subscriptions":[{"id":0,"channelId":3},{"id":1,"channelId":5}]})");
  ASSERT_EQ(r.kind, Kind::kSubscribe);
  ASSERT_EQ(r.subscribe.size(), 2u);
  EXPECT_EQ(r.subscribe[1].id, 1u);
  EXPECT_EQ(r.subscribe[1].channel_id, 5u);
  r = fox::parse_client(R"({"op":"unsubscribe","subscriptionIds":[0, 1]})");
  ASSERT_EQ(r.kind, Kind::kUnsubscribe);
  EXPECT_EQ(r.unsubscribe, (std::vector<std::uint32_t>{0, 1}));
  EXPECT_EQ(fox::parse_client(R"({"op":"getParameters","parameterNames":[]})").kind,
            Kind::kUnsupported);
  for (const char* bad : {"", "junk", "[1]", R"({"op":1})", R"({"op":"subscribe"})",
                          R"({"op":"subscribe","subscriptions":[{"id":-1,"channelId":1}]})",
                          R"({"op":"subscribe","subscriptions":[{"id":0.5,"channelId":1}]})",
                          R"({"op":"subscribe","subscriptions":[{"id":4294967296,"channelId":1}]})",
                          R"({"op":"unsubscribe","subscriptionIds":["a"]})"}) {
    EXPECT_EQ(fox::parse_client(bad).kind, Kind::kInvalid) << bad;
  }
  // Deep nesting is refused before the (recursive) JSON reader sees it.
  EXPECT_EQ(fox::parse_client(std::string(100000, '[')).kind, Kind::kInvalid);
}

TEST(Foxglove, Subscriptions) {
  std::vector<fox::Channel> chans(2);
  chans[0].id = 1;
  chans[1].id = 2;
  fox::Subscriptions s;
  auto p = s.apply(
      fox::parse_client(R"({"op":"subscribe","subscriptions":[{"id":7,"channelId":1}]})"), chans);
  EXPECT_TRUE(p.empty());
  EXPECT_EQ(s.on_channel(1), (std::vector<std::uint32_t>{7}));
  EXPECT_TRUE(s.on_channel(2).empty());
  // Unknown channel, an id in use, a channel already subscribed: refused, each said.
  p = s.apply(
      fox::parse_client(
          R"({"op":"subscribe","subscriptions":[{"id":8,"channelId":9},{"id":7,"channelId":2},{"id":9,"channelId":1}]})"),
      chans);
  EXPECT_EQ(p.size(), 3u);
  EXPECT_EQ(s.size(), 1u);
  p = s.apply(fox::parse_client(R"({"op":"unsubscribe","subscriptionIds":[7, 8]})"), chans);
  EXPECT_EQ(p.size(), 1u);  // 8 was never there
  EXPECT_EQ(s.size(), 0u);
  EXPECT_TRUE(s.on_channel(1).empty());
}

// Two channels; each poll gives one message per channel, "A<n>" and "B<n>" (or `big` bytes).
class TestFeed : public teleop::monitor::FoxgloveFeed {
 public:
  explicit TestFeed(std::size_t big = 0) : big_(big) {
    chans_.resize(2);
    chans_[0].id = 1;
    chans_[0].topic = "/a";
    chans_[0].schema_name = "test.A";
    chans_[0].schema = "schema-a";
    chans_[1].id = 2;
    chans_[1].topic = "/b";
    chans_[1].schema_name = "test.B";
    chans_[1].schema = "schema-b";
  }
  const std::vector<fox::Channel>& channels() const override { return chans_; }
  std::map<std::string, std::string> metadata() const override { return {{"k", "v"}}; }
  void poll(std::vector<fox::Message>& out, const std::set<std::uint32_t>&) override {
    ++n_;
    for (std::uint32_t c = 1; c <= 2; ++c) {
      std::string p = std::string(c == 1 ? "A" : "B") + std::to_string(n_);
      if (big_) p.resize(big_, 'x');
      out.push_back(fox::Message{c, 1000 * n_, std::make_shared<const std::string>(p)});
    }
  }

 private:
  std::vector<fox::Channel> chans_;
  std::uint64_t n_ = 0;
  std::size_t big_;
};

struct RunningServer {
  teleop::monitor::SessionView view;
  TestFeed feed;
  teleop::monitor::Server server;
  std::thread thread;
  explicit RunningServer(std::size_t big = 0, std::size_t queue = 8)
      : feed(big), server(options(queue), view, nullptr, &feed) {
    thread = std::thread([this] { server.run(); });
  }
  ~RunningServer() {
    server.stop();
    thread.join();
  }
  static teleop::monitor::ServerOptions options(std::size_t queue) {
    teleop::monitor::ServerOptions o;
    o.listen_port = 0;
    o.rate_hz = 100;
    o.backfill_s = 0;
    o.foxglove_queue = queue;
    o.handle_signals = false;
    return o;
  }
};

using Ws = websocket::stream<net::ip::tcp::socket>;

// Connects offering the Foxglove subprotocol (and another before it); returns the one answered.
std::string connect_foxglove(Ws& ws, std::uint16_t port, const char* path = "/") {
  ws.next_layer().connect({net::ip::make_address("127.0.0.1"), port});
  websocket::response_type res;
  ws.set_option(websocket::stream_base::decorator([](websocket::request_type& req) {
    req.set(beast::http::field::sec_websocket_protocol, "x.other, foxglove.websocket.v1");
  }));
  ws.handshake(res, "127.0.0.1", path);
  return std::string(res[beast::http::field::sec_websocket_protocol]);
}

std::string read_one(Ws& ws, bool& binary) {
  beast::flat_buffer buf;
  ws.read(buf);
  binary = ws.got_binary();
  return beast::buffers_to_string(buf.data());
}

TEST(FoxgloveServer, HandshakeAdvertiseSubscribeUnsubscribe) {
  RunningServer s;
  net::io_context ioc;
  Ws ws(ioc);
  ASSERT_EQ(connect_foxglove(ws, s.server.port()), "foxglove.websocket.v1");
  bool binary = true;
  const Json info = parse_json(read_one(ws, binary));
  EXPECT_FALSE(binary);
  EXPECT_EQ(info["op"].str, "serverInfo");
  EXPECT_EQ(info["name"].str, "teleop-monitor");
  EXPECT_EQ(info["metadata"]["k"].str, "v");
  EXPECT_FALSE(info["sessionId"].str.empty());
  const Json adv = parse_json(read_one(ws, binary));
  EXPECT_FALSE(binary);
  ASSERT_EQ(adv["op"].str, "advertise");
  ASSERT_EQ(adv["channels"].array.size(), 2u);
  EXPECT_EQ(adv["channels"][1]["topic"].str, "/b");
  EXPECT_EQ(unbase64(adv["channels"][1]["schema"].str), "schema-b");
  // Nothing before a subscription: the next message is the answer to a bad request.
  ws.text(true);
  ws.write(
      net::buffer(std::string(R"({"op":"subscribe","subscriptions":[{"id":5,"channelId":99}]})")));
  const Json st = parse_json(read_one(ws, binary));
  EXPECT_FALSE(binary);
  EXPECT_EQ(st["op"].str, "status");
  EXPECT_EQ(st["level"].num(), 2);
  // Channel 2 as subscription 7: only B messages, with id 7, in order, timestamps 1000 n.
  ws.write(
      net::buffer(std::string(R"({"op":"subscribe","subscriptions":[{"id":7,"channelId":2}]})")));
  std::uint64_t last_n = 0;
  for (int k = 0; k < 20; ++k) {
    const std::string m = read_one(ws, binary);
    ASSERT_TRUE(binary);
    ASSERT_GE(m.size(), 14u);
    EXPECT_EQ(static_cast<std::uint8_t>(m[0]), 0x01);
    EXPECT_EQ(le(m, 1, 4), 7u);
    ASSERT_EQ(m[13], 'B');
    const std::uint64_t n = std::stoull(m.substr(14));
    EXPECT_EQ(le(m, 5, 8), 1000 * n);
    if (last_n) {
      EXPECT_EQ(n, last_n + 1);  // nothing dropped for a client that reads
    }
    last_n = n;
  }
  // Unsubscribe 7, subscribe channel 1 as 8: after what was in flight, only 8's.
  ws.write(net::buffer(std::string(R"({"op":"unsubscribe","subscriptionIds":[7]})")));
  ws.write(
      net::buffer(std::string(R"({"op":"subscribe","subscriptions":[{"id":8,"channelId":1}]})")));
  int sevens = 0, eights = 0;
  for (int k = 0; k < 400 && eights < 24; ++k) {
    const std::string m = read_one(ws, binary);
    ASSERT_TRUE(binary);
    const std::uint64_t id = le(m, 1, 4);
    if (id == 7) {
      EXPECT_EQ(eights, 0) << "a message of subscription 7 after its unsubscribe took effect";
      ++sevens;
    } else {
      ASSERT_EQ(id, 8u);
      EXPECT_EQ(m[13], 'A');
      ++eights;
    }
  }
  EXPECT_EQ(eights, 24);
  // Whatever else it sends is answered with a status and changes nothing.
  ws.write(net::buffer(std::string(R"({"op":"getParameters","parameterNames":[]})")));
  ws.binary(true);
  ws.write(net::buffer(std::string("\x01\x00\x00\x00\x00junk", 9)));
  bool got_status = false;
  for (int k = 0; k < 40 && !got_status; ++k) {
    const std::string m = read_one(ws, binary);
    if (!binary) {
      got_status = parse_json(m)["op"].str == "status";
    } else {
      EXPECT_EQ(le(m, 1, 4), 8u);
    }
  }
  EXPECT_TRUE(got_status);
  ws.next_layer().close();
}

TEST(FoxgloveServer, OtherClientsAreUnchanged) {
  RunningServer s;
  net::io_context ioc;
  // /ws without the subprotocol: the JSON frames, no subprotocol in the answer.
  Ws json_ws(ioc);
  json_ws.next_layer().connect({net::ip::make_address("127.0.0.1"), s.server.port()});
  websocket::response_type res;
  json_ws.handshake(res, "127.0.0.1", "/ws");
  EXPECT_EQ(res.count(beast::http::field::sec_websocket_protocol), 0u);
  bool binary = true;
  const Json f = parse_json(read_one(json_ws, binary));
  EXPECT_FALSE(binary);
  EXPECT_EQ(f["type"].str, "frame");
  // A Foxglove client on /ws is a Foxglove client too.
  Ws fws(ioc);
  EXPECT_EQ(connect_foxglove(fws, s.server.port(), "/ws"), "foxglove.websocket.v1");
  EXPECT_EQ(parse_json(read_one(fws, binary))["op"].str, "serverInfo");
  // An upgrade on / without the subprotocol is not a WebSocket (the page is there).
  Ws plain(ioc);
  plain.next_layer().connect({net::ip::make_address("127.0.0.1"), s.server.port()});
  EXPECT_THROW(plain.handshake("127.0.0.1", "/"), boost::system::system_error);
  json_ws.next_layer().close();
  fws.next_layer().close();
}

// A Foxglove client that subscribes to everything and stops reading: the monitor drops its
// oldest messages (counted in the frames' monitor.foxglove_dropped) and the JSON client keeps
// getting every frame.
TEST(FoxgloveServer, ASlowClientIsDroppedNotWaitedFor) {
  RunningServer s(32768, 16);  // 2 x 32 KB per tick: the socket buffers fill within a second
  net::io_context ioc;
  Ws slow(ioc);
  slow.next_layer().open(net::ip::tcp::v4());
  slow.next_layer().set_option(net::socket_base::receive_buffer_size(4096));
  ASSERT_EQ(connect_foxglove(slow, s.server.port()), "foxglove.websocket.v1");
  bool binary = true;
  read_one(slow, binary);  // serverInfo
  read_one(slow, binary);  // advertise
  slow.text(true);
  slow.write(net::buffer(std::string(
      R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":1},{"id":2,"channelId":2}]})")));
  Ws json_ws(ioc);
  json_ws.next_layer().connect({net::ip::make_address("127.0.0.1"), s.server.port()});
  json_ws.handshake("127.0.0.1", "/ws");
  // 1.5 s of frames at 100 Hz.
  Json last;
  int frames = 0;
  const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(1500);
  while (std::chrono::steady_clock::now() < until) {
    last = parse_json(read_one(json_ws, binary));
    ++frames;
  }
  EXPECT_GE(frames, 100);  // >= 2/3 of the rate on a loaded machine
  EXPECT_EQ(last["monitor"]["foxglove_clients"].num(), 1);
  EXPECT_GT(last["monitor"]["foxglove_dropped"].num(), 50);
  EXPECT_EQ(last["monitor"]["clients"].num(), 1);
  json_ws.next_layer().close();
  slow.next_layer().close();
}

// The monitor's channels from what the view received: every sample on /<side>/state (its values,
// log time seq x h), the newest one's frames on /<side>/tf once per poll (with the digest's
// links), a safety event at the first sample and at each change of mode; schemas that parse.
TEST(ChannelFeed, PublishesWhatTheViewReceived) {
  using teleop::monitor::ChannelFeed;
  teleop::monitor::SessionView view;
  ChannelFeed feed(view);
  ASSERT_EQ(feed.channels().size(), 6u);
  for (const fox::Channel& c : feed.channels()) {
    google::protobuf::FileDescriptorSet set;
    ASSERT_TRUE(set.ParseFromString(c.schema)) << c.topic;
    EXPECT_GE(set.file_size(), 1) << c.topic;
    EXPECT_EQ(c.encoding, "protobuf");
  }
  EXPECT_EQ(feed.channels()[0].topic, "/master/state");
  EXPECT_EQ(feed.channels()[0].schema_name, "teleop.channels.JointState");
  EXPECT_EQ(feed.channels()[4].topic, "/slave/tf");
  EXPECT_EQ(feed.channels()[4].schema_name, "foxglove.FrameTransforms");
  teleop::transport::SessionDigest d;
  d.side = "slave";
  d.dof = 2;
  d.period_ns = 1'000'000;
  d.link_length_m = {1.0, 2.0};
  view.on_session(d);
  const std::array<std::uint8_t, 12> w{1};
  for (std::uint64_t k = 100; k < 105; ++k) {
    teleop::transport::StateSample s;
    s.seq = k;
    s.dof = 2;
    s.q = {0.01 * static_cast<double>(k), -0.5};
    s.tau = {1.5, -2.5};
    s.t_send_ns = 1'700'000'000'000'000'000 + static_cast<std::int64_t>(k) * 1'000'000;
    s.t_recv_ns = s.t_send_ns + 300'000'000;
    s.t_recv_mono_ns = 5'000'000'000 + static_cast<std::int64_t>(k) * 1'000'000;
    s.flags = k >= 103 ? teleop::transport::kFlagSafeHold : 0;
    view.on_state(teleop::Side::kSlave, s, w);
  }
  std::vector<fox::Message> out;
  const std::set<std::uint32_t> all{1, 2, 3, 4, 5, 6};
  feed.poll(out, all);
  std::vector<std::uint64_t> seqs;
  int tf = 0, safety = 0;
  for (const fox::Message& m : out) {
    ASSERT_TRUE(m.payload);
    if (m.channel_id == ChannelFeed::kStateId[1]) {
      teleop::channels::JointState st;
      ASSERT_TRUE(st.ParseFromString(*m.payload));
      EXPECT_EQ(st.side(), "slave");
      EXPECT_EQ(m.log_time_ns, st.seq() * 1'000'000);
      EXPECT_DOUBLE_EQ(st.t_send(), 1e-3 * static_cast<double>(st.seq()));
      ASSERT_EQ(st.q_size(), 2);
      EXPECT_DOUBLE_EQ(st.q(0), 0.01 * static_cast<double>(st.seq()));
      EXPECT_DOUBLE_EQ(st.tau(1), -2.5);
      seqs.push_back(st.seq());
    } else if (m.channel_id == ChannelFeed::kTfId[1]) {
      ::foxglove::FrameTransforms f;
      ASSERT_TRUE(f.ParseFromString(*m.payload));
      EXPECT_EQ(f.transforms_size(), 2 + 2);  // world -> base -> link1 -> link2 -> tip
      EXPECT_EQ(m.log_time_ns, 104u * 1'000'000);
      EXPECT_DOUBLE_EQ(f.transforms(3).translation().x(), 2.0);  // link 2's length to the tip
      ++tf;
    } else if (m.channel_id == ChannelFeed::kSafetyId[1]) {
      teleop::channels::SafetyEvent ev;
      ASSERT_TRUE(ev.ParseFromString(*m.payload));
      EXPECT_EQ(ev.mode(), safety == 0 ? 0u : 1u);
      ++safety;
    } else {
      ADD_FAILURE() << "a message of channel " << m.channel_id << " (nothing came from the master)";
    }
  }
  ASSERT_EQ(view.rejected(), 0u);
  EXPECT_EQ(seqs, (std::vector<std::uint64_t>{100, 101, 102, 103, 104}));
  EXPECT_EQ(tf, 1);
  EXPECT_EQ(safety, 2);  // the first sample's mode, then the hold at 103
  // The safety channel is latched: a new subscriber gets the hold first.
  const auto latched = feed.latched(ChannelFeed::kSafetyId[1]);
  ASSERT_EQ(latched.size(), 1u);
  teleop::channels::SafetyEvent ev;
  ASSERT_TRUE(ev.ParseFromString(*latched[0].payload));
  EXPECT_EQ(ev.mode_name(), "safe_hold");
  EXPECT_EQ(latched[0].log_time_ns, 103u * 1'000'000);
  EXPECT_TRUE(feed.latched(ChannelFeed::kSafetyId[0]).empty());  // nothing from the master yet
  EXPECT_TRUE(feed.latched(ChannelFeed::kStateId[1]).empty());
  // Nothing new: nothing sent (not even the frames again).
  out.clear();
  feed.poll(out, all);
  EXPECT_TRUE(out.empty());
  // Channels nobody subscribes to are not made; the safety mode is still followed (latched).
  for (std::uint64_t k = 105; k < 108; ++k) {
    teleop::transport::StateSample s;
    s.seq = k;
    s.dof = 2;
    s.t_send_ns = 1'700'000'000'000'000'000 + static_cast<std::int64_t>(k) * 1'000'000;
    s.t_recv_ns = s.t_send_ns + 300'000'000;
    s.t_recv_mono_ns = 5'000'000'000 + static_cast<std::int64_t>(k) * 1'000'000;
    view.on_state(teleop::Side::kSlave, s, w);  // flags 0: back to normal
  }
  feed.poll(out, {ChannelFeed::kTfId[1]});
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].channel_id, ChannelFeed::kTfId[1]);
  const auto now = feed.latched(ChannelFeed::kSafetyId[1]);
  ASSERT_EQ(now.size(), 1u);
  ASSERT_TRUE(ev.ParseFromString(*now[0].payload));
  EXPECT_EQ(ev.mode_name(), "normal");
  EXPECT_EQ(ev.previous_mode(), 1u);
}

}  // namespace
