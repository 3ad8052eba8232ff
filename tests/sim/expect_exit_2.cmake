# Runs ${SIM} ${ARGS}; passes when it exits with 2 and prints exactly one line on stderr.
execute_process(COMMAND ${SIM} ${ARGS} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err
                TIMEOUT 60)
string(STRIP "${err}" err_stripped)
string(REGEX MATCHALL "\n" newlines "${err_stripped}")
list(LENGTH newlines extra_lines)
if(NOT rc EQUAL 2)
  message(FATAL_ERROR "expected exit code 2, got ${rc}; stderr: ${err}")
endif()
if(err_stripped STREQUAL "" OR NOT extra_lines EQUAL 0)
  message(FATAL_ERROR "expected a one-line error, got: ${err}")
endif()
message(STATUS "exit 2: ${err_stripped}")
