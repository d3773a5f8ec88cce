# DDS types: fastddsgen (Debian's, needs Java) generates C++ into the build tree at build time.
find_program(FASTDDSGEN fastddsgen REQUIRED)
set(IDL_OUT ${CMAKE_CURRENT_BINARY_DIR}/gen)
set(IDL_SRCS ${IDL_OUT}/teleop.cxx ${IDL_OUT}/teleopPubSubTypes.cxx)
add_custom_command(
  OUTPUT ${IDL_SRCS} ${IDL_OUT}/teleop.h ${IDL_OUT}/teleopPubSubTypes.h
  COMMAND ${CMAKE_COMMAND} -E make_directory ${IDL_OUT}
  COMMAND ${FASTDDSGEN} -replace -d ${IDL_OUT} ${CMAKE_CURRENT_SOURCE_DIR}/teleop.idl > /dev/null
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/teleop.idl
  COMMENT "fastddsgen teleop.idl")
add_library(teleop_idl ${IDL_SRCS})
add_library(teleop::idl ALIAS teleop_idl)
target_include_directories(teleop_idl PUBLIC ${IDL_OUT})
target_link_libraries(teleop_idl PUBLIC fastrtps fastcdr)
set_source_files_properties(${IDL_SRCS} PROPERTIES COMPILE_OPTIONS "-w")
