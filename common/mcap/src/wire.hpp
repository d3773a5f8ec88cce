// The MCAP wire format's pieces shared by the writer and the reader: opcodes, the magic, and
// little-endian appends.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace teleop::mcap::wire {

inline constexpr char kMagic[8] = {'\x89', 'M', 'C', 'A', 'P', '0', '\r', '\n'};

enum Op : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

/// opcode (1) + content length (8)
inline constexpr std::size_t kRecordHeader = 9;

inline void put_u8(std::string& o, std::uint8_t v) { o.push_back(static_cast<char>(v)); }
inline void put_u16(std::string& o, std::uint16_t v) {
  for (int i = 0; i < 2; ++i) o.push_back(static_cast<char>((v >> (8 * i)) & 0xFFu));
}
inline void put_u32(std::string& o, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) o.push_back(static_cast<char>((v >> (8 * i)) & 0xFFu));
}
inline void put_u64(std::string& o, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) o.push_back(static_cast<char>((v >> (8 * i)) & 0xFFu));
}
inline void put_string(std::string& o, std::string_view s) {
  put_u32(o, static_cast<std::uint32_t>(s.size()));
  o.append(s.data(), s.size());
}
inline void put_record_header(std::string& o, Op op, std::uint64_t length) {
  put_u8(o, op);
  put_u64(o, length);
}

const char* op_name(std::uint8_t op);

}  // namespace teleop::mcap::wire
