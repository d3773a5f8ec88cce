// MCAP files (https://mcap.dev/spec, format version 0), written and read by code of our own: a
// recorder thread writes timestamped messages of several channels, each channel with its schema
// (a protobuf FileDescriptorSet for encoding "protobuf"), and any MCAP reader opens the file.
//
// What of the specification is implemented:
//  - Writer: magic, Header; the data section as uncompressed Chunks (compression "", the chunk's
//    uncompressed_crc over its records) holding the Schema and Channel records before the first
//    Message that needs them, and the Messages; after each Chunk a Message Index record per
//    channel with messages in it; on close a Data End record with the data section's CRC, the
//    summary section (the Schema records, the Channel records, one Statistics record, the Chunk
//    Index records, each group contiguous), a Summary Offset record per group, the Footer with
//    summary_start, summary_offset_start and summary_crc, and the trailing magic.
//    A chunk is written to the file (fwrite, then fflush to the OS; no fsync) as soon as the
//    next message's log time is Options::chunk_span_ns (100 ms) or more past the chunk's first,
//    or its records reach Options::chunk_bytes, or on flush(): a process killed with SIGKILL
//    loses only the chunk being filled (at most ~100 ms of log time).
//    Not written: Attachment, Metadata and their indexes, compressed chunks, messages outside
//    chunks.
//  - Reader: reads the file front to back (memory-mapped) and checks the magic at both ends,
//    every record's framing, each chunk's CRC, the Data End record's data section CRC, the
//    Footer's summary CRC, that the Footer's summary_start is where the summary began and that
//    the Statistics record counts the messages read. It returns the schemas, the channels and
//    the messages in file order, from chunks and from the data section alike. Records it does
//    not use (Message Index, Attachment, Metadata, the index records, private opcodes) are
//    skipped by their length. A compressed chunk is an error (no lz4 or zstd here).
//    A file cut anywhere (the writer killed) reads without error up to its last complete chunk
//    and is reported as truncated, with what was recovered and where the file ends. A file
//    that ends with the magic claims to be complete: any framing or CRC error in it throws
//    std::runtime_error naming the byte offset.
// Checked by tests/unit/mcap (CRCs against zlib, every cut, every flipped byte, SIGKILL) and by
// code we did not write, npm's @mcap/core readers and writer with protobufjs (tests/npm).
//
// Errors: both throw std::runtime_error whose text starts with the path (the style of
// teleop/recording/recording.hpp). Neither is for the real-time thread: the writer allocates
// while its buffers grow (amortized: the chunk buffer and the per-channel indexes are reused).
#pragma once

#include <cstdint>
#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace teleop::mcap {

/// A Schema record: id (from 1), name ("teleop.recording.pb.Header"), encoding ("protobuf"),
/// data (for protobuf: a serialized google.protobuf.FileDescriptorSet).
struct Schema {
  std::uint16_t id = 0;
  std::string name;
  std::string encoding;
  std::string data;
};

/// A Channel record. schema_id 0 means no schema.
struct Channel {
  std::uint16_t id = 0;
  std::uint16_t schema_id = 0;
  std::string topic;
  std::string message_encoding;
  std::map<std::string, std::string> metadata;
};

/// A Message record.
struct Message {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time_ns = 0;
  std::uint64_t publish_time_ns = 0;
  std::string data;
};

/// CRC-32 (IEEE 802.3, the zlib one) of `n` bytes, continuing from `crc` (0 to start).
std::uint32_t crc32(std::uint32_t crc, const void* data, std::size_t n);

/// Writes an MCAP file; see the header comment for what it writes and when.
class Writer {
 public:
  struct Options {
    std::uint64_t chunk_span_ns = 100'000'000;  ///< a chunk covers less than this log time
    std::size_t chunk_bytes = 1 << 20;          ///< or closes once its records reach this
  };

  Writer() = default;
  ~Writer();  ///< closes (the summary and footer); errors are swallowed there, call close()
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// Creates (truncates) the file and writes the magic and the Header record.
  void open(const std::string& path, std::string_view profile, std::string_view library);
  void open(const std::string& path, std::string_view profile, std::string_view library,
            const Options& options);

