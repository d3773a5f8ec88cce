// What every test that runs DDS participants or processes needs, once: a DDS domain id for this
// test process, an empty output directory. (Intraprocess delivery off: dds_env.hpp.)
#pragma once

#include <unistd.h>

#include <filesystem>
#include <string>

namespace teleop::testing {

/// Fast DDS accepts domain ids 0-232 (its port formula). A test process gets `slots`
/// consecutive ids from a block chosen by its pid (parallel CTest processes get other blocks);
/// `k` picks one of them. Never above 232, whatever the pid.
inline int domain_id(int k, int slots = 4) {
  const int blocks = 232 / slots;  // block b covers b*slots .. b*slots + slots - 1 <= 231
  return static_cast<int>(getpid() % blocks) * slots + (k % slots + slots) % slots;
}

/// An empty directory build/test-out/<group>/<name> (removed first if it exists).
inline std::filesystem::path fresh_dir(const std::string& group, const std::string& name) {
  const std::filesystem::path dir = std::filesystem::path(TELEOP_BINARY_DIR) / "test-out" / group / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace teleop::testing
