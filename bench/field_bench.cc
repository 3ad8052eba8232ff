// GF(p) throughput: the native Mersenne-127 multiplication against the GMP mpn Mersenne path and
// the generic-prime path (mpn_mul_n + mpn_tdiv_qr), plus addition and inversion.
//
// "Chain" benchmarks are dependent (each result feeds the next operation: latency-bound);
// "Array" benchmarks run over 1024 independent pairs (throughput-bound).

#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "privauction/field.h"

namespace privauction {
namespace {

constexpr int kArray = 1024;
constexpr int kChain = 64;  // dependent operations per benchmark iteration

Field Generic107() {
  // 2^107 - 1 is prime; only 2^127 - 1 is flagged Mersenne, so this takes the generic path.
  return *Field::FromModulus((static_cast<u128>(1) << 107) - 1);
}

std::vector<Fp> RandomElements(const Field& f, int n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<Fp> v(n);
  for (Fp& x : v) {
    uint8_t b[32];
    for (uint8_t& c : b) c = static_cast<uint8_t>(rng());
    x = f.FromUniform256(b);
    if (x.v == 0) x = f.One();
  }
  return v;
}

// op(a, b) -> Fp over a dependent chain.
template <typename Op>
void RunChain(benchmark::State& state, const Field& f, Op op) {
  const std::vector<Fp> v = RandomElements(f, 2, 1);
  Fp x = v[0];
  const Fp y = v[1];
  for (auto _ : state) {
    for (int i = 0; i < kChain; ++i) x = op(x, y);
    benchmark::DoNotOptimize(x);
  }
  state.SetItemsProcessed(state.iterations() * kChain);
}

template <typename Op>
void RunArray(benchmark::State& state, const Field& f, Op op) {
  const std::vector<Fp> a = RandomElements(f, kArray, 2);
  const std::vector<Fp> b = RandomElements(f, kArray, 3);
  std::vector<Fp> out(kArray);
  for (auto _ : state) {
    for (int i = 0; i < kArray; ++i) out[i] = op(a[i], b[i]);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * kArray);
}

void BM_MulMersenne127Native_Chain(benchmark::State& state) {
  RunChain(state, Field::Mersenne127(), [](Fp a, Fp b) { return Field::MulMersenne127(a, b); });
}
void BM_MulMersenne127Native_Array(benchmark::State& state) {
  RunArray(state, Field::Mersenne127(), [](Fp a, Fp b) { return Field::MulMersenne127(a, b); });
}
void BM_MulMersenne127Gmp_Chain(benchmark::State& state) {
  RunChain(state, Field::Mersenne127(), [](Fp a, Fp b) { return Field::MulMersenne127Gmp(a, b); });
}
void BM_MulMersenne127Gmp_Array(benchmark::State& state) {
  RunArray(state, Field::Mersenne127(), [](Fp a, Fp b) { return Field::MulMersenne127Gmp(a, b); });
}
// Field::Mul on the default field: the native path behind the is-Mersenne dispatch.
void BM_FieldMulMersenne127_Array(benchmark::State& state) {
  const Field f = Field::Mersenne127();
  RunArray(state, f, [&f](Fp a, Fp b) { return f.Mul(a, b); });
}
void BM_MulGeneric107_Chain(benchmark::State& state) {
  const Field f = Generic107();
  RunChain(state, f, [&f](Fp a, Fp b) { return f.Mul(a, b); });
}
void BM_MulGeneric107_Array(benchmark::State& state) {
  const Field f = Generic107();
  RunArray(state, f, [&f](Fp a, Fp b) { return f.Mul(a, b); });
}
void BM_AddMersenne127_Chain(benchmark::State& state) {
  const Field f = Field::Mersenne127();
  RunChain(state, f, [&f](Fp a, Fp b) { return f.Add(a, b); });
}
void BM_AddMersenne127_Array(benchmark::State& state) {
  const Field f = Field::Mersenne127();
  RunArray(state, f, [&f](Fp a, Fp b) { return f.Add(a, b); });
}
void BM_InvMersenne127(benchmark::State& state) {
  const Field f = Field::Mersenne127();
  RunChain(state, f, [&f](Fp a, Fp) { return f.Inv(a); });
}
void BM_InvGeneric107(benchmark::State& state) {
  const Field f = Generic107();
  RunChain(state, f, [&f](Fp a, Fp) { return f.Inv(a); });
}

BENCHMARK(BM_MulMersenne127Native_Chain);
BENCHMARK(BM_MulMersenne127Native_Array);
BENCHMARK(BM_MulMersenne127Gmp_Chain);
BENCHMARK(BM_MulMersenne127Gmp_Array);
BENCHMARK(BM_FieldMulMersenne127_Array);
BENCHMARK(BM_MulGeneric107_Chain);
BENCHMARK(BM_MulGeneric107_Array);
BENCHMARK(BM_AddMersenne127_Chain);
BENCHMARK(BM_AddMersenne127_Array);
BENCHMARK(BM_InvMersenne127);
BENCHMARK(BM_InvGeneric107);

}  // namespace
}  // namespace privauction

BENCHMARK_MAIN();
