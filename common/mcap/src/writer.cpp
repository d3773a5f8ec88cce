// The MCAP writer: records are serialized into the current chunk's buffer (reused), a chunk is
// written out with its message indexes in one go, and close() adds the summary and the footer.
#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "teleop/mcap/mcap.hpp"
#include "wire.hpp"

namespace teleop::mcap {

using namespace wire;

namespace {

std::uint64_t string_size(std::string_view s) { return 4 + s.size(); }

void put_schema(std::string& o, const Schema& s) {
  put_record_header(o, kSchema,
                    2 + string_size(s.name) + string_size(s.encoding) + string_size(s.data));
  put_u16(o, s.id);
  put_string(o, s.name);
  put_string(o, s.encoding);
  put_string(o, s.data);
}

void put_channel(std::string& o, const Channel& c) {
  std::uint64_t map_size = 0;
  for (const auto& [k, v] : c.metadata) map_size += string_size(k) + string_size(v);
  put_record_header(o, kChannel,
                    2 + 2 + string_size(c.topic) + string_size(c.message_encoding) + 4 + map_size);
  put_u16(o, c.id);
  put_u16(o, c.schema_id);
  put_string(o, c.topic);
  put_string(o, c.message_encoding);
  put_u32(o, static_cast<std::uint32_t>(map_size));
  for (const auto& [k, v] : c.metadata) {
    put_string(o, k);
    put_string(o, v);
  }
}

}  // namespace

Writer::~Writer() {
  try {
    close();
  } catch (...) {  // a destructor does not throw; close() explicitly to see the error
  }
}

void Writer::fail(const std::string& what) const { throw std::runtime_error(path_ + ": " + what); }

void Writer::io_fail(const std::string& what) {
  // Closed at once: nothing more goes into the file, which stays a clean truncated MCAP (read
  // back up to its last complete chunk), never a chunk written twice or a footer over a gap.
  if (file_) std::fclose(file_);
  file_ = nullptr;
  fail(what);
}

void Writer::require_open(const char* what) const {
  if (!file_) throw std::logic_error(std::string("mcap::Writer::") + what + " on a closed writer");
}

void Writer::open(const std::string& path, std::string_view profile, std::string_view library) {
  open(path, profile, library, Options{});
}

void Writer::open(const std::string& path, std::string_view profile, std::string_view library,
                  const Options& options) {
  if (file_) throw std::logic_error("mcap::Writer::open: already open");
  path_ = path;
  options_ = options;
  schemas_.clear();
  channels_.clear();
  chunk_.clear();
  chunk_indexes_.clear();
  chunk_channels_.clear();
  offset_ = 0;
  data_crc_ = 0;
  chunk_messages_ = message_count_ = 0;
  chunk_count_ = 0;
  chunk_start_ = chunk_end_ = start_time_ = end_time_ = 0;
  file_ = std::fopen(path.c_str(), "wb");
  if (!file_) fail(std::string("cannot create the MCAP file: ") + std::strerror(errno));
  try {
    scratch_.clear();
    scratch_.append(kMagic, sizeof kMagic);
    put_record_header(scratch_, kHeader, string_size(profile) + string_size(library));
    put_string(scratch_, profile);
    put_string(scratch_, library);
    emit(scratch_.data(), scratch_.size());
    if (std::fflush(file_) != 0) io_fail(std::string("cannot write: ") + std::strerror(errno));
  } catch (...) {  // not open then: the destructor has nothing to finish
    if (file_) std::fclose(file_);  // io_fail closed it already
    file_ = nullptr;
    throw;
  }
}

std::uint16_t Writer::add_schema(std::string_view name, std::string_view encoding,
                                 std::string_view data) {
  require_open("add_schema");
  if (schemas_.size() >= 0xFFFF) throw std::length_error("mcap::Writer: 65535 schemas already");
  SchemaState s;
  s.schema.id = static_cast<std::uint16_t>(schemas_.size() + 1);
  s.schema.name = name;
  s.schema.encoding = encoding;
  s.schema.data = data;
  schemas_.push_back(std::move(s));
  return schemas_.back().schema.id;
}

std::uint16_t Writer::add_channel(std::uint16_t schema_id, std::string_view topic,
                                  std::string_view message_encoding,
                                  const std::map<std::string, std::string>& metadata) {
  require_open("add_channel");
  if (schema_id > schemas_.size())
    throw std::invalid_argument("mcap::Writer::add_channel: no schema " +
                                std::to_string(schema_id));
  if (channels_.size() >= 0xFFFF) throw std::length_error("mcap::Writer: 65535 channels already");
  ChannelState c;
  c.channel.id = static_cast<std::uint16_t>(channels_.size() + 1);
  c.channel.schema_id = schema_id;
  c.channel.topic = topic;
  c.channel.message_encoding = message_encoding;
  c.channel.metadata = metadata;
  channels_.push_back(std::move(c));
  return channels_.back().channel.id;
}

void Writer::write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time_ns,
                   std::uint64_t publish_time_ns, std::string_view data) {
  require_open("write");
  if (channel_id == 0 || channel_id > channels_.size())
    throw std::invalid_argument("mcap::Writer::write: no channel " + std::to_string(channel_id));
  if (chunk_messages_ > 0 && log_time_ns > chunk_start_ &&
      log_time_ns - chunk_start_ >= options_.chunk_span_ns)
    close_chunk();

  ChannelState& c = channels_[channel_id - 1];
  if (!c.written) {  // the schema and the channel go before the first message that needs them
    if (c.channel.schema_id != 0) {
      SchemaState& s = schemas_[c.channel.schema_id - 1];
      if (!s.written) {
        put_schema(chunk_, s.schema);
        s.written = true;
      }
    }
    put_channel(chunk_, c.channel);
    c.written = true;
  }

  const std::uint64_t at = chunk_.size();
  put_record_header(chunk_, kMessage, 2 + 4 + 8 + 8 + data.size());
  put_u16(chunk_, channel_id);
  put_u32(chunk_, sequence);
  put_u64(chunk_, log_time_ns);
  put_u64(chunk_, publish_time_ns);
  chunk_.append(data.data(), data.size());

  if (c.index.empty()) chunk_channels_.push_back(channel_id);
  c.index.push_back(log_time_ns);
  c.index.push_back(at);
  ++c.count;
  if (chunk_messages_ == 0) {
    chunk_start_ = chunk_end_ = log_time_ns;
  } else {
    chunk_start_ = std::min(chunk_start_, log_time_ns);
    chunk_end_ = std::max(chunk_end_, log_time_ns);
  }
  if (message_count_ == 0) {
    start_time_ = end_time_ = log_time_ns;
  } else {
    start_time_ = std::min(start_time_, log_time_ns);
    end_time_ = std::max(end_time_, log_time_ns);
  }
  ++chunk_messages_;
  ++message_count_;
  if (chunk_.size() >= options_.chunk_bytes) close_chunk();
}

