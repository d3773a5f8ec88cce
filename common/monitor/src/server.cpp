// teleop-monitor's HTTP / WebSocket server (see server.hpp). Everything here runs on one thread,
// the io_context's: no locks, the SessionView has its own.
#include "teleop/monitor/server.hpp"

#include <time.h>

#include <algorithm>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/signal_set.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <cmath>
#include <deque>
#include <stdexcept>
#include <vector>

#include "teleop/core/json.hpp"
#include "teleop/core/time.hpp"
#include "teleop/monitor/frame_queue.hpp"

extern const char kTeleopMonitorPage[];
extern const std::size_t kTeleopMonitorPageSize;

namespace teleop::monitor {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;

const std::string& page_html() {
  static const std::string page(kTeleopMonitorPage, kTeleopMonitorPageSize);
  return page;
}

namespace {

// A server-side WebSocket as both kinds of session use it: a small kernel send buffer (Linux
// doubles it), so a client that stops reading reaches its queue, and its drops, soon and holds
// little memory; the suggested server timeouts with a 2 s handshake; at most `read_max` bytes
// taken from a client in one message.
template <class Stream>
void prepare_server_stream(Stream& ws, int send_buffer, std::size_t read_max) {
  beast::error_code ec;
  beast::get_lowest_layer(ws).socket().set_option(net::socket_base::send_buffer_size(send_buffer),
                                                  ec);
  websocket::stream_base::timeout t =
      websocket::stream_base::timeout::suggested(beast::role_type::server);
  t.handshake_timeout = std::chrono::seconds(2);
  ws.set_option(t);
  ws.read_message_max(read_max);
}

class WsSession : public std::enable_shared_from_this<WsSession> {
 public:
  /// `on_text`: each text message the client sends (the drive panel's input); `on_closed`: once,
  /// when the connection is gone. Both on the network thread.
  using OnText = std::function<void(const std::shared_ptr<WsSession>&, const std::string&)>;
  using OnClosed = std::function<void(const WsSession*)>;

  WsSession(tcp::socket&& socket, std::size_t queue, OnText on_text, OnClosed on_closed)
      : ws_(std::move(socket)),
        queue_(queue),
        on_text_(std::move(on_text)),
        on_closed_(std::move(on_closed)) {
    // 32 kB: about a second of frames. 4 kB per client message: a drive message of 8 joints is
    // about 250 bytes; a bigger one ends the connection (Beast's message-too-big).
    prepare_server_stream(ws_, 32768, 4096);
  }

  template <class Request, class OnOpen>
  void start(const Request& req, OnOpen on_open) {
    ws_.async_accept(req, [self = shared_from_this(), on_open](beast::error_code ec) {
      if (ec) return;
      self->open_ = true;
      on_open(self);
      self->read();
    });
  }

  /// Sends `f` now, or queues it behind the write in flight (dropping the oldest when full).
  void push(const Frame& f) {
    if (!open_) return;
    if (writing_) {
      queue_.push(f);
      return;
    }
    write(f);
  }

  void close() {
    if (!open_) return;
    open_ = false;
    if (writing_) {
      beast::error_code ec;
      beast::get_lowest_layer(ws_).socket().close(ec);  // a stuck client: no close handshake
      return;
    }
    ws_.async_close(websocket::close_code::going_away,
                    [self = shared_from_this()](beast::error_code) {});
  }

  bool is_open() const noexcept { return open_; }
  std::uint64_t dropped() const noexcept { return queue_.dropped(); }
  /// When this client's last drive input was taken (CLOCK_MONOTONIC; 0: never).
  std::int64_t last_input_ns = 0;
  /// The page came from this server (its Origin is this Host, or a client that sends none): only
  /// such a page may drive, so that another site open in the operator's browser cannot.
  bool same_origin = true;

 private:
  void write(const Frame& f) {
    writing_ = true;
    in_flight_ = f;
    ws_.text(true);
    ws_.async_write(net::buffer(*in_flight_),
                    [self = shared_from_this()](beast::error_code ec, std::size_t) {
                      self->writing_ = false;
                      self->in_flight_.reset();
                      if (ec) {
                        self->open_ = false;
                        return;
                      }
                      if (!self->open_) return;
                      if (Frame next = self->queue_.pop()) self->write(next);
                    });
  }

