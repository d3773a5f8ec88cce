// teleop::mcap: a round trip of schemas, channels and messages; the file's CRCs against zlib's
// crc32 over the bytes an independent walk of the records finds; the file cut at every byte
// (reads, recovers the whole chunks, never throws); every byte flipped in turn (an error naming
// the offset); chunks of 100 ms of log time or of a byte budget; a writer killed with SIGKILL (it
// loses under 100 ms); write errors.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>
#include <zlib.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "teleop/mcap/mcap.hpp"
#include "test_env.hpp"

namespace teleop::mcap {
namespace {

std::string dir(const std::string& name) {
  return teleop::testing::fresh_dir("mcap", name).string();
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

void spit(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::uint64_t le(const std::string& b, std::size_t at, int n) {
  std::uint64_t v = 0;
  for (int i = n - 1; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(b.at(at + i));
  return v;
}

std::uint32_t zcrc(const std::string& b, std::size_t from, std::size_t n) {
  return static_cast<std::uint32_t>(
      ::crc32(0L, reinterpret_cast<const Bytef*>(b.data() + from), static_cast<uInt>(n)));
}

// The top-level records of a file, found by their framing alone (not with the library).
struct Rec {
  std::uint8_t op;
  std::size_t offset, length;  // length: the whole record
  std::size_t messages = 0;    // a chunk's Message records
};
std::vector<Rec> walk(const std::string& b) {
  std::vector<Rec> out;
  std::size_t at = 8;
  while (at + 9 <= b.size()) {
    Rec r{static_cast<std::uint8_t>(b[at]), at, 9 + le(b, at + 1, 8)};
    if (r.op == 0x06) {
      const std::size_t comp = le(b, at + 9 + 28, 4);
      const std::size_t rec_at = at + 9 + 32 + comp + 8;
      const std::size_t rec_n = le(b, at + 9 + 32 + comp, 8);
      for (std::size_t i = rec_at; i < rec_at + rec_n; i += 9 + le(b, i + 1, 8))
        r.messages += b[i] == 0x05;
    }
    out.push_back(r);
    at += r.length;
    if (r.op == 0x02) break;
  }
  return out;
}

struct Sample {
  std::uint16_t channel;
  std::uint32_t seq;
  std::uint64_t log, pub;
  std::string data;
};

// A small file: two schemas, three channels (one without a schema, one with metadata), messages
// at 10 ms steps over chunks of 30 ms.
std::vector<Sample> write_small(const std::string& path, std::size_t n = 12) {
  Writer w;
  Writer::Options o;
  o.chunk_span_ns = 30'000'000;
  w.open(path, "teleop", "teleop-mcap test", o);
  const auto a = w.add_schema("pkg.A", "protobuf",
                              std::string("\x0a\x03"
                                          "abc",
                                          5));
  const auto b = w.add_schema("pkg.B", "jsonschema", "{}");
  const auto c1 = w.add_channel(a, "/a", "protobuf", {{"side", "master"}, {"k", ""}});
  const auto c2 = w.add_channel(b, "/b", "json");
  const auto c3 = w.add_channel(0, "/raw", "");
  std::vector<Sample> s;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint16_t ch = i % 3 == 0 ? c1 : i % 3 == 1 ? c2 : c3;
    std::string data(i * 3, static_cast<char>('a' + i));
    if (i == 4) data = std::string("\0\x89MCA\xff", 6);
    s.push_back({ch, static_cast<std::uint32_t>(i), 1'000'000'000 + i * 10'000'000,
                 999'000'000 + i * 10'000'000, data});
    w.write(ch, s.back().seq, s.back().log, s.back().pub, s.back().data);
  }
  w.close();
  return s;
}

void expect_messages(const std::vector<Message>& got, const std::vector<Sample>& want,
                     std::size_t n) {
  ASSERT_EQ(got.size(), n);
  for (std::size_t i = 0; i < n; ++i) {
    EXPECT_EQ(got[i].channel_id, want[i].channel) << i;
    EXPECT_EQ(got[i].sequence, want[i].seq) << i;
    EXPECT_EQ(got[i].log_time_ns, want[i].log) << i;
    EXPECT_EQ(got[i].publish_time_ns, want[i].pub) << i;
    EXPECT_EQ(got[i].data, want[i].data) << i;
  }
}

TEST(Mcap, RoundTrip) {
  const std::string path = dir("round_trip") + "/a.mcap";
  const auto want = write_small(path, 40);
  const Contents c = Reader::read(path);
  EXPECT_TRUE(c.complete);
  EXPECT_FALSE(c.truncated);
  EXPECT_TRUE(c.data_crc_checked);
  EXPECT_TRUE(c.summary_crc_checked);
  EXPECT_TRUE(c.has_summary);
  EXPECT_EQ(c.profile, "teleop");
  EXPECT_EQ(c.library, "teleop-mcap test");
  ASSERT_EQ(c.schemas.size(), 2u);
  EXPECT_EQ(c.schemas[0].id, 1);
  EXPECT_EQ(c.schemas[0].name, "pkg.A");
  EXPECT_EQ(c.schemas[0].encoding, "protobuf");
  EXPECT_EQ(c.schemas[0].data, std::string("\x0a\x03"
                                           "abc",
                                           5));
  EXPECT_EQ(c.schemas[1].name, "pkg.B");
  ASSERT_EQ(c.channels.size(), 3u);
  EXPECT_EQ(c.channels[0].topic, "/a");
  EXPECT_EQ(c.channels[0].schema_id, 1);
  EXPECT_EQ(c.channels[0].message_encoding, "protobuf");
  EXPECT_EQ(c.channels[0].metadata,
            (std::map<std::string, std::string>{{"side", "master"}, {"k", ""}}));
  EXPECT_EQ(c.channels[1].schema_id, 2);
  EXPECT_EQ(c.channels[2].schema_id, 0);
  EXPECT_EQ(c.channels[2].topic, "/raw");
  expect_messages(c.messages, want, want.size());
  EXPECT_EQ(c.chunks, 14u);  // 40 messages, 3 per 30 ms chunk
  EXPECT_NE(c.status.find("complete: 40 messages on 3 channels in 14 chunks"), std::string::npos)
      << c.status;
}

TEST(Mcap, EmptyFileAndUnusedChannels) {
  const std::string path = dir("empty") + "/e.mcap";
  {
    Writer w;
    w.open(path, "", "x");
    w.add_channel(w.add_schema("s", "protobuf", "d"), "/never", "protobuf");
  }  // the destructor closes
  const Contents c = Reader::read(path);
  EXPECT_TRUE(c.complete);
  EXPECT_TRUE(c.messages.empty());
  ASSERT_EQ(c.channels.size(), 1u);  // in the data section although no message used it
  EXPECT_EQ(c.schemas.size(), 1u);
}

TEST(Mcap, CrcsAgainstZlib) {
  const std::string known = "123456789";
  EXPECT_EQ(crc32(0, known.data(), known.size()), 0xCBF43926u);
  std::mt19937 rng(7);
  std::string random(100'000, '\0');
  for (char& ch : random) ch = static_cast<char>(rng());
  EXPECT_EQ(crc32(0, random.data(), random.size()), zcrc(random, 0, random.size()));
  EXPECT_EQ(crc32(crc32(0, random.data(), 333), random.data() + 333, random.size() - 333),
            zcrc(random, 0, random.size()));

  const std::string path = dir("crc") + "/c.mcap";
  write_small(path, 40);
  const std::string b = slurp(path);
  ASSERT_EQ(b.substr(0, 8), std::string("\x89MCAP0\r\n"));
  ASSERT_EQ(b.substr(b.size() - 8), std::string("\x89MCAP0\r\n"));
  const std::vector<Rec> recs = walk(b);
  ASSERT_GE(recs.size(), 3u);
  EXPECT_EQ(recs.front().op, 0x01);
  std::size_t chunks = 0, data_end = 0;
  for (const Rec& r : recs) {
    if (r.op == 0x06) {  // uncompressed_crc over the records field
      ++chunks;
      const std::size_t records = le(b, r.offset + 9 + 16, 8);
      const std::uint32_t stored = static_cast<std::uint32_t>(le(b, r.offset + 9 + 24, 4));
      EXPECT_EQ(le(b, r.offset + 9 + 28, 4), 0u);  // compression ""
      EXPECT_EQ(le(b, r.offset + 9 + 32, 8), records);
      EXPECT_EQ(stored, zcrc(b, r.offset + 9 + 40, records)) << "chunk at " << r.offset;
      EXPECT_EQ(r.offset + r.length, r.offset + 9 + 40 + records);
    }
    if (r.op == 0x0F) {
      data_end = r.offset;
      EXPECT_EQ(le(b, r.offset + 9, 4), zcrc(b, 0, r.offset));
    }
  }
  EXPECT_EQ(chunks, 14u);
  ASSERT_NE(data_end, 0u);
  const Rec& footer = recs.back();
  ASSERT_EQ(footer.op, 0x02);
  ASSERT_EQ(footer.length, 29u);
  ASSERT_EQ(footer.offset + 29 + 8, b.size());
  const std::size_t summary_start = le(b, footer.offset + 9, 8);
  const std::size_t summary_offset_start = le(b, footer.offset + 17, 8);
  EXPECT_EQ(summary_start, data_end + 13);
  EXPECT_EQ(le(b, footer.offset + 25, 4),
            zcrc(b, summary_start, footer.offset + 9 + 16 - summary_start));
  // The summary offsets point at whole groups of one opcode each, all of the summary covered.
  std::size_t covered = 0;
  for (const Rec& r : recs) {
    if (r.op != 0x0E) continue;
    EXPECT_GE(r.offset, summary_offset_start);
    const std::uint8_t op = static_cast<std::uint8_t>(b[r.offset + 9]);
    const std::size_t start = le(b, r.offset + 10, 8), length = le(b, r.offset + 18, 8);
    for (const Rec& g : recs) {
      if (g.offset >= start && g.offset < start + length) {
        EXPECT_EQ(g.op, op);
      }
    }
    covered += length;
  }
  EXPECT_EQ(covered, summary_offset_start - summary_start);
}

// Cut at every byte: no throw, the messages of the chunks wholly before the cut, in order.
TEST(Mcap, TruncatedAtEveryByte) {
  const std::string d = dir("truncated");
  const std::string path = d + "/full.mcap";
  const auto want = write_small(path, 12);
  const std::string b = slurp(path);
  const std::vector<Rec> recs = walk(b);
  const std::string cut = d + "/cut.mcap";
  for (std::size_t n = 0; n < b.size(); ++n) {
    spit(cut, b.substr(0, n));
    std::size_t expected = 0, chunks = 0;
    for (const Rec& r : recs) {
      if (r.op == 0x06 && r.offset + r.length <= n) {
        expected += r.messages;
        ++chunks;
      }
    }
    Contents c;
    ASSERT_NO_THROW(c = Reader::read(cut)) << "cut at " << n;
    EXPECT_TRUE(c.truncated) << n;
    EXPECT_FALSE(c.complete) << n;
    EXPECT_EQ(c.chunks, chunks) << n;
    expect_messages(c.messages, want, expected);
    EXPECT_EQ(c.status.rfind("recovered " + std::to_string(expected) + " messages", 0), 0u)
        << n << ": " << c.status;
    if (::testing::Test::HasFailure()) FAIL() << "cut at " << n << ": " << c.status;
  }
  spit(cut, b.substr(0, recs[3].offset + 100));
  std::cout << "a cut file: " << Reader::read(cut).status << "\n";
}

// Any one byte flipped in a complete file is an error (the CRCs, the framing, the magic).
TEST(Mcap, FlippedByteIsAnError) {
  const std::string d = dir("flipped");
  const std::string path = d + "/full.mcap";
  write_small(path, 12);
  const std::string b = slurp(path);
  const std::string bad = d + "/bad.mcap";
  for (std::size_t i = 0; i < b.size(); ++i) {
    std::string f = b;
    f[i] = static_cast<char>(f[i] ^ 0x10);
    spit(bad, f);
    EXPECT_THROW(Reader::read(bad), std::runtime_error) << "byte " << i << " flipped";
  }
  // A byte inside a chunk's records: the chunk's CRC, naming the chunk's offset.
  const std::vector<Rec> recs = walk(b);
  const Rec& chunk = recs[1];
  ASSERT_EQ(chunk.op, 0x06);
  std::string f = b;
  f[chunk.offset + 60] ^= 1;
  spit(bad, f);
  try {
    Reader::read(bad);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("CRC mismatch in the chunk at byte " +
                                         std::to_string(chunk.offset)),
              std::string::npos)
        << e.what();
    std::cout << "flipped: " << e.what() << "\n";
  }
}

// 1 kHz for 1 s: ten chunks of 100 messages, each spanning 99 ms, each on disk once the next
// message is 100 ms past its first.
TEST(Mcap, ChunksOf100msOfLogTime) {
  const std::string path = dir("chunk_time") + "/t.mcap";
  Writer w;
  w.open(path, "", "test");
  const auto ch = w.add_channel(0, "/x", "raw");
  const std::uint64_t t0 = 5'000'000'000;
  for (std::uint32_t k = 0; k < 1000; ++k) {
    w.write(ch, k, t0 + k * 1'000'000ull, t0, std::string(40, 'x'));
    if (k == 99) {
      EXPECT_EQ(w.chunks_written(), 0u);
    }
    if (k == 100) {  // the first chunk is in the file, not only in the writer's buffer
      EXPECT_EQ(w.chunks_written(), 1u);
      const std::string b = slurp(path);
      const std::vector<Rec> recs = walk(b);
      ASSERT_EQ(recs.size(), 3u);  // header, chunk, message index
      EXPECT_EQ(recs[1].messages, 100u);
      EXPECT_EQ(recs[2].op, 0x07);
      EXPECT_EQ(b.size(), recs[2].offset + recs[2].length);
    }
  }
  w.close();
  const std::string b = slurp(path);
  std::size_t chunks = 0;
  for (const Rec& r : walk(b)) {
    if (r.op != 0x06) continue;
    const std::uint64_t start = le(b, r.offset + 9, 8), end = le(b, r.offset + 17, 8);
    EXPECT_EQ(start, t0 + chunks * 100'000'000ull);
    EXPECT_EQ(end - start, 99'000'000u);
    EXPECT_EQ(r.messages, 100u);
    ++chunks;
  }
  EXPECT_EQ(chunks, 10u);
  EXPECT_EQ(Reader::read(path).messages.size(), 1000u);
}

// A writer process killed with SIGKILL while it writes a message every millisecond: the file reads
// as truncated, and what is lost is less than 100 ms of log time before the last message written
// (shared with the parent through an anonymous shared mapping).
TEST(Mcap, SigkillLosesLessThan100ms) {
  const std::string path = dir("sigkill") + "/k.mcap";
  void* shared = ::mmap(nullptr, sizeof(std::atomic<std::uint64_t>), PROT_READ | PROT_WRITE,
                        MAP_SHARED | MAP_ANONYMOUS, -1, 0);
  ASSERT_NE(shared, MAP_FAILED);
  auto* last = new (shared) std::atomic<std::uint64_t>(0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    Writer w;
    w.open(path, "", "sigkill test");
    const auto ch = w.add_channel(0, "/tick", "raw");
    const auto t0 = std::chrono::steady_clock::now();
    for (std::uint32_t k = 0;; ++k) {
      const auto ns =
          static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                         std::chrono::steady_clock::now() - t0)
                                         .count());
      w.write(ch, k, ns, ns, std::string(64, 'k'));
      last->store(ns);
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }
  // Killed once it has written 250 ms of log time (however loaded the machine), mid-chunk.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (last->load() < 250'000'000u + 37'000'000u && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  ::kill(child, SIGKILL);
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  const std::uint64_t last_written = last->load();
  ::munmap(shared, sizeof(std::atomic<std::uint64_t>));

  Contents c;
  ASSERT_NO_THROW(c = Reader::read(path));
  EXPECT_TRUE(c.truncated);
  ASSERT_FALSE(c.messages.empty()) << c.status;
  const std::uint64_t recovered = c.messages.back().log_time_ns;
  EXPECT_LT(last_written - recovered, 100'000'000u) << c.status;
  std::cout << "killed after a message at " << static_cast<double>(last_written) / 1e6
            << " ms: " << c.status << "; lost "
            << static_cast<double>(last_written - recovered) / 1e6 << " ms\n";
}

TEST(Mcap, ChunksByBytesAndFlush) {
  const std::string path = dir("chunk_bytes") + "/b.mcap";
  Writer w;
  Writer::Options o;
  o.chunk_bytes = 1000;
  w.open(path, "", "test", o);
  const auto ch = w.add_channel(0, "/x", "raw");
  for (std::uint32_t k = 0; k < 100; ++k) w.write(ch, k, k, k, std::string(100 - 31, 'y'));
  EXPECT_EQ(w.chunks_written(), 10u);  // 100-byte Message records, 10 to a chunk
  w.write(ch, 100, 100, 100, "z");
  w.flush();
  EXPECT_EQ(w.chunks_written(), 11u);
  EXPECT_EQ(std::filesystem::file_size(path), w.bytes_written());
  w.close();
  const Contents c = Reader::read(path);
  EXPECT_EQ(c.chunks, 11u);
  EXPECT_EQ(c.messages.size(), 101u);
}

TEST(Mcap, Errors) {
  const std::string d = dir("errors");
  Writer w;
  EXPECT_THROW(w.open(d + "/no/such/dir/x.mcap", "", ""), std::runtime_error);
  if (std::filesystem::exists("/dev/full")) {  // ENOSPC on every write
    Writer full;
    EXPECT_THROW(full.open("/dev/full", "", ""), std::runtime_error);
    EXPECT_FALSE(full.is_open());
  }
  const std::string path = d + "/ok.mcap";
  Writer ok;
  ok.open(path, "", "");
  EXPECT_THROW(ok.add_channel(3, "/x", ""), std::invalid_argument);
  EXPECT_THROW(ok.write(1, 0, 0, 0, ""), std::invalid_argument);
  ok.close();
  EXPECT_THROW(ok.write(1, 0, 0, 0, ""), std::logic_error);
  EXPECT_THROW(Reader::read(d + "/missing.mcap"), std::runtime_error);
  spit(d + "/junk.mcap", "not an mcap file at all");
  EXPECT_THROW(Reader::read(d + "/junk.mcap"), std::runtime_error);
}

// A write that fails mid-run (here: the file-size limit, EFBIG, as a full disk gives ENOSPC):
// the writer throws once, closes the file where it stood and is closed from then on; the file
// reads back up to its last complete chunk, never a chunk written twice or a footer over a gap.
TEST(Mcap, AWriteErrorMidRunLeavesACleanTruncatedFile) {
  const std::string path = dir("write_error") + "/w.mcap";
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {  // the child: a 20 kB file-size limit, SIGXFSZ ignored (the write fails instead)
    signal(SIGXFSZ, SIG_IGN);
    const rlimit lim{20000, 20000};
    setrlimit(RLIMIT_FSIZE, &lim);
    int code = 1;
    try {
      Writer w;
      w.open(path, "", "");
      const std::uint16_t c = w.add_channel(0, "/x", "raw");
      std::uint32_t k = 0;
      try {
        for (; k < 100000; ++k) w.write(c, k, 1000000ULL * k, 1000000ULL * k, std::string(100, 'a'));
      } catch (const std::runtime_error&) {
        code = w.is_open() ? 2 : 0;  // closed after the error
      }
      w.close();  // a no-op now, not a second footer
      try {
        w.write(c, k, 0, 0, "x");
        code = 3;
      } catch (const std::logic_error&) {
      }
    } catch (...) {
      code = 4;
    }
    _exit(code);
  }
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  ASSERT_EQ(WEXITSTATUS(status), 0) << "1: no error; 2: still open; 3: wrote after it; 4: threw";
  Contents c;
  ASSERT_NO_THROW(c = Reader::read(path));
  EXPECT_TRUE(c.truncated) << c.status;
  EXPECT_FALSE(c.complete);
  EXPECT_GT(c.messages.size(), 50u) << c.status;
  for (std::size_t i = 0; i < c.messages.size(); ++i) ASSERT_EQ(c.messages[i].sequence, i);
}

}  // namespace
}  // namespace teleop::mcap
