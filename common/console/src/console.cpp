// The operator's console (see console.hpp).
#include "teleop/console/console.hpp"

#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>

#include "teleop/core/csv.hpp"
#include "teleop/core/time.hpp"

namespace teleop::console {

void MasterFeed::on_state(transport::Side side, const transport::StateSample& s,
                          const std::array<std::uint8_t, 12>&) {
  if (side != transport::Side::kMaster) return;
  std::lock_guard<std::mutex> lock(mu_);
  v_.have_state = true;
  if (v_.dof == 0) v_.dof = static_cast<int>(std::min<std::uint32_t>(s.dof, transport::kMaxJoints));
  v_.q = s.q;
  v_.tau_ext = s.tau_ext;
  v_.flags = s.flags;
  v_.t_recv_ns = s.t_recv_ns;
  ++v_.samples;
}

void MasterFeed::on_session(const transport::SessionDigest& d) {
  if (d.side != "master") return;
  std::lock_guard<std::mutex> lock(mu_);
  v_.have_session = true;
  v_.dof = static_cast<int>(std::min<std::uint32_t>(d.dof, transport::kMaxJoints));
  if (d.start_unix_ns > 0) v_.start_unix_ns = d.start_unix_ns;
}

MasterView MasterFeed::snapshot() const {
  std::lock_guard<std::mutex> lock(mu_);
  return v_;
}

CsvScript CsvScript::load(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  const csv::Table t = csv::read(in, path);
  int dof = 0;
  while (dof < transport::kMaxJoints &&
         std::find(t.header.begin(), t.header.end(), "q_" + std::to_string(dof + 1)) !=
             t.header.end())
    ++dof;
  if (dof == 0) throw std::runtime_error(path + ": no column q_1 (the header: t,q_1,...,q_n)");
  for (const std::string& h : t.header) {
    if (h == "t" || h == "engaged" || h == "stop" || h == "present") continue;
    bool joint = false;
    for (int j = 1; j <= dof; ++j) joint = joint || h == "q_" + std::to_string(j);
    if (!joint)
      throw std::runtime_error(path + ": column '" + h + "': the columns are t, q_1 .. q_" +
                               std::to_string(dof) + " (without a gap), engaged, stop, present");
  }
  CsvScript s;
  s.dof_ = dof;
  const std::size_t ct = t.column("t");
  std::vector<std::size_t> cq;
  for (int j = 0; j < dof; ++j) cq.push_back(t.column("q_" + std::to_string(j + 1)));
  auto optional = [&](const char* name) -> long {
    for (std::size_t k = 0; k < t.header.size(); ++k)
      if (t.header[k] == name) return static_cast<long>(k);
    return -1;
  };
  const long ce = optional("engaged"), cs = optional("stop"), cp = optional("present");
  double prev = -INFINITY;
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    const std::vector<double>& row = t.rows[r];
    Row x{};
    x.t = row[ct];
    const std::string where = path + ": row " + std::to_string(r + 1) + " (after the header)";
    if (!std::isfinite(x.t) || x.t <= prev)
      throw std::runtime_error(where + ": t must be finite and increase");
    prev = x.t;
    for (int j = 0; j < dof; ++j) {
      x.q[static_cast<std::size_t>(j)] = row[cq[static_cast<std::size_t>(j)]];
      if (!std::isfinite(x.q[static_cast<std::size_t>(j)]) ||
          std::abs(x.q[static_cast<std::size_t>(j)]) > 1e3)
        throw std::runtime_error(where + ": q_" + std::to_string(j + 1) +
                                 " must be finite, |q| <= 1000 rad");
    }
    auto flag = [&](long c, bool dflt, const char* name) {
      if (c < 0) return dflt;
      const double v = row[static_cast<std::size_t>(c)];
      if (v != 0.0 && v != 1.0) throw std::runtime_error(where + ": " + name + " must be 0 or 1");
      return v == 1.0;
    };
    x.engaged = flag(ce, true, "engaged");
    x.stop = flag(cs, false, "stop");
    x.present = flag(cp, true, "present");
    s.rows_.push_back(x);
  }
  if (s.rows_.empty()) throw std::runtime_error(path + ": no rows");
  return s;
}

Input CsvScript::at(double t) const {
  Input in;
  if (!std::isfinite(t) || t < rows_.front().t || t > rows_.back().t) {
    in.present = false;
    return in;
  }
  const auto hi = std::upper_bound(rows_.begin(), rows_.end(), t,
                                   [](double v, const Row& r) { return v < r.t; });
  const Row& a = *(hi - 1);
  const Row& b = hi == rows_.end() ? a : *hi;
  const double f = b.t > a.t ? (t - a.t) / (b.t - a.t) : 0.0;
  for (int j = 0; j < dof_; ++j) {
    const auto k = static_cast<std::size_t>(j);
    in.q_ref[k] = a.q[k] + f * (b.q[k] - a.q[k]);
  }
  in.engaged = a.engaged;
  in.stop = a.stop;
  in.present = a.present;
  return in;
}

