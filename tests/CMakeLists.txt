include(GoogleTest)

# One test binary per file; `libs` are what it links besides GoogleTest.
function(privauction_test name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60
                       PROPERTIES TIMEOUT 600)
endfunction()

foreach(t auction_output_test auction_plain_test auction_test build_config_test determinant_test
          engine_test field_test
          protocols_test prss_test random_test shamir_test)
  privauction_test(${t} core/${t}.cc privauction_core privauction_testkit)
endforeach()
foreach(t delay_relay_test frame_codec_test pki_test s_client_test tls_mesh_test)
  privauction_test(${t} daemon/${t}.cc privauctiond_net privauction_testkit privauction_sim_lib)
endforeach()
add_subdirectory(sim)