  void read() {
    ws_.async_read(rbuf_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec) {
        self->open_ = false;
        // A read is always pending while the session lives, so every way of ending (the client
        // closing, a write error, close()) ends up here: the one place to say it is gone.
        if (self->on_closed_) {
          auto f = std::move(self->on_closed_);
          self->on_closed_ = nullptr;
          f(self.get());
        }
        return;
      }
      if (self->ws_.got_text() && self->on_text_ && self->open_) {
        self->on_text_(self, beast::buffers_to_string(self->rbuf_.data()));
      }  // binary: nothing is offered that way, ignored
      self->rbuf_.consume(self->rbuf_.size());
      self->read();
    });
  }

  websocket::stream<beast::tcp_stream> ws_;
  FrameQueue queue_;
  OnText on_text_;
  OnClosed on_closed_;
  Frame in_flight_;
  beast::flat_buffer rbuf_;
  bool open_ = false, writing_ = false;
};

// A Foxglove-protocol client (foxglove.hpp): serverInfo and advertise first, then the binary
// messages of the channels it subscribes to. Two queues: the protocol's text messages (never
// dropped; a client that makes more than kMaxControl of them wait is closed) before the data
// messages (bounded: the oldest dropped and counted).
// The subscription id of a Message Data frame (opcode, then the u32 id, little endian).
std::uint32_t subscription_of(const std::string& frame) {
  if (frame.size() < 5) return 0;
  std::uint32_t id = 0;
  for (int i = 4; i >= 1; --i) id = (id << 8) | static_cast<unsigned char>(frame[i]);
  return id;
}

class FoxgloveSession : public std::enable_shared_from_this<FoxgloveSession> {
 public:
  static constexpr std::size_t kMaxControl = 64;

  using Latched = std::function<std::vector<foxglove::Message>(std::uint32_t channel_id)>;

  FoxgloveSession(tcp::socket&& socket, std::size_t queue,
                  std::shared_ptr<const std::vector<foxglove::Channel>> channels, Latched latched)
      : ws_(std::move(socket)),
        data_(queue),
        channels_(std::move(channels)),
        latched_(std::move(latched)) {
    prepare_server_stream(ws_, 65536, 65536);  // subscribe requests; nothing else is taken
  }

  template <class Request, class OnOpen>
  void start(const Request& req, OnOpen on_open) {
    ws_.set_option(websocket::stream_base::decorator([](websocket::response_type& res) {
      res.set(http::field::sec_websocket_protocol, foxglove::kSubprotocol);
      res.set(http::field::server, "teleop-monitor");
    }));
    ws_.async_accept(req, [self = shared_from_this(), on_open](beast::error_code ec) {
      if (ec) return;
      self->open_ = true;
      on_open(self);
      self->read();
    });
  }

  /// A protocol message (text): queued before any data message, never dropped.
  void push_text(std::string text) {
    if (!open_) return;
    if (control_.size() >= kMaxControl) {  // it asks faster than it reads
      close();
      return;
    }
    control_.push_back(std::make_shared<const std::string>(std::move(text)));
    if (!writing_) write_next();
  }

  /// `m` to each of this client's subscriptions on its channel.
  void push(const foxglove::Message& m) {
    if (!open_ || !m.payload) return;
    for (std::uint32_t sub : subs_.on_channel(m.channel_id)) {
      data_.push(std::make_shared<const std::string>(
          foxglove::message_data(sub, m.log_time_ns, *m.payload)));
    }
    if (!writing_) write_next();
  }

  void close() {
    if (!open_) return;
    open_ = false;
    if (writing_) {
      beast::error_code ec;
      beast::get_lowest_layer(ws_).socket().close(ec);
      return;
    }
    ws_.async_close(websocket::close_code::going_away,
                    [self = shared_from_this()](beast::error_code) {});
  }

  bool is_open() const noexcept { return open_; }
  std::uint64_t dropped() const noexcept { return data_.dropped(); }
  std::uint64_t sent() const noexcept { return sent_; }
  /// Adds the channels this client subscribes to.
  void add_channels(std::set<std::uint32_t>& to) const {
    for (const foxglove::Channel& c : *channels_) {
      if (!subs_.on_channel(c.id).empty()) to.insert(c.id);
    }
  }

