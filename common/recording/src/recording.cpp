// recording.mcap (teleop::mcap, the channels of teleop::channels) and the older length-delimited
// protobuf record stream (recording.pb): writers and tolerant readers. The step message is built
// at run time from the field table (step_record.hpp) and its schema goes into the file (MCAP: the
// step channels' Schema records; recording.pb: the header), so a recording describes itself and
// a field added to the table needs no code here.
#include "teleop/recording/recording.hpp"

#include <fcntl.h>
#include <google/protobuf/descriptor.h>
#include <google/protobuf/descriptor.pb.h>
#include <google/protobuf/dynamic_message.h>
#include <google/protobuf/io/zero_copy_stream_impl.h>
#include <google/protobuf/util/delimited_message_util.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <stdexcept>

#include "foxglove/FrameTransforms.pb.h"
#include "recording.pb.h"
#include "teleop/channels/channels.hpp"
#include "teleop/channels/channels.pb.h"
#include "teleop/mcap/mcap.hpp"

namespace teleop::recording {
namespace {

namespace gp = google::protobuf;
constexpr const char* kMagic = "teleop-recording";
constexpr std::uint32_t kFormatVersion = 2;      // recording.pb
constexpr std::uint32_t kMcapFormatVersion = 3;  // recording.mcap
constexpr char kMcapMagic[8] = {'\x89', 'M', 'C', 'A', 'P', '0', '\r', '\n'};
constexpr const char* kStepType = "teleop.recording.Step";

// The schema of the step message for the given sides: t = 1, then every table field of each
// side, numbered by its place in the table (stable whichever sides a file holds).
gp::FileDescriptorProto step_schema(bool master, bool slave) {
  gp::FileDescriptorProto file;
  file.set_name("teleop/recording/step.proto");
  file.set_package("teleop.recording");
  file.set_syntax("proto3");
  gp::DescriptorProto* msg = file.add_message_type();
  msg->set_name("Step");
  auto add = [msg](const std::string& name, int number, bool repeated) {
    gp::FieldDescriptorProto* f = msg->add_field();
    f->set_name(name);
    f->set_number(number);
    f->set_type(gp::FieldDescriptorProto::TYPE_DOUBLE);
    f->set_label(repeated ? gp::FieldDescriptorProto::LABEL_REPEATED
                          : gp::FieldDescriptorProto::LABEL_OPTIONAL);
  };
  add("t", 1, false);
  int index = 0;
  for (const Field& fd : kFields) {
    for (const Side s : kSides) {
      if (s == Side::kMaster ? master : slave)
        add(field_name(fd, s), 2 + 2 * index + static_cast<int>(s), fd.shape == Shape::kJoints);
    }
    ++index;
  }
  return file;
}

const char* sides_text(bool master, bool slave) {
  return master && slave ? "both" : master ? "master" : "slave";
}

// Where each table field of each side sits in a step message, or nullptr when the message has no
// such field. Format 1 names are looked up through their aliases.
struct Layout {
  const gp::FieldDescriptor* t = nullptr;
  const gp::FieldDescriptor* at[std::size(kFields)][2] = {};
};

// Format 1's names for a field of one side (its own networked fields were unsuffixed).
std::string legacy_name(const Field& f, Side s, Side producer, bool producer_is_side) {
  const std::string n = f.name;
  const bool m = s == Side::kMaster;
  const std::string sfx = m ? "m" : "s";
  if (n == "q" || n == "dq" || n == "e" || n == "de") return n + sfx;
  if (n == "S") return std::string("s") + sfx;
  if (n == "tau") return std::string("f") + sfx;
  if (n == "tau_ext") return m ? "fh" : "fe";
  if (n == "age") return m ? "dts" : "dtm";
  if (n == "delay") return m ? "dts_transport" : "dtm_transport";
  if (n == "mode" || n == "limits") return n + "_" + sfx;
  if (n == "w_norm") return std::string("w") + sfx + "_norm";
  if (!producer_is_side || s != producer) return "";  // zeros in teleop-sim's format 1 files
  if (n == "delay_est") return "dt_est_s";
  if (n == "lateness") return "lateness_s";
  if (n == "offset_est") return "offset_est_s";
  if (n == "remote_seq") return "remote_seq";
  return "";
}

Layout layout_of(const gp::Descriptor* d, const HeaderInfo& h) {
  Layout l;
  l.t = d->FindFieldByName("t");
  const bool legacy = h.format_version < 2;
  const bool is_side = h.producer == "teleop-master" || h.producer == "teleop-slave";
  const Side producer = h.producer == "teleop-slave" ? Side::kSlave : Side::kMaster;
  for (std::size_t i = 0; i < std::size(kFields); ++i) {
    for (const Side s : kSides) {
      const std::string name =
          legacy ? legacy_name(kFields[i], s, producer, is_side) : field_name(kFields[i], s);
      l.at[i][static_cast<int>(s)] = name.empty() ? nullptr : d->FindFieldByName(name);
    }
  }
  return l;
}

double get(const gp::Reflection* r, const gp::Message& m, const gp::FieldDescriptor* f, int index) {
  using C = gp::FieldDescriptor;
  if (f->is_repeated()) {
    if (index >= r->FieldSize(m, f)) return NAN;
    switch (f->cpp_type()) {
      case C::CPPTYPE_DOUBLE:
        return r->GetRepeatedDouble(m, f, index);
      default:
        return NAN;
    }
  }
  switch (f->cpp_type()) {
    case C::CPPTYPE_DOUBLE:
      return r->GetDouble(m, f);
    case C::CPPTYPE_UINT32:
      return r->GetUInt32(m, f);
    case C::CPPTYPE_INT64:
      return static_cast<double>(r->GetInt64(m, f));
    default:
      return NAN;
  }
}

StepRecord decode(const gp::Message& m, const Layout& l, const HeaderInfo& h) {
  const gp::Reflection* r = m.GetReflection();
  StepRecord s;
  s.t = l.t ? r->GetDouble(m, l.t) : NAN;
  for (const Side side : kSides) {
    const int si = static_cast<int>(side);
    s.present[si] = side == Side::kMaster ? h.has_master : h.has_slave;
    s.side[si] = absent_side();
    if (!s.present[si]) continue;
    for (std::size_t i = 0; i < std::size(kFields); ++i) {
      const gp::FieldDescriptor* f = l.at[i][si];
      if (!f) continue;
      for (int j = 0; j < width(kFields[i], h.dof); ++j)
        value(s.side[si], kFields[i], j) = get(r, m, f, j);
    }
  }
  return s;
}

HeaderInfo header_of(const pb::Header& p) {
  HeaderInfo h;
  h.software_version = p.software_version();
  h.producer = p.producer();
  h.scenario_path = p.scenario_path();
  h.scenario_text = p.scenario_text();
  h.controller = p.controller();
  h.dof = static_cast<int>(p.dof());
  h.step_s = p.step_s();
  h.seed = p.seed();
  h.start_unix_ns = p.start_unix_ns();
  h.late_from_s = p.late_from_s();
  h.settle_tol_rad = p.settle_tol_rad();
  h.bound_limit = p.bound_limit();
  h.log_period_s = p.log_period_s();
  h.format_version = static_cast<int>(p.format_version());
  h.has_scenario_summary = p.has_scenario();
  h.scenario_name = p.scenario().name();
  for (const pb::ScenarioWindow& w : p.scenario().windows())
    h.scenario_windows.push_back({w.t_start_s(), w.t_end_s(), w.kind()});
  h.master_length_m.assign(p.master_link_length_m().begin(), p.master_link_length_m().end());
  h.slave_length_m.assign(p.slave_link_length_m().begin(), p.slave_link_length_m().end());
  const std::string sides = p.sides();
  if (h.format_version < 2) {  // a side's format 1 file held zeros for the other side
    h.has_master = h.producer != "teleop-slave";
    h.has_slave = h.producer != "teleop-master";
  } else {
    h.has_master = sides != "slave";
    h.has_slave = sides != "master";
  }
  return h;
}

// The header message; the caller adds the step schema where it goes in the header.
pb::Header pb_header(const HeaderInfo& h, std::uint32_t format_version) {
  pb::Header header;
  pb::Header* hp = &header;
  hp->set_magic(kMagic);
  hp->set_format_version(format_version);
  hp->set_software_version(h.software_version);
  hp->set_producer(h.producer);
  hp->set_scenario_path(h.scenario_path);
  hp->set_scenario_text(h.scenario_text);
  hp->set_controller(h.controller);
  hp->set_dof(static_cast<std::uint32_t>(h.dof));
  hp->set_step_s(h.step_s);
  hp->set_seed(h.seed);
  hp->set_start_unix_ns(h.start_unix_ns);
  hp->set_late_from_s(h.late_from_s);
  hp->set_settle_tol_rad(h.settle_tol_rad);
  hp->set_bound_limit(h.bound_limit);
  hp->set_log_period_s(h.log_period_s);
  hp->set_sides(sides_text(h.has_master, h.has_slave));
  if (h.has_scenario_summary) {
    pb::ScenarioSummary* summary = hp->mutable_scenario();
    summary->set_name(h.scenario_name);
    for (const ScenarioWindow& window : h.scenario_windows) {
      pb::ScenarioWindow* pw = summary->add_windows();
      pw->set_t_start_s(window.t_start_s);
      pw->set_t_end_s(window.t_end_s);
      pw->set_kind(window.kind);
    }
  }
  for (const double l : h.master_length_m) hp->add_master_link_length_m(l);
  for (const double l : h.slave_length_m) hp->add_slave_link_length_m(l);
  return header;
}

}  // namespace

struct LegacyWriter::Impl {
  int fd = -1;
  std::unique_ptr<gp::io::FileOutputStream> out;
  gp::DescriptorPool pool;
  gp::DynamicMessageFactory factory{&pool};
  std::unique_ptr<gp::Message> step;  // reused, so its repeated fields keep their capacity
  Layout layout;
  HeaderInfo header;
  pb::Record record;
  std::string buffer;
  std::uint64_t steps = 0;
};

LegacyWriter::LegacyWriter(const std::string& path, const HeaderInfo& h)
    : impl_(std::make_unique<Impl>()) {
  Impl& w = *impl_;
  w.fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (w.fd < 0) throw std::runtime_error(path + ": cannot create the recording");
  w.out = std::make_unique<gp::io::FileOutputStream>(w.fd, 1 << 16);
  w.header = h;
  w.header.format_version = static_cast<int>(kFormatVersion);
  const gp::FileDescriptorProto schema = step_schema(h.has_master, h.has_slave);
  const gp::FileDescriptor* file = w.pool.BuildFile(schema);
  if (!file) throw std::logic_error("the step schema does not build");
  const gp::Descriptor* d = file->FindMessageTypeByName("Step");
  w.step.reset(w.factory.GetPrototype(d)->New());
  w.layout = layout_of(d, w.header);

  pb::Record rec;
  *rec.mutable_header() = pb_header(h, kFormatVersion);
  gp::FileDescriptorSet set;
  *set.add_file() = schema;
  set.SerializeToString(rec.mutable_header()->mutable_step_schema());
  gp::util::SerializeDelimitedToZeroCopyStream(rec, w.out.get());
}

LegacyWriter::~LegacyWriter() { close(); }

void LegacyWriter::write(const StepRecord& s) {
  Impl& w = *impl_;
  gp::Message& m = *w.step;
  const gp::Reflection* r = m.GetReflection();
  r->SetDouble(&m, w.layout.t, s.t);
  for (const Side side : kSides) {
    const int si = static_cast<int>(side);
    for (std::size_t i = 0; i < std::size(kFields); ++i) {
      const gp::FieldDescriptor* f = w.layout.at[i][si];
      if (!f) continue;
      const double* v = nullptr;
      if (kFields[i].joints) {
        v = (s.side[si].*kFields[i].joints).data();
        r->ClearField(&m, f);
        for (int j = 0; j < w.header.dof; ++j) r->AddDouble(&m, f, v[j]);
      } else {
        r->SetDouble(&m, f, s.side[si].*kFields[i].scalar);
      }
    }
  }
  m.SerializeToString(&w.buffer);
  w.record.set_step_data(w.buffer);
  gp::util::SerializeDelimitedToZeroCopyStream(w.record, w.out.get());
  ++w.steps;
}

void LegacyWriter::flush() {
  if (impl_->out) impl_->out->Flush();
}

void LegacyWriter::close() {
  if (!impl_ || !impl_->out) return;
  pb::Record rec;
  rec.mutable_footer()->set_steps(impl_->steps);
  gp::util::SerializeDelimitedToZeroCopyStream(rec, impl_->out.get());
  impl_->out->Close();  // flushes and closes the descriptor
  impl_->out.reset();
  impl_->fd = -1;
}

namespace {

Contents read_pb(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw std::runtime_error(path + ": cannot open the recording");
  gp::io::FileInputStream in(fd);
  in.SetCloseOnDelete(true);
  Contents c;
  pb::Record rec;
  bool clean_eof = false;
  if (!gp::util::ParseDelimitedFromZeroCopyStream(&rec, &in, &clean_eof) || !rec.has_header() ||
      rec.header().magic() != kMagic) {
    throw std::runtime_error(path + ": not a teleop recording (no header)");
  }
  c.header = header_of(rec.header());

  // The step message: format 2's own schema, or format 1's compiled LegacyStep.
  gp::DescriptorPool pool;
  gp::DynamicMessageFactory factory(&pool);
  const gp::Descriptor* d = pb::LegacyStep::descriptor();
  if (c.header.format_version >= 2) {
    gp::FileDescriptorSet set;
    if (!set.ParseFromString(rec.header().step_schema()) || set.file_size() != 1)
      throw std::runtime_error(path + ": the header's step schema does not parse");
    const gp::FileDescriptor* file = pool.BuildFile(set.file(0));
    d = file ? pool.FindMessageTypeByName(kStepType) : nullptr;
    if (!d) throw std::runtime_error(path + ": the header's step schema has no " + kStepType);
  }
  const Layout layout = layout_of(d, c.header);
  std::unique_ptr<gp::Message> step;
  if (c.header.format_version >= 2) step.reset(factory.GetPrototype(d)->New());

  while (true) {
    clean_eof = false;
    rec.Clear();  // parsing merges into the message
    if (!gp::util::ParseDelimitedFromZeroCopyStream(&rec, &in, &clean_eof)) {
      c.truncated = !clean_eof;
      break;
    }
    if (rec.has_footer()) {
      c.complete = true;
      break;
    }
    if (rec.has_step()) {
      c.steps.push_back(decode(rec.step(), layout, c.header));
    } else if (rec.has_step_data() && step) {
      step->Clear();
      if (!step->ParseFromString(rec.step_data())) {
        c.truncated = true;
        break;
      }
      c.steps.push_back(decode(*step, layout, c.header));
    }  // else a newer record kind: skip it
  }
  c.status = std::string(c.complete    ? "complete"
                         : c.truncated ? "truncated inside a record"
                                       : "no footer") +
             ": " + std::to_string(c.steps.size()) + " steps (recording.pb, format " +
             std::to_string(c.header.format_version) + ")";
  return c;
}

// recording.mcap: the header on /session/header, each side's steps on /<side>/step (a step
// message of that side's fields), joined back into StepRecords on their log time.
Contents read_mcap(const std::string& path) {
  const mcap::Contents m = mcap::Reader::read(path);
  Contents c;
  std::uint16_t header_channel = 0;
  for (const mcap::Channel& ch : m.channels)
    if (ch.topic == channels::kSessionHeaderTopic) header_channel = ch.id;
  const mcap::Message* header_msg = nullptr;
  for (const mcap::Message& msg : m.messages) {
    if (header_channel != 0 && msg.channel_id == header_channel) {
      header_msg = &msg;
      break;
    }
  }
  pb::Header hp;
  if (!header_msg || !hp.ParseFromString(header_msg->data) || hp.magic() != kMagic)
    throw std::runtime_error(path + ": not a teleop recording (no " +
                             channels::kSessionHeaderTopic + " message; " + m.status + ")");
  c.header = header_of(hp);

  // Each step channel's message type, built from its own Schema record.
  struct StepChannel {
    std::unique_ptr<gp::DescriptorPool> pool;
    std::unique_ptr<gp::DynamicMessageFactory> factory;
    std::unique_ptr<gp::Message> msg;
    Layout layout;
    Side side = Side::kMaster;
  };
  std::map<std::uint16_t, StepChannel> steps;
  for (const mcap::Channel& ch : m.channels) {
    Side side;
    if (ch.topic == channels::topic(Side::kMaster, channels::Stream::kStep))
      side = Side::kMaster;
    else if (ch.topic == channels::topic(Side::kSlave, channels::Stream::kStep))
      side = Side::kSlave;
    else
      continue;
    const mcap::Schema* schema = nullptr;
    for (const mcap::Schema& sc : m.schemas)
      if (sc.id == ch.schema_id) schema = &sc;
    gp::FileDescriptorSet set;
    if (!schema || !set.ParseFromString(schema->data))
      throw std::runtime_error(path + ": the schema of " + ch.topic + " does not parse");
    StepChannel sc;
    sc.side = side;
    sc.pool = std::make_unique<gp::DescriptorPool>();
    for (const gp::FileDescriptorProto& f : set.file()) sc.pool->BuildFile(f);
    const gp::Descriptor* d = sc.pool->FindMessageTypeByName(schema->name);
    if (!d)
      throw std::runtime_error(path + ": the schema of " + ch.topic + " has no " + schema->name);
    sc.factory = std::make_unique<gp::DynamicMessageFactory>(sc.pool.get());
    sc.msg.reset(sc.factory->GetPrototype(d)->New());
    sc.layout = layout_of(d, c.header);
    steps.emplace(ch.id, std::move(sc));
  }

  // The messages of a step are written together, master first; a step of a side is joined to
  // the last step read if that has the same log time and not yet that side.
  std::uint64_t last_time = 0;
  std::array<bool, 2> filled{};
  for (const mcap::Message& msg : m.messages) {
    const auto it = steps.find(msg.channel_id);
    if (it == steps.end()) continue;
    StepChannel& sc = it->second;
    sc.msg->Clear();
    if (!sc.msg->ParseFromString(msg.data))
      throw std::runtime_error(path + ": a " + std::string(to_string(sc.side)) +
                               " step message at log time " + std::to_string(msg.log_time_ns) +
                               " ns does not parse");
    const int si = static_cast<int>(sc.side);
    const StepRecord s = decode(*sc.msg, sc.layout, c.header);
    if (!c.steps.empty() && msg.log_time_ns == last_time && !filled[static_cast<std::size_t>(si)]) {
      c.steps.back().side[static_cast<std::size_t>(si)] = s.side[static_cast<std::size_t>(si)];
    } else {
      c.steps.push_back(s);
      filled = {};
    }
    filled[static_cast<std::size_t>(si)] = true;
    last_time = msg.log_time_ns;
  }
  c.complete = m.complete;
  c.truncated = m.truncated;
  c.status = m.status + " (" + std::to_string(c.steps.size()) + " steps)";
  return c;
}

}  // namespace

std::string path_in(const std::string& dir) {
  const std::filesystem::path d(dir);
  if (!std::filesystem::exists(d / kFileName) && std::filesystem::exists(d / kOldFileName))
    return (d / kOldFileName).string();
  return (d / kFileName).string();
}

Contents read(const std::string& path) {
  char magic[sizeof kMcapMagic] = {};
  {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw std::runtime_error(path + ": cannot open the recording");
    in.read(magic, sizeof magic);
  }
  if (std::memcmp(magic, kMcapMagic, sizeof magic) == 0) return read_mcap(path);
  return read_pb(path);
}

// recording.mcap ----------------------------------------------------------------------------

struct Writer::Impl {
  mcap::Writer out;
  HeaderInfo header;
  // Per side (both in teleop-sim, one in a networked side's file).
  struct SideOut {
    bool on = false;
    std::unique_ptr<gp::DescriptorPool> pool;
    std::unique_ptr<gp::DynamicMessageFactory> factory;
    std::unique_ptr<gp::Message> step;  // reused, so its repeated fields keep their capacity
    Layout layout;
    std::uint16_t step_ch = 0, state_ch = 0, tf_ch = 0, safety_ch = 0, external_ch = 0, link_ch = 0;
    std::vector<double> length_m;
    double mode = 0.0;
    double remote_seq = -1.0;
    double t_send = NAN;  // of the last sample written to the link channel
    bool first = true;
  };
  std::array<SideOut, 2> side;
  std::vector<std::uint32_t> seq;  // per channel id: the next message's sequence number
  std::int64_t tf_every = 10;      // steps between two frames messages (10 ms)
  std::uint64_t steps = 0;
  channels::JointState state;
  channels::SafetyEvent event;
  channels::LinkSample link;
  channels::ExternalInput external;
  foxglove::FrameTransforms tf;
  std::string buffer;

