// teleop-monitor's HTTP and WebSocket server (Boost.Beast): GET / is the page, GET /frame.json
// the newest frame, /ws a WebSocket that first sends the last backfill_s of frames in one message
// and then streams one JSON frame per display tick. A WebSocket upgrade on any path that offers
// the subprotocol foxglove.websocket.v1 gets the Foxglove protocol instead (foxglove.hpp): the
// FoxgloveFeed's channels and, each display tick, its new messages. What a /ws client sends is
// ignored (counted) unless the server has a DriveSink (teleop-monitor --drive): then the driving
// page's drive messages go to it (docs/monitor.md "Driving the master"). One thread runs it
// (run()); the DDS listener threads only feed the SessionView.
#pragma once

#include <array>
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

/// A driving page silent this long loses the drive to the next page that sends [s] (a tab left
/// open with its panel closed must not keep everyone else out).
inline constexpr double kDriverTakeoverS = 1.0;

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

/// One drive message from the driving page (docs/monitor.md "Driving the master"), checked:
/// dof the session's, finite, |q_ref| <= kMaxAbsDriveQ.
struct DriveInput {
  std::uint32_t dof = 0;
  std::array<double, transport::kMaxJoints> q_ref{};
  bool engaged = false, stop = false;
  std::int64_t t_mono_ns = 0;  ///< when the server took it (CLOCK_MONOTONIC)
};
inline constexpr double kMaxAbsDriveQ = 1e3;

/// Where the driving page's input goes (teleop-monitor --drive: a console writer). Called on the
/// network thread only, so implementations hand the input on without blocking.
class DriveSink {
 public:
  virtual ~DriveSink() = default;
  /// Each valid message of the driving page.
  virtual void on_input(const DriveInput& in) = 0;
  /// The driving page has gone (its WebSocket closed, or the server stops): publish no more.
  virtual void on_release() = 0;
  /// Inputs published so far (shown in the frame).
  virtual std::uint64_t published() const { return 0; }
};

/// What a page's text message on /ws is, as the server reads it (exposed for tests).
struct DriveParse {
  enum class Kind { kDrive, kInvalid } kind = Kind::kInvalid;
  DriveInput input;
  std::string error;  ///< kInvalid: why
};
/// Parses `{"drive":{"q_ref":[...],"engaged":B,"stop":B}}` for a session of `dof` joints; never
/// throws. engaged and stop default to false; other keys are ignored.
DriveParse parse_drive(const std::string& text, std::uint32_t dof);

class Server {
 public:
  /// Binds the listening socket; throws std::runtime_error ("cannot listen on HOST:PORT: why").
  /// `extras` is called on the network thread each tick for the DDS health. Without a
  /// `foxglove` feed an upgrade offering foxglove.websocket.v1 is an ordinary one (/ws only).
  /// Each Foxglove client has a queue of foxglove_queue messages: when full, the oldest is
  /// dropped and counted. `foxglove` must outlive the server.
  /// With a `drive` sink (teleop-monitor --drive) the first page that sends a valid drive message
  /// on /ws becomes the driver and its messages go to the sink; others' are refused (counted)
  /// until the driver's WebSocket closes or it has sent nothing for kDriverTakeoverS. Without
  /// one every message a page sends is ignored (counted). `drive` must outlive the server.
  Server(const ServerOptions& options, SessionView& view, std::function<FrameExtras()> extras,
         FoxgloveFeed* foxglove = nullptr, DriveSink* drive = nullptr);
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
