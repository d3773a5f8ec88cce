// The monitor's session view and its JSON frame (see view.hpp, docs/monitor.md).
#include "teleop/monitor/view.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "teleop/core/json_writer.hpp"

namespace teleop::monitor {

namespace {

transport::ClockSyncOptions estimating() {
  transport::ClockSyncOptions o;
  o.mode = transport::ClockMode::kEstimate;
  return o;
}

std::string array(const std::array<double, transport::kMaxJoints>& v, std::uint32_t n) {
  std::string out = "[";
  for (std::uint32_t j = 0; j < n; ++j) out += (j ? "," : "") + json::number(v[j]);
  return out + "]";
}

// Text off the wire, as JSON: printable ASCII only.
std::string wire_text(const std::string& s) {
  std::string kept;
  for (char c : s) {
    if (c >= 0x20 && c < 0x7f) kept += c;
  }
  return json::quoted(kept);
}

}  // namespace

const char* mode_name(std::uint32_t flags) noexcept {
  if (flags & transport::kFlagShuttingDown) return "stopping";
  if (flags & transport::kFlagSafeHold) return "hold";
  if (flags & transport::kFlagResuming) return "resuming";
  return "plain";
}

SessionView::SessionView(const ViewOptions& options) : opt_(options), sync_(estimating()) {}

void SessionView::on_state(Side side, const transport::StateSample& s,
                           const std::array<std::uint8_t, 12>& writer) {
  std::lock_guard<std::mutex> lock(mu_);
  SideData& d = data(side);
  // The sides' own plausibility checks (finite, DOF, magnitude, time); no seq or writer checks:
  // a restarted side is a new writer, and the view shows whoever writes the topic.
  transport::SampleLimits limits;
  limits.dof = d.digest ? d.digest->dof : s.dof;
  if (limits.dof < 1 || limits.dof > transport::kMaxJoints ||
      transport::check_sample(s, limits, false, 0, 0) != transport::Reject::kNone) {
    ++rejected_;
    return;
  }
  ++d.received;
  d.have = true;
  d.s = s;
  d.writer = writer;
  if (keep_cap_ > 0) {
    auto& kept = kept_[side == Side::kMaster ? 0 : 1];
    if (kept.size() >= keep_cap_) {
      kept.pop_front();
      ++kept_dropped_;
    }
    kept.push_back(s);
  }
  // The clock offset as the master estimates it (docs/design.md#clocks-and-delays), from the
  // echoes only: the master's echo of slave sample X gives t3 = X's send time and t4; X's own
  // echo gives t1, t2.
  if (side == Side::kSlave) {
    if (s.echo_t_send_ns != 0 &&
        (slave_echoes_.empty() || s.t_send_ns > slave_echoes_.back().t_send_ns)) {
      slave_echoes_.push_back(Echo{s.t_send_ns, s.echo_t_send_ns, s.echo_t_recv_ns});
    }
    while (
        slave_echoes_.size() > 8192 ||
        (!slave_echoes_.empty() && s.t_send_ns - slave_echoes_.front().t_send_ns > 5'000'000'000)) {
      slave_echoes_.pop_front();
    }
  } else if (s.op_echo_t_send_ns != 0 && s.op_echo_t_send_ns != last_op_echo_ns_) {
    // The first master sample that used a new operator input: from that input's publication
    // (the console's CLOCK_REALTIME) to this state's arrival here (ours). The console is this
    // process under --drive, so one clock; for another console it includes the clocks' offset.
    const bool first = last_op_echo_ns_ == 0;
    last_op_echo_ns_ = s.op_echo_t_send_ns;
    // The first one seen may be an input taken up long before the monitor started.
    if (!first && s.t_recv_ns != 0) {
      op_latency_ms_.push_back(1e-6 * static_cast<double>(s.t_recv_ns - s.op_echo_t_send_ns));
      ++op_latency_n_;
      if (op_latency_ms_.size() > kLatencyKeep) op_latency_ms_.pop_front();
    }
  }
  if (side == Side::kMaster && s.echo_t_send_ns != 0 && s.echo_t_send_ns != last_master_echo_ns_) {
    last_master_echo_ns_ = s.echo_t_send_ns;
    const auto it = std::lower_bound(slave_echoes_.begin(), slave_echoes_.end(), s.echo_t_send_ns,
                                     [](const Echo& e, std::int64_t t) { return e.t_send_ns < t; });
    if (it != slave_echoes_.end() && it->t_send_ns == s.echo_t_send_ns) {
      sync_.on_sample(it->t1_ns, it->t2_ns, s.echo_t_send_ns, s.echo_t_recv_ns);
    }
  }
}

void SessionView::on_session(const transport::SessionDigest& d) {
  std::lock_guard<std::mutex> lock(mu_);
  if (d.side == "master") {
    master_.digest = d;
  } else if (d.side == "slave") {
    slave_.digest = d;
  } else {
    return;
  }
  if (const auto m = transport::clock_mode_from_string(d.clock_mode)) mode_ = *m;
}

void SessionView::keep_samples(std::size_t capacity) {
  std::lock_guard<std::mutex> lock(mu_);
  keep_cap_ = capacity;
  for (auto& k : kept_) {
    while (k.size() > keep_cap_) {
      k.pop_front();
      ++kept_dropped_;
    }
  }
}

void SessionView::take_samples(Taken& out) {
  std::lock_guard<std::mutex> lock(mu_);
  for (std::size_t k = 0; k < 2; ++k) {
    out.samples[k].clear();
    out.samples[k].insert(out.samples[k].end(), kept_[k].begin(), kept_[k].end());
    kept_[k].clear();
  }
  out.digest = {master_.digest, slave_.digest};
  out.dropped = kept_dropped_;
}

std::uint32_t SessionView::drive_dof() const {
  std::lock_guard<std::mutex> lock(mu_);
  if (master_.digest && master_.digest->dof >= 1 && master_.digest->dof <= transport::kMaxJoints)
    return master_.digest->dof;
  return master_.have ? master_.s.dof : 0;
}

std::string drive_json(const DriveStatus& d, bool driving) {
  json::Object o;
  o.boolean("enabled", d.enabled)
      .boolean("driving", driving)
      .boolean("others", d.driver && !driving)
      .str("message", !d.enabled ? "drive is off (teleop-monitor --drive enables it)"
                      : driving  ? "this page is driving"
                      : d.driver ? "another page is driving"
                                 : "nobody is driving")
      .uinteger("published", d.published)
      .uinteger("accepted", d.accepted)
      .uinteger("ignored", d.ignored)
      .uinteger("invalid", d.invalid)
      .uinteger("refused", d.refused)
      .uinteger("foreign_origin", d.foreign_origin);
  return o.text();
}

std::uint64_t SessionView::rejected() const {
  std::lock_guard<std::mutex> lock(mu_);
  return rejected_;
}

// One frame's facts, fixed at its start (under the view's lock), and its parts in frame order.
struct SessionView::FrameBuilder {
  FrameBuilder(SessionView& view, std::int64_t now_mono_ns)
      : v(view),
        now_ns(now_mono_ns),
        first(v.ticks_.front()),
        last(v.ticks_.back()),
        span_s(1e-9 * static_cast<double>(last.mono_ns - first.mono_ns)),
        digest(v.master_.digest ? &*v.master_.digest
                                : (v.slave_.digest ? &*v.slave_.digest : nullptr)),
        period_ns(digest && digest->period_ns > 0 ? static_cast<std::int64_t>(digest->period_ns)
                                                  : v.opt_.default_period_ns) {}

  bool alive(const SideData& d) const {
    return d.have && 1e-9 * static_cast<double>(now_ns - d.s.t_recv_mono_ns) <= v.opt_.silence_s;
  }
  double t_of(const SideData& d) const {
    return 1e-9 * static_cast<double>(d.s.seq) * static_cast<double>(period_ns);
  }

  // t_s: the newer side's step time, null before any sample.
  void add_time(json::Object& f) const {
    if (v.master_.have || v.slave_.have) {
      f.num("t_s",
            std::max(v.master_.have ? t_of(v.master_) : 0.0, v.slave_.have ? t_of(v.slave_) : 0.0));
    } else {
      f.raw("t_s", "null");
    }
  }

  // What the sides' session digests say, null before the first.
  void add_session(json::Object& f) const {
    if (!digest) {
      f.raw("session", "null");
      return;
    }
    json::Object sess;
    std::string sides = "[";
    if (v.master_.digest) sides += "\"master\"";
    if (v.slave_.digest) sides += std::string(v.master_.digest ? "," : "") + "\"slave\"";
    sess.raw("scenario", wire_text(digest->scenario_name))
        .raw("controller", wire_text(digest->controller))
        .raw("clock_mode", wire_text(digest->clock_mode.empty() ? "unknown" : digest->clock_mode))
        .uinteger("dof", digest->dof)
        .num("period_ms", 1e-6 * static_cast<double>(period_ns))
        .raw("version", wire_text(digest->software_version))
        .raw("sides", sides + "]");
    f.object("session", sess);
  }

  // Side k (0 master, 1 slave): its newest sample, its rate over the window, its writers.
  void add_side(json::Object& f, int k, const FrameExtras& extras) const {
    const SideData& d = k == 0 ? v.master_ : v.slave_;
    json::Object o;
    o.boolean("data", alive(d));
    // The side's own plant, from its digest, so that the page draws the arm that runs.
    if (d.digest && d.digest->dof >= 1 && d.digest->dof <= transport::kMaxJoints &&
        d.digest->link_length_m[0] > 0) {
      std::array<double, transport::kMaxJoints> len{};
      std::copy(d.digest->link_length_m.begin(), d.digest->link_length_m.end(), len.begin());
      o.raw("link_length_m", array(len, d.digest->dof));
    } else {
      o.raw("link_length_m", "null");
    }
    if (d.have) {
      o.uinteger("seq", d.s.seq)
          .num("t_s", t_of(d))
          .str("mode", mode_name(d.s.flags))
          .uinteger("dof", d.s.dof)
          .raw("q", array(d.s.q, d.s.dof))
          .raw("dq", array(d.s.dq, d.s.dof))
          .raw("tau", array(d.s.tau, d.s.dof))
          .raw("tau_ext", array(d.s.tau_ext, d.s.dof))
          .num("age_ms", 1e-6 * static_cast<double>(now_ns - d.s.t_recv_mono_ns));
    } else {
      for (const char* key : {"seq", "t_s", "mode", "q", "dq", "tau", "tau_ext", "age_ms"})
        o.raw(key, "null");
    }
    o.num("rate_hz",
          span_s > 0 ? static_cast<double>(last.received[k] - first.received[k]) / span_s : NAN)
        .integer("writers", extras.health[k].writers)
        .uinteger("liveliness_lost", extras.health[k].liveliness_lost);
    f.object(k == 0 ? "master" : "slave", o);
  }

  // |e| here: q_m - q_s of the newest samples (both on the session clock), not the controllers'
  // errors against delayed data.
  void add_error(json::Object& f) const {
    const SideData& m = v.master_;
    const SideData& s = v.slave_;
    if (m.have && s.have && m.s.dof == s.s.dof) {
      std::array<double, transport::kMaxJoints> e{};
      for (std::uint32_t j = 0; j < m.s.dof; ++j) e[j] = m.s.q[j] - s.s.q[j];
      f.raw("e_rad", array(e, m.s.dof));
    } else {
      f.raw("e_rad", "null");
    }
  }

  // Delays from the sides' echo fields: the slave's echo is the forward one (master -> slave),
  // the master's the backward one; theta (slave clock - master clock) applies in estimate mode.
  void add_delays(json::Object& f, const transport::ClockSyncEstimate& est) const {
    const std::int64_t theta =
        v.mode_ == transport::ClockMode::kEstimate && est.valid ? est.measured_offset_ns : 0;
    // Both sides must be heard: a silent sender's last sample would keep its delay on show.
    const auto delay_ms = [&](const SideData& receiver, std::int64_t sign) {
      if (!alive(v.master_) || !alive(v.slave_) || receiver.s.echo_t_send_ns == 0 ||
          receiver.s.echo_t_recv_ns == 0) {
        return static_cast<double>(NAN);
      }
      return 1e-6 * static_cast<double>(receiver.s.echo_t_recv_ns - receiver.s.echo_t_send_ns -
                                        sign * theta);
    };
    f.num("delay_est_fwd_ms", delay_ms(v.slave_, 1))
        .num("delay_est_bwd_ms", delay_ms(v.master_, -1));
  }

  // Per direction over the window, of the sender's steps (its samples sent): the shares its
  // receiver's link dropped (lost: never arrived; the report's loss_fwd / loss_bwd) and that
  // arrived but were not used (superseded: older than one already delivered, or refused), from
  // the receiver's own counts in its samples. Unknown while the receiver is silent, was restarted
  // within the window (its counts began again) or its counts do not move (none sent: all zero).
  void add_directions(json::Object& f) const {
    for (int k = 0; k < 2; ++k) {
      const int sender = k, receiver = 1 - k;
      const auto delta = [](std::uint64_t a, std::uint64_t b) {
        return static_cast<double>(b) - static_cast<double>(a);
      };
      const double sent = delta(first.seq[sender], last.seq[sender]);
      const double lost = delta(first.in_dropped[receiver], last.in_dropped[receiver]);
      const double accepted = delta(first.in_accepted[receiver], last.in_accepted[receiver]);
      const bool known = span_s > 0 && sent > 0 && lost >= 0 && accepted >= 0 &&
                         lost + accepted > 0 && alive(receiver == 0 ? v.master_ : v.slave_);
      json::Object dir;
      dir.num("rate_hz", known ? accepted / span_s : NAN)
          .num("loss", known ? std::min(1.0, lost / sent) : NAN)
          .num("superseded", known ? std::clamp(1.0 - (lost + accepted) / sent, 0.0, 1.0) : NAN)
          .num("sent_hz", span_s > 0 && sent > 0 ? sent / span_s : NAN);
      f.object(k == 0 ? "fwd" : "bwd", dir);
    }
  }

  // The clock offset only where the sides estimate it (estimate mode): with the clocks assumed
  // synchronized nobody applies one, and the echoes' "offset" is then half the difference of the
  // two directions' delays (the link's asymmetry), not a clock fault.
  void add_clock(json::Object& f, const transport::ClockSyncEstimate& est) const {
    const bool estimated = v.mode_ == transport::ClockMode::kEstimate && est.valid;
    json::Object clock;
    clock.str("mode", transport::to_string(v.mode_))
        .boolean("valid", est.valid)
        .num("offset_ms", estimated ? 1e-6 * static_cast<double>(est.measured_offset_ns) : NAN)
        .num("bound_ms", estimated ? 1e-6 * static_cast<double>(est.asymmetry_bound_ns) : NAN);
    f.object("clock", clock);
  }

  // The operator's state at the master, from its newest sample's flags, and the input -> master
  // latency; nulls before any master sample.
  void add_operator(json::Object& f) const {
    const SideData& m = v.master_;
    json::Object op;
    if (m.have) {
      const std::uint32_t fl = m.s.flags;
      const bool stopped = fl & transport::kFlagEmergencyStop;
      const bool stale = fl & transport::kFlagInputStale;
      const bool engaged = fl & transport::kFlagEngaged;
      // One word, the most pressing first: a latched stop outranks stale input.
      op.boolean("engaged", engaged)
          .boolean("stopped", stopped)
          .boolean("stale", stale)
          .str("state", stopped   ? "STOPPED"
                        : stale   ? "input stale"
                        : engaged ? "engaged"
                                  : "disengaged");
    } else {
      for (const char* key : {"engaged", "stopped", "stale", "state"}) op.raw(key, "null");
    }
    if (!v.op_latency_ms_.empty()) {
      std::vector<double> sorted(v.op_latency_ms_.begin(), v.op_latency_ms_.end());
      std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
      op.num("latency_ms", v.op_latency_ms_.back())
          .num("latency_p50_ms", sorted[sorted.size() / 2]);
    } else {
      op.raw("latency_ms", "null").raw("latency_p50_ms", "null");
    }
    op.uinteger("latency_n", v.op_latency_n_);
    f.object("operator", op);
  }

  SessionView& v;
  const std::int64_t now_ns;
  const Tick& first;
  const Tick& last;
  const double span_s;
  const transport::SessionDigest* digest;
  const std::int64_t period_ns;
};

void SessionView::advance_window(std::int64_t now_mono_ns) {
  ticks_.push_back(Tick{now_mono_ns,
                        {master_.received, slave_.received},
                        {master_.s.seq, slave_.s.seq},
                        {master_.s.in_dropped, slave_.s.in_dropped},
                        {master_.s.in_accepted, slave_.s.in_accepted}});
  const auto window_ns = static_cast<std::int64_t>(opt_.rate_window_s * 1e9);
  while (ticks_.size() > 2 && now_mono_ns - ticks_[1].mono_ns >= window_ns) ticks_.pop_front();
}

std::string SessionView::frame(std::int64_t now_mono_ns, std::int64_t now_unix_ns,
                               const FrameExtras& extras) {
  std::lock_guard<std::mutex> lock(mu_);
  ++frames_;
  advance_window(now_mono_ns);
  const FrameBuilder b(*this, now_mono_ns);
  json::Object f;
  f.str("type", "frame").uinteger("n", frames_).integer("unix_ms", now_unix_ns / 1'000'000);
  b.add_time(f);
  b.add_session(f);
  f.num("settle_tol_rad", opt_.settle_tol_rad);
  for (int k = 0; k < 2; ++k) b.add_side(f, k, extras);
  b.add_error(f);
  const transport::ClockSyncEstimate est = sync_.estimate();
  b.add_delays(f, est);
  b.add_directions(f);
  b.add_clock(f, est);
  json::Object mon;
  mon.integer("clients", extras.clients)
      .uinteger("dropped", extras.dropped)
      .uinteger("rejected", rejected_)
      .integer("foxglove_clients", extras.foxglove_clients)
      .uinteger("foxglove_dropped", extras.foxglove_dropped);
  f.object("monitor", mon);
  b.add_operator(f);
  // Last, so that the server can make the driving page's copy by replacing it (drive_json()).
  f.raw("drive", drive_json(extras.drive, false));
  return f.text();
}

}  // namespace teleop::monitor
