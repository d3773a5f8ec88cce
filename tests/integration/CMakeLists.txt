# Integration tests: real DDS participants in one process, the shim in the path (label
# "integration").
include(GoogleTest)
add_executable(test_shim test_shim.cpp)
target_link_libraries(test_shim PRIVATE teleop::netem teleop::idl teleop::sim teleop::config teleop::test_support
                                        GTest::gtest_main teleop::warnings)
# Timing-sensitive (2 ms precision on real sockets): alone, not beside other tests.
gtest_discover_tests(test_shim DISCOVERY_MODE PRE_TEST
  PROPERTIES LABELS integration TIMEOUT 120 RUN_SERIAL TRUE)

add_executable(test_endpoint test_endpoint.cpp)
target_link_libraries(test_endpoint PRIVATE teleop::transport teleop::idl teleop::test_support fastrtps GTest::gtest_main
                                            teleop::warnings)
gtest_discover_tests(test_endpoint DISCOVERY_MODE PRE_TEST PROPERTIES LABELS integration TIMEOUT 60)

# DDS-Security: generates credentials with deploy/security/make-pki.sh into the build tree; as
# root / CAP_NET_RAW it also captures loopback datagrams (AF_PACKET; skipped without). Fixed UDP
# domains per process.
add_executable(test_security test_security.cpp)
target_link_libraries(test_security PRIVATE teleop::transport teleop::idl teleop::test_support fastrtps
                                            GTest::gtest_main teleop::warnings)
gtest_discover_tests(test_security DISCOVERY_MODE PRE_TEST
  PROPERTIES LABELS integration TIMEOUT 60 RUN_SERIAL TRUE)

# The operator's path: a console's inputs to the master's console reader, the pinning, the counts.
add_executable(test_console test_console.cpp)
target_link_libraries(test_console PRIVATE teleop::transport teleop::test_support fastrtps
                                           GTest::gtest_main teleop::warnings)
gtest_discover_tests(test_console DISCOVERY_MODE PRE_TEST PROPERTIES LABELS integration TIMEOUT 60)

# DDS-Security on the operator's path (teleop_operator): the operator identity drives the
# master's console reader, the monitor's and an unsecured console cannot. Its own credentials in
# the build tree (make-pki.sh plus a forged permissions document).
add_executable(test_console_security test_console_security.cpp)
target_link_libraries(test_console_security PRIVATE teleop::transport teleop::idl teleop::test_support
                                                    fastrtps GTest::gtest_main teleop::warnings)
gtest_discover_tests(test_console_security DISCOVERY_MODE PRE_TEST
  PROPERTIES LABELS integration TIMEOUT 60 RUN_SERIAL TRUE)
