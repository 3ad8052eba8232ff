# privauction-sim: the simulator and benchmark driver over the in-memory transport.
add_library(privauction_sim_lib STATIC sim_ops.cc sim_auction.cc sim_party.cc instances.cc)
target_include_directories(privauction_sim_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(privauction_sim_lib PUBLIC privauction_core privauctiond_net privauction_testkit
                      nlohmann_json::nlohmann_json)
add_executable(privauction-sim privauction_sim.cc)
find_package(CLI11 2.1 REQUIRED)
target_link_libraries(privauction-sim PRIVATE privauction_sim_lib CLI11::CLI11)
