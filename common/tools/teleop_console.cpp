// teleop-console: the operator's console (docs/design.md#the-operator). A game controller (SDL2)
// or a scripted CSV reference becomes the operator's input, published to the master on topic
// teleop_operator at 100 Hz over a participant of its own (not through the link's shim); the
// master's state comes back for the status line and the pad's rumble.
#include <chrono>
#include <csignal>
#include <thread>
#include <optional>
#include <string>

#include "teleop/cli/cli.hpp"
#include "teleop/console/console.hpp"
#include "teleop/core/log.hpp"
#include "teleop/core/time.hpp"
#include "teleop/transport/observer.hpp"

namespace {

using namespace teleop;

constexpr const char* kProg = "teleop-console";
std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop.store(true); }

struct Args {
  int domain = 0;
  std::vector<std::string> masters{"127.0.0.1"}, interfaces;
  std::string csv, security_dir;
  std::optional<int> pad;
  bool use_pad = false, quiet = false;
  console::LoopOptions loop;
  gamepad::Mapping mapping;
};

int serve(Args& a) {
  // A script is read whole before any DDS traffic: a bad one is a usage error (exit 2).
  std::optional<console::CsvScript> script;
  if (!a.csv.empty()) {
    try {
      script = console::CsvScript::load(a.csv);
    } catch (const std::runtime_error& e) {
      log::error(kProg, "%s", e.what());
      return 2;
    }
  }
  transport::SecurityOptions sec;
  if (!a.security_dir.empty()) {
    sec.enabled = true;
    sec.dir = a.security_dir;
    sec.identity = "operator";
    transport::check_security_files(sec, "operator");
  }
  console::MasterFeed feed;
  transport::ObserverOptions oo;
  oo.domain = a.domain;
  oo.peers = a.masters;
  oo.interfaces = a.interfaces;
  oo.security = sec;
  transport::Observer observer(oo, feed);
  transport::ConsoleOptions co;
  co.domain = a.domain;
  co.peers = a.masters;
  co.interfaces = a.interfaces;
  co.security = sec;
  transport::ConsoleWriter writer(co);

  std::unique_ptr<gamepad::Gamepad> pad;
  console::Source source;
  console::PadDriver driver(a.mapping);
  if (a.use_pad) {
    pad = std::make_unique<gamepad::Gamepad>(a.pad.value_or(-1));
    gamepad::Gamepad* p = pad.get();
    const double dz = a.mapping.deadzone;
    source = [p, dz, &driver](double, const console::MasterView& mv, double dt) {
      return driver.update(p->poll(dz), mv, dt);
    };
    if (!a.quiet)
      log::info(kProg, "game controller: %s (A engages, B stops, Back releases the stop)",
                pad->name().empty() ? "none yet (plug one in)" : pad->name().c_str());
  }
  if (!a.quiet)
    log::info(kProg, "publishing on teleop_operator to %s, DDS domain %d%s", a.masters[0].c_str(),
              a.domain, sec.enabled ? ", identity operator" : "");
  std::function<bool()> done;
  if (!a.csv.empty()) {
    // The script's joints must be the master's: wait for its session (or its state) first.
    if (!a.quiet) log::info(kProg, "waiting for the master");
    console::MasterView mv;
    while (!g_stop.load() && (mv = feed.snapshot()).dof == 0)
      std::this_thread::sleep_for(std::chrono::milliseconds(20));  // polling the DDS listener's view
    if (g_stop.load()) return 130;
    if (mv.dof != script->dof()) {
      log::error(kProg, "%s has %d joints (q_1..q_%d); the master has %d", a.csv.c_str(),
                 script->dof(), script->dof(), mv.dof);
      return 2;
    }
    const console::CsvScript* s = &*script;
    source = [s](double t, const console::MasterView&, double) { return s->at(t); };
    done = [s, &feed] {
      const console::MasterView v = feed.snapshot();
      return v.start_unix_ns > 0 &&
             1e-9 * static_cast<double>(clock_ns(CLOCK_REALTIME) - v.start_unix_ns) > s->end_s();
    };
    if (!a.quiet)
      log::info(kProg, "script %s: t = %.2f .. %.2f s of the session", a.csv.c_str(),
                script->start_s(), script->end_s());
  }
  if (!a.quiet) a.loop.status = [](const std::string& line) { log::plain("%s", line.c_str()); };
  const console::LoopResult r = console::run(writer, feed, source, a.loop, g_stop, pad.get(), done);
  if (!a.quiet)
    log::info(kProg, "%s: published %llu inputs", g_stop.load() ? "interrupted" : "done",
              static_cast<unsigned long long>(r.published));
  return g_stop.load() ? 130 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "teleop-console: the operator's console. Publishes the operator's joint reference, clutch\n"
      "and emergency stop to teleop-master (a scenario with operator.console) on DDS topic\n"
      "teleop_operator at --rate Hz, from a game controller (--pad: the sticks move the joints,\n"
      "A engages, B stops, Back releases the stop; it rumbles with the coupling torque) or a\n"
      "scripted reference (--csv FILE: columns t,q_1..q_n[,engaged][,stop][,present], t in the\n"
      "session's time). The browser alternative is teleop-monitor --drive."};
  Args a;
  cli::add_domain_option(app, a.domain, "DDS domain id of the pair");
  app.add_option("--master", a.masters, "the master's IPv4 address (repeatable; default 127.0.0.1)");
  cli::add_interface_option(app, a.interfaces);
  auto* pad = app.add_option("--pad", a.pad, "drive with a game controller (SDL2; INDEX: which one)")
                  ->expected(0, 1);
  app.add_option("--csv", a.csv, "drive with a scripted reference (CSV, see above)")
      ->excludes(pad);
  app.add_option("--rate", a.loop.rate_hz, "inputs per second")->check(CLI::Range(100.0, 1000.0));
  app.add_option("--duration", a.loop.duration_s, "stop after this many seconds (0: never)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--speed", a.mapping.speed_rad_s, "pad: joint speed at full stick [rad/s]")
      ->check(CLI::Range(0.01, 10.0));
  app.add_option("--rumble-full-scale", a.loop.rumble_full_scale_nm,
                 "pad: |F_h| that rumbles at full amplitude [N m]")
      ->check(CLI::PositiveNumber);
  app.add_option("--security-dir", a.security_dir,
                 "DDS-Security credentials with an 'operator' identity (deploy/security/make-pki.sh)");
  app.add_flag("-q,--quiet", a.quiet, "no status line");
  if (const std::optional<int> code = cli::parse(app, argc, argv)) return *code;
  a.use_pad = pad->count() > 0;
  if (!a.use_pad && a.csv.empty()) {
    log::error(kProg, "give --pad or --csv FILE (see --help)");
    return 2;
  }
  if (!cli::check_ipv4_list(kProg, "--master", a.masters) ||
      !cli::check_ipv4_list(kProg, "--interface", a.interfaces))
    return 2;
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  return cli::run(kProg, [&] { return serve(a); }, cli::ConfigErrors::kFailure);
}
