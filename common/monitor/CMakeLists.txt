# teleop-monitor's pieces: the session view and its JSON frames, the per-client frame queue, the
# Boost.Beast HTTP / WebSocket server and the page it serves (web/index.html, embedded), the
# Foxglove WebSocket protocol and the recording's channels it publishes (teleop::channels).
set(page_src ${CMAKE_CURRENT_SOURCE_DIR}/web/index.html)
set(page_cpp ${CMAKE_CURRENT_BINARY_DIR}/monitor_page.cpp)
add_custom_command(
  OUTPUT ${page_cpp}
  COMMAND ${CMAKE_COMMAND} -DIN=${page_src} -DOUT=${page_cpp} -DNAME=kTeleopMonitorPage
          -P ${PROJECT_SOURCE_DIR}/cmake/embed_file.cmake
  DEPENDS ${page_src} ${PROJECT_SOURCE_DIR}/cmake/embed_file.cmake
  COMMENT "Embedding the monitor's page")

add_library(teleop_monitor src/view.cpp src/server.cpp src/foxglove.cpp src/channel_feed.cpp
                           ${page_cpp})
add_library(teleop::monitor ALIAS teleop_monitor)
target_include_directories(teleop_monitor PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(teleop_monitor PUBLIC teleop::transport teleop::core Boost::headers
                                     Threads::Threads PRIVATE teleop::channels teleop::warnings)
