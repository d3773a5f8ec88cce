// Writes the MCAP file that tests/npm/read_mcap.mjs opens with npm's @mcap/core: real messages of
// the project (recording.proto's Header, LegacyStep and Footer), each schema a serialized
// google.protobuf.FileDescriptorSet of recording.proto and its dependencies, four channels,
// 1 kHz steps over 650 ms (seven chunks); a copy cut in the middle of the fourth chunk; and
// expected.json: every message as protobuf's own JSON mapping prints it, which chunks the cut
// copy keeps whole, and what teleop::mcap::Reader says of both files.
// With --read it goes the other way: teleop::mcap::Reader reads a file npm's McapWriter wrote and
// prints, as JSON, what it found and every message decoded from the file's own schemas.
//
// usage: teleop-mcap-npm-writer OUT_DIR
//        teleop-mcap-npm-writer --read FILE OUT_JSON
#include <google/protobuf/descriptor.pb.h>
#include <google/protobuf/dynamic_message.h>
#include <google/protobuf/util/json_util.h>

#include <cmath>
#include <fstream>
#include <iostream>
#include <iterator>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "recording.pb.h"
#include "teleop/mcap/mcap.hpp"

namespace {

namespace gp = google::protobuf;
namespace pb = teleop::recording::pb;

// The file of `d` and every file it imports, dependencies first.
void add_file(const gp::FileDescriptor* f, std::set<std::string>& seen, gp::FileDescriptorSet& s) {
  if (!seen.insert(f->name()).second) return;
  for (int i = 0; i < f->dependency_count(); ++i) add_file(f->dependency(i), seen, s);
  f->CopyTo(s.add_file());
}

std::string schema_of(const gp::Descriptor* d) {
  gp::FileDescriptorSet set;
  std::set<std::string> seen;
  add_file(d->file(), seen, set);
  return set.SerializeAsString();
}

std::string json(const gp::Message& m) {
  gp::util::JsonPrintOptions o;
  o.preserve_proto_field_names = true;
  o.always_print_primitive_fields = true;
  std::string out;
  if (!gp::util::MessageToJsonString(m, &out, o).ok()) throw std::runtime_error("json");
  return out;
}

std::string quote(const std::string& s) {
  std::string o = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    if (static_cast<unsigned char>(c) < 0x20) {
      char b[8];
      std::snprintf(b, sizeof b, "\\u%04x", c);
      o += b;
    } else {
      o += c;
    }
  }
  return o + "\"";
}

struct Expected {
  std::string topic;
  std::uint32_t sequence;
  std::uint64_t log, pub;
  std::string value;  // JSON
};

// A protobuf schema of the file, ready to parse its messages.
struct Decoder {
  gp::DescriptorPool pool;
  gp::DynamicMessageFactory factory{&pool};
  const gp::Message* prototype = nullptr;
};

