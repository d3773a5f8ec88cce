// The MCAP reader: the file memory-mapped and walked record by record from the front; a record
// that runs past the end of the file is where a killed writer stopped, unless the file ends with
// the magic (then it claims to be whole and the record is corrupt).
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <set>
#include <stdexcept>

#include "teleop/mcap/mcap.hpp"
#include "wire.hpp"

namespace teleop::mcap {

using namespace wire;

const char* wire::op_name(std::uint8_t op) {
  switch (op) {
    case kHeader:
      return "Header";
    case kFooter:
      return "Footer";
    case kSchema:
      return "Schema";
    case kChannel:
      return "Channel";
    case kMessage:
      return "Message";
    case kChunk:
      return "Chunk";
    case kMessageIndex:
      return "Message Index";
    case kChunkIndex:
      return "Chunk Index";
    case kAttachment:
      return "Attachment";
    case kAttachmentIndex:
      return "Attachment Index";
    case kStatistics:
      return "Statistics";
    case kMetadata:
      return "Metadata";
    case kMetadataIndex:
      return "Metadata Index";
    case kSummaryOffset:
      return "Summary Offset";
    case kDataEnd:
      return "Data End";
    default:
      return op >= 0x80 ? "private record" : "unknown record";
  }
}

namespace {

std::string hex(std::uint32_t v) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%08x", v);
  return b;
}

/// The whole file, read-only.
struct Mapping {
  const std::uint8_t* p = nullptr;
  std::size_t n = 0;
  Mapping(const std::string& path) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0)
      throw std::runtime_error(path + ": cannot open the MCAP file: " + std::strerror(errno));
    struct stat st {};
    if (::fstat(fd, &st) != 0) {
      ::close(fd);
      throw std::runtime_error(path + ": cannot stat the MCAP file");
    }
    n = static_cast<std::size_t>(st.st_size);
    if (n > 0) {
      void* m = ::mmap(nullptr, n, PROT_READ, MAP_PRIVATE, fd, 0);
      if (m == MAP_FAILED) {
        ::close(fd);
        throw std::runtime_error(path + ": cannot map the MCAP file: " + std::strerror(errno));
      }
      p = static_cast<const std::uint8_t*>(m);
    }
    ::close(fd);
  }
  ~Mapping() {
    if (p) ::munmap(const_cast<std::uint8_t*>(p), n);
  }
  Mapping(const Mapping&) = delete;
  Mapping& operator=(const Mapping&) = delete;
};

/// Reads the fields of one record's content; a field past its end is a malformed record.
struct Fields {
  const std::uint8_t* p;
  std::uint64_t n, at = 0;
  std::uint64_t record_offset;  // in the file, for the error text
  std::uint8_t op;

  [[noreturn]] void bad() const {
    throw std::runtime_error("the " + std::string(op_name(op)) + " record at byte " +
                             std::to_string(record_offset) + " is malformed (a field runs past " +
                             "its end)");
  }
  const std::uint8_t* take(std::uint64_t k) {
    if (k > n - at) bad();
    const std::uint8_t* q = p + at;
    at += k;
    return q;
  }
  std::uint64_t le(int bytes) {
    const std::uint8_t* q = take(static_cast<std::uint64_t>(bytes));
    std::uint64_t v = 0;
    for (int i = bytes - 1; i >= 0; --i) v = (v << 8) | q[i];
    return v;
  }
  std::uint8_t u8() { return static_cast<std::uint8_t>(le(1)); }
  std::uint16_t u16() { return static_cast<std::uint16_t>(le(2)); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(le(4)); }
  std::uint64_t u64() { return le(8); }
  std::string str() {
    const std::uint32_t k = u32();
    const std::uint8_t* q = take(k);
    return std::string(reinterpret_cast<const char*>(q), k);
  }
  std::string rest() {
    const std::uint64_t k = n - at;
    return std::string(reinterpret_cast<const char*>(take(k)), k);
  }
  std::map<std::string, std::string> string_map() {
    const std::uint32_t k = u32();
    Fields m{take(k), k, 0, record_offset, op};
    std::map<std::string, std::string> out;
    while (m.at < m.n) {
      std::string key = m.str();
      out[key] = m.str();
    }
    return out;
  }
};

