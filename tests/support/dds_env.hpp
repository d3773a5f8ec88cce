// For tests with several Fast DDS participants in one process (links fastrtps).
#pragma once

#include <fastrtps/xmlparser/XMLProfileManager.h>

#include "test_env.hpp"

namespace teleop::testing {

/// Participants in one process: without this Fast DDS hands samples over in memory and no
/// transport (hence no shim) sees them.
inline void disable_intraprocess() {
  eprosima::fastrtps::LibrarySettingsAttributes lib;
  lib.intraprocess_delivery = eprosima::fastrtps::INTRAPROCESS_OFF;
  eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings(lib);
}

}  // namespace teleop::testing
