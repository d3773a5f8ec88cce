// Length-delimited protobuf record stream: writer and tolerant reader. The step message is built
// at run time from the field table (step_record.hpp) and its schema goes into the header, so a
// recording describes itself and a field added to the table needs no code here.
#include "teleop/recording/recording.hpp"

#include <fcntl.h>
#include <google/protobuf/descriptor.h>
#include <google/protobuf/descriptor.pb.h>
#include <google/protobuf/dynamic_message.h>
#include <google/protobuf/io/zero_copy_stream_impl.h>
#include <google/protobuf/util/delimited_message_util.h>
#include <unistd.h>

#include <stdexcept>

#include "recording.pb.h"

namespace teleop::recording {
namespace {

namespace gp = google::protobuf;
constexpr const char* kMagic = "teleop-recording";
constexpr std::uint32_t kFormatVersion = 2;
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

}  // namespace

struct Writer::Impl {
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

Writer::Writer(const std::string& path, const HeaderInfo& h) : impl_(std::make_unique<Impl>()) {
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
  pb::Header* hp = rec.mutable_header();
  hp->set_magic(kMagic);
  hp->set_format_version(kFormatVersion);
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
  gp::FileDescriptorSet set;
  *set.add_file() = schema;
  set.SerializeToString(hp->mutable_step_schema());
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
  gp::util::SerializeDelimitedToZeroCopyStream(rec, w.out.get());
}

Writer::~Writer() { close(); }

void Writer::write(const StepRecord& s) {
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

void Writer::flush() {
  if (impl_->out) impl_->out->Flush();
}

void Writer::close() {
  if (!impl_ || !impl_->out) return;
  pb::Record rec;
  rec.mutable_footer()->set_steps(impl_->steps);
  gp::util::SerializeDelimitedToZeroCopyStream(rec, impl_->out.get());
  impl_->out->Close();  // flushes and closes the descriptor
  impl_->out.reset();
  impl_->fd = -1;
}

Contents read(const std::string& path) {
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
  return c;
}

}  // namespace teleop::recording
