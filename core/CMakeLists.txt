# privauction_core: the MPC engine. Links GMP, libcrypto and the standard library only; it knows
# nothing of sockets, TLS, logging or systemd (those live in daemon/).
file(GLOB PRIVAUCTION_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
add_library(privauction_core STATIC ${PRIVAUCTION_CORE_SOURCES})
target_include_directories(privauction_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(privauction_core PUBLIC PkgConfig::GMP OpenSSL::Crypto Threads::Threads)
set_target_properties(privauction_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
