// What teleop-monitor publishes to Foxglove-protocol clients: the recording's channels, with its
// schemas (common/channels), filled from what the monitor receives off DDS. Per side:
//   /<side>/state   teleop.channels.JointState  every sample the monitor received (about 1 kHz)
//   /<side>/tf      foxglove.FrameTransforms    the arm's frames from the newest sample's q and
//                                               the link lengths of the side's digest, once per
//                                               display tick (none before a digest with them)
//   /<side>/safety  teleop.channels.SafetyEvent on each change of the safety mode the flags say;
//                                               latched: a new subscriber gets the last one first
// Each message's time (its log time, and the frames' stamps) is the step's session time,
// seq x h, as in the recording; so values at one time are the recording's at that time.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "teleop/monitor/server.hpp"
#include "teleop/monitor/view.hpp"

namespace teleop::monitor {

class ChannelFeed final : public FoxgloveFeed {
 public:
  /// Makes `view` keep its samples for the feed (up to `keep` per side between two display
  /// ticks). `view` must outlive the feed.
  explicit ChannelFeed(SessionView& view, std::size_t keep = 4096);

  const std::vector<foxglove::Channel>& channels() const override { return channels_; }
  std::map<std::string, std::string> metadata() const override;
  /// Messages of the channels in `wanted` only; the safety mode is followed always (latched).
  void poll(std::vector<foxglove::Message>& out, const std::set<std::uint32_t>& wanted) override;
  std::vector<foxglove::Message> latched(std::uint32_t channel_id) const override;

  /// The channel ids of a side's streams.
  static constexpr std::uint32_t kStateId[2] = {1, 4}, kTfId[2] = {2, 5}, kSafetyId[2] = {3, 6};

 private:
  SessionView& view_;
  std::vector<foxglove::Channel> channels_;
  SessionView::Taken taken_;
  std::array<std::int64_t, 2> last_mode_{-1, -1};  ///< -1: none yet
  std::array<std::uint64_t, 2> last_tf_seq_{~0ull, ~0ull};
  std::array<foxglove::Message, 2> last_safety_{};  ///< per side, payload null before any
};

}  // namespace teleop::monitor
