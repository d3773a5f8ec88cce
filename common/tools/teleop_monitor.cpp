// teleop-monitor: watch a running session live in a browser, or in Foxglove / Lichtblick. A third,
// read-only DDS participant (it subscribes to both state topics and the session topic, never
// writes) and a small HTTP / WebSocket server: GET / is the page, /ws streams one JSON frame per
// display tick, /frame.json is the newest frame, and a WebSocket offering the subprotocol
// foxglove.websocket.v1 (on any path) gets the recording's channels in the Foxglove protocol
// (docs/monitor.md).
#include <sys/resource.h>
#include <time.h>

#include <cerrno>
#include <csignal>
#include <cstring>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "teleop/cli/cli.hpp"
#include "teleop/core/log.hpp"
#include "teleop/core/validation.hpp"
#include "teleop/monitor/channel_feed.hpp"
#include "teleop/monitor/server.hpp"
#include "teleop/monitor/view.hpp"
#include "teleop/transport/observer.hpp"

namespace {

using namespace teleop;

constexpr const char* kProg = "teleop-monitor";

// "HOST:PORT" -> host, port; false when malformed.
bool split_listen(const std::string& s, std::string& host, std::uint16_t& port) {
  const std::size_t colon = s.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 >= s.size()) return false;
  host = s.substr(0, colon);
  const std::string p = s.substr(colon + 1);
  if (p.find_first_not_of("0123456789") != std::string::npos || p.size() > 5) return false;
  const unsigned long v = std::stoul(p);
  if (v > 65535) return false;
  port = static_cast<std::uint16_t>(v);
  return is_ipv4_address(host);
}

struct Args {
  transport::ObserverOptions oo;
  std::string listen = "127.0.0.1:8080", security_dir;
  monitor::ServerOptions so;
  monitor::ViewOptions vo;
  bool quiet = false, no_foxglove = false;
  int nice = 10;
};

void add_options(CLI::App& app, Args& a) {
  cli::add_domain_option(app, a.oo.domain, "DDS domain id of the pair");
  app.add_option("--peer", a.oo.peers,
                 "an IPv4 address of a side (repeatable: give both sides' on two hosts)")
      ->required();
  cli::add_interface_option(app, a.oo.interfaces);
  app.add_option("--listen", a.listen,
                 "HOST:PORT of the page and the WebSocket (loopback by default; port 0: any)");
  app.add_option("--rate", a.so.rate_hz, "frames per second to each client")
      ->check(CLI::Range(1.0, 120.0));
  app.add_option("--client-queue", a.so.client_queue,
                 "frames waiting per client before the oldest is dropped")
      ->check(CLI::Range(1, 1000));
  app.add_option("--foxglove-queue", a.so.foxglove_queue,
                 "messages waiting per Foxglove client before the oldest is dropped")
      ->check(CLI::Range(16, 100000));
  app.add_flag("--no-foxglove", a.no_foxglove,
               "no Foxglove WebSocket protocol (foxglove.websocket.v1): the page and /ws only");
  app.add_option("--backfill", a.so.backfill_s,
                 "seconds of frames a new client gets first (its plots' whole window)")
      ->check(CLI::Range(0.0, 60.0));
  app.add_option("--silence", a.vo.silence_s,
                 "seconds without a sample before a side shows 'no data'")
      ->check(CLI::Range(0.05, 60.0));
  app.add_option(
      "--security-dir", a.security_dir,
      "DDS-Security credentials with a 'monitor' identity (deploy/security/make-pki.sh)");
  app.add_option("--nice", a.nice,
                 "niceness of the monitor (a viewer yields to the sides' non-real-time threads)")
      ->check(CLI::Range(0, 19));
  app.add_flag("-q,--quiet", a.quiet, "no start-up line");
}

// The checks CLI11 cannot make: IPv4 addresses, --listen, the security files. False after saying
// what is wrong.
bool check_args(Args& a) {
  if (!cli::check_ipv4_list(kProg, "--peer", a.oo.peers) ||
      !cli::check_ipv4_list(kProg, "--interface", a.oo.interfaces)) {
    return false;
  }
  if (!split_listen(a.listen, a.so.listen_host, a.so.listen_port)) {
    log::error(kProg, "--listen %s: expected IPV4:PORT like 127.0.0.1:8080 (port 0-65535)",
               a.listen.c_str());
    return false;
  }
  if (!a.security_dir.empty()) {
    a.oo.security.enabled = true;
    a.oo.security.dir = a.security_dir;
    a.oo.security.identity = "monitor";
    try {
      transport::check_security_files(a.oo.security, "monitor");
    } catch (const std::runtime_error& e) {
      log::error(kProg, "%s", e.what());
      return false;
    }
  }
  return true;
}

// The page and the DDS participant until SIGINT or SIGTERM.
int serve(const Args& a) {
  monitor::SessionView view(a.vo);
  std::unique_ptr<monitor::ChannelFeed> feed;  // before the server, which uses it
  if (!a.no_foxglove) feed = std::make_unique<monitor::ChannelFeed>(view);
  transport::Observer* observer = nullptr;  // set below; the server reads it on its thread
  // The server first: it catches SIGINT and SIGTERM from here on.
  monitor::Server server(
      a.so, view,
      [&observer] {
        monitor::FrameExtras ex;
        if (observer) {
          ex.health = {observer->health(transport::Side::kMaster),
                       observer->health(transport::Side::kSlave)};
        }
        return ex;
      },
      feed.get());
  transport::Observer dds(a.oo, view);
  observer = &dds;
  if (!a.quiet) {
    std::string peers;
    for (const std::string& p : a.oo.peers) peers += (peers.empty() ? "" : ",") + p;
    log::info(kProg, "http://%s:%u/ (WebSocket /ws%s), DDS domain %d, peers %s",
              a.so.listen_host.c_str(), static_cast<unsigned>(server.port()),
              feed ? "; Foxglove WebSocket on the same port" : "", a.oo.domain, peers.c_str());
  }
  const int sig = server.run();
  if (!a.quiet)
    log::info(kProg, "stopped (%s)",
              sig == SIGINT    ? "SIGINT"
              : sig == SIGTERM ? "SIGTERM"
                               : "stop");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "teleop-monitor: a read-only DDS participant on a running teleop session that serves a\n"
      "live page (GET /) and a WebSocket stream of JSON frames (/ws; newest frame: /frame.json),\n"
      "and the recording's channels to Foxglove or Lichtblick (Foxglove WebSocket, same port).\n"
      "It only subscribes and cannot affect the pair. Start it before or after the pair."};
  Args a;
  add_options(app, a);
  if (const std::optional<int> code = cli::parse(app, argc, argv)) return *code;
  if (!check_args(a)) return 2;
  // Its threads (DDS, network) all inherit it; failing to lower its own priority is harmless.
  if (a.nice > 0 && setpriority(PRIO_PROCESS, 0, a.nice) != 0 && !a.quiet) {
    log::error(kProg, "setpriority (running at normal priority): %s", std::strerror(errno));
  }
  return cli::run(
      kProg, [&] { return serve(a); }, cli::ConfigErrors::kFailure);
}