 private:
  void write_next() {
    Frame f;
    bool binary = false;
    if (!control_.empty()) {
      f = std::move(control_.front());
      control_.pop_front();
    } else {
      // Message Data frames queued for a subscription the client has since dropped are not sent
      // (the spec: no messages after an unsubscribe). Bytes 1-4: the subscription id, LE.
      while ((f = data_.pop()) && !subs_.has(subscription_of(*f))) f.reset();
      if (!f) return;
      binary = true;
    }
    writing_ = true;
    in_flight_ = std::move(f);
    ws_.binary(binary);
    ws_.async_write(net::buffer(*in_flight_),
                    [self = shared_from_this(), binary](beast::error_code ec, std::size_t) {
                      self->writing_ = false;
                      self->in_flight_.reset();
                      if (ec) {
                        self->open_ = false;
                        return;
                      }
                      if (binary) ++self->sent_;
                      if (self->open_) self->write_next();
                    });
  }

  void read() {
    ws_.async_read(rbuf_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec) {
        self->open_ = false;
        return;
      }
      if (self->ws_.got_text()) {
        const foxglove::ClientRequest r =
            foxglove::parse_client(beast::buffers_to_string(self->rbuf_.data()));
        const std::size_t before = self->subs_.size();
        const auto problems = self->subs_.apply(r, *self->channels_);
        // A new subscription gets its channel's latched message first.
        if (r.kind == foxglove::ClientRequest::Kind::kSubscribe && self->latched_ &&
            self->subs_.size() > before) {
          for (const auto& want : r.subscribe) {
            const auto ids = self->subs_.on_channel(want.channel_id);
            if (ids.size() != 1 || ids[0] != want.id) continue;
            for (const foxglove::Message& m : self->latched_(want.channel_id)) {
              if (!m.payload) continue;
              self->data_.push(std::make_shared<const std::string>(
                  foxglove::message_data(want.id, m.log_time_ns, *m.payload)));
            }
          }
          if (!self->writing_) self->write_next();
        }
        for (const std::string& problem : problems) {
          self->push_text(foxglove::status(
              r.kind == foxglove::ClientRequest::Kind::kUnsupported ? 1 : 2, problem));
        }
      }  // binary (client publishing, service calls): not offered, ignored
      self->rbuf_.consume(self->rbuf_.size());
      if (self->open_) self->read();
    });
  }

  websocket::stream<beast::tcp_stream> ws_;
  std::deque<Frame> control_;
  FrameQueue data_;
  std::shared_ptr<const std::vector<foxglove::Channel>> channels_;
  Latched latched_;
  foxglove::Subscriptions subs_;
  Frame in_flight_;
  beast::flat_buffer rbuf_;
  bool open_ = false, writing_ = false;
  std::uint64_t sent_ = 0;
};

// Whether a WebSocket upgrade comes from this server's own page: a browser sends the page's
// Origin (http://HOST:PORT), which must name the Host it connects to; a client that is not a
// browser sends none. Another site open in the same browser can open ws://127.0.0.1:8080/ws
// too, but its Origin is its own.
bool same_origin(const http::request<http::string_body>& req) {
  const auto origin = req.find(http::field::origin);
  if (origin == req.end()) return true;
  const auto host = req.find(http::field::host);
  if (host == req.end()) return false;
  const std::string o(origin->value()), h(host->value());
  return o == "http://" + h;
}

// Whether any Sec-WebSocket-Protocol header of `req` offers foxglove.websocket.v1.
template <class Request>
bool offers_foxglove(const Request& req) {
  for (auto [it, end] = req.equal_range(http::field::sec_websocket_protocol); it != end; ++it) {
    const auto v = it->value();
    if (foxglove::offers_subprotocol(std::string_view(v.data(), v.size()))) return true;
  }
  return false;
}


}  // namespace