  void put(std::uint16_t channel, std::uint64_t t_ns, const gp::Message& m) {
    m.SerializeToString(&buffer);
    if (seq.size() <= channel) seq.resize(channel + 1u, 0);
    out.write(channel, seq[channel]++, t_ns, t_ns, buffer);
  }
  std::uint16_t channel(std::uint16_t schema, const std::string& topic) {
    return out.add_channel(schema, topic, channels::kEncoding);
  }
};

Writer::Writer(const std::string& path, const HeaderInfo& h) : impl_(std::make_unique<Impl>()) {
  Impl& w = *impl_;
  w.header = h;
  w.header.format_version = static_cast<int>(kMcapFormatVersion);
  try {
    w.out.open(path, "", std::string("teleop ") + h.software_version);
  } catch (const std::exception&) {
    throw std::runtime_error(path + ": cannot create the recording");
  }
  if (h.step_s > 0.0) w.tf_every = std::max<std::int64_t>(1, std::llround(0.01 / h.step_s));
  auto schema = [&](const gp::Descriptor* d) {
    return w.out.add_schema(d->full_name(), channels::kEncoding, channels::descriptor_set(d));
  };
  const std::uint16_t header_schema = schema(pb::Header::descriptor());
  const std::uint16_t header_ch = w.channel(header_schema, channels::kSessionHeaderTopic);
  const std::uint16_t state_schema = schema(channels::JointState::descriptor());
  const std::uint16_t tf_schema = schema(foxglove::FrameTransforms::descriptor());
  const std::uint16_t safety_schema = schema(channels::SafetyEvent::descriptor());
  const std::uint16_t external_schema = schema(channels::ExternalInput::descriptor());
  const std::uint16_t link_schema = schema(channels::LinkSample::descriptor());
  for (const Side s : kSides) {
    Impl::SideOut& so = w.side[static_cast<std::size_t>(s)];
    so.on = s == Side::kMaster ? h.has_master : h.has_slave;
    if (!so.on) continue;
    // This side's step message: its fields of the table (numbered as in a file of both sides).
    const gp::FileDescriptorProto file = step_schema(s == Side::kMaster, s == Side::kSlave);
    so.pool = std::make_unique<gp::DescriptorPool>();
    const gp::FileDescriptor* fd = so.pool->BuildFile(file);
    if (!fd) throw std::logic_error("the step schema does not build");
    const gp::Descriptor* d = fd->FindMessageTypeByName("Step");
    so.factory = std::make_unique<gp::DynamicMessageFactory>(so.pool.get());
    so.step.reset(so.factory->GetPrototype(d)->New());
    so.layout = layout_of(d, w.header);
    gp::FileDescriptorSet set;
    *set.add_file() = file;
    const std::uint16_t step_schema_id =
        w.out.add_schema(kStepType, channels::kEncoding, set.SerializeAsString());
    so.step_ch = w.channel(step_schema_id, channels::topic(s, channels::Stream::kStep));
    so.state_ch = w.channel(state_schema, channels::topic(s, channels::Stream::kState));
    so.length_m = s == Side::kMaster ? h.master_length_m : h.slave_length_m;
    if (static_cast<int>(so.length_m.size()) >= h.dof && h.dof > 0)
      so.tf_ch = w.channel(tf_schema, channels::topic(s, channels::Stream::kTf));
    so.safety_ch = w.channel(safety_schema, channels::topic(s, channels::Stream::kSafety));
    if (s == Side::kMaster)  // the operator's input; the slave's F_e is in its step record
      so.external_ch = w.channel(external_schema, channels::topic(s, channels::Stream::kExternal));
    so.link_ch = w.channel(link_schema, channels::link_topic_received_by(s));
  }
  w.put(header_ch, 0, pb_header(w.header, kMcapFormatVersion));
  w.out.flush();  // the header is in the file from the start
}

Writer::~Writer() {
  try {
    close();
  } catch (...) {  // a destructor does not throw; close() reports it to a caller who asks
  }
}

namespace {
const char* mode_name(double mode) {
  return mode == 1.0 ? "safe_hold" : mode == 2.0 ? "resuming" : "normal";
}
const char* mode_reason(double from, double to) {
  if (to == 1.0) return "entered the safe hold (side.json and the side's log say why)";
  if (to == 2.0) return "leaving the safe hold: resuming";
  if (from == 2.0) return "resumed: normal operation";
  if (from == 1.0) return "left the safe hold";
  return "";
}
}  // namespace

void Writer::write(const StepRecord& s) {
  Impl& w = *impl_;
  const int dof = w.header.dof;
  const std::uint64_t t_ns = s.t > 0.0 ? static_cast<std::uint64_t>(std::llround(s.t * 1e9)) : 0;
  const std::int64_t k = w.header.step_s > 0.0 ? std::llround(s.t / w.header.step_s) : 0;
  for (const Side side : kSides) {
    Impl::SideOut& so = w.side[static_cast<std::size_t>(side)];
    if (!so.on) continue;
    const int si = static_cast<int>(side);
    const SideRecord& r = s.side[static_cast<std::size_t>(si)];
    // The step record.
    gp::Message& m = *so.step;
    const gp::Reflection* refl = m.GetReflection();
    refl->SetDouble(&m, so.layout.t, s.t);
    for (std::size_t i = 0; i < std::size(kFields); ++i) {
      const gp::FieldDescriptor* f = so.layout.at[i][si];
      if (!f) continue;
      if (kFields[i].joints) {
        const double* v = (r.*kFields[i].joints).data();
        refl->ClearField(&m, f);
        for (int j = 0; j < dof; ++j) refl->AddDouble(&m, f, v[j]);
      } else {
        refl->SetDouble(&m, f, r.*kFields[i].scalar);
      }
    }
    w.put(so.step_ch, t_ns, m);

    // The state as the side sends it.
    channels::JointState& st = w.state;
    st.set_side(to_string(side));
    st.set_seq(static_cast<std::uint64_t>(std::max<std::int64_t>(0, k)));
    st.set_t_send(s.t);
    st.set_flags(r.mode == 1.0 ? 1u : r.mode == 2.0 ? 4u : 0u);
    st.set_dof(static_cast<std::uint32_t>(dof));
    auto fill = [dof](gp::RepeatedField<double>* to, const Joints& from) {
      to->Clear();
      for (int j = 0; j < dof; ++j) to->Add(from[static_cast<std::size_t>(j)]);
    };
    fill(st.mutable_q(), r.q);
    fill(st.mutable_dq(), r.dq);
    fill(st.mutable_ddq(), r.ddq);
    fill(st.mutable_tau(), r.tau);
    fill(st.mutable_wave(), r.wave);
    fill(st.mutable_energy(), r.energy);
    w.put(so.state_ch, t_ns, st);

    if (so.external_ch != 0) {
      w.external.set_t(s.t);
      w.external.set_side(to_string(side));
      fill(w.external.mutable_tau_ext(), r.tau_ext);
      w.external.clear_op_in();
      w.external.clear_q_ref();
      if (std::isfinite(r.op_age)) {  // a console's input has arrived
        fill(w.external.mutable_op_in(), r.op_in);
        fill(w.external.mutable_q_ref(), r.q_ref);
      }
      const unsigned bits = std::isfinite(r.op_flags) ? static_cast<unsigned>(r.op_flags) : 0u;
      w.external.set_fresh((bits & 1u) != 0);
      w.external.set_engaged((bits & 2u) != 0);
      w.external.set_stop((bits & 4u) != 0);
      w.external.set_stop_latched((bits & 8u) != 0);
      w.put(so.external_ch, t_ns, w.external);
    }

    if (so.tf_ch != 0 && (so.first || k % w.tf_every == 0)) {
      channels::arm_transforms(side, dof, r.q.data(), so.length_m.data(), t_ns, &w.tf);
      w.put(so.tf_ch, t_ns, w.tf);
    }

    if (r.mode != so.mode || (so.first && r.mode != 0.0)) {
      channels::SafetyEvent& ev = w.event;
      ev.set_t(s.t);
      ev.set_side(to_string(side));
      ev.set_mode(static_cast<std::uint32_t>(r.mode));
      ev.set_mode_name(mode_name(r.mode));
      ev.set_previous_mode(static_cast<std::uint32_t>(so.mode));
      ev.set_reason(mode_reason(so.mode, r.mode));
      ev.set_limits(static_cast<std::uint32_t>(r.limits));
      w.put(so.safety_ch, t_ns, ev);
      so.mode = r.mode;
    }

    // The incoming direction's sample in use, once per sample: when a new one is in use (its
    // seq, or in teleop-sim, which has none, its send time t - age changed).
    const double t_send = std::isfinite(r.age) ? s.t - r.age : NAN;
    const bool new_sample = r.remote_seq >= 0.0
                                ? r.remote_seq != so.remote_seq
                                : std::isfinite(t_send) && !(std::abs(t_send - so.t_send) < 1e-12);
    if (new_sample) {
      channels::LinkSample& l = w.link;
      l.set_direction(channels::direction_received_by(side));
      l.set_seq(r.remote_seq >= 0.0 ? static_cast<std::uint64_t>(r.remote_seq) : 0u);
      l.set_t(s.t);
      l.set_age(r.age);
      l.set_t_send(t_send);
      l.set_delay(r.delay);
      l.set_t_recv(t_send + r.delay);
      l.set_delay_est(r.delay_est);
      l.set_dropped(false);
      w.put(so.link_ch, t_ns, l);
      so.remote_seq = r.remote_seq;
      so.t_send = t_send;
    }
    so.first = false;
  }
  ++w.steps;
}

void Writer::flush() {
  if (impl_->out.is_open()) impl_->out.flush();
}

void Writer::close() {
  if (impl_ && impl_->out.is_open()) impl_->out.close();
}

std::uint64_t Writer::bytes_written() const { return impl_->out.bytes_written(); }

}  // namespace teleop::recording
