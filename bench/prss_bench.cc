// Local cost of producing random shared values, per party, under either PRF cipher
// (random.h, PrfKind: aes = AES-128, chacha20 = ChaCha20):
//   * PRSS: no communication, C(N - 1, t) PRF evaluations per element (grows fast with N);
//   * Shamir::Share: the local work of interactive random sharing (each party shares a random
//     value and the parties add up what they receive; the network round is not measured here);
//   * the PRF (keystream + reduction) and the Prg on their own, with bytes/s of keystream.
// t = floor((N - 1) / 2) throughout, the maximal threshold with N >= 2t + 1. Benchmarks are
// named BM_X/<cipher>/<arg>; to compare a CPU without AES instructions on x86, run with
// OPENSSL_ia32cap="~0x200000200000000" (AES-NI and PCLMULQDQ masked) as well.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "privauction/field.h"
#include "privauction/prss.h"
#include "privauction/random.h"
#include "privauction/shamir.h"

namespace privauction {
namespace {

constexpr size_t kBatch = 1024;
constexpr PrfKind kKinds[] = {PrfKind::kAes128, PrfKind::kChaCha20};

Shamir MakeShamir(const Field& f, int n) {
  auto s = Shamir::Create(f, n, (n - 1) / 2);
  if (!s.ok()) std::abort();
  return std::move(s).value();
}

// Party 0's PRSS with freshly dealt keys.
Prss MakePrss(const Shamir& shamir, PrfKind kind) {
  Prg rng = Prg::FromSeed(1);
  std::map<PartySet, Prg::Seed> keys;
  for (PartySet c : Prss::Coalitions(shamir.parties(), shamir.threshold())) {
    const Prg::Seed k = rng.NextKey();
    if ((c & 1) == 0) keys[c] = k;
  }
  auto p = Prss::Create(shamir, 0, std::move(keys), kind);
  if (!p.ok()) std::abort();
  return std::move(p).value();
}

void BM_PrssRandomShares(benchmark::State& state, PrfKind kind) {
  const int n = static_cast<int>(state.range(0));
  const Field f = Field::Mersenne127();
  const Shamir shamir = MakeShamir(f, n);
  const Prss prss = MakePrss(shamir, kind);
  std::vector<Fp> out(kBatch);
  uint64_t counter = 0;
  for (auto _ : state) {
    prss.RandomShares(counter, kBatch, out.data());
    counter += Prss::RandomCounters(kBatch);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * kBatch));
  state.SetBytesProcessed(static_cast<int64_t>(prss.prf_bytes()));  // PRF keystream
  state.counters["t"] = shamir.threshold();
  state.counters["keys"] = static_cast<double>(Prss::CoalitionCount(n - 1, shamir.threshold()));
}

void BM_PrssZeroShares(benchmark::State& state, PrfKind kind) {
  const int n = static_cast<int>(state.range(0));
  const Field f = Field::Mersenne127();
  const Shamir shamir = MakeShamir(f, n);
  const Prss prss = MakePrss(shamir, kind);
  std::vector<Fp> out(kBatch);
  uint64_t counter = 0;
  for (auto _ : state) {
    prss.ZeroShares(counter, kBatch, out.data());
    counter += prss.ZeroCounters(kBatch);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * kBatch));
  state.SetBytesProcessed(static_cast<int64_t>(prss.prf_bytes()));
  state.counters["t"] = shamir.threshold();
  state.counters["keys"] = static_cast<double>(Prss::CoalitionCount(n - 1, shamir.threshold()));
}