DriveParse parse_drive(const std::string& text, std::uint32_t dof) {
  DriveParse out;
  const auto invalid = [&out](std::string why) {
    out.kind = DriveParse::Kind::kInvalid;
    out.error = std::move(why);
    return out;
  };
  if (dof < 1 || dof > transport::kMaxJoints) return invalid("the session's dof is not known yet");
  if (json::nesting(text) > 4) return invalid("nested too deeply");
  json::Json j;
  try {
    j = json::parse_json(text);
  } catch (const std::exception& e) {
    return invalid(e.what());
  }
  if (j.type != json::Json::Type::kObject || !j.has("drive") ||
      j["drive"].type != json::Json::Type::kObject) {
    return invalid("not {\"drive\": {...}}");
  }
  const json::Json& d = j["drive"];
  if (!d.has("q_ref") || d["q_ref"].type != json::Json::Type::kArray)
    return invalid("no q_ref array");
  const auto& q = d["q_ref"].array;
  if (q.size() != dof) {
    return invalid("q_ref has " + std::to_string(q.size()) + " values, the session " +
                   std::to_string(dof) + " joints");
  }
  for (std::size_t k = 0; k < q.size(); ++k) {
    if (q[k].type != json::Json::Type::kNumber) return invalid("q_ref holds a non-number");
    if (!std::isfinite(q[k].number)) return invalid("q_ref holds a value that is not finite");
    if (std::fabs(q[k].number) > kMaxAbsDriveQ) return invalid("|q_ref| beyond 1e3 rad");
    out.input.q_ref[k] = q[k].number;
  }
  for (const char* key : {"engaged", "stop"}) {
    if (d.has(key) && d[key].type != json::Json::Type::kBool)
      return invalid(std::string(key) + " is not true or false");
  }
  out.input.dof = dof;
  out.input.engaged = d.has("engaged") && d["engaged"].b;
  out.input.stop = d.has("stop") && d["stop"].b;
  out.kind = DriveParse::Kind::kDrive;
  return out;
}

struct Server::Impl : std::enable_shared_from_this<Server::Impl> {
  ServerOptions opt;
  SessionView& view;
  std::function<FrameExtras()> extras;
  FoxgloveFeed* feed;
  DriveSink* drive;
  DriveStatus drive_status;         // the counts; `driver` and `published` set each tick
  std::weak_ptr<WsSession> driver;  // the driving page, while it is connected
  std::shared_ptr<const std::vector<foxglove::Channel>> fox_channels;  // the feed's, copied
  std::string session_id;  // serverInfo's: this server's start (CLOCK_REALTIME ns)
  net::io_context ioc{1};
  tcp::acceptor acceptor{ioc};
  net::steady_timer tick{ioc};
  net::signal_set signals{ioc};
  std::chrono::steady_clock::time_point next_tick;
  std::vector<std::weak_ptr<WsSession>> clients;
  std::uint64_t dropped_gone = 0;  // frames dropped for clients that have left
  std::vector<std::weak_ptr<FoxgloveSession>> fox_clients;
  std::uint64_t fox_dropped_gone = 0;  // messages dropped for Foxglove clients that have left
  std::vector<foxglove::Message> fox_messages;  // this tick's
  std::set<std::uint32_t> fox_wanted;           // the channels subscribed to, this tick
  Frame latest;
  // The last backfill_s of frames, oldest first from `ring_next` once full: a fixed ring, so the
  // monitor holds at most rate x backfill_s frames however long it runs.
  std::vector<Frame> ring;
  std::size_t ring_cap = 0, ring_next = 0;
  int stop_signal = 0;
  bool stopping = false;

  Impl(const ServerOptions& o, SessionView& v, std::function<FrameExtras()> e, FoxgloveFeed* f,
       DriveSink* d)
      : opt(o),
        view(v),
        extras(std::move(e)),
        feed(f),
        drive(d),
        fox_channels(f ? std::make_shared<const std::vector<foxglove::Channel>>(f->channels())
                       : nullptr),
        session_id(std::to_string(clock_ns(CLOCK_REALTIME))) {
    const double n = std::ceil(o.rate_hz * o.backfill_s);
    ring_cap = n > 0 ? static_cast<std::size_t>(n) : 0;
    ring.reserve(ring_cap);
    drive_status.enabled = d != nullptr;
  }

