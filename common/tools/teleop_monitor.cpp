// teleop-monitor: watch a running session live in a browser, or in Foxglove / Lichtblick. A third,
// read-only DDS participant (it subscribes to both state topics and the session topic, never
// writes) and a small HTTP / WebSocket server: GET / is the page, /ws streams one JSON frame per
// display tick, /frame.json is the newest frame, and a WebSocket offering the subprotocol
// foxglove.websocket.v1 (on any path) gets the recording's channels in the Foxglove protocol
// (docs/monitor.md). With --drive it is also the operator's console: the page's drive panel
// sends a joint reference over /ws, and a console writer publishes it to the master at 100 Hz
// (docs/monitor.md "Driving the master"); without it the monitor never writes.
#include <sys/resource.h>
#include <time.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "teleop/cli/cli.hpp"
#include "teleop/core/log.hpp"
#include "teleop/core/time.hpp"
#include "teleop/core/validation.hpp"
#include "teleop/monitor/channel_feed.hpp"
#include "teleop/monitor/server.hpp"
#include "teleop/monitor/view.hpp"
#include "teleop/transport/console.hpp"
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
  bool quiet = false, no_foxglove = false, drive = false;
  std::string drive_security_dir;
  transport::ConsoleOptions co;  // --drive: the console writer's participant
  int nice = 10;
};

// The rate the page's input goes to the master at, and how old the driving page's last message
// may be for it to still go: the page sends every 20 ms, so 150 ms is several lost messages; past
// it nothing is published and the master's input goes stale (kFlagInputStale) by itself.
constexpr double kDriveRateHz = 100.0;
constexpr std::int64_t kDriveFreshNs = 150'000'000;

// --drive: takes the driving page's input on the network thread and publishes the newest one at
// kDriveRateHz on a thread of its own, so that a slow DDS write never holds up the page's server
// and a page that stops sending stops the input within kDriveFreshNs.
class DrivePublisher final : public monitor::DriveSink {
 public:
  explicit DrivePublisher(const transport::ConsoleOptions& o)
      : writer_(o), thread_([this] { run(); }) {}
  ~DrivePublisher() override {
    {
      std::lock_guard<std::mutex> lock(mu_);
      quit_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }

  void on_input(const monitor::DriveInput& in) override {
    std::lock_guard<std::mutex> lock(mu_);
    in_ = in;
    have_ = true;
  }
  void on_release() override {
    std::lock_guard<std::mutex> lock(mu_);
    have_ = false;
  }
  std::uint64_t published() const override { return writer_.published(); }
  int matched() const noexcept { return writer_.matched(); }

 private:
  void run() {
    const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(1.0 / kDriveRateHz));
    auto next = std::chrono::steady_clock::now();
    std::unique_lock<std::mutex> lock(mu_);
    while (!quit_) {
      next += period;
      const auto now = std::chrono::steady_clock::now();
      if (next < now) next = now;  // after a stall: no burst of old input
      if (cv_.wait_until(lock, next, [this] { return quit_; })) break;
      // in_.t_mono_ns is the server's CLOCK_MONOTONIC, as is clock_ns here.
      if (!have_ || clock_ns(CLOCK_MONOTONIC) - in_.t_mono_ns > kDriveFreshNs) continue;
      const monitor::DriveInput in = in_;
      lock.unlock();
      std::uint32_t flags = 0;
      if (in.engaged) flags |= transport::kInputEngaged;
      if (in.stop) flags |= transport::kInputStop;
      writer_.publish(in.q_ref.data(), static_cast<int>(in.dof), flags);
      lock.lock();
    }
  }

  transport::ConsoleWriter writer_;
  std::mutex mu_;
  std::condition_variable cv_;
  monitor::DriveInput in_;
  bool have_ = false, quit_ = false;
  std::thread thread_;  // last: it starts once the rest is made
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
  app.add_flag("--drive", a.drive,
               "let the page drive the master: its drive panel (drag the arm, sliders, a gamepad; "
               "engage, emergency stop) sends a joint reference that a console writer publishes "
               "on teleop_operator at 100 Hz while the page keeps sending (off: read-only)");
  app.add_option("--drive-security-dir", a.drive_security_dir,
                 "with --drive and --security-dir: the 'operator' identity's credentials "
                 "(default: the directory 'operator' beside --security-dir's)");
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
  if (!a.drive_security_dir.empty() && (!a.drive || a.security_dir.empty())) {
    log::error(kProg, "--drive-security-dir needs --drive and --security-dir");
    return false;
  }
  if (a.drive) {
    a.co.domain = a.oo.domain;
    a.co.peers = a.oo.peers;
    a.co.interfaces = a.oo.interfaces;
    if (!a.security_dir.empty()) {
      // The console writes teleop_operator, which the monitor's grant does not allow: the
      // operator's own identity, from its own bundle (hosts/operator beside hosts/monitor).
      std::string dir = a.drive_security_dir;
      if (dir.empty()) {
        std::string given = a.security_dir;
        while (given.size() > 1 && given.back() == '/') given.pop_back();
        dir = (std::filesystem::path(given).parent_path() / "operator").string();
      }
      a.co.security.enabled = true;
      a.co.security.dir = dir;
      a.co.security.identity = "operator";
      try {
        transport::check_security_files(a.co.security, "operator");
      } catch (const std::runtime_error& e) {
        log::error(kProg, "--drive: %s", e.what());
        return false;
      }
    }
  }
  return true;
}

// The page and the DDS participant until SIGINT or SIGTERM.
int serve(const Args& a) {
  monitor::SessionView view(a.vo);
  std::unique_ptr<monitor::ChannelFeed> feed;  // before the server, which uses it
  if (!a.no_foxglove) feed = std::make_unique<monitor::ChannelFeed>(view);
  std::unique_ptr<DrivePublisher> drive;  // before the server, which hands it the page's input
  if (a.drive) drive = std::make_unique<DrivePublisher>(a.co);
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
      feed.get(), drive.get());
  transport::Observer dds(a.oo, view);
  observer = &dds;
  if (!a.quiet) {
    std::string peers;
    for (const std::string& p : a.oo.peers) peers += (peers.empty() ? "" : ",") + p;
    log::info(
        kProg, "http://%s:%u/ (WebSocket /ws%s), DDS domain %d, peers %s%s",
        a.so.listen_host.c_str(), static_cast<unsigned>(server.port()),
        feed ? "; Foxglove WebSocket on the same port" : "", a.oo.domain, peers.c_str(),
        drive ? "; drive panel on: the page's input goes to the master (teleop_operator)" : "");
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
      "teleop-monitor: a DDS participant on a running teleop session (read-only unless --drive)\n"
      "that serves a live page (GET /) and a WebSocket stream of JSON frames (/ws; newest frame:\n"
      "/frame.json), and the recording's channels to Foxglove or Lichtblick (Foxglove WebSocket,\n"
      "same port).\n"
      "Without --drive it only subscribes and cannot affect the pair. With --drive the page's\n"
      "drive panel is the operator's console: its joint reference, engage and emergency stop\n"
      "go to the master on teleop_operator at 100 Hz while the page keeps sending (a page that\n"
      "goes away is a hand that lets go). Start it before or after the pair."};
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
