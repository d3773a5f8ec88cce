# The step record and its field table (header-only: the real-time side step fills it).
add_library(teleop_step_record INTERFACE)
add_library(teleop::step_record ALIAS teleop_step_record)
target_include_directories(teleop_step_record INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(teleop_step_record INTERFACE teleop::core)

# Recording files: recording.mcap (teleop::mcap, the channels of teleop::channels) and the older
# recording.pb stream (protobuf, generated into the build tree).
protobuf_generate_cpp(RECORDING_PB_SRCS RECORDING_PB_HDRS proto/recording.proto)
add_library(teleop_recording src/recording.cpp ${RECORDING_PB_SRCS})
add_library(teleop::recording ALIAS teleop_recording)
target_include_directories(teleop_recording PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                            PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(teleop_recording PUBLIC protobuf::libprotobuf teleop::step_record
                                        PRIVATE teleop::mcap teleop::channels teleop::warnings)
set_source_files_properties(${RECORDING_PB_SRCS} PROPERTIES COMPILE_OPTIONS "-w")
