#include "privauction/in_memory_transport.h"

#include <string>

namespace privauction {

class InMemoryNetwork::Endpoint final : public Transport {
 public:
  Endpoint(InMemoryNetwork& net, int self) : net_(net), self_(self) {}

  int self() const override { return self_; }
  int parties() const override { return net_.parties(); }

  Status Send(int to, uint64_t session, uint64_t step, Bytes payload) override {
    if (to < 0 || to >= parties() || to == self_) {
      return Status::InvalidArgument("no such peer " + std::to_string(to));
    }
    // In one process every frame comes from our own code: nothing to refuse.
    (void)net_.mailbox(to).Deliver(Frame{FrameType::kData, session, step, self_, std::move(payload)});
    return Status::Ok();
  }

  Result<Bytes> Receive(int from, uint64_t session, uint64_t step,
                        Clock::time_point deadline) override {
    return net_.mailbox(self_).Take(from, session, step, deadline);
  }

  void SendAbort(uint64_t session, const Bytes& encoded) override {
    for (int p = 0; p < parties(); ++p) {
      if (p != self_) (void)net_.mailbox(p).Deliver(Frame{FrameType::kAbort, session, 0, self_, encoded});
    }
  }

  std::vector<std::pair<int, Bytes>> CollectAborts(uint64_t session,
                                                   Clock::time_point until) override {
    return net_.mailbox(self_).CollectAborts(session, self_, until);
  }

  void EndSession(uint64_t session) override { net_.mailbox(self_).EndSession(session); }

 private:
  InMemoryNetwork& net_;
  int self_;
};

InMemoryNetwork::InMemoryNetwork(int parties) {
  for (int i = 0; i < parties; ++i) mailboxes_.push_back(std::make_unique<Mailbox>(parties));
  for (int i = 0; i < parties; ++i) endpoints_.push_back(std::make_unique<Endpoint>(*this, i));
}

InMemoryNetwork::~InMemoryNetwork() = default;

Transport& InMemoryNetwork::endpoint(int party) { return *endpoints_[party]; }

}  // namespace privauction
