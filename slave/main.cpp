// teleop-slave: the slave side (see common/runtime).
#include "teleop/runtime/side_main.hpp"

int main(int argc, char** argv) {
  return teleop::runtime::side_main(argc, argv, teleop::transport::Side::kSlave);
}
