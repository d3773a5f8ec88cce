// teleop-monitor: watch a running session live in a browser. A third, read-only DDS participant
// (it subscribes to both state topics and the session topic, never writes) and a small HTTP /
// WebSocket server: GET / is the page, /ws streams one JSON frame per display tick, /frame.json
// is the newest frame (docs/monitor.md).
#include <sys/resource.h>
#include <time.h>

#include <CLI/CLI.hpp>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include "teleop/core/validation.hpp"
#include "teleop/monitor/server.hpp"
#include "teleop/monitor/view.hpp"
#include "teleop/transport/observer.hpp"

namespace {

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
  return teleop::is_ipv4_address(host);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace teleop;
  CLI::App app{
      "teleop-monitor: a read-only DDS participant on a running teleop session that serves a\n"
      "live page (GET /) and a WebSocket stream of JSON frames (/ws; newest frame: /frame.json).\n"
      "It only subscribes and cannot affect the pair. Start it before or after the pair."};
  transport::ObserverOptions oo;
  std::string listen = "127.0.0.1:8080", security_dir;
  monitor::ServerOptions so;
  monitor::ViewOptions vo;
  bool quiet = false;
  int nice = 10;
  app.add_option("--domain", oo.domain, "DDS domain id of the pair")->check(CLI::Range(0, 232));
  app.add_option("--peer", oo.peers,
                 "an IPv4 address of a side (repeatable: give both sides' on two hosts)")
      ->required();
  app.add_option("--interface", oo.interfaces,
                 "local IPv4 address to use (repeatable; default all)");
  app.add_option("--listen", listen,
                 "HOST:PORT of the page and the WebSocket (loopback by default; port 0: any)");
  app.add_option("--rate", so.rate_hz, "frames per second to each client")
      ->check(CLI::Range(1.0, 120.0));
  app.add_option("--client-queue", so.client_queue,
                 "frames waiting per client before the oldest is dropped")
      ->check(CLI::Range(1, 1000));
  app.add_option("--silence", vo.silence_s,
                 "seconds without a sample before a side shows 'no data'")
      ->check(CLI::Range(0.05, 60.0));
  app.add_option(
      "--security-dir", security_dir,
      "DDS-Security credentials with a 'monitor' identity (deploy/security/make-pki.sh)");
  app.add_option("--nice", nice,
                 "niceness of the monitor (a viewer yields to the sides' non-real-time threads)")
      ->check(CLI::Range(0, 19));
  app.add_flag("-q,--quiet", quiet, "no start-up line");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  for (const auto* list : {&oo.peers, &oo.interfaces}) {
    for (const std::string& ip : *list) {
      if (!is_ipv4_address(ip)) {
        std::cerr << "teleop-monitor: " << (list == &oo.peers ? "--peer " : "--interface ") << ip
                  << ": expected an IPv4 address like 10.0.0.2\n";
        return 2;
      }
    }
  }
  if (!split_listen(listen, so.listen_host, so.listen_port)) {
    std::cerr << "teleop-monitor: --listen " << listen
              << ": expected IPV4:PORT like 127.0.0.1:8080 (port 0-65535)\n";
    return 2;
  }
  if (!security_dir.empty()) {
    oo.security.enabled = true;
    oo.security.dir = security_dir;
    oo.security.identity = "monitor";
    try {
      transport::check_security_files(oo.security, "monitor");
    } catch (const std::runtime_error& e) {
      std::cerr << "teleop-monitor: " << e.what() << "\n";
      return 2;
    }
  }

  // Its threads (DDS, network) all inherit it; failing to lower its own priority is harmless.
  if (nice > 0 && setpriority(PRIO_PROCESS, 0, nice) != 0 && !quiet) {
    std::perror("teleop-monitor: setpriority (running at normal priority)");
  }
  try {
    monitor::SessionView view(vo);
    transport::Observer* observer = nullptr;  // set below; the server reads it on its thread
    // The server first: it catches SIGINT and SIGTERM from here on.
    monitor::Server server(so, view, [&observer] {
      monitor::FrameExtras ex;
      if (observer) {
        ex.health = {observer->health(transport::Side::kMaster),
                     observer->health(transport::Side::kSlave)};
      }
      return ex;
    });
    transport::Observer dds(oo, view);
    observer = &dds;
    if (!quiet) {
      std::string peers;
      for (const std::string& p : oo.peers) peers += (peers.empty() ? "" : ",") + p;
      std::fprintf(
          stderr, "teleop-monitor: http://%s:%u/ (WebSocket /ws), DDS domain %d, peers %s\n",
          so.listen_host.c_str(), static_cast<unsigned>(server.port()), oo.domain, peers.c_str());
    }
    const int sig = server.run();
    if (!quiet)
      std::fprintf(stderr, "teleop-monitor: stopped (%s)\n",
                   sig == SIGINT    ? "SIGINT"
                   : sig == SIGTERM ? "SIGTERM"
                                    : "stop");
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "teleop-monitor: " << e.what() << "\n";
    return 1;
  }
}