/// The state of one pass over a file.
struct Scan {
  const std::string& path;
  const std::uint8_t* p;
  std::uint64_t size;
  Contents& c;
  std::set<std::uint16_t> schema_ids, channel_ids;
  std::uint64_t last_chunk_end_time = 0;
  bool any_chunk_time = false;

  [[noreturn]] void fail(const std::string& what) const {
    throw std::runtime_error(path + ": " + what);
  }

  // The data records that matter, in a chunk or in the data section.
  void data_record(std::uint8_t op, const std::uint8_t* content, std::uint64_t len,
                   std::uint64_t offset) {
    Fields f{content, len, 0, offset, op};
    switch (op) {
      case kSchema: {
        Schema s;
        s.id = f.u16();
        s.name = f.str();
        s.encoding = f.str();
        s.data = f.str();
        if (s.id != 0 && schema_ids.insert(s.id).second) c.schemas.push_back(std::move(s));
        break;
      }
      case kChannel: {
        Channel ch;
        ch.id = f.u16();
        ch.schema_id = f.u16();
        ch.topic = f.str();
        ch.message_encoding = f.str();
        ch.metadata = f.string_map();
        if (channel_ids.insert(ch.id).second) c.channels.push_back(std::move(ch));
        break;
      }
      case kMessage: {
        Message m;
        m.channel_id = f.u16();
        m.sequence = f.u32();
        m.log_time_ns = f.u64();
        m.publish_time_ns = f.u64();
        m.data = f.rest();
        c.messages.push_back(std::move(m));
        break;
      }
      default:
        break;  // a record the reader does not use (private ones included)
    }
  }

  void chunk(const std::uint8_t* content, std::uint64_t len, std::uint64_t offset) {
    Fields f{content, len, 0, offset, kChunk};
    const std::uint64_t start = f.u64();
    const std::uint64_t end = f.u64();
    const std::uint64_t uncompressed_size = f.u64();
    const std::uint32_t stored = f.u32();
    const std::string compression = f.str();
    const std::uint64_t records_size = f.u64();
    const std::uint8_t* records = f.take(records_size);
    if (!compression.empty())
      fail("the chunk at byte " + std::to_string(offset) + " is compressed with '" + compression +
           "', which this reader does not support");
    if (uncompressed_size != records_size)
      fail("the chunk at byte " + std::to_string(offset) + " says " +
           std::to_string(uncompressed_size) + " uncompressed bytes but holds " +
           std::to_string(records_size));
    if (stored != 0) {
      const std::uint32_t computed = crc32(0, records, records_size);
      if (computed != stored)
        fail("CRC mismatch in the chunk at byte " + std::to_string(offset) + ": stored " +
             hex(stored) + ", computed " + hex(computed));
    }
    const std::uint64_t records_offset = offset + kRecordHeader + f.at - records_size;
    std::uint64_t at = 0;
    while (at < records_size) {
      if (records_size - at < kRecordHeader)
        fail("the chunk at byte " + std::to_string(offset) + " ends inside a record header at " +
             "byte " + std::to_string(records_offset + at));
      const std::uint8_t op = records[at];
      Fields h{records + at + 1, 8, 0, offset, kChunk};
      const std::uint64_t rlen = h.u64();
      if (rlen > records_size - at - kRecordHeader)
        fail("the " + std::string(op_name(op)) + " record at byte " +
             std::to_string(records_offset + at) + " runs past the end of its chunk");
      data_record(op, records + at + kRecordHeader, rlen, records_offset + at);
      at += kRecordHeader + rlen;
    }
    ++c.chunks;
    if (end != 0 || start != 0) {
      last_chunk_end_time = any_chunk_time ? std::max(last_chunk_end_time, end) : end;
      any_chunk_time = true;
    }
  }
};

