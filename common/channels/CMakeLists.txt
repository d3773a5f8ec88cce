# Channel definitions shared by the recorder (recording.mcap) and the live monitor: topic names,
# the foxglove schemas we publish (proto/foxglove, written from the published definitions), our
# own messages (proto/teleop/channels) and the arms' frames (include/teleop/channels/channels.hpp).
# Compiled with -I proto/ so each file's descriptor is named as published ("foxglove/Vector3.proto").
set(CHANNELS_PROTO_DIR ${CMAKE_CURRENT_SOURCE_DIR}/proto)
set(CHANNELS_GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/gen)
set(CHANNELS_PROTOS foxglove/Vector3.proto foxglove/Quaternion.proto foxglove/FrameTransform.proto
                    foxglove/FrameTransforms.proto teleop/channels/channels.proto)
set(CHANNELS_PB_SRCS)
set(CHANNELS_PB_HDRS)
foreach(proto ${CHANNELS_PROTOS})
  string(REGEX REPLACE "\\.proto$" "" base ${proto})
  list(APPEND CHANNELS_PB_SRCS ${CHANNELS_GEN_DIR}/${base}.pb.cc)
  list(APPEND CHANNELS_PB_HDRS ${CHANNELS_GEN_DIR}/${base}.pb.h)
endforeach()
list(TRANSFORM CHANNELS_PROTOS PREPEND ${CHANNELS_PROTO_DIR}/ OUTPUT_VARIABLE CHANNELS_PROTO_FILES)
add_custom_command(
  OUTPUT ${CHANNELS_PB_SRCS} ${CHANNELS_PB_HDRS}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CHANNELS_GEN_DIR}
  COMMAND protobuf::protoc --cpp_out=${CHANNELS_GEN_DIR} -I ${CHANNELS_PROTO_DIR} ${CHANNELS_PROTOS}
  DEPENDS ${CHANNELS_PROTO_FILES} protobuf::protoc
  WORKING_DIRECTORY ${CHANNELS_PROTO_DIR}
  COMMENT "protoc: the channel schemas (foxglove, teleop.channels)"
  VERBATIM)
set_source_files_properties(${CHANNELS_PB_SRCS} PROPERTIES COMPILE_OPTIONS "-w")
add_library(teleop_channels src/channels.cpp ${CHANNELS_PB_SRCS})
add_library(teleop::channels ALIAS teleop_channels)
target_include_directories(teleop_channels PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                                  ${CMAKE_CURRENT_BINARY_DIR}/gen)
target_link_libraries(teleop_channels PUBLIC protobuf::libprotobuf teleop::core
                                       PRIVATE teleop::warnings)