Input PadDriver::update(const gamepad::PadState& s, const MasterView& master, double dt) noexcept {
  if (!anchored_ && master.have_state) {
    in_.q_ref = master.q;
    anchored_ = true;
  }
  if (s.stop_pressed) {
    in_.stop = true;
    in_.engaged = false;
  }
  if (s.release_pressed) in_.stop = false;
  if (s.engage_pressed && !in_.stop) {
    in_.engaged = !in_.engaged;
    // From the master's pose: the master re-anchors at engage anyway, and the sticks then move
    // the reference from where the arm is.
    if (in_.engaged && master.have_state) in_.q_ref = master.q;
  }
  if (anchored_) gamepad::integrate(s, map_, dt, in_.q_ref.data(), master.dof);
  // A pad pulled out, or no master yet: nothing is sent, and the master's input goes stale. A
  // stop pressed as the pad went is still sent (with the last reference) until released.
  in_.present = anchored_ && master.dof > 0 && (s.connected || in_.stop);
  return in_;
}

double norm(const std::array<double, transport::kMaxJoints>& v, int dof) noexcept {
  double s = 0.0;
  for (int j = 0; j < dof && j < transport::kMaxJoints; ++j)
    s += v[static_cast<std::size_t>(j)] * v[static_cast<std::size_t>(j)];
  return std::sqrt(s);
}

LoopResult run(transport::ConsoleWriter& writer, const MasterFeed& feed, const Source& source,
               const LoopOptions& o, const std::atomic<bool>& stop, gamepad::Gamepad* pad,
               const std::function<bool()>& done) {
  LoopResult r;
  const std::int64_t period = std::llround(1e9 / o.rate_hz);
  const std::int64_t t0 = mono_ns();
  std::int64_t next = t0, next_status = t0;
  const double dt = 1.0 / o.rate_hz;
  while (!stop.load()) {
    next += period;
    const timespec ts = to_timespec(next);
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
    const MasterView mv = feed.snapshot();
    const double t_session = mv.start_unix_ns > 0
                                 ? 1e-9 * static_cast<double>(clock_ns(CLOCK_REALTIME) -
                                                              mv.start_unix_ns)
                                 : NAN;
    const Input in = source(t_session, mv, dt);
    ++r.ticks;
    if (in.present && mv.dof > 0) {
      const std::uint32_t flags = (in.engaged ? transport::kInputEngaged : 0u) |
                                  (in.stop ? transport::kInputStop : 0u);
      writer.publish(in.q_ref.data(), mv.dof, flags);
      ++r.published;
    }
    if (pad) {
      // The coupling torque the master applied, as a haptic device would render it.
      const double amp =
          mv.have_state ? gamepad::rumble_amplitude(norm(mv.tau_ext, mv.dof), o.rumble_full_scale_nm)
                        : 0.0;
      pad->rumble(amp, 100);
      r.last_rumble = amp;
      r.max_rumble = std::max(r.max_rumble, amp);
      if (amp > 0.0) ++r.rumbles;
    }
    const std::int64_t now = mono_ns();
    if (o.status && now >= next_status) {
      next_status = now + 500'000'000;
      char line[200];
      std::snprintf(line, sizeof line,
                    "t=%7.1f s  sent %llu  %s%s  |F_h| %.2f N m  master %s",
                    std::isfinite(t_session) ? t_session : 0.0,
                    static_cast<unsigned long long>(r.published),
                    !in.present ? "not sending" : in.engaged ? "engaged" : "disengaged",
                    in.stop ? "  STOP" : "", norm(mv.tau_ext, mv.dof),
                    !mv.have_state                                   ? "not seen yet"
                    : (mv.flags & transport::kFlagEmergencyStop) != 0 ? "STOPPED"
                    : (mv.flags & transport::kFlagEngaged) != 0      ? "coupled"
                    : (mv.flags & transport::kFlagInputStale) != 0   ? "input stale"
                                                                     : "not coupled");
      o.status(line);
    }
    if (done && done()) break;
    if (o.duration_s > 0 && 1e-9 * static_cast<double>(now - t0) >= o.duration_s) break;
  }
  if (pad) pad->rumble(0.0, 0);
  return r;
}

}  // namespace teleop::console
