# MCAP files (https://mcap.dev/spec): a writer and a reader of our own (include/teleop/mcap/mcap.hpp
# says which parts of the specification). No dependency beyond the C++ library and POSIX.
add_library(teleop_mcap src/crc32.cpp src/writer.cpp src/reader.cpp)
add_library(teleop::mcap ALIAS teleop_mcap)
target_include_directories(teleop_mcap PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(teleop_mcap PRIVATE teleop::warnings)
