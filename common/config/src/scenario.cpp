// Scenario loader: Protobuf text format -> validated plain structs, every problem reported at once.
#include "teleop/config/scenario.hpp"

#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/text_format.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "scenario.pb.h"

namespace teleop::config {
namespace {

namespace gp = google::protobuf;

// Levenshtein distance: insertions, deletions and substitutions of one character each.
std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

// The candidate nearest to `word` by edit distance, when it is near enough to be a typo of it
// (at most a third of the word's letters, at least 2); empty otherwise.
std::string nearest(const std::string& word, const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t best_d = std::max<std::size_t>(2, word.size() / 3) + 1;
  for (const std::string& c : candidates) {
    const std::size_t d = edit_distance(word, c);
    if (d < best_d) {
      best_d = d;
      best = c;
    }
  }
  return best;
}

// The text between the n-th pair of double quotes of `message` (n = 0, 1, ...), or empty.
std::string quoted_part(const std::string& message, int n) {
  std::size_t a = std::string::npos, b = 0;
  for (int k = 0; k <= n; ++k) {
    a = message.find('"', b);
    if (a == std::string::npos) return "";
    b = message.find('"', a + 1);
    if (b == std::string::npos) return "";
    ++b;
  }
  return message.substr(a + 1, b - a - 2);
}

// "; did you mean "x"?" for the parser's unknown field and unknown enum value errors, from the
// schema's names by edit distance; empty when nothing is near.
std::string did_you_mean(const std::string& message) {
  const gp::Descriptor* scenario = pb::Scenario::descriptor();
  std::vector<std::string> names;
  std::string word;
  if (message.find("has no field named") != std::string::npos) {
    // Message type "teleop.config.pb.Link" has no field named "unifrom".
    const gp::Descriptor* type =
        gp::DescriptorPool::generated_pool()->FindMessageTypeByName(quoted_part(message, 0));
    word = quoted_part(message, 1);
    if (type) {
      for (int k = 0; k < type->field_count(); ++k) names.push_back(type->field(k)->name());
    }
  } else if (message.find("Unknown enumeration value") != std::string::npos) {
    // Unknown enumeration value of "PAKET" for field "channel".
    word = quoted_part(message, 0);
    const std::string field = quoted_part(message, 1);
    const gp::FileDescriptor* file = scenario->file();
    for (int m = 0; m < file->message_type_count(); ++m) {
      const gp::FieldDescriptor* f = file->message_type(m)->FindFieldByName(field);
      if (!f || !f->enum_type()) continue;
      for (int v = 0; v < f->enum_type()->value_count(); ++v)
        names.push_back(f->enum_type()->value(v)->name());
    }
  }
  const std::string best = word.empty() ? "" : nearest(word, names);
  return best.empty() ? "" : "; did you mean \"" + best + "\"?";
}

class Collector : public gp::io::ErrorCollector {
 public:
  explicit Collector(Problems& problems) : problems_(problems) {}
  void AddError(int line, gp::io::ColumnNumber column, const std::string& message) override {
    const std::string hint = did_you_mean(message);
    std::string text = message;
    if (!hint.empty() && !text.empty() && text.back() == '.') text.pop_back();
    problems_.add("line " + std::to_string(line + 1) + ":" + std::to_string(column + 1), "",
                  text + hint);
  }
  void AddWarning(int line, gp::io::ColumnNumber column, const std::string& message) override {
    AddError(line, column, message);
  }

