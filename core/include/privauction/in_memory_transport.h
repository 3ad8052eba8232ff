// InMemoryNetwork: N parties in one process, for tests, benchmarks and privauction-sim.
//
// Each party gets an endpoint implementing Transport; a frame sent to party j is parked in j's
// Mailbox at once. Delivery is reliable and in order. The results of a protocol run are
// deterministic given the parties' seeds: frames are keyed, so thread scheduling changes only
// timing, never what a party computes. Thread-safe: each party runs on its own thread.
#pragma once

#include <memory>
#include <vector>

#include "privauction/mailbox.h"
#include "privauction/transport.h"

namespace privauction {

class InMemoryNetwork {
 public:
  explicit InMemoryNetwork(int parties);
  InMemoryNetwork(const InMemoryNetwork&) = delete;
  InMemoryNetwork& operator=(const InMemoryNetwork&) = delete;
  ~InMemoryNetwork();

  int parties() const { return static_cast<int>(endpoints_.size()); }
  Transport& endpoint(int party);
  Mailbox& mailbox(int party) { return *mailboxes_[party]; }

 private:
  class Endpoint;
  std::vector<std::unique_ptr<Mailbox>> mailboxes_;
  std::vector<std::unique_ptr<Endpoint>> endpoints_;
};

}  // namespace privauction
