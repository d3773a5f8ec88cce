// The monitor's Foxglove channels (see channel_feed.hpp).
#include "teleop/monitor/channel_feed.hpp"

#include <memory>

#include "foxglove/FrameTransforms.pb.h"
#include "teleop/channels/channels.hpp"
#include "teleop/channels/channels.pb.h"

namespace teleop::monitor {

namespace {

constexpr std::array<Side, 2> kBoth{Side::kMaster, Side::kSlave};

foxglove::Channel channel(std::uint32_t id, Side side, channels::Stream stream,
                          const google::protobuf::Descriptor* d) {
  foxglove::Channel c;
  c.id = id;
  c.topic = channels::topic(side, stream);
  c.encoding = channels::kEncoding;
  c.schema_name = d->full_name();
  c.schema = channels::descriptor_set(d);
  c.schema_encoding = channels::kEncoding;
  return c;
}

// The recording's mode numbers: 0 normal, 1 safe hold, 2 resuming (a stopping side: normal).
std::uint32_t mode_of(std::uint32_t flags) {
  if (flags & transport::kFlagSafeHold) return 1;
  if (flags & transport::kFlagResuming) return 2;
  return 0;
}
const char* mode_text(std::uint32_t mode) {
  return mode == 1 ? "safe_hold" : mode == 2 ? "resuming" : "normal";
}

// Text off the wire, for JSON text frames (which must be UTF-8): printable ASCII only.
std::string printable(const std::string& s) {
  std::string kept;
  for (char c : s) {
    if (c >= 0x20 && c < 0x7f) kept += c;
  }
  return kept;
}

std::shared_ptr<const std::string> serialized(const google::protobuf::Message& m) {
  return std::make_shared<const std::string>(m.SerializeAsString());
}

}  // namespace

ChannelFeed::ChannelFeed(SessionView& view, std::size_t keep) : view_(view) {
  for (std::size_t k = 0; k < 2; ++k) {
    const Side s = kBoth[k];
    channels_.push_back(channel(kStateId[k], s, channels::Stream::kState,
                                teleop::channels::JointState::descriptor()));
    channels_.push_back(
        channel(kTfId[k], s, channels::Stream::kTf, ::foxglove::FrameTransforms::descriptor()));
    channels_.push_back(channel(kSafetyId[k], s, channels::Stream::kSafety,
                                teleop::channels::SafetyEvent::descriptor()));
  }
  view_.keep_samples(keep);
}

std::map<std::string, std::string> ChannelFeed::metadata() const {
  std::map<std::string, std::string> m{{"source", "teleop-monitor, live from DDS"}};
  // The digests as of the last display tick.
  const auto& d = taken_.digest[0] ? taken_.digest[0] : taken_.digest[1];
  if (d) {
    m["scenario"] = printable(d->scenario_name);
    m["controller"] = printable(d->controller);
    m["dof"] = std::to_string(d->dof);
    m["version"] = printable(d->software_version);
  }
  return m;
}

std::vector<foxglove::Message> ChannelFeed::latched(std::uint32_t channel_id) const {
  for (std::size_t k = 0; k < 2; ++k) {
    if (channel_id == kSafetyId[k] && last_safety_[k].payload) return {last_safety_[k]};
  }
  return {};
}

void ChannelFeed::poll(std::vector<foxglove::Message>& out, const std::set<std::uint32_t>& wanted) {
  view_.take_samples(taken_);
  teleop::channels::JointState st;
  for (std::size_t k = 0; k < 2; ++k) {
    const Side side = kBoth[k];
    const auto& d = taken_.digest[k];
    const std::uint64_t period_ns = d && d->period_ns > 0 ? d->period_ns : 1'000'000;
    const auto stamp = [&](const transport::StateSample& s) { return s.seq * period_ns; };
    const bool want_state = wanted.count(kStateId[k]) != 0;
    for (const transport::StateSample& s : taken_.samples[k]) {
      const std::uint32_t dof = std::min<std::uint32_t>(s.dof, transport::kMaxJoints);
      const std::uint32_t mode = mode_of(s.flags);
      if (static_cast<std::int64_t>(mode) != last_mode_[k]) {
        teleop::channels::SafetyEvent ev;
        ev.set_t(1e-9 * static_cast<double>(stamp(s)));
        ev.set_side(to_string(side));
        ev.set_mode(mode);
        ev.set_mode_name(mode_text(mode));
        ev.set_previous_mode(last_mode_[k] < 0 ? 0u : static_cast<std::uint32_t>(last_mode_[k]));
        ev.set_reason(last_mode_[k] < 0 ? "first sample the monitor received"
                                        : "the side's flags changed");
        last_safety_[k] = foxglove::Message{kSafetyId[k], stamp(s), serialized(ev)};
        if (wanted.count(kSafetyId[k])) out.push_back(last_safety_[k]);
        last_mode_[k] = mode;
      }
      if (!want_state) continue;
      st.Clear();
      st.set_side(to_string(side));
      st.set_seq(s.seq);
      st.set_t_send(1e-9 * static_cast<double>(stamp(s)));
      st.set_t_send_ns(s.t_send_ns);
      st.set_flags(s.flags);
      st.set_dof(dof);
      for (std::uint32_t j = 0; j < dof; ++j) {
        st.add_q(s.q[j]);
        st.add_dq(s.dq[j]);
        st.add_ddq(s.ddq[j]);
        st.add_tau(s.tau[j]);
        st.add_wave(s.wave[j]);
        st.add_energy(s.energy[j]);
      }
      st.set_in_dropped(s.in_dropped);
      st.set_in_accepted(s.in_accepted);
      out.push_back(foxglove::Message{kStateId[k], stamp(s), serialized(st)});
    }
    // The frames of the newest sample, once per tick, when the digest gives the links.
    if (taken_.samples[k].empty() || !d || !wanted.count(kTfId[k])) continue;
    const transport::StateSample& s = taken_.samples[k].back();
    if (s.dof < 1 || s.dof > transport::kMaxJoints || d->dof != s.dof || d->link_length_m[0] <= 0 ||
        s.seq == last_tf_seq_[k]) {
      continue;
    }
    ::foxglove::FrameTransforms tf;
    channels::arm_transforms(side, static_cast<int>(s.dof), s.q.data(), d->link_length_m.data(),
                             stamp(s), &tf);
    out.push_back(foxglove::Message{kTfId[k], stamp(s), serialized(tf)});
    last_tf_seq_[k] = s.seq;
  }
}

}  // namespace teleop::monitor
