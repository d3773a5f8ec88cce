// Scenario loader: Protobuf text format -> validated plain structs, every problem reported at once
// (docs/design.md#configuration). The steps: parse the text (text_format.cpp), convert and check
// each block (convert.cpp, checks.cpp), then throw every problem found, each naming its file.
#include "teleop/config/scenario.hpp"

#include <google/protobuf/text_format.h>

#include <cstdio>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "parts.hpp"
#include "scenario.pb.h"

namespace teleop::config {

namespace {
struct LawName {
  ControllerKind kind;
  const char* name;
  pb::ControllerKind proto;
};
constexpr LawName kLaws[] = {{ControllerKind::kAftc, "aftc", pb::AFTC},
                             {ControllerKind::kFtc, "ftc", pb::FTC},
                             {ControllerKind::kPd, "pd", pb::PD},
                             {ControllerKind::kWave, "wave", pb::WAVE},
                             {ControllerKind::kTdpa, "tdpa", pb::TDPA}};
}  // namespace

const char* to_string(ControllerKind kind) noexcept {
  for (const LawName& l : kLaws)
    if (l.kind == kind) return l.name;
  return "unknown";
}

std::vector<std::string> controller_names() {
  std::vector<std::string> out;
  for (const LawName& l : kLaws) out.emplace_back(l.name);
  return out;
}

std::vector<std::string> law_warnings(const Scenario& sc) {
  std::vector<std::string> out;
  if (sc.controller == ControllerKind::kPd) {
    // docs/controllers/pd.md#stability: 4 B_m B_s > K_m K_s (T_fwd + T_bwd)^2.
    const control::PdParams& m = sc.master.pd;
    const control::PdParams& s = sc.slave.pd;
    const double tf = netem::delay_bound_s(sc.network.forward.link);
    const double tb = netem::delay_bound_s(sc.network.backward.link);
    const double lhs = 4.0 * m.B * s.B;
    const double rhs = m.K * s.K * (tf + tb) * (tf + tb);
    if (!(lhs > rhs)) {
      char b[400];
      std::snprintf(b, sizeof b,
                    "pd: the P+d condition 4 B_m B_s > K_m K_s (T_fwd + T_bwd)^2 does not hold: "
                    "4 * %g * %g = %g <= %g * %g * (%g + %g)^2 = %g (largest delays [s]; "
                    "docs/controllers/pd.md#stability); the run goes on without the guarantee",
                    m.B, s.B, lhs, m.K, s.K, tf, tb, rhs);
      out.emplace_back(b);
    }
  }
  return out;
}

bool parse_controller(const std::string& text, ControllerKind& kind) noexcept {
  for (const LawName& l : kLaws) {
    if (text == l.name) {
      kind = l.kind;
      return true;
    }
  }
  return false;
}

namespace {

using namespace detail;

// The scenario's message: the text parsed, the override's network block in place of its own.
pb::Scenario parse_message(const std::string& text, const std::string& source,
                           const NetworkOverride* ov) {
  pb::Scenario s;
  parse_text(text, source, s);
  if (ov) apply_network_override(*ov, s);
  return s;
}

// Name, canonical text, dof and controller. Throws at once on a dof out of range: every
// per-joint check depends on it.
void convert_header(const pb::Scenario& s, const std::string& source, Scenario& out) {
  out.source_path = source;
  google::protobuf::TextFormat::PrintToString(s, &out.text);
  out.name = s.name();
  out.dof = static_cast<int>(s.dof());
  if (out.dof < kMinDof || out.dof > kMaxDof) {
    Problems pr;
    pr.add("dof", std::to_string(s.dof()),
           "must be " + std::to_string(kMinDof) + " or " + std::to_string(kMaxDof));
    pr.throw_if_any(source);
  }
  for (const LawName& l : kLaws)
    if (l.proto == s.controller()) out.controller = l.kind;
}

// Throws every problem: with an override file, each line names its own file.
void throw_problems(const Problems& pr, const std::string& source, const Problems& override_pr,
                    const NetworkOverride* ov) {
  if (ov && !(pr.empty() && override_pr.empty())) {
    std::vector<Problem> all;
    for (const auto& [list, file] :
         {std::pair{&pr, &source}, std::pair{&override_pr, &ov->source}}) {
      for (const Problem& p : list->list())
        all.push_back({*file + ": " + p.path, p.value, p.allowed});
    }
    throw ConfigError("", std::move(all));
  }
  pr.throw_if_any(source);
}

Scenario parse_impl(const std::string& text, const std::string& source, const NetworkOverride* ov) {
  const pb::Scenario s = parse_message(text, source, ov);
  Scenario out;
  convert_header(s, source, out);

  Problems pr;
  out.simulation = to_simulation(s.simulation(), pr);
  out.master = to_side(s, true, out.dof, pr);
  out.slave = to_side(s, false, out.dof, pr);
  out.op = to_operator(s.operator_(), out.dof, pr);
  out.environment = to_environment(s.environment(), out.dof, pr);

  // The network block's problems are the override file's when there is one, and its trace files
  // are found next to that file.
  Problems override_pr;
  const std::string base_dir =
      std::filesystem::path(ov ? ov->source : source).parent_path().string();
  out.network = to_network(s.network(), out.simulation.step_s, base_dir, ov ? override_pr : pr);

  out.metrics = to_metrics(s.metrics(), pr);
  out.safety = to_safety(s.safety());
  check_safety(out, pr);
  out.security = to_security(s.security(), source);

  throw_problems(pr, source, override_pr, ov);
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

namespace {

// The link a side receives: the master the backward one, the slave the forward one.
const netem::LinkConfig& incoming_link(const Scenario& sc, Side side) {
  return side == Side::kMaster ? sc.network.backward.link : sc.network.forward.link;
}

}  // namespace

control::SafetyParams safety_for(const Scenario& sc, Side side) {
  control::SafetyParams p = sc.safety;
  if (p.watchdog_age_s == 0.0)
    p.watchdog_age_s = netem::watchdog_delay_bound(incoming_link(sc, side)).s + kWatchdogMarginS;
  return p;
}

std::string watchdog_age_source(const Scenario& sc, Side side) {
  if (sc.safety.watchdog_age_s != 0.0) return "given in the scenario (safety.watchdog_age_s)";
  return std::string("automatic: the ") + (side == Side::kMaster ? "backward" : "forward") +
         " link's " + netem::watchdog_delay_bound(incoming_link(sc, side)).how + " + 0.5 s margin";
}

}  // namespace teleop::config
