# Real privauctiond processes on 127.0.0.1, driven through privauctionctl and the raw API socket
# (tests/fleet/fleet_test.py says what each scenario shows).
find_package(Python3 REQUIRED COMPONENTS Interpreter)
set(FLEET ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/fleet_test.py
    $<TARGET_FILE:privauctiond> $<TARGET_FILE:privauctionctl>)
foreach(shape "3 0 3" "5 0 5" "6 1 6" "4 1 3")
  string(REPLACE " " "_" name "${shape}")
  separate_arguments(args UNIX_COMMAND "${shape}")
  add_test(NAME fleet.solve_${name} COMMAND ${FLEET} solve ${args})
endforeach()
# Committee mode: "robots helpers tasks committee"; clients inside and outside.
foreach(shape "2 2 2 3" "7 0 5 3" "4 2 4 5" "12 0 8 3")
  string(REPLACE " " "_" name "${shape}")
  separate_arguments(args UNIX_COMMAND "${shape}")
  add_test(NAME fleet.committee_${name} COMMAND ${FLEET} committee ${args})
  set_tests_properties(fleet.committee_${name} PROPERTIES TIMEOUT 600 PASS_REGULAR_EXPRESSION "PASS")
endforeach()
foreach(who client member)
  add_test(NAME fleet.committee_lost_${who} COMMAND ${FLEET} committee_lost ${who})
  set_tests_properties(fleet.committee_lost_${who} PROPERTIES TIMEOUT 600
                       PASS_REGULAR_EXPRESSION "PASS")
endforeach()
# A hostile authenticated peer (issue 23): 1,100,000 flood frames and 20,000 random frame streams
# per target daemon, all robots computing and as a committee client. Under the sanitizers, which
# look for memory errors rather than at the counts, 250,000 and 5,000 (the bounds on what a
# daemon holds are the same).
if(PRIVAUCTION_SANITIZE)
  set(hostile_counts 250000 5000)
else()
  set(hostile_counts 1100000 20000)
endif()
foreach(mode robots committee)
  add_test(NAME fleet.hostile_${mode} COMMAND ${FLEET} hostile ${mode}
           $<TARGET_FILE:privauction-hostile> ${hostile_counts})
  set_tests_properties(fleet.hostile_${mode} PROPERTIES TIMEOUT 900 PASS_REGULAR_EXPRESSION "PASS")
endforeach()
# Issue 27: the daemon built with the cheat hook, a test-only binary (never installed or
# packaged): PRIVAUCTION_TEST_CHEAT="PHASE:ROUND:DELTA" makes it deviate from the protocol.
add_executable(privauctiond-test-cheat ${PROJECT_SOURCE_DIR}/daemon/main.cc)
target_compile_definitions(privauctiond-test-cheat PRIVATE PRIVAUCTIOND_TEST_CHEAT_BUILD=1)
target_link_libraries(privauctiond-test-cheat PRIVATE privauctiond_lib)
foreach(scenario waiting kill kill_final stop unprovisioned api group notify secrets range
         watch python_client cpp_client)
  add_test(NAME fleet.${scenario} COMMAND ${FLEET} ${scenario})
endforeach()
add_test(NAME fleet.malicious COMMAND ${FLEET} malicious $<TARGET_FILE:privauctiond-test-cheat>)
# ... in committee mode: a client that deals an inconsistent row, a member that lies to the
# clients in their output shares.
add_test(NAME fleet.malicious_committee
         COMMAND ${FLEET} malicious_committee $<TARGET_FILE:privauctiond-test-cheat>)
# ... past 12 computing peers: 13 robots, no PRSS (interactive randomness, verified).
add_test(NAME fleet.malicious_large
         COMMAND ${FLEET} malicious_large $<TARGET_FILE:privauctiond-test-cheat>)
set_tests_properties(fleet.solve_3_0_3 fleet.solve_5_0_5 fleet.solve_6_1_6 fleet.solve_4_1_3
                     fleet.waiting fleet.kill fleet.kill_final fleet.watch fleet.python_client fleet.cpp_client fleet.malicious fleet.malicious_committee fleet.malicious_large fleet.stop fleet.unprovisioned fleet.api
                     fleet.group fleet.notify fleet.secrets fleet.range
                     PROPERTIES TIMEOUT 600 PASS_REGULAR_EXPRESSION "PASS")
# Ten robots with the default configuration, each daemon with about a fifth of this 2-core
# machine: minutes, so labelled `long` (scripts/test --long runs it; CI does not).
add_test(NAME fleet.solve_10_0_10 COMMAND ${FLEET} solve 10 0 10)
set_tests_properties(fleet.solve_10_0_10 PROPERTIES TIMEOUT 1800 PASS_REGULAR_EXPRESSION "PASS"
                     LABELS long RUN_SERIAL TRUE)
# A scenario that cannot run here (e.g. fleet.group without root) exits 77: a skip, never a pass.
get_property(fleet_tests DIRECTORY PROPERTY TESTS)
set_tests_properties(${fleet_tests} PROPERTIES SKIP_RETURN_CODE 77)
# Robots that come and go (issue 25): absent robots, below the quorum, a split fleet, and a churn
# soak (short here; scripts/test --long runs 200 auctions).
set(CHURN ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/churn_test.py
    $<TARGET_FILE:privauctiond> $<TARGET_FILE:privauctionctl>)
foreach(scenario absent quorum split committee_quorum)
  add_test(NAME fleet.${scenario} COMMAND ${CHURN} ${scenario})
  set_tests_properties(fleet.${scenario} PROPERTIES TIMEOUT 600 PASS_REGULAR_EXPRESSION "PASS"
                       SKIP_RETURN_CODE 77)
endforeach()
# Robots missing in malicious mode: the auctions run among the present ones, verified.
add_test(NAME fleet.absent_malicious COMMAND ${CHURN} absent malicious)
set_tests_properties(fleet.absent_malicious PROPERTIES TIMEOUT 600 PASS_REGULAR_EXPRESSION "PASS"
                     SKIP_RETURN_CODE 77)
add_test(NAME fleet.churn_short COMMAND ${CHURN} churn 12)
set_tests_properties(fleet.churn_short PROPERTIES TIMEOUT 900 PASS_REGULAR_EXPRESSION "PASS"
                     SKIP_RETURN_CODE 77)
add_test(NAME fleet.churn COMMAND ${CHURN} churn 200)
set_tests_properties(fleet.churn PROPERTIES TIMEOUT 3600 PASS_REGULAR_EXPRESSION "PASS"
                     LABELS long RUN_SERIAL TRUE SKIP_RETURN_CODE 77)
set_tests_properties(fleet.cpp_client PROPERTIES ENVIRONMENT
                     "PRIVAUCTION_EXAMPLE_ROBOT=$<TARGET_FILE:privauction-example-robot>")
# Scenarios that mostly wait (gathering windows, timeouts, restarts) and run code paths the
# sanitized fleet tests above already cover: labelled `native_only`, so that scripts/test runs
# them in the normal build only (its ASan stage runs -LE 'long|native_only').
set_tests_properties(fleet.churn_short fleet.committee_lost_client fleet.stop fleet.split
                     fleet.absent_malicious fleet.committee_12_0_8_3 fleet.committee_quorum
                     fleet.malicious_large PROPERTIES LABELS native_only)
