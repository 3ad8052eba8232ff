# The daemon's layers: net/ is the TLS peer mesh (privauctiond_net, namespace privauctiond::net).
add_subdirectory(net)

# privauctiond_pki: the fleet's PKI (CA, keys, CSRs, signing, PEM files with safe modes), product
# code used by privauctionctl and, underneath TestPki, by the tests.
add_library(privauctiond_pki STATIC src/fleet_pki.cc)
target_include_directories(privauctiond_pki PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(privauctiond_pki PUBLIC privauction_core privauctiond_net OpenSSL::Crypto)

# privauctionctl: the robot-side and operator tool (daemon/ctl/). Its pieces are a library so
# that tests can reach them; it never links privauction_testkit.
find_package(CLI11 REQUIRED)
add_library(privauctionctl_lib STATIC
  ctl/api_client.cc
  ctl/ctl_format.cc
  ctl/fleet_init.cc
  ctl/values.cc)
target_include_directories(privauctionctl_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/ctl)
target_link_libraries(privauctionctl_lib PUBLIC privauctiond_pki nlohmann_json::nlohmann_json)
add_executable(privauctionctl ctl/main.cc)
target_link_libraries(privauctionctl PRIVATE privauctionctl_lib CLI11::CLI11)
target_compile_definitions(privauctionctl PRIVATE
                           PRIVAUCTIOND_VERSION="${PROJECT_VERSION}")
