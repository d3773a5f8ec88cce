// RTPS 2.x submessage walk (OMG DDSI-RTPS 2.3, section 9.4).
#include "teleop/netem/rtps_inspect.hpp"

namespace teleop::netem {
namespace {

constexpr std::uint8_t kData = 0x15;
constexpr std::uint8_t kDataFrag = 0x16;
constexpr std::uint8_t kInfoTs = 0x09;
constexpr std::uint8_t kPad = 0x01;
constexpr std::uint8_t kSrtpsPrefix = 0x33;
constexpr std::size_t kHeader = 20;  // "RTPS", version, vendor, guid prefix

std::uint16_t u16(const std::uint8_t* p, bool little) noexcept {
  return little ? static_cast<std::uint16_t>(p[0] | (p[1] << 8))
                : static_cast<std::uint16_t>((p[0] << 8) | p[1]);
}

std::uint32_t u32(const std::uint8_t* p, bool little) noexcept {
  return little
             ? static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
                   (static_cast<std::uint32_t>(p[2]) << 16) |
                   (static_cast<std::uint32_t>(p[3]) << 24)
             : (static_cast<std::uint32_t>(p[0]) << 24) | (static_cast<std::uint32_t>(p[1]) << 16) |
                   (static_cast<std::uint32_t>(p[2]) << 8) | static_cast<std::uint32_t>(p[3]);
}

}  // namespace

RtpsInfo inspect_rtps(const std::uint8_t* data, std::size_t size) noexcept {
  RtpsInfo info;
  if (size < kHeader || data[0] != 'R' || data[1] != 'T' || data[2] != 'P' || data[3] != 'S') {
    return info;
  }
  info.rtps = true;
  std::size_t pos = kHeader;
  while (pos + 4 <= size) {
    const std::uint8_t id = data[pos];
    const bool little = (data[pos + 1] & 0x01) != 0;
    std::size_t len = u16(data + pos + 2, little);
    const std::size_t body = pos + 4;
    if (len == 0 && id != kPad && id != kInfoTs) len = size - body;  // "to the end"
    if (body + len > size) break;
    if (id == kSrtpsPrefix) {
      // Whole-message protection: the submessages are encrypted; it can only be user data or
      // discovery, and we cannot tell. Treated as user data (the traffic the shim delays).
      info.secure = true;
      info.user_data = true;
      return info;
    }
    // DATA / DATA_FRAG: extraFlags(2) octetsToInlineQos(2) readerId(4) writerId(4) writerSN(8).
    if ((id == kData || id == kDataFrag) && len >= 20) {
      const std::uint8_t* w = data + body + 8;
      const std::uint8_t kind = w[3];
      if ((kind & 0xC0) != 0xC0) {  // 0xC0: built-in entities (discovery, liveliness)
        if (info.user_samples == 0) {
          info.writer_entity = (static_cast<std::uint32_t>(w[0]) << 24) |
                               (static_cast<std::uint32_t>(w[1]) << 16) |
                               (static_cast<std::uint32_t>(w[2]) << 8) | kind;
          const std::uint32_t high = u32(data + body + 12, little);
          const std::uint32_t low = u32(data + body + 16, little);
          info.writer_sn = (static_cast<std::uint64_t>(high) << 32) | low;
        }
        info.user_data = true;
        ++info.user_samples;
      }
    }
    pos = body + len;
  }
  return info;
}

}  // namespace teleop::netem
