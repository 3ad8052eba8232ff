# Scenario tests of privauction-sim, numbered in the manner of chrony's test/simulation.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
set(SIM $<TARGET_FILE:privauction-sim>)
set(CHECK ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_json.py ${SIM})

add_test(NAME sim.001_compare_5_parties_10000
         COMMAND ${CHECK} "d['mismatches'] == 0" "d['rounds'] <= 10" "d['count'] == 10000"
                 -- ops --op compare --parties 5 --count 10000 --json)
add_test(NAME sim.002_argmax_length_10
         COMMAND ${CHECK} "d['mismatches'] == 0" "d['rounds'] <= 4 * (8 + 1)"
                 -- ops --op argmax --parties 5 --count 200 --length 10 --json)
add_test(NAME sim.003_mul_one_round
         COMMAND ${CHECK} "d['mismatches'] == 0" "d['rounds'] == 1" "d['threshold'] == 3"
                 -- ops --op mul --parties 7 --count 5000 --seed 3 --json)
add_test(NAME sim.004_equal_interactive
         COMMAND ${CHECK} "d['mismatches'] == 0" "d['randomness'] == 'interactive'"
                 -- ops --op equal --parties 4 --count 2000 --randomness interactive --json)
add_test(NAME sim.005_compare_explicit_threshold
         COMMAND ${CHECK} "d['mismatches'] == 0" "d['threshold'] == 1"
                 -- ops --op compare --parties 6 --threshold 1 --count 500 --ell 16 --json)
add_test(NAME sim.006_argmax_many_parties
         COMMAND ${CHECK} "d['mismatches'] == 0"
                 -- ops --op argmax --parties 11 --count 20 --length 7 --json)

# Bad arguments: a one-line error and exit code 2.
foreach(bad
    "ops --op divide --parties 3 --count 1 --json"
    "ops --op mul --parties 3 --json"
    "ops --op mul --parties x --count 1 --json"
    "ops --op mul --parties 3 --count 1"
    "ops --op mul --parties 2 --count 1 --json"
    "ops --op compare --parties 3 --count 1 --ell 90 --json"
    "ops --op compare --parties 3 --count 1 --prime 2305843009213693951 --json"
    "ops --op mul --parties 3 --count 1 --threshold 2 --json"
    "frobnicate")
  string(MAKE_C_IDENTIFIER "${bad}" name)
  separate_arguments(args UNIX_COMMAND "${bad}")
  add_test(NAME sim.bad_args.${name}
           COMMAND ${CMAKE_COMMAND} -DSIM=${SIM} "-DARGS=${args}"
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit_2.cmake)
endforeach()
