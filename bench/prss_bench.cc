// Local cost of producing random shared values, per party:
//   * PRSS: no communication, C(N - 1, t) PRF evaluations per element (grows fast with N);
//   * Shamir::Share: the local work of interactive random sharing (each party shares a random
//     value and the parties add up what they receive; the network round is not measured here);
//   * the PRF (AES-128-CTR + reduction) on its own.
// t = floor((N - 1) / 2) throughout, the maximal threshold with N >= 2t + 1.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <map>
#include <vector>

#include "privauction/field.h"
#include "privauction/prss.h"
#include "privauction/random.h"
#include "privauction/shamir.h"

namespace privauction {
namespace {

constexpr size_t kBatch = 1024;

Shamir MakeShamir(const Field& f, int n) {
  auto s = Shamir::Create(f, n, (n - 1) / 2);
  if (!s.ok()) std::abort();
  return std::move(s).value();
}

// Party 0's PRSS with freshly dealt keys.
Prss MakePrss(const Shamir& shamir) {
  Prg rng = Prg::FromSeed(1);
  std::map<PartySet, Prg::Seed> keys;
  for (PartySet c : Prss::Coalitions(shamir.parties(), shamir.threshold())) {
    const Prg::Seed k = rng.NextKey();
    if ((c & 1) == 0) keys[c] = k;
  }
  auto p = Prss::Create(shamir, 0, std::move(keys));
  if (!p.ok()) std::abort();
  return std::move(p).value();
}

void BM_PrssRandomShares(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Field f = Field::Mersenne127();
  const Shamir shamir = MakeShamir(f, n);
  const Prss prss = MakePrss(shamir);
  std::vector<Fp> out(kBatch);
  uint64_t counter = 0;
  for (auto _ : state) {
    prss.RandomShares(counter, kBatch, out.data());
    counter += Prss::RandomCounters(kBatch);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * kBatch));
  state.counters["t"] = shamir.threshold();
  state.counters["keys"] = static_cast<double>(Prss::CoalitionCount(n - 1, shamir.threshold()));
}

void BM_PrssZeroShares(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Field f = Field::Mersenne127();
  const Shamir shamir = MakeShamir(f, n);
  const Prss prss = MakePrss(shamir);
  std::vector<Fp> out(kBatch);
  uint64_t counter = 0;
  for (auto _ : state) {
    prss.ZeroShares(counter, kBatch, out.data());
    counter += prss.ZeroCounters(kBatch);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * kBatch));
  state.counters["t"] = shamir.threshold();
  state.counters["keys"] = static_cast<double>(Prss::CoalitionCount(n - 1, shamir.threshold()));
}

void BM_ShamirShare(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Field f = Field::Mersenne127();
  const Shamir shamir = MakeShamir(f, n);
  Prg rng = Prg::FromSeed(2);
  std::vector<Fp> secrets(kBatch);
  for (Fp& s : secrets) s = rng.RandomElement(f);
  std::vector<Fp> out(kBatch * static_cast<size_t>(n));
  for (auto _ : state) {
    for (size_t k = 0; k < kBatch; ++k) shamir.Share(secrets[k], rng, out.data() + k * static_cast<size_t>(n));
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * kBatch));
  state.counters["t"] = shamir.threshold();
}

void BM_PrfExpandElements(benchmark::State& state) {
  const size_t n = static_cast<size_t>(state.range(0));
  const Field f = Field::Mersenne127();
  Prg rng = Prg::FromSeed(3);
  const Prf prf(rng.NextKey());
  std::vector<Fp> out(n);
  uint64_t counter = 0;
  for (auto _ : state) {
    prf.ExpandElements(f, counter, n, out.data());
    counter += n;
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * n));
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * n * 32));
}

void BM_PrgRandomElement(benchmark::State& state) {
  const Field f = Field::Mersenne127();
  Prg rng = Prg::FromSeed(4);
  for (auto _ : state) benchmark::DoNotOptimize(rng.RandomElement(f));
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()));
}

BENCHMARK(BM_PrssRandomShares)->DenseRange(3, 11);
BENCHMARK(BM_PrssZeroShares)->DenseRange(3, 11);
BENCHMARK(BM_ShamirShare)->DenseRange(3, 11);
BENCHMARK(BM_PrfExpandElements)->Arg(1)->Arg(16)->Arg(1024);
BENCHMARK(BM_PrgRandomElement);

}  // namespace
}  // namespace privauction

BENCHMARK_MAIN();