  // A page's text message on /ws. Without a drive sink the monitor stays read-only: counted, not
  // even read. With one: checked, then the driver's go to the sink and the others' are refused.
  void on_text(const std::shared_ptr<WsSession>& c, const std::string& text) {
    if (!drive) {
      ++drive_status.ignored;
      return;
    }
    if (!c->same_origin) {
      ++drive_status.foreign_origin;
      return;
    }
    const DriveParse p = parse_drive(text, view.drive_dof());
    if (p.kind != DriveParse::Kind::kDrive) {
      ++drive_status.invalid;
      return;
    }
    const std::int64_t now = clock_ns(CLOCK_MONOTONIC);
    std::shared_ptr<WsSession> d = driver.lock();
    if (d && !d->is_open()) d.reset();
    // The first page that sends drives; a driver silent for kDriverTakeoverS gives way.
    if (d && d != c && 1e-9 * static_cast<double>(now - d->last_input_ns) > kDriverTakeoverS) {
      d.reset();
    }
    if (d && d != c) {
      ++drive_status.refused;
      return;
    }
    driver = c;
    c->last_input_ns = now;
    DriveInput in = p.input;
    in.t_mono_ns = now;
    ++drive_status.accepted;
    drive->on_input(in);
  }

  // A /ws client has gone: if it was driving, the sink publishes no more (a page that goes away
  // is a hand that lets go).
  void on_closed(const WsSession* c) {
    if (!drive) return;
    if (driver.lock().get() == c) {
      driver.reset();
      drive->on_release();
    }
  }

  void keep(const Frame& f) {
    if (ring_cap == 0) return;
    if (ring.size() < ring_cap) {
      ring.push_back(f);
    } else {
      ring[ring_next] = f;
      ring_next = (ring_next + 1) % ring.size();
    }
  }

  // {"type": "backfill", "frames": [oldest, ..., newest]}: the kept frames in one message; null
  // when none is kept yet.
  Frame backfill() const {
    if (ring.empty()) return nullptr;
    std::size_t bytes = 64;
    for (const Frame& f : ring) bytes += f->size() + 1;
    auto out = std::make_shared<std::string>();
    out->reserve(bytes);
    *out += "{\"type\": \"backfill\", \"frames\": [";
    for (std::size_t k = 0; k < ring.size(); ++k) {
      *out += k ? "," : "";
      *out += *ring[(ring_next + k) % ring.size()];
    }
    *out += "]}";
    return out;
  }

  int live_clients() {
    int n = 0;
    for (auto& w : clients) {
      if (auto c = w.lock(); c && c->is_open()) ++n;
    }
    for (auto& w : fox_clients) {
      if (auto c = w.lock(); c && c->is_open()) ++n;
    }
    return n;
  }

  void accept() {
    acceptor.async_accept(ioc, [self = shared_from_this()](beast::error_code ec, tcp::socket s) {
      if (self->stopping) return;
      if (!ec) self->serve_http(std::move(s));
      self->accept();
    });
  }

  // One HTTP connection: reads requests until it closes or upgrades to a WebSocket.
  struct Http : std::enable_shared_from_this<Http> {
    std::shared_ptr<Impl> server;
    beast::tcp_stream stream;
    beast::flat_buffer buffer;
    std::unique_ptr<http::request_parser<http::string_body>> parser;
    http::response<http::string_body> res;
    Http(std::shared_ptr<Impl> s, tcp::socket&& sock)
        : server(std::move(s)), stream(std::move(sock)) {}

    void read() {
      parser = std::make_unique<http::request_parser<http::string_body>>();
      parser->body_limit(4096);
      parser->header_limit(8192);
      stream.expires_after(std::chrono::seconds(10));
      http::async_read(stream, buffer, *parser,
                       [self = shared_from_this()](beast::error_code ec, std::size_t) {
                         if (ec) {
                           beast::error_code ignored;
                           self->stream.socket().shutdown(tcp::socket::shutdown_both, ignored);
                           return;
                         }
                         self->on_request();
                       });
    }

