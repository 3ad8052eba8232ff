# privauction_net: the daemon's networking and platform pieces (TLS peer mesh over Boost.Asio and
# OpenSSL, frame codec, session set-up, throwaway PKI for tests and the simulator, the delaying
# relay used to emulate Wi-Fi). The MPC core stays free of all of this: it sees only Transport.
file(GLOB PRIVAUCTION_NET_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
add_library(privauction_net STATIC ${PRIVAUCTION_NET_SOURCES})
target_include_directories(privauction_net PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(privauction_net PUBLIC privauction_core Boost::headers OpenSSL::SSL
                      OpenSSL::Crypto spdlog::spdlog Threads::Threads)
target_compile_definitions(privauction_net PUBLIC BOOST_ASIO_NO_DEPRECATED)
