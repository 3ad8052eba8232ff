# Contract tests of privauctionctl (check_ctl.py): usage errors exit 2 with the reason, an
# unreachable daemon exits 1 with the path and a hint, `result` exit codes and the requests sent
# against a fake daemon on a Unix socket, fleet-init's lines and files, the cert round trip;
# ctl.diagnose: what `status` says when the daemon cannot be reached, with the real
# privauctiond --check.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
foreach(case usage unreachable api fleet cert)
  add_test(NAME ctl.${case}
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_ctl.py
                   $<TARGET_FILE:privauctionctl> ${case})
  set_tests_properties(ctl.${case} PROPERTIES TIMEOUT 300)
endforeach()
add_test(NAME ctl.diagnose
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_ctl.py
                 $<TARGET_FILE:privauctionctl> diagnose $<TARGET_FILE:privauctiond>)
set_tests_properties(ctl.diagnose PROPERTIES TIMEOUT 300 LABELS native_only)  # (tests/fleet)
