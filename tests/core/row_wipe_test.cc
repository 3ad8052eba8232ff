// A robot's row leaves no copy behind (issue 23: two of three values of a submitted row were
// found in a core dump after the auction). This binary replaces the global operator new and
// delete; while a scan is on, every freed block is searched for the field encodings of party
// 0's (distinctive) valuations. RunAuction and RunAuctionClient must wipe the row, its shares
// and the assignment's shares on every way out, so no freed block may hold them.
#include <gtest/gtest.h>
#include <malloc.h>

#include <atomic>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <new>

#include "privauction/auction.h"
#include "privauction/committee.h"
#include "privauction/faulty_transport.h"
#include "privauction/local_cluster.h"
#include "privauction/random.h"

namespace {

constexpr int kPatterns = 3;
unsigned char g_patterns[kPatterns][sizeof(privauction::Fp)];
std::atomic<bool> g_scanning{false};
std::atomic<int> g_found{0};

void Scan(void* p) {
  if (p == nullptr || !g_scanning.load(std::memory_order_relaxed)) return;
  const size_t n = malloc_usable_size(p);
  const auto* b = static_cast<const unsigned char*>(p);
  for (int k = 0; k < kPatterns; ++k) {
    const size_t w = sizeof(g_patterns[k]);
    for (size_t i = 0; i + w <= n; i += 8) {  // allocations are 8-aligned, so are elements
      if (std::memcmp(b + i, g_patterns[k], w) == 0) {
        g_found.fetch_add(1, std::memory_order_relaxed);
        return;
      }
    }
  }
}

}  // namespace

void* operator new(size_t n) {
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* operator new[](size_t n) { return operator new(n); }
void operator delete(void* p) noexcept {
  Scan(p);
  std::free(p);
}
void operator delete[](void* p) noexcept { operator delete(p); }
void operator delete(void* p, size_t) noexcept { operator delete(p); }
void operator delete[](void* p, size_t) noexcept { operator delete(p); }

namespace privauction {
namespace {

const int64_t kSecret[kPatterns] = {0x3a5c7e91, 0x2b4d6f83, 0x1c3e5a77};

void SetPatterns() {
  const Field f = Field::Mersenne127();
  for (int k = 0; k < kPatterns; ++k) {
    const Fp x = f.FromInt(kSecret[k]);
    std::memcpy(g_patterns[k], &x, sizeof(x));
  }
}

AuctionParams Params() {
  AuctionParams p;
  p.ell = 32;
  // Padded: in the 4 x 3 committee case three tasks want the two robots with the secret
  // (about 2^30) values over the others (1..3), a price war the rectangular auction ends only
  // after its scaled phases (about 150 iterations at ell = 32, doc/auction.md), too slow for
  // this test. What is tested here is the wiping, not the algorithm.
  p.bertsekas.rectangular = 0;
  return p;
}

// A party's body: RunAuction with row {1, 2, 3}, engine party 0's the secret one; the row is
// wiped afterwards, as the daemon does.
PartyBody AuctionBody(AuctionShape shape) {
  return [shape](PartyContext& ctx) -> Status {
    Engine& e = ctx.engine();
    std::vector<int64_t> row = {1, 2, 3};
    if (e.self() == 0) row.assign(kSecret, kSecret + kPatterns);
    Result<AuctionOutcome> out = RunAuction(e, shape, Params(), row);
    SecureWipe(row);
    return out.status();
  };
}

// Runs `run` with the scan of freed blocks on; returns how many held the secret row.
int FreedBlocksHoldingTheRow(const std::function<void()>& run) {
  SetPatterns();
  g_found = 0;
  g_scanning = true;
  run();
  g_scanning = false;
  return g_found.load();
}

TEST(RowWipe, NoFreedBlockHoldsTheRowAfterAnAuction) {
  ClusterOptions o;
  o.parties = 3;
  o.seed = 11;
  Result<std::vector<PartyOutcome>> r = Status::Internal("not run");
  const int found = FreedBlocksHoldingTheRow(
      [&] { r = RunLocalCluster(Field::Mersenne127(), o, AuctionBody({3, 3})); });
  ASSERT_TRUE(r.ok());
  for (const auto& p : *r) ASSERT_TRUE(p.status.ok()) << p.status.ToString();
  EXPECT_EQ(found, 0) << "freed blocks held party 0's valuations";
}

TEST(RowWipe, NoFreedBlockHoldsTheRowAfterAnAbort) {
  // Party 2 corrupts its frames of the input round (step 2; set-up is step 1): party 0 leaves
  // RunAuction through an error return with its row in hand.
  ClusterOptions o;
  o.parties = 3;
  o.seed = 12;
  o.engine.abort_grace = std::chrono::milliseconds(200);
  o.faults.resize(3);
  o.faults[2].corrupt_at_step = 2;
  Result<std::vector<PartyOutcome>> r = Status::Internal("not run");
  const int found = FreedBlocksHoldingTheRow(
      [&] { r = RunLocalCluster(Field::Mersenne127(), o, AuctionBody({3, 3})); });
  ASSERT_TRUE(r.ok());
  ASSERT_EQ((*r)[0].status.code(), StatusCode::kAborted);
  EXPECT_EQ((*r)[0].status.abort_info()->step, 2u);
  EXPECT_EQ(found, 0) << "freed blocks held party 0's valuations";
}

TEST(RowWipe, NoFreedBlockHoldsTheRowOfACommitteeClient) {
  // Endpoint 0 is a client (its row goes through RunAuctionClient); engine party 0 (endpoint
  // 1) holds the same secret row as a member robot.
  ClusterOptions o;
  o.parties = 4;
  o.committee = {1, 2, 3};
  o.seed = 13;
  Result<std::vector<PartyOutcome>> r = Status::Internal("not run");
  const int found = FreedBlocksHoldingTheRow([&] {
    r = RunLocalCluster(Field::Mersenne127(), o, AuctionBody({4, 3}),
                        [&](CommitteeClient& client) -> Status {
                          std::vector<int64_t> row(kSecret, kSecret + kPatterns);
                          Result<AuctionOutcome> out =
                              RunAuctionClient(client, AuctionShape{4, 3}, Params(), row);
                          SecureWipe(row);
                          return out.status();
                        });
  });
  ASSERT_TRUE(r.ok());
  for (const auto& p : *r) ASSERT_TRUE(p.status.ok()) << p.status.ToString();
  EXPECT_EQ(found, 0) << "freed blocks held the client's valuations";
}

}  // namespace
}  // namespace privauction
