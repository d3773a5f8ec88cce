// RTPS inspection on hand-built datagrams: user data vs discovery, the writer's sequence number,
// both endiannesses, truncated input.
#include <gtest/gtest.h>

#include <vector>

#include "teleop/netem/rtps_inspect.hpp"

namespace teleop::netem {
namespace {

std::vector<std::uint8_t> header() {
  std::vector<std::uint8_t> d = {'R', 'T', 'P', 'S', 2, 3, 1, 15};
  d.resize(20, 0xAB);  // guid prefix
  return d;
}

void put_u16(std::vector<std::uint8_t>& d, std::uint16_t v, bool little) {
  if (little) {
    d.push_back(static_cast<std::uint8_t>(v));
    d.push_back(static_cast<std::uint8_t>(v >> 8));
  } else {
    d.push_back(static_cast<std::uint8_t>(v >> 8));
    d.push_back(static_cast<std::uint8_t>(v));
  }
}

void put_u32(std::vector<std::uint8_t>& d, std::uint32_t v, bool little) {
  for (int k = 0; k < 4; ++k) {
    const int shift = little ? 8 * k : 8 * (3 - k);
    d.push_back(static_cast<std::uint8_t>(v >> shift));
  }
}

// A DATA submessage from writer entity {0, 0, 1, kind} with sequence number sn.
void data(std::vector<std::uint8_t>& d, std::uint8_t kind, std::uint64_t sn, bool little) {
  d.push_back(0x15);
  d.push_back(little ? 0x05 : 0x04);
  put_u16(d, 24, little);  // extraFlags..writerSN (20) + 4 bytes of payload
  put_u16(d, 0, little);
  put_u16(d, 16, little);
  d.insert(d.end(), 4, std::uint8_t{0});  // readerId
  for (std::uint8_t b : {std::uint8_t{0}, std::uint8_t{0}, std::uint8_t{1}, kind}) d.push_back(b);
  put_u32(d, static_cast<std::uint32_t>(sn >> 32), little);
  put_u32(d, static_cast<std::uint32_t>(sn), little);
  put_u32(d, 0xDEADBEEF, little);  // payload
}

TEST(RtpsInspect, UserDataWithItsSequenceNumberInBothEndiannesses) {
  for (bool little : {true, false}) {
    std::vector<std::uint8_t> d = header();
    d.push_back(0x09);  // INFO_TS first
    d.push_back(little ? 0x01 : 0x00);
    put_u16(d, 8, little);
    for (int k = 0; k < 8; ++k) d.push_back(0);
    data(d, 0x03, (5ull << 32) | 42u, little);
    const RtpsInfo info = inspect_rtps(d.data(), d.size());
    EXPECT_TRUE(info.rtps);
    EXPECT_TRUE(info.user_data);
    EXPECT_EQ(info.writer_sn, (5ull << 32) | 42u);
    EXPECT_EQ(info.writer_entity, 0x00000103u);
    EXPECT_EQ(info.user_samples, 1);
  }
}

TEST(RtpsInspect, BuiltinWritersAreNotUserData) {
  std::vector<std::uint8_t> d = header();
  data(d, 0xC2, 7, true);  // SPDP/SEDP writers have kind 0xC2 / 0xC3
  const RtpsInfo info = inspect_rtps(d.data(), d.size());
  EXPECT_TRUE(info.rtps);
  EXPECT_FALSE(info.user_data);
}

TEST(RtpsInspect, NotRtpsAndTruncatedInputAreSafe) {
  const std::uint8_t junk[] = {'H', 'E', 'L', 'O', 0, 0};
  EXPECT_FALSE(inspect_rtps(junk, sizeof junk).rtps);
  std::vector<std::uint8_t> d = header();
  data(d, 0x03, 9, true);
  for (size_t cut = 20; cut < d.size(); ++cut) {
    const RtpsInfo info = inspect_rtps(d.data(), cut);  // must not read past `cut`
    EXPECT_TRUE(info.rtps);
  }
}

}  // namespace
}  // namespace teleop::netem