void Writer::emit(const void* data, std::size_t n) {
  if (n == 0) return;
  if (std::fwrite(data, 1, n, file_) != n)
    io_fail("cannot write at byte " + std::to_string(offset_) + ": " + std::strerror(errno));
  data_crc_ = crc32(data_crc_, data, n);
  offset_ += n;
}

void Writer::close_chunk() {
  if (chunk_.empty()) return;
  const std::uint64_t chunk_offset = offset_;
  const std::uint64_t records = chunk_.size();
  const std::uint32_t crc = crc32(0, chunk_.data(), chunk_.size());
  const std::uint64_t start = chunk_messages_ ? chunk_start_ : 0;
  const std::uint64_t end = chunk_messages_ ? chunk_end_ : 0;

  scratch_.clear();
  put_record_header(scratch_, kChunk, 8 + 8 + 8 + 4 + string_size("") + 8 + records);
  put_u64(scratch_, start);
  put_u64(scratch_, end);
  put_u64(scratch_, records);  // uncompressed_size
  put_u32(scratch_, crc);
  put_string(scratch_, "");  // compression
  put_u64(scratch_, records);
  emit(scratch_.data(), scratch_.size());
  emit(chunk_.data(), chunk_.size());
  const std::uint64_t chunk_length = offset_ - chunk_offset;

  // A Message Index per channel with messages here (in id order), and this chunk's Chunk Index
  // into the summary's buffer.
  std::sort(chunk_channels_.begin(), chunk_channels_.end());
  const std::uint64_t k = chunk_channels_.size();
  put_record_header(chunk_indexes_, kChunkIndex,
                    8 + 8 + 8 + 8 + 4 + 10 * k + 8 + string_size("") + 8 + 8);
  put_u64(chunk_indexes_, start);
  put_u64(chunk_indexes_, end);
  put_u64(chunk_indexes_, chunk_offset);
  put_u64(chunk_indexes_, chunk_length);
  put_u32(chunk_indexes_, static_cast<std::uint32_t>(10 * k));
  scratch_.clear();
  for (const std::uint16_t id : chunk_channels_) {
    ChannelState& c = channels_[id - 1];
    put_u16(chunk_indexes_, id);
    put_u64(chunk_indexes_, offset_ + scratch_.size());
    const std::uint64_t bytes = 8 * c.index.size();
    put_record_header(scratch_, kMessageIndex, 2 + 4 + bytes);
    put_u16(scratch_, id);
    put_u32(scratch_, static_cast<std::uint32_t>(bytes));
    for (const std::uint64_t v : c.index) put_u64(scratch_, v);
    c.index.clear();
  }
  put_u64(chunk_indexes_, scratch_.size());  // message_index_length
  put_string(chunk_indexes_, "");
  put_u64(chunk_indexes_, records);  // compressed_size
  put_u64(chunk_indexes_, records);  // uncompressed_size
  emit(scratch_.data(), scratch_.size());
  if (std::fflush(file_) != 0)
    io_fail("cannot write at byte " + std::to_string(offset_) + ": " + std::strerror(errno));

  chunk_.clear();
  chunk_channels_.clear();
  chunk_messages_ = 0;
  ++chunk_count_;
}

