// Length-delimited protobuf record stream: writer and tolerant reader.
#include "teleop/recording/recording.hpp"

#include <fcntl.h>
#include <google/protobuf/io/zero_copy_stream_impl.h>
#include <google/protobuf/util/delimited_message_util.h>
#include <unistd.h>

#include <stdexcept>

#include "recording.pb.h"

namespace teleop::recording {
namespace {

namespace gp = google::protobuf;
constexpr const char* kMagic = "teleop-recording";
constexpr std::uint32_t kFormatVersion = 1;

void put(gp::RepeatedField<double>* dst, const std::vector<double>& src) {
  dst->Clear();
  dst->Add(src.begin(), src.end());
}

std::vector<double> get(const gp::RepeatedField<double>& src) {
  return std::vector<double>(src.begin(), src.end());
}

}  // namespace

void StepRecord::resize(int dof) {
  for (std::vector<double>* v :
       {&qm, &qs, &dqm, &dqs, &em, &es, &dem, &des, &sm, &ss, &fm, &fs, &fh, &fe}) {
    v->assign(static_cast<size_t>(dof), 0.0);
  }
}

struct Writer::Impl {
  int fd = -1;
  std::unique_ptr<gp::io::FileOutputStream> out;
  pb::Record record;  // reused, so its repeated fields keep their capacity
  std::uint64_t steps = 0;
};

Writer::Writer(const std::string& path, const HeaderInfo& h) : impl_(std::make_unique<Impl>()) {
  impl_->fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (impl_->fd < 0) throw std::runtime_error(path + ": cannot create the recording");
  impl_->out = std::make_unique<gp::io::FileOutputStream>(impl_->fd, 1 << 16);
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
  gp::util::SerializeDelimitedToZeroCopyStream(rec, impl_->out.get());
}

Writer::~Writer() { close(); }

void Writer::write(const StepRecord& s) {
  pb::Step* p = impl_->record.mutable_step();
  p->set_t(s.t);
  put(p->mutable_qm(), s.qm);
  put(p->mutable_qs(), s.qs);
  put(p->mutable_dqm(), s.dqm);
  put(p->mutable_dqs(), s.dqs);
  put(p->mutable_em(), s.em);
  put(p->mutable_es(), s.es);
  put(p->mutable_dem(), s.dem);
  put(p->mutable_des(), s.des);
  put(p->mutable_sm(), s.sm);
  put(p->mutable_ss(), s.ss);
  put(p->mutable_fm(), s.fm);
  put(p->mutable_fs(), s.fs);
  put(p->mutable_fh(), s.fh);
  put(p->mutable_fe(), s.fe);
  p->set_dtm(s.dtm);
  p->set_dts(s.dts);
  p->set_dtm_transport(s.dtm_transport);
  p->set_dts_transport(s.dts_transport);
  p->set_wm_norm(s.wm_norm);
  p->set_ws_norm(s.ws_norm);
  p->set_dt_est_s(s.dt_est_s);
  p->set_dt_true_s(s.dt_true_s);
  p->set_offset_est_s(s.offset_est_s);
  p->set_lateness_s(s.lateness_s);
  p->set_remote_seq(s.remote_seq);
  p->set_mode_m(static_cast<std::uint32_t>(s.mode_m));
  p->set_mode_s(static_cast<std::uint32_t>(s.mode_s));
  p->set_limits_m(static_cast<std::uint32_t>(s.limits_m));
  p->set_limits_s(static_cast<std::uint32_t>(s.limits_s));
  gp::util::SerializeDelimitedToZeroCopyStream(impl_->record, impl_->out.get());
  ++impl_->steps;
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
  const pb::Header& h = rec.header();
  c.header = {h.software_version(), h.producer(),       h.scenario_path(),
              h.scenario_text(),    h.controller(),     static_cast<int>(h.dof()),
              h.step_s(),           h.seed(),           h.start_unix_ns(),
              h.late_from_s(),      h.settle_tol_rad(), h.bound_limit(),
              h.log_period_s()};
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
    if (!rec.has_step()) continue;  // a newer record kind: skip it
    const pb::Step& p = rec.step();
    StepRecord s;
    s.t = p.t();
    s.qm = get(p.qm());
    s.qs = get(p.qs());
    s.dqm = get(p.dqm());
    s.dqs = get(p.dqs());
    s.em = get(p.em());
    s.es = get(p.es());
    s.dem = get(p.dem());
    s.des = get(p.des());
    s.sm = get(p.sm());
    s.ss = get(p.ss());
    s.fm = get(p.fm());
    s.fs = get(p.fs());
    s.fh = get(p.fh());
    s.fe = get(p.fe());
    s.dtm = p.dtm();
    s.dts = p.dts();
    s.dtm_transport = p.dtm_transport();
    s.dts_transport = p.dts_transport();
    s.wm_norm = p.wm_norm();
    s.ws_norm = p.ws_norm();
    s.dt_est_s = p.dt_est_s();
    s.dt_true_s = p.dt_true_s();
    s.offset_est_s = p.offset_est_s();
    s.lateness_s = p.lateness_s();
    s.remote_seq = p.remote_seq();
    s.mode_m = static_cast<int>(p.mode_m());
    s.mode_s = static_cast<int>(p.mode_s());
    s.limits_m = static_cast<int>(p.limits_m());
    s.limits_s = static_cast<int>(p.limits_s());
    c.steps.push_back(std::move(s));
  }
  return c;
}

}  // namespace teleop::recording
