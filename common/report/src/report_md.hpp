// The text of report.md. Private to teleop::report.
#pragma once

#include <string>
#include <vector>

#include "figures.hpp"
#include "teleop/report/report.hpp"
#include "trajectory_reader.hpp"

namespace teleop::report::detail {

/// report.md's file name in out_dir.
inline constexpr const char* kReportFile = "report.md";

/// report.md for `runs` (trs[i] read from runs[i]) and the figures drawn: the title, the runs'
/// notes, the metrics table, the event windows shaded (per run), the figures embedded, and the
/// input folders.
std::string report_text(const std::vector<RunInput>& runs, const std::vector<Trajectory>& trs,
                        const std::vector<Figure>& figs, const std::string& title);

}  // namespace teleop::report::detail