    void on_request() {
      http::request<http::string_body> req = parser->release();
      const std::string target(req.target());
      // Foxglove and Lichtblick open ws://HOST:PORT (any path) offering the subprotocol.
      if (websocket::is_upgrade(req) && server->feed && offers_foxglove(req)) {
        if (server->stopping || server->live_clients() >= server->opt.max_clients) {
          respond(req, http::status::service_unavailable, "text/plain", "too many clients\n");
          return;
        }
        stream.expires_never();
        auto fc = std::make_shared<FoxgloveSession>(
            stream.release_socket(), server->opt.foxglove_queue, server->fox_channels,
            [feed = server->feed](std::uint32_t id) { return feed->latched(id); });
        fc->start(req, [srv = server](const std::shared_ptr<FoxgloveSession>& c) {
          srv->fox_clients.push_back(c);
          c->push_text(
              foxglove::server_info("teleop-monitor", srv->session_id, srv->feed->metadata()));
          c->push_text(foxglove::advertise(*srv->fox_channels));
        });
        return;
      }
      if (websocket::is_upgrade(req) && target == "/ws") {
        if (server->stopping || server->live_clients() >= server->opt.max_clients) {
          respond(req, http::status::service_unavailable, "text/plain", "too many clients\n");
          return;
        }
        stream.expires_never();
        std::weak_ptr<Impl> weak = server;
        auto ws = std::make_shared<WsSession>(
            stream.release_socket(), server->opt.client_queue,
            [weak](const std::shared_ptr<WsSession>& c, const std::string& text) {
              if (auto srv = weak.lock()) srv->on_text(c, text);
            },
            [weak](const WsSession* c) {
              if (auto srv = weak.lock()) srv->on_closed(c);
            });
        ws->same_origin = same_origin(req);
        ws->start(req, [srv = server](const std::shared_ptr<WsSession>& c) {
          srv->clients.push_back(c);
          // The window so far first (its last frame is the newest), then the live stream.
          if (Frame b = srv->backfill()) {
            c->push(b);
          } else if (srv->latest) {
            c->push(srv->latest);
          }
        });
        return;
      }
      if (req.method() != http::verb::get && req.method() != http::verb::head) {
        respond(req, http::status::method_not_allowed, "text/plain", "GET only\n");
      } else if (target == "/" || target == "/index.html") {
        respond(req, http::status::ok, "text/html; charset=utf-8", page_html());
      } else if (target == "/frame.json") {
        respond(req, http::status::ok, "application/json",
                server->latest ? *server->latest : std::string("null"));
      } else {
        respond(req, http::status::not_found, "text/plain", "not found: / /frame.json /ws\n");
      }
    }

    void respond(const http::request<http::string_body>& req, http::status status, const char* type,
                 const std::string& body) {
      res = http::response<http::string_body>(status, req.version());
      res.set(http::field::server, "teleop-monitor");
      res.set(http::field::content_type, type);
      res.set(http::field::cache_control, "no-store");
      res.keep_alive(req.keep_alive());
      if (req.method() != http::verb::head) res.body() = body;
      res.prepare_payload();
      http::async_write(stream, res,
                        [self = shared_from_this()](beast::error_code ec, std::size_t) {
                          if (ec || !self->res.keep_alive() || self->server->stopping) {
                            beast::error_code ignored;
                            self->stream.socket().shutdown(tcp::socket::shutdown_both, ignored);
                            return;
                          }
                          self->read();
                        });
    }
  };

  void serve_http(tcp::socket&& s) {
    std::make_shared<Http>(shared_from_this(), std::move(s))->read();
  }