int read_file(const std::string& file, const std::string& out) {
  const teleop::mcap::Contents c = teleop::mcap::Reader::read(file);
  std::cout << "teleop::mcap::Reader, " << file << ": " << c.status << "\n";
  std::map<std::uint16_t, std::unique_ptr<Decoder>> decoders;  // by schema id
  for (const auto& s : c.schemas) {
    if (s.encoding != "protobuf") continue;
    auto d = std::make_unique<Decoder>();
    gp::FileDescriptorSet set;
    if (!set.ParseFromString(s.data)) throw std::runtime_error("schema " + s.name + ": no set");
    for (const auto& f : set.file()) d->pool.BuildFile(f);
    const gp::Descriptor* type = d->pool.FindMessageTypeByName(s.name);
    if (!type) throw std::runtime_error("schema " + s.name + ": no such message in its set");
    d->prototype = d->factory.GetPrototype(type);
    decoders[s.id] = std::move(d);
  }
  std::map<std::uint16_t, const Decoder*> by_channel;
  std::ofstream j(out);
  j << std::boolalpha;
  j << "{\n\"status\": " << quote(c.status) << ", \"complete\": " << c.complete
    << ", \"truncated\": " << c.truncated << ", \"chunks\": " << c.chunks << ",\n\"channels\": [";
  const char* sep = "";
  for (const auto& ch : c.channels) {
    const auto d = decoders.find(ch.schema_id);
    by_channel[ch.id] = d == decoders.end() ? nullptr : d->second.get();
    j << sep << "\n  {\"id\": " << ch.id << ", \"topic\": " << quote(ch.topic) << "}";
    sep = ",";
  }
  j << "],\n\"messages\": [";
  sep = "";
  for (const auto& m : c.messages) {
    j << sep << "\n  {\"channel\": " << m.channel_id << ", \"sequence\": " << m.sequence
      << ", \"log_time\": \"" << m.log_time_ns << "\", \"publish_time\": \"" << m.publish_time_ns
      << "\", \"value\": ";
    const Decoder* d = by_channel.count(m.channel_id) ? by_channel[m.channel_id] : nullptr;
    std::unique_ptr<gp::Message> msg(d ? d->prototype->New() : nullptr);
    if (msg && msg->ParseFromString(m.data)) {
      j << json(*msg);
    } else {
      j << "null";
    }
    j << "}";
    sep = ",";
  }
  j << "\n]}\n";
  return j ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 4 && std::string(argv[1]) == "--read") {
    try {
      return read_file(argv[2], argv[3]);
    } catch (const std::exception& e) {
      std::cerr << "teleop-mcap-npm-writer: " << e.what() << "\n";
      return 1;
    }
  }
  if (argc != 2) {
    std::cerr << "usage: teleop-mcap-npm-writer OUT_DIR | --read FILE OUT_JSON\n";
    return 2;
  }
  const std::string dir = argv[1];
  const std::string path = dir + "/teleop.mcap", cut_path = dir + "/teleop-cut.mcap";
  try {
    teleop::mcap::Writer w;
    w.open(path, "", "teleop-mcap (tests/npm)");
    const auto header_schema = w.add_schema(pb::Header::descriptor()->full_name(), "protobuf",
                                            schema_of(pb::Header::descriptor()));
    const auto step_schema = w.add_schema(pb::LegacyStep::descriptor()->full_name(), "protobuf",
                                          schema_of(pb::LegacyStep::descriptor()));
    const auto footer_schema = w.add_schema(pb::Footer::descriptor()->full_name(), "protobuf",
                                            schema_of(pb::Footer::descriptor()));
    const auto ch_header = w.add_channel(header_schema, "/session/header", "protobuf");
    const auto ch_master =
        w.add_channel(step_schema, "/master/step", "protobuf", {{"side", "master"}});
    const auto ch_slave =
        w.add_channel(step_schema, "/slave/step", "protobuf", {{"side", "slave"}});
    const auto ch_footer = w.add_channel(footer_schema, "/session/footer", "protobuf");
    const std::string topics[] = {"", "/session/header", "/master/step", "/slave/step",
                                  "/session/footer"};

    std::vector<Expected> expected;
    std::string bytes;
    auto put = [&](std::uint16_t ch, std::uint32_t seq, std::uint64_t log, std::uint64_t pub,
                   const gp::Message& m) {
      m.SerializeToString(&bytes);
      w.write(ch, seq, log, pub, bytes);
      expected.push_back({topics[ch], seq, log, pub, json(m)});
    };
    struct ChunkEnd {
      std::uint64_t offset;
      std::size_t messages;
    };
    std::vector<ChunkEnd> ends;  // where each chunk (and its message indexes) ended
    auto note_chunks = [&](std::uint32_t before, std::size_t messages_before) {
      if (w.chunks_written() != before) ends.push_back({w.bytes_written(), messages_before});
    };

    const std::uint64_t t0 = 1'766'000'000'000'000'000ull;  // a CLOCK_REALTIME in 2025
    pb::Header h;
    h.set_magic("teleop-recording");
    h.set_format_version(1);
    h.set_software_version("mcap-test \xce\x94t");
    h.set_producer("teleop-sim");
    h.set_scenario_text("dof: 2\ncontroller: AFTC\n");
    h.set_controller("aftc");
    h.set_dof(2);
    h.set_step_s(0.001);
    h.set_seed(18'446'744'073'709'551'000ull);  // beyond 2^53: a uint64 as a string in JSON
    h.set_start_unix_ns(-1'234'567'890'123'456'789ll);
    h.set_step_schema(std::string("\x00\xff\x10 bytes", 9));
    h.set_sides("both");
    put(ch_header, 0, t0, t0 - 5, h);

    pb::LegacyStep s;
    constexpr int kSteps = 650;
    for (int k = 0; k < kSteps; ++k) {
      const double t = k * 0.001;
      for (const bool master : {true, false}) {
        s.Clear();
        s.set_t(t);
        for (int j = 0; j < 2; ++j) {
          const double q = std::sin(2 * M_PI * 0.5 * t + j) * (master ? 1.0 : 0.98);
          (master ? s.add_qm(q) : s.add_qs(q));
          (master ? s.add_dqm(std::cos(t + j) / 3) : s.add_dqs(std::cos(t - j) / 7));
          s.add_fm(1e-9 * k * (j + 1));
          s.add_fs(-123456.789 * (j + 1));
        }
        s.set_dtm(0.1 + 1e-6 * k);
        s.set_wm_norm(k == 0 ? 0.0 : 1.0 / k);
        s.set_remote_seq(master ? k - 100 : -1);
        s.set_mode_m(master ? static_cast<std::uint32_t>(k % 3) : 0u);
        s.set_limits_s(master ? 0u : 4294967295u);
        const std::uint64_t log = t0 + 1'000'000ull * static_cast<std::uint64_t>(k) + 250'000;
        const std::uint32_t before = w.chunks_written();
        const std::size_t messages_before = expected.size();
        put(master ? ch_master : ch_slave, static_cast<std::uint32_t>(k), log,
            log - 150'000 * (master ? 1 : 2), s);
        note_chunks(before, messages_before);
      }
    }
    pb::Footer f;
    f.set_steps(kSteps);
    put(ch_footer, 1, t0 + 1'000'000ull * kSteps, t0 + 1'000'000ull * kSteps, f);
    const std::uint32_t chunks = w.chunks_written() + 1;  // with the one close() writes
    const std::uint64_t messages = w.messages_written();
    w.close();
    const std::uint64_t size = w.bytes_written();

    // The cut copy: the first three chunks whole, then half of the fourth.
    if (ends.size() < 4) throw std::runtime_error("fewer chunks than the test needs");
    const std::uint64_t cut = ends[2].offset + (ends[3].offset - ends[2].offset) / 2;
    std::ifstream in(path, std::ios::binary);
    std::string all{std::istreambuf_iterator<char>(in), {}};
    std::ofstream(cut_path, std::ios::binary).write(all.data(), static_cast<std::streamsize>(cut));

    const teleop::mcap::Contents full = teleop::mcap::Reader::read(path);
    const teleop::mcap::Contents part = teleop::mcap::Reader::read(cut_path);
    std::cout << "teleop::mcap::Reader, " << path << ": " << full.status << "\n";
    std::cout << "teleop::mcap::Reader, " << cut_path << ": " << part.status << "\n";

    std::ofstream j(dir + "/expected.json");
    j << "{\n\"file\": " << quote(path) << ",\n\"size\": " << size << ",\n\"chunks\": " << chunks
      << ",\n\"messages\": " << messages << ",\n\"channels\": [";
    const char* sep = "";
    for (const auto& c : full.channels) {
      std::size_t count = 0;
      for (const auto& e : expected) count += e.topic == c.topic;
      j << sep << "\n  {\"id\": " << c.id << ", \"topic\": " << quote(c.topic)
        << ", \"schema\": " << quote(full.schemas.at(c.schema_id - 1).name)
        << ", \"count\": " << count << "}";
      sep = ",";
    }
    j << "],\n\"cut\": {\"file\": " << quote(cut_path) << ", \"size\": " << cut
      << ", \"whole_chunks\": 3, \"messages\": " << ends[2].messages
      << ", \"teleop_reader_messages\": " << part.messages.size()
      << ", \"teleop_reader_status\": " << quote(part.status) << "},\n";
    j << "\"teleop_reader_status\": " << quote(full.status) << ",\n\"expected\": [";
    sep = "";
    for (const auto& e : expected) {
      j << sep << "\n  {\"topic\": " << quote(e.topic) << ", \"sequence\": " << e.sequence
        << ", \"log_time\": \"" << e.log << "\", \"publish_time\": \"" << e.pub
        << "\", \"value\": " << e.value << "}";
      sep = ",";
    }
    j << "\n]}\n";
    if (!j) throw std::runtime_error(dir + "/expected.json: cannot write");
  } catch (const std::exception& e) {
    std::cerr << "teleop-mcap-npm-writer: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