void Writer::flush() {
  require_open("flush");
  close_chunk();
  if (std::fflush(file_) != 0)
    io_fail("cannot write at byte " + std::to_string(offset_) + ": " + std::strerror(errno));
}

void Writer::close() {
  if (!file_) return;
  try {
    // Schemas and channels no message used still belong in the data section.
    for (SchemaState& s : schemas_) {
      if (!s.written) put_schema(chunk_, s.schema);
      s.written = true;
    }
    for (ChannelState& c : channels_) {
      if (!c.written) put_channel(chunk_, c.channel);
      c.written = true;
    }
    close_chunk();

    scratch_.clear();
    put_record_header(scratch_, kDataEnd, 4);
    put_u32(scratch_, data_crc_);  // every byte before this record
    emit(scratch_.data(), scratch_.size());

    // The summary, grouped by opcode; each group's place for its Summary Offset record.
    const std::uint64_t summary_start = offset_;
    std::string& s = scratch_;
    s.clear();
    struct Group {
      Op op;
      std::uint64_t start, length;
    };
    std::vector<Group> groups;
    auto group = [&](Op op, std::size_t from) {
      if (s.size() > from) groups.push_back({op, summary_start + from, s.size() - from});
    };
    std::size_t from = s.size();
    for (const SchemaState& x : schemas_) put_schema(s, x.schema);
    group(kSchema, from);
    from = s.size();
    for (const ChannelState& x : channels_) put_channel(s, x.channel);
    group(kChannel, from);
    from = s.size();
    put_record_header(s, kStatistics, 8 + 2 + 4 + 4 + 4 + 4 + 8 + 8 + 4 + 10 * channels_.size());
    put_u64(s, message_count_);
    put_u16(s, static_cast<std::uint16_t>(schemas_.size()));
    put_u32(s, static_cast<std::uint32_t>(channels_.size()));
    put_u32(s, 0);  // attachments
    put_u32(s, 0);  // metadata
    put_u32(s, chunk_count_);
    put_u64(s, start_time_);
    put_u64(s, end_time_);
    put_u32(s, static_cast<std::uint32_t>(10 * channels_.size()));
    for (const ChannelState& x : channels_) {
      put_u16(s, x.channel.id);
      put_u64(s, x.count);
    }
    group(kStatistics, from);
    from = s.size();
    s += chunk_indexes_;
    group(kChunkIndex, from);

    const std::uint64_t summary_offset_start = summary_start + s.size();
    for (const Group& g : groups) {
      put_record_header(s, kSummaryOffset, 1 + 8 + 8);
      put_u8(s, g.op);
      put_u64(s, g.start);
      put_u64(s, g.length);
    }
    put_record_header(s, kFooter, 8 + 8 + 4);
    put_u64(s, summary_start);
    put_u64(s, summary_offset_start);
    put_u32(s, crc32(0, s.data(), s.size()));  // the summary up to this field
    s.append(kMagic, sizeof kMagic);
    emit(s.data(), s.size());
    if (std::fflush(file_) != 0) io_fail(std::string("cannot write: ") + std::strerror(errno));
  } catch (...) {
    if (file_) std::fclose(file_);
    file_ = nullptr;
    throw;
  }
  const int rc = std::fclose(file_);
  file_ = nullptr;
  if (rc != 0) fail(std::string("cannot close the MCAP file: ") + std::strerror(errno));
}

}  // namespace teleop::mcap
