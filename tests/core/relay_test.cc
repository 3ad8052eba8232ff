// The two relays of Engine (all-to-all and king) on N parties in one process: the same values
// from every kind of round, with PRSS and with interactive randomness, and frame and byte
// counts equal to FusedRoundCost (round_cost.h).
#include <gtest/gtest.h>

#include <tuple>

#include "privauction/arith.h"
#include "privauction/comparison.h"
#include "privauction/local_cluster.h"
#include "privauction/preprocessing.h"
#include "privauction/round_cost.h"

namespace privauction {
namespace {

const Field kField = Field::Mersenne127();

struct Case {
  int parties;
  RandomnessMode randomness;
  Relay relay;
  PrfKind prf = PrfKind::kAes128;
};

std::string Name(const testing::TestParamInfo<Case>& info) {
  const Case& c = info.param;
  return "N" + std::to_string(c.parties) +
         (c.randomness == RandomnessMode::kPrss ? "_prss" : "_interactive") +
         (c.relay == Relay::kKing ? "_king" : "_all") +
         (c.prf == PrfKind::kAes128 ? "" : std::string("_") + PrfKindName(c.prf));
}

class RelayTest : public testing::TestWithParam<Case> {
 protected:
  ClusterOptions Options() const {
    ClusterOptions o;
    o.parties = GetParam().parties;
    o.engine.randomness = GetParam().randomness;
    o.engine.relay = GetParam().relay;
    o.engine.prf = GetParam().prf;
    return o;
  }
};

// Party 0 inputs 2k values; the round reduces k products, opens k values and (PRSS) opens k
// local degree-2t products; every result is checked against the plaintext (and every opening
// against all N shares, so a zero sharing of the wrong degree fails too).
TEST_P(RelayTest, EveryKindOfRoundGivesThePlaintextResult) {
  const ClusterOptions o = Options();
  const int n = o.parties;
  for (size_t k : {size_t{1}, size_t{3}, size_t{40}}) {
    std::vector<Fp> a_plain, b_plain;
    for (size_t i = 0; i < k; ++i) {
      a_plain.push_back(kField.FromInt(static_cast<int64_t>(7 * i) - 50));
      b_plain.push_back(kField.FromInt(static_cast<int64_t>(i * i) + 3));
    }
    std::vector<Status> bad(n, Status::Ok());
    auto r = RunLocalCluster(kField, o, [&](PartyContext& ctx) -> Status {
      Engine& e = ctx.engine();
      std::vector<size_t> counts(n, 0);
      counts[0] = 2 * k;
      std::vector<Fp> mine;
      if (e.self() == 0) {
        mine = a_plain;
        mine.insert(mine.end(), b_plain.begin(), b_plain.end());
      }
      PA_ASSIGN_OR_RETURN(auto in, e.Input(counts, mine));
      const Shares a(in[0].begin(), in[0].begin() + k), b(in[0].begin() + k, in[0].end());
      Shares local(k), local2(k);
      for (size_t i = 0; i < k; ++i) local[i] = kField.Mul(a[i], b[i]);
      for (size_t i = 0; i < k; ++i) local2[i] = kField.Mul(a[i], a[i]);
      PA_ASSIGN_OR_RETURN(auto fused, e.FusedRound(local, b, local2));
      PA_ASSIGN_OR_RETURN(auto products, e.Open(fused.products, "products"));
      for (size_t i = 0; i < k; ++i) {
        if (products[i] != kField.Mul(a_plain[i], b_plain[i]) || fused.opened[i] != b_plain[i] ||
            fused.opened_products[i] != kField.Mul(a_plain[i], a_plain[i])) {
          bad[e.self()] = Status::Internal("wrong value at " + std::to_string(i));
        }
      }
      PA_ASSIGN_OR_RETURN(Shares m, e.Mul(a, b));
      PA_ASSIGN_OR_RETURN(auto mv, e.Open(m, "mul"));
      for (size_t i = 0; i < k; ++i) {
        if (mv[i] != kField.Mul(a_plain[i], b_plain[i])) bad[e.self()] = Status::Internal("mul");
      }
      return Status::Ok();
    });
    ASSERT_TRUE(r.ok());
    for (int i = 0; i < n; ++i) {
      ASSERT_TRUE((*r)[i].status.ok()) << (*r)[i].status.ToString();
      EXPECT_TRUE(bad[i].ok()) << "party " << i << " k=" << k << ": " << bad[i].ToString();
    }
  }
}

// Comparisons run end to end on either relay (masks, masked opening, carry tree).
TEST_P(RelayTest, LessThanIsRight) {
  const ClusterOptions o = Options();
  const int n = o.parties;
  std::vector<int64_t> x = {-5, 0, 7, 1000, -1000, 3}, y = {3, 0, 7, -1000, 999, -4};
  std::vector<std::vector<Fp>> got(n);
  auto r = RunLocalCluster(kField, o, [&](PartyContext& ctx) -> Status {
    Engine& e = ctx.engine();
    std::vector<size_t> counts(n, 0);
    counts[0] = 2 * x.size();
    std::vector<Fp> mine;
    if (e.self() == 0) {
      for (int64_t v : x) mine.push_back(kField.FromInt(v));
      for (int64_t v : y) mine.push_back(kField.FromInt(v));
    }
    PA_ASSIGN_OR_RETURN(auto in, e.Input(counts, mine));
    const Shares a(in[0].begin(), in[0].begin() + x.size()), b(in[0].begin() + x.size(), in[0].end());
    PA_ASSIGN_OR_RETURN(Shares lt, LessThan(e, a, b, ComparisonParams{}));
    PA_ASSIGN_OR_RETURN(got[e.self()], e.Open(lt, "lt"));
    return Status::Ok();
  });
  ASSERT_TRUE(r.ok());
  for (int i = 0; i < n; ++i) {
    ASSERT_TRUE((*r)[i].status.ok()) << (*r)[i].status.ToString();
    for (size_t k = 0; k < x.size(); ++k) {
      EXPECT_EQ(got[i][k], x[k] < y[k] ? kField.One() : kField.Zero()) << k;
    }
  }
}

// One round of each shape costs exactly what FusedRoundCost says (all parties together).
TEST_P(RelayTest, RoundTrafficEqualsTheFormula) {
  const ClusterOptions o = Options();
  const int n = o.parties;
  const std::vector<RoundShape> shapes = {{5, 0, 0}, {0, 5, 0}, {0, 0, 5}, {3, 4, 5},
                                          {1, 0, 0}, {0, 1, 0}, {2 * static_cast<size_t>(n), 1, 0},
                                          {0, 0, 0}};
  for (const RoundShape& shape : shapes) {
    std::vector<RoundCost> measured(n);
    bool prss = false;
    auto r = RunLocalCluster(kField, o, [&](PartyContext& ctx) -> Status {
      Engine& e = ctx.engine();
      prss = e.uses_prss();
      PA_ASSIGN_OR_RETURN(Shares s, e.Random(shape.products + shape.opens + shape.product_opens));
      const Shares p(s.begin(), s.begin() + shape.products);
      const Shares q(s.begin() + shape.products, s.begin() + shape.products + shape.opens);
      const Shares z(s.begin() + shape.products + shape.opens, s.end());
      ctx.BeginOp();
      PA_ASSIGN_OR_RETURN(auto out, e.FusedRound(p, q, z));
      ctx.EndOp();
      measured[e.self()] = RoundCost{ctx.op_stats.rounds, ctx.op_stats.messages_sent,
                                     ctx.op_stats.bytes_sent};
      return Status::Ok();
    });
    ASSERT_TRUE(r.ok());
    RoundCost total;
    for (int i = 0; i < n; ++i) {
      ASSERT_TRUE((*r)[i].status.ok()) << (*r)[i].status.ToString();
      EXPECT_EQ(measured[i].rounds, measured[0].rounds);
      total.messages += measured[i].messages;
      total.bytes += measured[i].bytes;
    }
    const RoundCost want = FusedRoundCost(GetParam().relay, prss, n, (n - 1) / 2, shape,
                                          kField.byte_width());
    EXPECT_EQ(measured[0].rounds, want.rounds) << shape.products << "/" << shape.opens << "/"
                                               << shape.product_opens;
    EXPECT_EQ(total.messages, want.messages) << shape.products << "/" << shape.opens << "/"
                                             << shape.product_opens;
    EXPECT_EQ(total.bytes, want.bytes) << shape.products << "/" << shape.opens << "/"
                                       << shape.product_opens;
  }
}

// The square trick opened directly at degree 2t gives bits, as the reduced opening does.
TEST_P(RelayTest, DirectSquaresGiveRandomBits) {
  const ClusterOptions o = Options();
  const int n = o.parties;
  for (SquareOpening sq : {SquareOpening::kReduced, SquareOpening::kDirect}) {
    std::vector<std::vector<Fp>> bits(n);
    auto r = RunLocalCluster(kField, o, [&](PartyContext& ctx) -> Status {
      Engine& e = ctx.engine();
      PA_ASSIGN_OR_RETURN(Preprocessed pre, Preprocess(e, {MaskShape{8, 8, 41}}, {PowerShape{3, 5}}, sq));
      PA_ASSIGN_OR_RETURN(bits[e.self()], e.Open(pre.masks[0].bits, "bits"));
      Shares p = pre.powers[0].powers;
      PA_ASSIGN_OR_RETURN(auto pv, e.Open(p, "powers"));
      for (size_t i = 0; i < 3; ++i) {
        for (int d = 1; d < 5; ++d) {
          if (pv[i * 5 + d] != kField.Mul(pv[i * 5 + d - 1], pv[i * 5])) {
            return Status::Internal("power tuple broken");
          }
        }
      }
      return Status::Ok();
    });
    ASSERT_TRUE(r.ok());
    int ones = 0;
    for (int i = 0; i < n; ++i) {
      ASSERT_TRUE((*r)[i].status.ok()) << (*r)[i].status.ToString();
      EXPECT_EQ(bits[i], bits[0]);
    }
    for (const Fp& b : bits[0]) {
      ASSERT_TRUE(b == kField.Zero() || b == kField.One());
      ones += b == kField.One();
    }
    EXPECT_GT(ones, 0);   // 64 fair bits: all equal with probability 2^-63
    EXPECT_LT(ones, 64);
  }
}

std::vector<Case> Cases() {
  std::vector<Case> out;
  for (int n : {3, 4, 5, 7, 10}) {
    for (RandomnessMode m : {RandomnessMode::kPrss, RandomnessMode::kInteractive}) {
      for (Relay relay : {Relay::kAllToAll, Relay::kKing}) out.push_back({n, m, relay});
    }
  }
  // ChaCha20 (random.h, PrfKind): PRSS, seeded and zero sharings under the other cipher.
  for (int n : {3, 5, 7}) {
    for (RandomnessMode m : {RandomnessMode::kPrss, RandomnessMode::kInteractive}) {
      for (Relay relay : {Relay::kAllToAll, Relay::kKing}) {
        out.push_back({n, m, relay, PrfKind::kChaCha20});
      }
    }
  }
  return out;
}

INSTANTIATE_TEST_SUITE_P(Relays, RelayTest, testing::ValuesIn(Cases()), Name);

}  // namespace
}  // namespace privauction