// Randomness from the party's Prg (t coefficients of 32 bytes per share).
void BM_ShamirShare(benchmark::State& state, PrfKind kind) {
  const int n = static_cast<int>(state.range(0));
  const Field f = Field::Mersenne127();
  const Shamir shamir = MakeShamir(f, n);
  Prg rng = Prg::FromSeed(2, 0, kind);
  std::vector<Fp> secrets(kBatch);
  for (Fp& s : secrets) s = rng.RandomElement(f);
  const uint64_t drawn = rng.bytes_drawn();
  std::vector<Fp> out(kBatch * static_cast<size_t>(n));
  for (auto _ : state) {
    for (size_t k = 0; k < kBatch; ++k) shamir.Share(secrets[k], rng, out.data() + k * static_cast<size_t>(n));
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * kBatch));
  state.SetBytesProcessed(static_cast<int64_t>(rng.bytes_drawn() - drawn));
  state.counters["t"] = shamir.threshold();
}

// Elements of GF(2^127 - 1) (16 bytes of keystream each) from one key.
void BM_PrfExpandElements(benchmark::State& state, PrfKind kind) {
  const size_t n = static_cast<size_t>(state.range(0));
  const Field f = Field::Mersenne127();
  Prg rng = Prg::FromSeed(3);
  const Prf prf(rng.NextKey(), kind);
  std::vector<Fp> out(n);
  uint64_t counter = 0;
  for (auto _ : state) {
    prf.ExpandElements(f, counter, n, out.data());
    counter += n;
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * n));
  state.SetBytesProcessed(static_cast<int64_t>(prf.output_bytes()));
}

// Raw PRF keystream: 16-byte integers of all 127 bits, no field reduction (bytes/s is the
// cipher's rate through the Prf's chunking).
void BM_PrfBytes(benchmark::State& state, PrfKind kind) {
  const size_t n = static_cast<size_t>(state.range(0));
  Prg rng = Prg::FromSeed(5);
  const Prf prf(rng.NextKey(), kind);
  std::vector<u128> out(n);
  uint64_t counter = 0;
  for (auto _ : state) {
    prf.ExpandIntegers(counter, n, 127, out.data());
    counter += n;
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.SetBytesProcessed(static_cast<int64_t>(prf.output_bytes()));
}

void BM_PrgFill(benchmark::State& state, PrfKind kind) {
  const size_t n = static_cast<size_t>(state.range(0));
  Prg rng = Prg::FromSeed(6, 0, kind);
  std::vector<uint8_t> out(n);
  for (auto _ : state) {
    rng.Fill(out.data(), n);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.SetBytesProcessed(static_cast<int64_t>(rng.bytes_drawn()));
}

void BM_PrgRandomElement(benchmark::State& state, PrfKind kind) {
  const Field f = Field::Mersenne127();
  Prg rng = Prg::FromSeed(4, 0, kind);
  for (auto _ : state) benchmark::DoNotOptimize(rng.RandomElement(f));
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()));
  state.SetBytesProcessed(static_cast<int64_t>(rng.bytes_drawn()));
}

void RegisterAll() {
  using Fn = void (*)(benchmark::State&, PrfKind);
  auto reg = [](const char* name, Fn fn, PrfKind kind) {
    const std::string full = std::string(name) + "/" + PrfKindName(kind);
    return benchmark::RegisterBenchmark(full.c_str(), fn, kind);
  };
  for (PrfKind k : kKinds) {
    reg("BM_PrssRandomShares", BM_PrssRandomShares, k)->DenseRange(3, 11);
    reg("BM_PrssZeroShares", BM_PrssZeroShares, k)->DenseRange(3, 11);
    reg("BM_ShamirShare", BM_ShamirShare, k)->DenseRange(3, 11);
    reg("BM_PrfExpandElements", BM_PrfExpandElements, k)->Arg(1)->Arg(16)->Arg(1024);
    reg("BM_PrfBytes", BM_PrfBytes, k)->Arg(256)->Arg(4096);
    reg("BM_PrgFill", BM_PrgFill, k)->Arg(4096);
    reg("BM_PrgRandomElement", BM_PrgRandomElement, k);
  }
}

}  // namespace
}  // namespace privauction

int main(int argc, char** argv) {
  privauction::RegisterAll();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
