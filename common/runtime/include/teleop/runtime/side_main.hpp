// The command line of teleop-master and teleop-slave (they differ only in the side).
#pragma once

#include "teleop/transport/endpoint.hpp"

namespace teleop::runtime {

/// Parses the command line, loads the scenario, runs the side. Returns the exit code.
int side_main(int argc, char** argv, transport::Side side);

}  // namespace teleop::runtime
