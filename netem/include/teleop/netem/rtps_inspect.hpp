// Just enough RTPS parsing to tell user data from discovery and to name the sample a datagram
// carries (the writer's entity id and sequence number of its first user DATA submessage).
#pragma once

#include <cstddef>
#include <cstdint>

namespace teleop::netem {

struct RtpsInfo {
  bool rtps = false;                ///< starts with the "RTPS" header
  bool user_data = false;           ///< holds a DATA or DATA_FRAG from a user-defined writer
  bool secure = false;              ///< SRTPS_PREFIX: the whole message is protected (DDS-Security)
  std::uint32_t writer_entity = 0;  ///< entity id of that writer (key << 8 | kind)
  std::uint64_t writer_sn = 0;      ///< its sequence number (the DDS sample's)
  int user_samples = 0;             ///< DATA/DATA_FRAG submessages from user writers
};

/// Walks the submessages of one datagram. Never reads past `size`; noexcept, no allocation.
RtpsInfo inspect_rtps(const std::uint8_t* data, std::size_t size) noexcept;

}  // namespace teleop::netem
