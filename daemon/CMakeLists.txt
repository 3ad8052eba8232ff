# The daemon's layers: net/ is the TLS peer mesh (privauctiond_net, namespace privauctiond::net).
add_subdirectory(net)

# privauctiond_pki: the fleet's PKI (CA, keys, CSRs, signing, PEM files with safe modes), product
# code used by privauctionctl and, underneath TestPki, by the tests.
add_library(privauctiond_pki STATIC src/fleet_pki.cc)
target_include_directories(privauctiond_pki PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(privauctiond_pki PUBLIC privauction_core privauctiond_net OpenSSL::Crypto)
