// teleop-monitor's HTTP and WebSocket server (Boost.Beast): GET / is the page, GET /frame.json
// the newest frame, /ws a WebSocket that first sends the last backfill_s of frames in one message
// and then streams one JSON frame per display tick. A WebSocket upgrade on any path that offers
// the subprotocol foxglove.websocket.v1 gets the Foxglove protocol instead (foxglove.hpp): the
// FoxgloveFeed's channels and, each display tick, its new messages. One thread runs it (run());
// the DDS listener threads only feed the SessionView.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "teleop/monitor/foxglove.hpp"
#include "teleop/monitor/view.hpp"

namespace teleop::monitor {

struct ServerOptions {
  std::string listen_host = "127.0.0.1";
  std::uint16_t listen_port = 8080;  ///< 0: any free port (see Server::port())
  double rate_hz = 50.0;             ///< display ticks (frames) per second
  std::size_t client_queue = 8;      ///< frames waiting per client before the oldest is dropped
  /// Messages waiting per Foxglove client before the oldest is dropped (a state channel brings
  /// about 1000 a second per side).
  std::size_t foxglove_queue = 1024;
  /// The last frames kept and sent to a new WebSocket client first, as one "backfill" message,
  /// so that its plots show the whole window at once [s]; 0: none.
  double backfill_s = 10.0;
  int max_clients = 64;        ///< more WebSocket clients (both kinds) are refused (503)
  bool handle_signals = true;  ///< SIGINT / SIGTERM end run() (caught from construction on)
};

/// What the server offers Foxglove-protocol clients. Called on the network thread only.
class FoxgloveFeed {
 public:
  virtual ~FoxgloveFeed() = default;
  /// The channels, advertised to every Foxglove client as it connects (fixed: ids stay).
  virtual const std::vector<foxglove::Channel>& channels() const = 0;
  /// serverInfo's metadata for a client connecting now.
  virtual std::map<std::string, std::string> metadata() const { return {}; }
  /// Appends the messages new since the last call (once per display tick) of the channels in
  /// `wanted` (those some client subscribes to: the others need not be made); each goes to the
  /// clients subscribed to its channel.
  virtual void poll(std::vector<foxglove::Message>& out, const std::set<std::uint32_t>& wanted) = 0;
  /// What a new subscription to `channel_id` gets first (a latched channel's last message, so a
  /// late client knows the current state); none by default.
  virtual std::vector<foxglove::Message> latched(std::uint32_t /*channel_id*/) const { return {}; }
};

class Server {
 public:
  /// Binds the listening socket; throws std::runtime_error ("cannot listen on HOST:PORT: why").
  /// `extras` is called on the network thread each tick for the DDS health. Without a
  /// `foxglove` feed an upgrade offering foxglove.websocket.v1 is an ordinary one (/ws only).
  /// Each Foxglove client has a queue of foxglove_queue messages: when full, the oldest is
  /// dropped and counted. `foxglove` must outlive the server.
  Server(const ServerOptions& options, SessionView& view, std::function<FrameExtras()> extras,
         FoxgloveFeed* foxglove = nullptr);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  /// The bound port (the chosen one when listen_port was 0).
  std::uint16_t port() const noexcept;
  /// Serves until stop() or SIGINT / SIGTERM (options.handle_signals); returns the signal number
  /// that stopped it (0: stop()).
  int run();
  /// Thread-safe: ends run() (closes the clients and the listener).
  void stop();

  struct Impl;

 private:
  std::shared_ptr<Impl> impl_;
};

/// The page (common/monitor/web/index.html, embedded at build time).
const std::string& page_html();

}  // namespace teleop::monitor
