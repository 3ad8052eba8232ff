# Client libraries of the local API (doc/api.md), for robot software:
# - libprivauction-client (C++, <privauction/client.h>, pkg-config privauction-client), a shared
#   library with SONAME libprivauction-client.so.1; privauctionctl talks to the daemon through it;
# - the Python module `privauction` (standard library only), installed where Debian's python3
#   finds modules.
include(GNUInstallDirs)

# One compilation, two libraries: the shared one that is installed, and a static one that
# privauctionctl links (so that the privauctiond package needs no libprivauction-client1).
add_library(privauction_client_objects OBJECT cpp/src/client.cc)
set_target_properties(privauction_client_objects PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(privauction_client_objects PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/cpp/include>)
target_link_libraries(privauction_client_objects PUBLIC nlohmann_json::nlohmann_json)

add_library(privauction_client SHARED $<TARGET_OBJECTS:privauction_client_objects>)
set_target_properties(privauction_client PROPERTIES
  OUTPUT_NAME privauction-client
  VERSION 1.0.0
  SOVERSION 1)
target_include_directories(privauction_client PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/cpp/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(privauction_client PUBLIC nlohmann_json::nlohmann_json)

add_library(privauction_client_static STATIC $<TARGET_OBJECTS:privauction_client_objects>)
target_include_directories(privauction_client_static PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/cpp/include>)
target_link_libraries(privauction_client_static PUBLIC nlohmann_json::nlohmann_json)
install(TARGETS privauction_client LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(FILES cpp/include/privauction/client.h
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/privauction)
configure_file(cpp/privauction-client.pc.in privauction-client.pc @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/privauction-client.pc
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

# The example robot program in C++ (examples/cpp/robot.cc), built with the tree and run by the
# fleet tests; installed as an example, not as a program.
add_executable(privauction-example-robot ${PROJECT_SOURCE_DIR}/examples/cpp/robot.cc)
target_link_libraries(privauction-example-robot PRIVATE privauction_client)

set(PRIVAUCTION_PYTHON_DIR lib/python3/dist-packages CACHE STRING
    "where the Python module privauction goes (under the prefix)")
install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/python/privauction/__init__.py
        DESTINATION ${PRIVAUCTION_PYTHON_DIR}/privauction)
