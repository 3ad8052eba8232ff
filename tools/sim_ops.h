// privauction-sim ops: K random instances of one MPC operation, run in one batch by N parties
// over the in-memory transport, every result checked against plaintext.
#pragma once

#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "privauction/engine.h"
#include "privauction/status.h"

namespace privauction::sim {

struct OpsOptions {
  std::string op;          // mul | compare | equal | argmax
  int parties = 3;
  int threshold = -1;      // -1: floor((N - 1) / 2)
  size_t count = 1;
  size_t length = 10;      // argmax vector length
  uint64_t seed = 1;
  int ell = 32;
  int kappa = 40;
  RandomnessMode randomness = RandomnessMode::kAuto;
  PrfKind prf = PrfKind::kAes128;  // the cipher of the parties' PRFs and Prgs (random.h)
  std::string prime;       // empty: 2^127 - 1
};

// Validates the options (InvalidArgument with a one-line message) and runs them.
Result<nlohmann::json> RunOps(const OpsOptions& options);

}  // namespace privauction::sim
