# privauctiond_net: the TLS peer mesh over Boost.Asio and OpenSSL (link framing, links, mesh,
# session set-up, the core's Transport over the mesh). Namespace privauctiond::net. The MPC core
# stays free of all of this: it sees only Transport.
add_library(privauctiond_net STATIC
  src/frame_codec.cc
  src/peer_link.cc
  src/peer_mesh.cc
  src/refusal_log.cc
  src/session_setup.cc
  src/tls_identity.cc
  src/tls_transport.cc)
target_include_directories(privauctiond_net PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(privauctiond_net PUBLIC privauction_core Boost::headers OpenSSL::SSL
                      OpenSSL::Crypto spdlog::spdlog Threads::Threads)
target_compile_definitions(privauctiond_net PUBLIC BOOST_ASIO_NO_DEPRECATED)