  void schedule() {
    next_tick += std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(1.0 / opt.rate_hz));
    const auto now = std::chrono::steady_clock::now();
    if (next_tick < now) next_tick = now;  // after a stall: no burst of catch-up frames
    tick.expires_at(next_tick);
    tick.async_wait([self = shared_from_this()](beast::error_code ec) {
      if (ec || self->stopping) return;
      self->on_tick();
      self->schedule();
    });
  }

  void on_tick() {
    FrameExtras ex = extras ? extras() : FrameExtras{};
    std::vector<std::shared_ptr<WsSession>> live;
    std::uint64_t dropped = dropped_gone;
    std::vector<std::weak_ptr<WsSession>> kept;
    for (auto& w : clients) {
      auto c = w.lock();
      if (!c) continue;
      if (!c->is_open()) {
        dropped_gone += c->dropped();
        dropped += c->dropped();
        continue;
      }
      dropped += c->dropped();
      live.push_back(c);
      kept.push_back(c);
    }
    clients.swap(kept);
    ex.clients = static_cast<int>(live.size());
    ex.dropped = dropped;
    std::vector<std::shared_ptr<FoxgloveSession>> fox_live;
    std::uint64_t fox_dropped = fox_dropped_gone;
    std::vector<std::weak_ptr<FoxgloveSession>> fox_kept;
    for (auto& w : fox_clients) {
      auto c = w.lock();
      if (!c) continue;
      fox_dropped += c->dropped();
      if (!c->is_open()) {
        fox_dropped_gone += c->dropped();
        continue;
      }
      fox_live.push_back(c);
      fox_kept.push_back(c);
    }
    fox_clients.swap(fox_kept);
    ex.foxglove_clients = static_cast<int>(fox_live.size());
    ex.foxglove_dropped = fox_dropped;
    if (feed) {
      // Polled with no client too, so that a client's first messages are new ones.
      fox_messages.clear();
      fox_wanted.clear();
      for (auto& c : fox_live) c->add_channels(fox_wanted);
      feed->poll(fox_messages, fox_wanted);
      for (auto& c : fox_live) {
        for (const foxglove::Message& m : fox_messages) c->push(m);
      }
    }
    std::shared_ptr<WsSession> d = driver.lock();
    if (d && !d->is_open()) d.reset();
    drive_status.driver = d != nullptr;
    drive_status.published = drive ? drive->published() : 0;
    ex.drive = drive_status;
    latest = std::make_shared<const std::string>(
        view.frame(clock_ns(CLOCK_MONOTONIC), clock_ns(CLOCK_REALTIME), ex));
    keep(latest);
    // The driving page's copy says so: the frame ends with the drive object (view.hpp).
    Frame driver_frame;
    if (d) {
      const std::string tail = drive_json(ex.drive, false) + "}";
      if (latest->size() >= tail.size() &&
          latest->compare(latest->size() - tail.size(), tail.size(), tail) == 0) {
        driver_frame = std::make_shared<const std::string>(
            latest->substr(0, latest->size() - tail.size()) + drive_json(ex.drive, true) + "}");
      }
    }
    for (auto& c : live) c->push(c == d && driver_frame ? driver_frame : latest);
  }

  void shutdown() {
    if (stopping) return;
    stopping = true;
    beast::error_code ec;
    acceptor.close(ec);
    tick.cancel();
    signals.cancel();
    for (auto& w : clients) {
      if (auto c = w.lock()) c->close();
    }
    if (drive && !driver.expired()) {
      driver.reset();
      drive->on_release();
    }
    for (auto& w : fox_clients) {
      if (auto c = w.lock()) c->close();
    }
  }
};

Server::Server(const ServerOptions& options, SessionView& view, std::function<FrameExtras()> extras,
               FoxgloveFeed* foxglove, DriveSink* drive)
    : impl_(std::make_shared<Impl>(options, view, std::move(extras), foxglove, drive)) {
  Impl& m = *impl_;
  const std::string where = options.listen_host + ":" + std::to_string(options.listen_port);
  beast::error_code ec;
  const net::ip::address addr = net::ip::make_address(options.listen_host, ec);
  if (ec) throw std::runtime_error("cannot listen on " + where + ": not an IP address");
  const tcp::endpoint ep(addr, options.listen_port);
  m.acceptor.open(ep.protocol(), ec);
  if (!ec) m.acceptor.set_option(net::socket_base::reuse_address(true), ec);
  if (!ec) m.acceptor.bind(ep, ec);
  if (!ec) m.acceptor.listen(net::socket_base::max_listen_connections, ec);
  if (ec) throw std::runtime_error("cannot listen on " + where + ": " + ec.message());
  if (options.handle_signals) {
    m.signals.add(SIGINT);
    m.signals.add(SIGTERM);
  }
}

Server::~Server() = default;

std::uint16_t Server::port() const noexcept {
  beast::error_code ec;
  return impl_->acceptor.local_endpoint(ec).port();
}

int Server::run() {
  Impl& m = *impl_;
  if (m.opt.handle_signals) {
    m.signals.async_wait([self = impl_](beast::error_code ec, int sig) {
      if (ec) return;
      self->stop_signal = sig;
      self->shutdown();
    });
  }
  m.accept();
  m.next_tick = std::chrono::steady_clock::now();
  m.schedule();
  m.ioc.run();
  return m.stop_signal;
}

void Server::stop() {
  net::post(impl_->ioc, [self = impl_] { self->shutdown(); });
}

}  // namespace teleop::monitor
