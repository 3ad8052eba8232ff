# The daemon's layers: net/ is the TLS peer mesh (privauctiond_net, namespace privauctiond::net).
add_subdirectory(net)

# privauctiond_lib: the daemon's own pieces (namespace privauctiond): the auction service and its
# control messages, the party order for the core; the config parser and API server join it.
add_library(privauctiond_lib STATIC
  src/auction_run.cc
  src/control_message.cc
  src/fleet_service.cc
  src/fleet_service_lifecycle.cc
  src/party_order.cc
  src/readiness.cc
  src/submission_check.cc)
target_include_directories(privauctiond_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(privauctiond_lib PUBLIC privauctiond_net privauction_core spdlog::spdlog
                      Boost::headers OpenSSL::Crypto Threads::Threads)