  /// Registers a schema; its record goes into the data section before the first channel that
  /// uses it. Returns its id (1, 2, ...).
  std::uint16_t add_schema(std::string_view name, std::string_view encoding, std::string_view data);
  /// Registers a channel (schema_id 0 or an id add_schema returned); its record goes into the
  /// data section before its first message. Returns its id (1, 2, ...).
  std::uint16_t add_channel(std::uint16_t schema_id, std::string_view topic,
                            std::string_view message_encoding,
                            const std::map<std::string, std::string>& metadata = {});
  /// Appends one message to the current chunk, first writing out the chunk if the message is
  /// chunk_span_ns or more past its first message.
  void write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time_ns,
             std::uint64_t publish_time_ns, std::string_view data);
  /// Writes out the current chunk (if it holds anything) and fflushes; a recorder that may
  /// go quiet calls it periodically.
  void flush();
  /// Writes the last chunk, Data End, the summary, the summary offsets and the footer, and
  /// closes the file. A second call does nothing.
  void close();

  bool is_open() const { return file_ != nullptr; }
  std::uint64_t bytes_written() const { return offset_; }
  std::uint64_t messages_written() const { return message_count_; }
  std::uint32_t chunks_written() const { return chunk_count_; }

 private:
  struct ChannelState {
    Channel channel;
    bool written = false;              // its record is in the data section already
    std::uint64_t count = 0;           // messages in the file
    std::vector<std::uint64_t> index;  // this chunk's (log_time, offset) pairs, flattened
  };
  struct SchemaState {
    Schema schema;
    bool written = false;
  };

  void emit(const void* data, std::size_t n);  // to the file, counting offset_ and CRCs
  void close_chunk();
  void require_open(const char* what) const;
  [[noreturn]] void fail(const std::string& what) const;
  // A write to the file failed: closes it (the writer is closed from then on) and throws.
  [[noreturn]] void io_fail(const std::string& what);

  std::string path_;
  std::FILE* file_ = nullptr;
  Options options_;
  std::uint64_t offset_ = 0;
  std::uint32_t data_crc_ = 0;          // of every byte written so far (the data section's CRC)
  std::vector<SchemaState> schemas_;    // id - 1
  std::vector<ChannelState> channels_;  // id - 1

  std::string chunk_;                          // the current chunk's records
  std::string scratch_;                        // a record's header, the message indexes
  std::vector<std::uint16_t> chunk_channels_;  // channels with messages in the current chunk
  std::uint64_t chunk_messages_ = 0;
  std::uint64_t chunk_start_ = 0, chunk_end_ = 0;  // log times of the current chunk

  std::string chunk_indexes_;  // the Chunk Index records, serialized as the chunks close
  std::uint64_t message_count_ = 0;
  std::uint32_t chunk_count_ = 0;
  std::uint64_t start_time_ = 0, end_time_ = 0;
};

/// Everything a file holds, as read back.
struct Contents {
  std::string profile, library;
  std::vector<Schema> schemas;    ///< in file order, each id once
  std::vector<Channel> channels;  ///< in file order, each id once
  std::vector<Message> messages;  ///< in file order
  /// The Footer and the trailing magic are there and every CRC the file holds checked out
  /// (our writer's files always have a summary and every CRC; see has_summary).
  bool complete = false;
  bool has_summary = false;  ///< the Footer points at a summary section
  /// The file ends before its Footer (inside a record, or after one): the tail was lost.
  bool truncated = false;
  std::uint64_t chunks = 0;  ///< complete chunks read
  std::uint64_t file_size = 0;
  std::uint64_t valid_end = 0;       ///< offset just past the last record read whole
  bool data_crc_checked = false;     ///< Data End held a CRC and it matched
  bool summary_crc_checked = false;  ///< the Footer held a CRC and it matched
  /// What was found: "complete: 1234 messages in 12 chunks ..." or "recovered 1234 messages in
  /// 12 complete chunks up to log time X ns; the file ends at byte N inside a chunk that starts
  /// at byte M; no summary or footer".
  std::string status;
};

/// Reads an MCAP file front to back.
class Reader {
 public:
  /// Reads the whole file: throws std::runtime_error (naming the path and the byte offset) if it
  /// is missing, is not MCAP, has a bad CRC or a malformed record; a cut tail is not an error.
  static Contents read(const std::string& path);
};

}  // namespace teleop::mcap