bool is_magic_prefix(const std::uint8_t* p, std::size_t n) {
  return std::memcmp(p, kMagic, std::min(n, sizeof kMagic)) == 0;
}

}  // namespace

Contents Reader::read(const std::string& path) {
  const Mapping map(path);
  Contents c;
  c.file_size = map.n;
  Scan scan{path, map.p, map.n, c, {}, {}};
  const std::uint8_t* p = map.p;
  const std::uint64_t size = map.n;

  if (size < sizeof kMagic) {
    if (size > 0 && !is_magic_prefix(p, size)) scan.fail("not an MCAP file (no magic)");
    c.truncated = true;
    c.status = "recovered 0 messages in 0 complete chunks; the file ends at byte " +
               std::to_string(size) + " inside the leading magic; no header, summary or footer";
    return c;
  }
  if (!is_magic_prefix(p, sizeof kMagic)) scan.fail("not an MCAP file (no magic)");

  // A file that ends with the magic claims to be whole: a record cut short is then corruption.
  const bool claims_whole = size >= 2 * sizeof kMagic + kRecordHeader + 20 &&
                            is_magic_prefix(p + size - sizeof kMagic, sizeof kMagic);
  enum class Section { kData, kSummary } section = Section::kData;
  std::uint64_t pos = sizeof kMagic;
  c.valid_end = pos;
  bool header = false, data_end = false, footer = false, has_summary = false;
  std::uint64_t summary_begin = 0;  // just after Data End
  std::uint64_t stats_messages = 0, chunk_indexes = 0;
  bool stats = false;
  std::string cut;  // where and how a truncated file ends

  while (true) {
    if (pos == size) {
      cut = "the file ends at byte " + std::to_string(size) + " after a whole " +
            (header ? "record" : "magic");
      break;
    }
    if (size - pos < kRecordHeader) {
      cut = "the file ends at byte " + std::to_string(size) + " inside a record's header that " +
            "starts at byte " + std::to_string(pos);
      break;
    }
    const std::uint8_t op = p[pos];
    Fields lf{p + pos + 1, 8, 0, pos, op};
    const std::uint64_t len = lf.u64();
    if (len > size - pos - kRecordHeader) {
      cut = "the file ends at byte " + std::to_string(size) + " inside a " + op_name(op) +
            " record that starts at byte " + std::to_string(pos);
      if (op == kChunk) cut += " (" + std::to_string(len + kRecordHeader) + " bytes long)";
      break;
    }
    const std::uint8_t* content = p + pos + kRecordHeader;
    if (!header) {
      if (op != kHeader)
        scan.fail("the first record (byte 8) is a " + std::string(op_name(op)) + ", not a Header");
      Fields f{content, len, 0, pos, op};
      c.profile = f.str();
      c.library = f.str();
      header = true;
    } else if (op == kFooter) {
      if (len != 20)
        scan.fail("the Footer at byte " + std::to_string(pos) + " is " + std::to_string(len) +
                  " bytes long, not 20");
      Fields f{content, len, 0, pos, op};
      const std::uint64_t summary_start = f.u64();
      f.u64();  // summary_offset_start
      const std::uint32_t stored = f.u32();
      if (summary_start != 0) {
        if (!data_end || summary_start != summary_begin)
          scan.fail("the Footer at byte " + std::to_string(pos) + " puts the summary at byte " +
                    std::to_string(summary_start) + ", but " +
                    (data_end ? "it begins at byte " + std::to_string(summary_begin)
                              : std::string("there is no Data End record")));
        has_summary = true;
      }
      if (stored != 0) {
        const std::uint64_t from = summary_start != 0 ? summary_start : pos;
        const std::uint32_t computed = crc32(0, p + from, pos + kRecordHeader + 16 - from);
        if (computed != stored)
          scan.fail("CRC mismatch in the summary (bytes " + std::to_string(from) + " to the " +
                    "Footer at byte " + std::to_string(pos) + "): stored " + hex(stored) +
                    ", computed " + hex(computed));
        c.summary_crc_checked = true;
      }
      pos += kRecordHeader + len;
      c.valid_end = pos;
      const std::uint64_t left = size - pos;
      if (left < sizeof kMagic) {
        if (!is_magic_prefix(p + pos, left))
          scan.fail("no magic after the Footer (byte " + std::to_string(pos) + ")");
        cut = "the file ends at byte " + std::to_string(size) + " inside the trailing magic";
        break;
      }
      if (!is_magic_prefix(p + pos, sizeof kMagic))
        scan.fail("no magic after the Footer (byte " + std::to_string(pos) + ")");
      if (left > sizeof kMagic)
        scan.fail(std::to_string(left - sizeof kMagic) + " bytes after the trailing magic");
      footer = true;
      break;
    } else if (section == Section::kData) {
      switch (op) {
        case kHeader:
          scan.fail("a second Header at byte " + std::to_string(pos));
        case kChunk:
          scan.chunk(content, len, pos);
          break;
        case kDataEnd: {
          if (len < 4)
            scan.fail("the Data End record at byte " + std::to_string(pos) + " is too short");
          Fields f{content, len, 0, pos, op};
          const std::uint32_t stored = f.u32();
          if (stored != 0) {
            const std::uint32_t computed = crc32(0, p, pos);
            if (computed != stored)
              scan.fail("CRC mismatch in the data section (bytes 0 to the Data End record at " +
                        std::string("byte ") + std::to_string(pos) + "): stored " + hex(stored) +
                        ", computed " + hex(computed));
            c.data_crc_checked = true;
          }
          data_end = true;
          section = Section::kSummary;
          summary_begin = pos + kRecordHeader + len;
          break;
        }
        default:
          scan.data_record(op, content, len, pos);
      }
    } else {  // the summary: counted and checked against what the data section held
      if (op == kStatistics) {
        Fields f{content, len, 0, pos, op};
        stats_messages = f.u64();
        stats = true;
      } else if (op == kChunkIndex) {
        ++chunk_indexes;
      } else if (op == kMessage || op == kChunk || op == kDataEnd || op == kHeader) {
        scan.fail("a " + std::string(op_name(op)) + " record in the summary (byte " +
                  std::to_string(pos) + ")");
      }
    }
    pos += kRecordHeader + len;
    c.valid_end = pos;
  }

  if (!footer && claims_whole)
    scan.fail("the file ends with the magic but its records do not lead to it: " + cut);
  if (footer && stats && stats_messages != c.messages.size())
    scan.fail("the Statistics record counts " + std::to_string(stats_messages) +
              " messages, the data section holds " + std::to_string(c.messages.size()));
  if (footer && chunk_indexes != 0 && chunk_indexes != c.chunks)
    scan.fail("the summary indexes " + std::to_string(chunk_indexes) + " chunks, the data " +
              "section holds " + std::to_string(c.chunks));

  std::string what = std::to_string(c.messages.size()) + " messages on " +
                     std::to_string(c.channels.size()) + " channels in " +
                     std::to_string(c.chunks) + (footer ? " chunks" : " complete chunks");
  if (!c.messages.empty()) {
    std::uint64_t lo = c.messages.front().log_time_ns, hi = lo;
    for (const Message& m : c.messages) {
      lo = std::min(lo, m.log_time_ns);
      hi = std::max(hi, m.log_time_ns);
    }
    what += ", log time " + std::to_string(lo) + " to " + std::to_string(hi) + " ns";
  }
  if (footer) {
    c.complete = true;
    c.has_summary = has_summary;
    c.status = "complete: " + what + "; " +
               (c.data_crc_checked ? "data section CRC valid" : "no data section CRC") + ", " +
               (has_summary ? (c.summary_crc_checked ? "summary CRC valid" : "summary without CRC")
                            : "no summary");
  } else {
    c.truncated = true;
    c.status = "recovered " + what + "; " + cut + "; " +
               (data_end ? "the data section is whole (" +
                               std::string(c.data_crc_checked ? "CRC valid" : "no CRC") +
                               "), the summary or footer is cut"
                         : "no summary or footer");
  }
  return c;
}

}  // namespace teleop::mcap
