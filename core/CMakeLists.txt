# privauction_core: the MPC engine. Links GMP, libcrypto and the standard library only; it knows
# nothing of sockets, TLS, logging or systemd (those live in daemon/).
add_library(privauction_core STATIC
  src/argmax.cc
  src/arith.cc
  src/abort_agreement.cc
  src/auction.cc
  src/auction_bertsekas.cc
  src/auction_paper.cc
  src/auction_rectangular.cc
  src/auction_plain.cc
  src/committee.cc
  src/comparison.cc
  src/cost_model.cc
  src/determinant.cc
  src/engine.cc
  src/engine_verify.cc
  src/faulty_transport.cc
  src/field.cc
  src/in_memory_transport.cc
  src/iteration_cost.cc
  src/link_model.cc
  src/local_cluster.cc
  src/mailbox.cc
  src/preprocessing.cc
  src/round_cost.cc
  src/seeded_sharing.cc
  src/prss.cc
  src/random.cc
  src/shamir.cc
  src/small_range.cc
  src/value_bits.cc
  src/status.cc
  src/wire.cc)
target_include_directories(privauction_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(privauction_core PUBLIC PkgConfig::GMP OpenSSL::Crypto Threads::Threads)
set_target_properties(privauction_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
