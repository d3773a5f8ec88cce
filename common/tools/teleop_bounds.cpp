// teleop-bounds: the settling-time bounds (docs/controller.md#settling-time-bounds) for a
// scenario's AFTC gains.
#include <cstdio>
#include <iostream>
#include <optional>

#include "teleop/analysis/bounds.hpp"
#include "teleop/cli/cli.hpp"
#include "teleop/config/scenario.hpp"
#include "teleop/dynamics/planar_arm.hpp"
#include "teleop/scenario/build.hpp"

namespace {

template <int N>
double lambda_max(const teleop::config::ArmConfig& a) {
  return teleop::dynamics::max_inertia_eigenvalue(
      teleop::dynamics::PlanarArm<N>(teleop::scenario::arm_params<N>(a)));
}

double lambda_max(const teleop::config::ArmConfig& a, int dof) {
  return dof == 2 ? lambda_max<2>(a) : lambda_max<3>(a);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "teleop-bounds: evaluates the AFTC settling-time bounds (T1 of eq. 48, T2 of eq. 52 in "
      "three\n"
      "readings, eq. 53 and the exact T(x0); docs/controller.md#settling-time-bounds) for a\n"
      "scenario's gains and nominal arms (lambda_max(M0) is found over the configuration space)."};
  teleop::cli::ScenarioOptions scenario_opts;
  bool json = false;
  teleop::cli::add_scenario_option(app, scenario_opts);
  app.add_flag("--json", json, "print one JSON object (default: a short table)");
  if (const std::optional<int> code = teleop::cli::parse(app, argc, argv)) return *code;
  return teleop::cli::run("teleop-bounds", [&] {
    const teleop::config::Scenario sc = teleop::cli::load_scenario(scenario_opts, "teleop-bounds");
    const double lm = lambda_max(sc.master.nominal, sc.dof);
    const double ls = lambda_max(sc.slave.nominal, sc.dof);
    const teleop::control::BoundsReport r =
        teleop::control::compute_bounds(sc.master.aftc, lm, sc.slave.aftc, ls);
    if (json) {
      std::cout << teleop::control::bounds_to_json(r);
    } else {
      const teleop::control::TimeBounds& t = r.overall;
      constexpr auto kUse =
          static_cast<std::size_t>(teleop::control::Reading::kLiteral48Corrected52);
      // What the lines are and which one to use, so that the table reads without the docs.
      std::printf(
          "Settling-time upper bounds of the AFTC for %s "
          "(docs/controller.md#settling-time-bounds):\n"
          "T = max over master and slave of T1 (reaching phase, eq. 48) + T2 (sliding phase, eq. "
          "52).\n"
          "Use T %s = %.4f s (marked below): the paper's (48) and (52), (52)'s negative term "
          "corrected.\n"
          "The rest are its parts and the other readings: literal = as printed ((52) is no bound "
          "when a term is negative);\n"
          "corrected, re-derived = our two fixes of (52), re-derived the tighter; "
          "Lemma-2-consistent doubles (48)'s second\n"
          "term; exact T(x0) = the sliding time from |e| = x0, literal (53) the paper's estimate "
          "of it: neither bounds T.\n\n",
          sc.name.c_str(), teleop::control::kReadingNames[kUse], t.t_total_s[kUse]);
      std::printf("lambda_max(M0): master %.6f, slave %.6f kg m^2\n", lm, ls);
      std::printf("chi3 %.6f  chi4 %.6f  beta0_min %.3f\n", r.reaching.chi3, r.reaching.chi4,
                  r.reaching.beta0_min);
      std::printf("T1 (48)  literal %.6f s   Lemma-2-consistent %.6f s\n", t.t1_literal.sum_s(),
                  t.t1_consistent.sum_s());
      std::printf("T2 (52)  literal %.6f s (%.6f %+.6f, invalid when negative)\n",
                  t.t2_literal.sum_s(), t.t2_literal.first_s, t.t2_literal.second_s);
      std::printf("         corrected %.6f s   re-derived %.6f s\n", t.t2_corrected.sum_s(),
                  t.t2_rederived.sum_s());
      for (size_t k = 0; k < teleop::control::kNumReadings; ++k) {
        std::printf("T = max_i(T1i + T2i), %-26s %.4f s%s\n", teleop::control::kReadingNames[k],
                    t.t_total_s[k], k == kUse ? "   <- use this" : "");
      }
      for (size_t k = 0; k < teleop::control::kNumX0; ++k) {
        std::printf("exact T(x0 = %-4s) %.6f s   literal (53) %.6f s\n",
                    teleop::control::kReportX0[k].key, t.t_exact_s[k], t.t2_hat_literal_s[k]);
      }
      for (const teleop::Problem& p : r.problems)
        std::printf("problem: %s\n", p.to_string().c_str());
    }
    return 0;
  });
}
