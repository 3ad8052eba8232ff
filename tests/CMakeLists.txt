include(GoogleTest)

# One test binary per file; `libs` are what it links besides GoogleTest.
function(privauction_test name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60
                       PROPERTIES TIMEOUT 1200)
endfunction()

foreach(t auction_output_test auction_plain_test auction_test build_config_test determinant_test
          committee_test engine_test field_test iteration_cost_test link_model_test mailbox_test
          malicious_auction_test malicious_test
          relay_test
          protocols_test prss_test random_test row_wipe_test seeded_sharing_test shamir_test
          value_bits_test)
  privauction_test(${t} core/${t}.cc privauction_core privauction_testkit)
endforeach()
# The portable 128-bit classes against the native __int128 (header only; core for the include path).
privauction_test(uint128_test core/uint128_test.cc privauction_core)
foreach(t delay_relay_test frame_codec_test pki_test s_client_test tls_mesh_test)
  privauction_test(${t} daemon/${t}.cc privauctiond_net privauction_testkit privauction_sim_lib)
endforeach()
# The product PKI and privauctionctl's pieces: product libraries only, no testkit.
privauction_test(fleet_pki_test daemon/fleet_pki_test.cc privauctiond_pki)
privauction_test(ctl_test daemon/ctl_test.cc privauctionctl_lib privauctiond_lib)
# The daemon's own pieces (privauctiond_lib); gmock for the fake AuctionService.
foreach(t api_protocol_test api_server_test config_test daemon_args_test logging_test
          notify_test)
  privauction_test(${t} daemon/${t}.cc privauctiond_lib privauction_testkit GTest::gmock)
endforeach()
target_compile_definitions(config_test PRIVATE PRIVAUCTION_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# Issue 23: the [api] limits and the handshake default against the documents; exact SAN match.
privauction_test(config_limits_test daemon/config_limits_test.cc privauctiond_lib)
target_compile_definitions(config_limits_test
                           PRIVATE PRIVAUCTION_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
privauction_test(tls_identity_test daemon/tls_identity_test.cc privauctiond_net privauction_testkit)
# The mesh's refusal log alone: a fake clock, no sockets.
privauction_test(refusal_log_test daemon/refusal_log_test.cc privauctiond_net privauction_testkit)
# Issue 23: what a reload reports as needing a restart; every API error code documented.
privauction_test(config_summary_test daemon/config_summary_test.cc privauctiond_lib)
privauction_test(api_error_codes_test daemon/api_error_codes_test.cc privauctiond_lib)
target_compile_definitions(api_error_codes_test
                           PRIVATE PRIVAUCTION_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
privauction_test(fleet_parts_test daemon/fleet_parts_test.cc privauctiond_lib privauction_testkit)
# The worker thread and its queue alone (issue 25).
privauction_test(auction_worker_test daemon/auction_worker_test.cc privauctiond_lib)
# libprivauction-client alone (the library robot software links).
privauction_test(client_test client/client_test.cc privauction_client)
privauction_test(fleet_service_test daemon/fleet_service_test.cc privauctiond_lib privauction_testkit)
add_subdirectory(sim)
add_subdirectory(ctl)
add_subdirectory(fleet)
# Every "see doc/X.md, "Heading"" in the code, scripts and units names a heading that exists.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME docs.hint_headings
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/docs/check_headings.py
                 ${PROJECT_SOURCE_DIR})
set_tests_properties(docs.hint_headings PROPERTIES PASS_REGULAR_EXPRESSION "PASS" TIMEOUT 60)
# The Python client alone (against a scripted stand-in for the daemon).
add_test(NAME python.client
         COMMAND ${Python3_EXECUTABLE} -m unittest -v test_privauction
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/python)
set_tests_properties(python.client PROPERTIES TIMEOUT 120
                     ENVIRONMENT "PYTHONPATH=${PROJECT_SOURCE_DIR}/client/python")