 private:
  Problems& problems_;
};

// The scenario file's names of the fields that the plain structs name otherwise: netem's
// DelayModelConfig (one struct for the Link's and the DelayModel's oneof) and LossConfig, the
// FTC's K. Problems name the field as the user wrote it, not as the struct holds it.
struct Rename {
  const char* internal;
  const char* written;
};
constexpr Rename kDelayNames[] = {
    {"constant_s", "constant.delay_s"},
    {"base_s", "paper_jitter.base_s"},
    {"amplitude_s", "paper_jitter.amplitude_s"},
    {"omega_rad_s", "paper_jitter.omega_rad_s"},
    {"phase_rad", "paper_jitter.phase_rad"},
    {"noise_mean_s", "paper_jitter.noise_mean_s"},
    {"noise_variance_s2", "paper_jitter.noise_variance_s2"},
    {"hold_s", "paper_jitter.hold_s"},
    {"uniform_lo_s", "uniform.lo_s"},
    {"uniform_hi_s", "uniform.hi_s"},
    {"normal_mean_s", "normal.mean_s"},
    {"normal_stddev_s", "normal.stddev_s"},
    {"pareto_scale_s", "pareto.scale_s"},
    {"pareto_shape", "pareto.shape"},
    {"offset_s", "pareto.offset_s"},
};
constexpr Rename kLossNames[] = {
    {"probability", "bernoulli"},
    {"p_good_to_bad", "gilbert_elliott.p_good_to_bad"},
    {"p_bad_to_good", "gilbert_elliott.p_bad_to_good"},
    {"loss_good", "gilbert_elliott.loss_good"},
    {"loss_bad", "gilbert_elliott.loss_bad"},
};
constexpr Rename kFtcNames[] = {{"K", "k"}};

template <std::size_t N>
std::string renamed(const std::string& name, const Rename (&table)[N]) {
  for (const Rename& r : table)
    if (name == r.internal) return r.written;
  return name;
}

// Whole-word replacement of the delay fields' internal names in a problem's text ("must be >=
// uniform_lo_s = 0.3").
std::string delay_names_as_written(std::string text) {
  for (const Rename& r : kDelayNames) {
    const std::string from = r.internal;
    for (std::size_t at = text.find(from); at != std::string::npos; at = text.find(from, at)) {
      const auto word = [&](std::size_t i) {
        return i < text.size() && (std::isalnum(static_cast<unsigned char>(text[i])) ||
                                   text[i] == '_' || text[i] == '.');
      };
      if ((at > 0 && word(at - 1)) || word(at + from.size())) {
        at += from.size();
        continue;
      }
      text.replace(at, from.size(), r.written);
      at += std::string(r.written).size();
    }
  }
  return text;
}

// A LinkConfig problem's path as the Link message spells it: "delay.uniform_hi_s" is
// "uniform.hi_s" (the Link holds the delay oneof itself), "regimes[0].delay.constant_s" is
// "regimes[0].delay.constant.delay_s", "loss.probability" is "loss.bernoulli".
std::string link_path_as_written(const std::string& path) {
  const std::size_t dot = path.rfind('.');
  const std::string head = dot == std::string::npos ? "" : path.substr(0, dot);
  const std::string leaf = dot == std::string::npos ? path : path.substr(dot + 1);
  if (head == "delay") return renamed(leaf, kDelayNames);
  if (head.size() > 6 && head.compare(head.size() - 6, 6, ".delay") == 0 &&
      head.rfind("regimes[", 0) == 0)
    return head + "." + renamed(leaf, kDelayNames);
  if (head == "loss") return head + "." + renamed(leaf, kLossNames);
  return path;
}

// Merges `from` into `into` under `prefix`, each path and text passed through `as_written`.
template <typename F>
void merge_as_written(Problems& into, const Problems& from, const std::string& prefix,
                      F&& as_written) {
  for (const Problem& p : from.list())
    into.add(prefix + "." + as_written(p.path), p.value, delay_names_as_written(p.allowed));
}

std::string count_text(int have, int want) {
  return "has " + std::to_string(have) + " values, expected " + std::to_string(want) +
         " (one per joint, dof = " + std::to_string(want) + ")";
}

void require_size(Problems& pr, const std::string& path, int have, int want, bool may_be_empty) {
  if (have == want || (may_be_empty && have == 0)) return;
  pr.add(path, "", count_text(have, want) + (may_be_empty ? " or none" : ""));
}

void require_finite(Problems& pr, const std::string& path, double v) {
  if (!std::isfinite(v)) pr.add(path, v, "must be finite");
}

Sinusoid to_sinusoid(const pb::Sinusoid& s, Problems& pr, const std::string& path) {
  require_finite(pr, path + ".amplitude", s.amplitude());
  require_finite(pr, path + ".omega_rad_s", s.omega_rad_s());
  require_finite(pr, path + ".phase_rad", s.phase_rad());
  require_finite(pr, path + ".offset", s.offset());
  return {s.amplitude(), s.omega_rad_s(), s.phase_rad(), s.offset()};
}

std::vector<Sinusoid> to_sinusoids(const gp::RepeatedPtrField<pb::Sinusoid>& list, Problems& pr,
                                   const std::string& path) {
  std::vector<Sinusoid> out;
  for (int k = 0; k < list.size(); ++k) {
    out.push_back(to_sinusoid(list[k], pr, path + "[" + std::to_string(k) + "]"));
  }
  return out;
}

ArmConfig to_arm(const pb::Arm& a, int dof, Problems& pr, const std::string& path, bool present) {
  ArmConfig arm;
  if (!present) {
    pr.add(path, "", "missing (needs mass_kg and length_m, one per joint)");
    return arm;
  }
  arm.mass_kg.assign(a.mass_kg().begin(), a.mass_kg().end());
  arm.length_m.assign(a.length_m().begin(), a.length_m().end());
  arm.gravity_mps2 = a.gravity_mps2();
  require_size(pr, path + ".mass_kg", a.mass_kg_size(), dof, false);
  require_size(pr, path + ".length_m", a.length_m_size(), dof, false);
  for (size_t k = 0; k < arm.mass_kg.size(); ++k) {
    pr.require_positive(path + ".mass_kg[" + std::to_string(k) + "]", arm.mass_kg[k]);
  }
  for (size_t k = 0; k < arm.length_m.size(); ++k) {
    pr.require_positive(path + ".length_m[" + std::to_string(k) + "]", arm.length_m[k]);
  }
  pr.require_at_least(path + ".gravity_mps2", arm.gravity_mps2, 0.0);
  return arm;
}

control::AftcParams to_aftc(const pb::AftcGains& g) {
  control::AftcParams p;
  p.a1 = g.a1();
  p.a2 = g.a2();
  p.b1 = g.b1();
  p.b2 = g.b2();
  p.p1 = g.p1();
  p.p2 = g.p2();
  p.k1 = g.k1();
  p.delta = g.delta();
  p.c1 = g.c1();
  p.c2 = g.c2();
  p.p3 = g.p3();
  p.p4 = g.p4();
  p.phi = g.phi();
  p.gamma = g.gamma();
  p.mu = g.mu();
  p.cheb_order = g.cheb_order();
  p.input_scale = g.input_scale();
  p.gravity_ff = g.gravity_ff();
  p.torque_limit = g.torque_limit_nm();
  return p;
}

control::FtcParams to_ftc(const pb::FtcGains& g) {
  control::FtcParams p;
  p.beta = g.beta();
  p.gamma = g.gamma();
  p.K = g.k();
  p.eta = g.eta();
  p.phi = g.phi();
  p.edot = g.edot() == pb::DIRECT ? control::FtcEdot::kDirect : control::FtcEdot::kTransmitted;
  p.torque_limit = g.torque_limit_nm();
  return p;
}

SideConfig to_side(const pb::Scenario& s, bool master, int dof, Problems& pr) {
  const std::string path = master ? "master" : "slave";
  const bool present = master ? s.has_master() : s.has_slave();
  const pb::Side& in = master ? s.master() : s.slave();
  SideConfig side;
  if (!present) {
    pr.add(path, "", "missing (needs plant, nominal and q0_rad)");
    return side;
  }
  side.plant = to_arm(in.plant(), dof, pr, path + ".plant", in.has_plant());
  side.nominal = to_arm(in.nominal(), dof, pr, path + ".nominal", in.has_nominal());
  side.q0_rad.assign(in.q0_rad().begin(), in.q0_rad().end());
  side.dq0_rad_s.assign(in.dq0_rad_s().begin(), in.dq0_rad_s().end());
  require_size(pr, path + ".q0_rad", in.q0_rad_size(), dof, false);
  require_size(pr, path + ".dq0_rad_s", in.dq0_rad_s_size(), dof, true);
  for (size_t k = 0; k < side.q0_rad.size(); ++k) {
    require_finite(pr, path + ".q0_rad[" + std::to_string(k) + "]", side.q0_rad[k]);
  }
  for (size_t k = 0; k < side.dq0_rad_s.size(); ++k) {
    require_finite(pr, path + ".dq0_rad_s[" + std::to_string(k) + "]", side.dq0_rad_s[k]);
  }
  if (side.dq0_rad_s.empty()) side.dq0_rad_s.assign(static_cast<size_t>(dof), 0.0);
  side.disturbance_nm = to_sinusoids(in.disturbance_nm(), pr, path + ".disturbance_nm");
  require_size(pr, path + ".disturbance_nm", in.disturbance_nm_size(), dof, true);
  const pb::Limits& lim = in.limits();
  side.limits.torque_nm.assign(lim.torque_nm().begin(), lim.torque_nm().end());
  side.limits.velocity_rad_s.assign(lim.velocity_rad_s().begin(), lim.velocity_rad_s().end());
  side.limits.position_min_rad.assign(lim.position_min_rad().begin(), lim.position_min_rad().end());
  side.limits.position_max_rad.assign(lim.position_max_rad().begin(), lim.position_max_rad().end());
  side.limits.wall_stiffness_nm_rad = lim.wall_stiffness_nm_rad();
  side.limits.brake_damping_nms_rad = lim.brake_damping_nms_rad();
  Problems limits;
  side.limits.validate(limits, dof);
  pr.merge(limits, path + ".limits");
  side.aftc = to_aftc(in.aftc());
  side.ftc = to_ftc(in.ftc());
  Problems gains;
  side.aftc.validate(gains);
  pr.merge(gains, path + ".aftc");
  Problems ftc;
  side.ftc.validate(ftc);
  merge_as_written(pr, ftc, path + ".ftc",
                   [](const std::string& name) { return renamed(name, kFtcNames); });
  return side;
}

void check_window(Problems& pr, const std::string& path, double t0, double t1) {
  require_finite(pr, path + ".t_start_s", t0);
  require_finite(pr, path + ".t_end_s", t1);
  if (!(t1 >= t0)) pr.add(path + ".t_end_s", t1, "must be >= t_start_s = " + format_double(t0));
}

TorqueWindow to_torque_window(const pb::TorqueWindow& w, int dof, Problems& pr,
                              const std::string& path) {
  TorqueWindow out;
  out.t_start_s = w.t_start_s();
  out.t_end_s = w.t_end_s();
  out.window_time = w.time_base() == pb::WINDOW_START;
  out.torque_nm = to_sinusoids(w.torque_nm(), pr, path + ".torque_nm");
  check_window(pr, path, out.t_start_s, out.t_end_s);
  require_size(pr, path + ".torque_nm", w.torque_nm_size(), dof, false);
  return out;
}

// The delay oneof of a Link or a DelayModel message (same field names) -> DelayModelConfig.
template <typename Msg>
netem::DelayModelConfig to_delay(const Msg& d, const netem::DelayModelConfig& paper, double step_s,
                                 std::uint64_t default_seed) {
  netem::DelayModelConfig c = paper;
  c.seed = d.has_seed() ? d.seed() : default_seed;
  c.min_s = d.has_min_s() ? d.min_s() : step_s;
  c.max_s = d.max_s();
  using K = netem::DelayModelConfig::Kind;
  if (d.has_constant()) {
    c.kind = K::kConstant;
    c.constant_s = d.constant().delay_s();
  } else if (d.has_uniform()) {
    c.kind = K::kUniform;
    c.uniform_lo_s = d.uniform().lo_s();
    c.uniform_hi_s = d.uniform().hi_s();
  } else if (d.has_normal()) {
    c.kind = K::kNormal;
    c.normal_mean_s = d.normal().mean_s();
    c.normal_stddev_s = d.normal().stddev_s();
  } else if (d.has_pareto()) {
    c.kind = K::kPareto;
    c.pareto_scale_s = d.pareto().scale_s();
    c.pareto_shape = d.pareto().shape();
    c.offset_s = d.pareto().offset_s();
  } else if (d.has_paper_jitter()) {
    const pb::PaperJitter& j = d.paper_jitter();
    c.kind = K::kPaperJitter;
    // Unset fields keep this direction's paper value (the proto defaults are the forward ones).
    if (j.has_base_s()) c.base_s = j.base_s();
    if (j.has_amplitude_s()) c.amplitude_s = j.amplitude_s();
    if (j.has_omega_rad_s()) c.omega_rad_s = j.omega_rad_s();
    if (j.has_phase_rad()) c.phase_rad = j.phase_rad();
    if (j.has_noise_mean_s()) c.noise_mean_s = j.noise_mean_s();
    if (j.has_noise_variance_s2()) c.noise_variance_s2 = j.noise_variance_s2();
    if (j.has_hold_s()) c.hold_s = j.hold_s();
  }  // none set: the paper's jitter for this direction
  return c;
}

DirectionConfig to_direction(const pb::Link& l, bool present, const netem::DelayModelConfig& paper,
                             double step_s, std::uint64_t default_seed, const std::string& base_dir,
                             const std::string& path, Problems& pr) {
  DirectionConfig out;
  netem::LinkConfig& c = out.link;
  c.seed = l.has_seed() ? l.seed() : default_seed;
  c.delay = to_delay(l, paper, step_s, c.seed);
  if (!present) return out;
  for (int k = 0; k < l.regimes_size(); ++k) {
    const pb::Regime& r = l.regimes(k);
    netem::RegimeConfig rc;
    rc.delay =
        to_delay(r.delay(), paper, step_s, netem::regime_seed(c.seed, static_cast<std::size_t>(k)));
    rc.mean_dwell_s = r.mean_dwell_s();
    c.regimes.push_back(rc);
  }
  if (l.has_trace_file()) {
    std::string file = l.trace_file();
    if (!file.empty() && file[0] != '/' && !base_dir.empty()) file = base_dir + "/" + file;
    c.trace_source = file;
    try {
      c.trace = netem::load_trace(file);
    } catch (const ConfigError& e) {
      pr.add(path + ".trace_file", l.trace_file(), e.what());
    }
  }
  if (l.loss().has_gilbert_elliott()) {
    const pb::GilbertElliott& g = l.loss().gilbert_elliott();
    c.loss.kind = netem::LossKind::kGilbertElliott;
    c.loss.p_good_to_bad = g.p_good_to_bad();
    c.loss.p_bad_to_good = g.p_bad_to_good();
    c.loss.loss_good = g.loss_good();
    c.loss.loss_bad = g.loss_bad();
  } else if (l.loss().kind_case() == pb::Loss::kBernoulli) {
    c.loss.kind = netem::LossKind::kBernoulli;
    c.loss.probability = l.loss().bernoulli();
  }
  c.duplicate_probability = l.duplicate_probability();
  c.outage.start_s = l.outage().start_s();
  c.outage.duration_s = l.outage().duration_s();
  c.reorder =
      l.reorder() == pb::FIFO ? netem::ReorderMode::kFifo : netem::ReorderMode::kIndependent;
  out.all_traffic = l.scope() == pb::ALL;
  return out;
}

}  // namespace

const char* to_string(ControllerKind kind) noexcept {
  return kind == ControllerKind::kFtc ? "ftc" : "aftc";
}

bool parse_controller(const std::string& text, ControllerKind& kind) noexcept {
  if (text == "aftc")
    kind = ControllerKind::kAftc;
  else if (text == "ftc")
    kind = ControllerKind::kFtc;
  else
    return false;
  return true;
}

namespace {

// Parses Protobuf text into `s`; on a syntax error throws every problem, named by `source`, and
// `hint` as a last line when there is one.
void parse_text(const std::string& text, const std::string& source, pb::Scenario& s,
                const char* hint = nullptr) {
  Problems pr;
  Collector collector(pr);
  gp::TextFormat::Parser parser;
  parser.RecordErrorsTo(&collector);
  if (!parser.ParseFromString(text, &s)) {
    if (pr.empty()) pr.add("syntax", "", "the file is not valid Protobuf text format");
    if (hint) pr.add("syntax", "", hint);
    pr.throw_if_any(source);
  }
}

// Replaces s's network block with the override file's; throws (naming the file) when the file is
// not exactly one network block.
void apply_network_override(const NetworkOverride& ov, pb::Scenario& s) {
  pb::Scenario o;
  parse_text(ov.text, ov.source, o,
             "a network override file holds one network { ... } block, written as in a scenario");
  Problems pr;
  std::vector<const gp::FieldDescriptor*> fields;
  o.GetReflection()->ListFields(o, &fields);
  for (const gp::FieldDescriptor* f : fields) {
    if (f->name() != "network") {
      pr.add(f->name(), "", "only a network { ... } block may appear in a network override file");
    }
  }
  if (!o.has_network()) {
    pr.add("network", "", "missing: a network override file holds one network { ... } block");
  }
  pr.throw_if_any(ov.source);
  *s.mutable_network() = o.network();
}

Scenario parse_impl(const std::string& text, const std::string& source,
                    const NetworkOverride* ov) {
  Problems pr;
  pb::Scenario s;
  parse_text(text, source, s);
  if (ov) apply_network_override(*ov, s);

  Scenario out;
  out.source_path = source;
  gp::TextFormat::PrintToString(s, &out.text);
  out.name = s.name();
  out.dof = static_cast<int>(s.dof());
  if (out.dof < kMinDof || out.dof > kMaxDof) {
    pr.add("dof", std::to_string(s.dof()),
           "must be " + std::to_string(kMinDof) + " or " + std::to_string(kMaxDof));
    pr.throw_if_any(source);  // every per-joint check depends on it
  }
  out.controller = s.controller() == pb::FTC ? ControllerKind::kFtc : ControllerKind::kAftc;

  const pb::Simulation& sim = s.simulation();
  out.simulation.duration_s = sim.duration_s();
  out.simulation.step_s = sim.step_s();
  out.simulation.log_period_s = sim.log_period_s();
  out.simulation.integrator = sim.integrator() == pb::SEMI_IMPLICIT_EULER
                                  ? IntegratorKind::kSemiImplicitEuler
                                  : IntegratorKind::kRk4;
  pr.require_positive("simulation.duration_s", sim.duration_s());
  pr.require_open("simulation.step_s", sim.step_s(), 0.0, 0.1);
  if (!(sim.log_period_s() >= sim.step_s()) || !std::isfinite(sim.log_period_s())) {
    pr.add("simulation.log_period_s", sim.log_period_s(),
           "must be finite and >= simulation.step_s = " + format_double(sim.step_s()));
  }

  out.master = to_side(s, true, out.dof, pr);
  out.slave = to_side(s, false, out.dof, pr);

  for (int k = 0; k < s.operator_().torque_size(); ++k) {
    out.op.torque.push_back(to_torque_window(s.operator_().torque(k), out.dof, pr,
                                             "operator.torque[" + std::to_string(k) + "]"));
  }
  for (int k = 0; k < s.operator_().impedance_size(); ++k) {
    const pb::ImpedanceWindow& w = s.operator_().impedance(k);
    const std::string path = "operator.impedance[" + std::to_string(k) + "]";
    ImpedanceWindow iw;
    iw.t_start_s = w.t_start_s();
    iw.t_end_s = w.t_end_s();
    iw.stiffness_nm_rad = w.stiffness_nm_rad();
    iw.damping_nms_rad = w.damping_nms_rad();
    iw.window_time = w.time_base() == pb::WINDOW_START;
    iw.reference_rad = to_sinusoids(w.reference_rad(), pr, path + ".reference_rad");
    check_window(pr, path, iw.t_start_s, iw.t_end_s);
    pr.require_at_least(path + ".stiffness_nm_rad", iw.stiffness_nm_rad, 0.0);
    pr.require_at_least(path + ".damping_nms_rad", iw.damping_nms_rad, 0.0);
    require_size(pr, path + ".reference_rad", w.reference_rad_size(), out.dof, false);
    out.op.impedance.push_back(iw);
  }
  for (int k = 0; k < s.environment().passive_size(); ++k) {
    const pb::PassiveContact& c = s.environment().passive(k);
    const std::string path = "environment.passive[" + std::to_string(k) + "]";
    PassiveContactConfig pc{c.t_start_s(), c.t_end_s(), c.mass_kg(), c.damping_ns_m(),
                            c.stiffness_n_m()};
    check_window(pr, path, pc.t_start_s, pc.t_end_s);
    pr.require_at_least(path + ".mass_kg", pc.mass_kg, 0.0);
    pr.require_at_least(path + ".damping_ns_m", pc.damping_ns_m, 0.0);
    pr.require_at_least(path + ".stiffness_n_m", pc.stiffness_n_m, 0.0);
    out.environment.passive.push_back(pc);
  }
  for (int k = 0; k < s.environment().torque_size(); ++k) {
    out.environment.torque.push_back(to_torque_window(
        s.environment().torque(k), out.dof, pr, "environment.torque[" + std::to_string(k) + "]"));
  }

  // The network block's problems are the override file's when there is one.
  Problems override_pr;
  Problems& npr = ov ? override_pr : pr;
  const pb::Network& net = s.network();
  const double h = sim.step_s();
  const std::string base_dir =
      std::filesystem::path(ov ? ov->source : source).parent_path().string();
  out.network.forward =
      to_direction(net.forward(), net.has_forward(), netem::DelayModelConfig::paper_forward(), h, 1,
                   base_dir, "network.forward", npr);
  out.network.backward =
      to_direction(net.backward(), net.has_backward(), netem::DelayModelConfig::paper_backward(), h,
                   2, base_dir, "network.backward", npr);
  out.network.shared_noise = net.shared_noise();
  if (net.shared_noise()) {
    out.network.backward.link.delay.seed = out.network.forward.link.delay.seed;
  }
  out.network.channel =
      net.channel() == pb::PACKET ? ChannelSemantics::kPacket : ChannelSemantics::kPaper;
  for (const auto& [dir, name] : {std::pair{&out.network.forward, "network.forward"},
                                  std::pair{&out.network.backward, "network.backward"}}) {
    Problems lp;
    dir->link.validate(lp);
    merge_as_written(npr, lp, name, link_path_as_written);
  }
  check_channel(out.network, npr);

  const pb::Metrics& m = s.metrics();
  out.metrics = {m.late_from_s(), m.settle_tol_rad(), m.bound_limit()};
  pr.require_at_least("metrics.late_from_s", m.late_from_s(), 0.0);
  pr.require_positive("metrics.settle_tol_rad", m.settle_tol_rad());
  pr.require_positive("metrics.bound_limit", m.bound_limit());

  const pb::Safety& sf = s.safety();
  out.safety.enabled = sf.enabled();
  out.safety.watchdog_age_s = sf.watchdog_age_s();
  out.safety.resume_after_s = sf.resume_after_s();
  out.safety.ramp_s = sf.ramp_s();
  out.safety.max_torque_step_nm = sf.max_torque_step_nm();
  out.safety.hold_kp_nm_rad = sf.hold_kp_nm_rad();
  out.safety.hold_kd_nms_rad = sf.hold_kd_nms_rad();
  out.safety.master_kd_nms_rad = sf.master_kd_nms_rad();
  out.safety.gravity_compensation = sf.gravity_compensation();
  if (!(sf.watchdog_age_s() >= 0.0)) {
    pr.add("safety.watchdog_age_s", sf.watchdog_age_s(), "must be >= 0 (0: automatic)");
  } else {
    Problems safety;
    safety_for(out, Side::kSlave).validate(safety);
    pr.merge(safety, "safety");
  }

  out.security.enabled = s.security().enabled();
  out.security.dir = s.security().dir();
  if (!out.security.dir.empty() && out.security.dir.front() != '/') {
    const std::filesystem::path base = std::filesystem::path(source).parent_path();
    out.security.dir = (base / out.security.dir).lexically_normal().string();
  }

  if (ov && !(pr.empty() && override_pr.empty())) {
    // Two files: each line names its own.
    std::vector<Problem> all;
    for (const auto& [list, file] : {std::pair{&pr, &source}, std::pair{&override_pr, &ov->source}}) {
      for (const Problem& p : list->list()) all.push_back({*file + ": " + p.path, p.value, p.allowed});
    }
    throw ConfigError("", std::move(all));
  }
  pr.throw_if_any(source);
  return out;
}

}  // namespace

Scenario parse_scenario(const std::string& text, const std::string& source) {
  return parse_impl(text, source, nullptr);
}

Scenario parse_scenario(const std::string& text, const std::string& source,
                        const NetworkOverride& network) {
  return parse_impl(text, source, &network);
}

void check_channel(const NetworkConfig& network, Problems& problems) {
  if (network.channel != ChannelSemantics::kPaper) return;
  for (const auto& [dir, name] : {std::pair{&network.forward, "network.forward"},
                                  std::pair{&network.backward, "network.backward"}}) {
    const netem::LinkConfig& l = dir->link;
    if (l.loss.kind != netem::LossKind::kNone || l.duplicate_probability > 0 ||
        l.outage.duration_s > 0) {
      problems.add(std::string(name), "",
                   "loss, duplication and outages need network.channel: PACKET "
                   "(the paper's channel has no packets to lose)");
    }
    // The paper's channel reads a delay at the receiver's time; a drop row has no delay there
    // (Link::delay_s() gives NaN), so it would poison dT and the interpolation.
    const auto drop = std::find_if(l.trace.begin(), l.trace.end(),
                                   [](const netem::TraceRow& r) { return r.drop; });
    if (drop == l.trace.end()) continue;
    const std::string where = drop->line > 0
                                  ? "line " + std::to_string(drop->line)
                                  : "trace[" + std::to_string(drop - l.trace.begin()) + "]";
    problems.add(std::string(name) + ".trace_file", l.trace_source,
                 where + " is a drop row (t_send_s " + format_double(drop->t_send_s) +
                     "): the paper's channel has no per-packet fate (the receiver reads the "
                     "sender's history at t - dT(t)); use network.channel: PACKET");
  }
}

control::SafetyParams safety_for(const Scenario& sc, Side side) {
  control::SafetyParams p = sc.safety;
  if (p.watchdog_age_s == 0.0) {
    // The incoming link: the master receives the backward one, the slave the forward one.
    const netem::LinkConfig& in =
        side == Side::kMaster ? sc.network.backward.link : sc.network.forward.link;
    p.watchdog_age_s = netem::max_delay_s(in) + 0.5;
  }
  return p;
}

namespace {
std::string read_file(const std::string& path, const char* what) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw ConfigError(path + ": cannot open the " + what + " (" + std::strerror(errno) + ")");
  std::string text;
  char buf[65536];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, f)) > 0;) text.append(buf, n);
  const bool failed = std::ferror(f) != 0;
  const int err = errno;
  std::fclose(f);
  // A directory opens but does not read (EISDIR).
  if (failed) throw ConfigError(path + ": cannot read the " + what + " (" + std::strerror(err) + ")");
  return text;
}
}  // namespace

Scenario load_scenario(const std::string& path) {
  return parse_scenario(read_file(path, "scenario file"), path);
}

NetworkOverride load_network_override(const std::string& path) {
  return {read_file(path, "network override file"), path};
}

Scenario load_scenario(const std::string& path, const std::string& network_path) {
  if (network_path.empty()) return load_scenario(path);
  const std::string text = read_file(path, "scenario file");
  return parse_scenario(text, path, load_network_override(network_path));
}

}  // namespace teleop::config
