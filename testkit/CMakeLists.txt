# privauction_testkit: test support that nothing installed links (namespace privauction::testkit):
# the throwaway PKI, the delaying relay, the loopback fleet, log capture, and helpers shared by
# the test files. privauctiond and privauctionctl never link it; tests, benchmarks and
# privauction-sim do.
add_library(privauction_testkit STATIC
  src/delay_relay.cc
  src/hostile_peer.cc
  src/loopback_fleet.cc
  src/pki.cc)
target_include_directories(privauction_testkit PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(privauction_testkit PUBLIC privauctiond_pki privauctiond_net privauction_core)

# privauction-hostile: an authenticated peer turned hostile, scripted, for tests/fleet (issue
# 23). A test tool: never installed.
if(PRIVAUCTION_BUILD_TESTS)
  find_package(CLI11 2 REQUIRED)
  add_executable(privauction-hostile tools/hostile_main.cc)
  target_link_libraries(privauction-hostile PRIVATE privauction_testkit privauctiond_lib
                        CLI11::CLI11 nlohmann_json::nlohmann_json)
endif()
