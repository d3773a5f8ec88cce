// Which side of the teleoperation pair a piece of code acts for.
#pragma once

namespace teleop {

enum class Side { kMaster, kSlave };

inline const char* to_string(Side s) noexcept { return s == Side::kMaster ? "master" : "slave"; }
/// The other side of the pair.
inline Side other(Side s) noexcept { return s == Side::kMaster ? Side::kSlave : Side::kMaster; }

}  // namespace teleop
