# The daemon's layers: net/ is the TLS peer mesh (privauctiond_net, namespace privauctiond::net);
# privauctiond_lib is the daemon's own pieces (namespace privauctiond): configuration, the local
# API (protocol and server), logging, systemd notification, argument parsing.
add_subdirectory(net)

find_package(tomlplusplus 3 REQUIRED)
find_package(CLI11 2 REQUIRED)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)

add_library(privauctiond_lib STATIC
  src/api_protocol.cc
  src/api_server.cc
  src/auction_run.cc
  src/auction_worker.cc
  src/config.cc
  src/config_summary.cc
  src/control_message.cc
  src/daemon_args.cc
  src/service_records.cc
  src/setup_check.cc
  src/start_plan.cc
  src/start_rules.cc
  src/fleet_service.cc
  src/fleet_service_lifecycle.cc
  src/fleet_service_start.cc
  src/logging.cc
  src/notify.cc
  src/party_order.cc
  src/readiness.cc
  src/submission_check.cc)
target_include_directories(privauctiond_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(privauctiond_lib PUBLIC privauctiond_net privauction_core spdlog::spdlog
                      nlohmann_json::nlohmann_json Boost::headers OpenSSL::Crypto
                      PkgConfig::SYSTEMD Threads::Threads
                      PRIVATE tomlplusplus::tomlplusplus CLI11::CLI11)
target_compile_definitions(privauctiond_lib PRIVATE
                           PRIVAUCTIOND_VERSION="${PROJECT_VERSION}")

# privauctiond_pki: the fleet's PKI (CA, keys, CSRs, signing, PEM files with safe modes), product
# code used by privauctionctl and, underneath TestPki, by the tests.
add_library(privauctiond_pki STATIC src/fleet_pki.cc)
target_include_directories(privauctiond_pki PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(privauctiond_pki PUBLIC privauction_core privauctiond_net OpenSSL::Crypto)

include(GNUInstallDirs)

# privauctionctl: the robot-side and operator tool (daemon/ctl/). Its pieces are a library so
# that tests can reach them; it never links privauction_testkit. `status` runs the installed
# privauctiond --check when the daemon cannot be reached (diagnose.h).
add_library(privauctionctl_lib STATIC
  ctl/api_client.cc
  ctl/ctl_format.cc
  ctl/diagnose.cc
  ctl/fleet_init.cc
  ctl/values.cc)
target_include_directories(privauctionctl_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/ctl)
target_link_libraries(privauctionctl_lib PUBLIC privauctiond_pki privauction_client_static
                      nlohmann_json::nlohmann_json)
target_compile_definitions(privauctionctl_lib PRIVATE
  PRIVAUCTIOND_INSTALLED_DAEMON="${CMAKE_INSTALL_FULL_SBINDIR}/privauctiond")
add_executable(privauctionctl ctl/main.cc)
target_link_libraries(privauctionctl PRIVATE privauctionctl_lib CLI11::CLI11)
target_compile_definitions(privauctionctl PRIVATE
                           PRIVAUCTIOND_VERSION="${PROJECT_VERSION}")

# privauctiond: the daemon, a thin composition of privauctiond_lib (never links the testkit).
add_executable(privauctiond main.cc)
target_link_libraries(privauctiond PRIVATE privauctiond_lib)

install(TARGETS privauctiond RUNTIME DESTINATION ${CMAKE_INSTALL_SBINDIR})
install(TARGETS privauctionctl RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# Debian bookworm keeps units in /lib/systemd/system (the package sets that); a plain install
# puts them under the prefix.
set(PRIVAUCTION_SYSTEMD_UNIT_DIR lib/systemd/system CACHE STRING "where the systemd units go")
install(FILES ${PROJECT_SOURCE_DIR}/systemd/privauctiond.service
              ${PROJECT_SOURCE_DIR}/systemd/privauctiond.socket
        DESTINATION ${PRIVAUCTION_SYSTEMD_UNIT_DIR})
set(PRIVAUCTION_TMPFILES_DIR lib/tmpfiles.d CACHE STRING "where the tmpfiles.d entry goes")
install(FILES ${PROJECT_SOURCE_DIR}/systemd/privauctiond.tmpfiles
        DESTINATION ${PRIVAUCTION_TMPFILES_DIR} RENAME privauctiond.conf)
install(FILES ${PROJECT_SOURCE_DIR}/etc/privauctiond.conf
        DESTINATION ${CMAKE_INSTALL_FULL_SYSCONFDIR}/privauctiond)
install(FILES ${PROJECT_SOURCE_DIR}/doc/man/privauctiond.8 DESTINATION ${CMAKE_INSTALL_MANDIR}/man8)
install(FILES ${PROJECT_SOURCE_DIR}/doc/man/privauctionctl.1 DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
install(FILES ${PROJECT_SOURCE_DIR}/doc/man/privauctiond.conf.5 DESTINATION ${CMAKE_INSTALL_MANDIR}/man5)
