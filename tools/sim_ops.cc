#include "sim_ops.h"

#include <algorithm>
#include <chrono>
#include <map>

#include "privauction/argmax.h"
#include "privauction/arith.h"
#include "privauction/preprocessing.h"
#include "privauction/small_range.h"
#include "privauction/comparison.h"
#include "privauction/local_cluster.h"
#include "privauction/random.h"

namespace privauction::sim {

namespace {

// Plaintext instances, drawn from a Prg seeded by the run's seed (label 1000 keeps the stream
// apart from the parties' own randomness).
class InstanceGen {
 public:
  InstanceGen(uint64_t seed, int ell) : rng_(Prg::FromSeed(seed, 1000)), ell_(ell) {}

  int64_t Uniform() {
    const uint64_t span = uint64_t{1} << ell_;
    return static_cast<int64_t>(rng_.Uniform(span)) - static_cast<int64_t>(span / 2);
  }
  int64_t Boundary() {
    const int64_t h = int64_t{1} << (ell_ - 1);
    const int64_t table[] = {-h, -h + 1, -1, 0, 1, h - 2, h - 1};
    return table[rng_.Uniform(7)];
  }
  // A mix: boundary values, small values (ties), uniform.
  int64_t Mixed() {
    switch (rng_.Uniform(4)) {
      case 0: return Boundary();
      case 1: return static_cast<int64_t>(rng_.Uniform(7)) - 3;
      default: return Uniform();
    }
  }
  uint64_t Below(uint64_t n) { return rng_.Uniform(n); }

 private:
  Prg rng_;
  int ell_;
};

nlohmann::json StatsJson(const std::vector<PartyOutcome>& outs, bool op) {
  uint64_t rounds = 0, messages = 0, bytes = 0, prf = 0, prg = 0;
  double ms = 0;
  for (const auto& o : outs) {
    const EngineStats& s = op ? o.op_stats : o.total_stats;
    rounds = std::max(rounds, s.rounds);
    messages = std::max(messages, s.messages_sent);
    bytes = std::max(bytes, s.bytes_sent);
    prf = std::max(prf, s.prf_bytes);
    prg = std::max(prg, s.prg_bytes);
    ms = std::max(ms, op ? o.op_ms : o.total_ms);
  }
  return {{"rounds", rounds},         {"messages_per_party", messages},
          {"bytes_per_party", bytes}, {"prf_bytes_per_party", prf},
          {"prg_bytes_per_party", prg}, {"wall_ms", ms}};
}

Status CheckOpsOptions(const OpsOptions& o) {
  if (o.op != "mul" && o.op != "compare" && o.op != "equal" && o.op != "argmax" &&
      o.op != "argmax-pairwise") {
    return Status::InvalidArgument(
        "--op must be one of mul, compare, equal, argmax, argmax-pairwise");
  }
  if (o.parties < 1 || o.parties > 64) return Status::InvalidArgument("--parties must be 1..64");
  if (o.count < 1 || o.count > 10'000'000) return Status::InvalidArgument("--count must be 1..10000000");
  const bool is_argmax = o.op == "argmax" || o.op == "argmax-pairwise";
  if (is_argmax && (o.length < 1 || o.length > 4096)) {
    return Status::InvalidArgument("--length must be 1..4096");
  }
  if (o.ell < 2 || o.ell > 62) return Status::InvalidArgument("--ell must be 2..62");
  return Status::Ok();
}

// The k vectors of `width` elements each that `sa` holds one after another.
std::vector<Shares> SplitVectors(const Shares& sa, size_t k, size_t width) {
  std::vector<Shares> vecs(k);
  for (size_t i = 0; i < k; ++i) vecs[i].assign(sa.begin() + i * width, sa.begin() + (i + 1) * width);
  return vecs;
}

// argmax-pairwise over the k vectors of `sa` (width each): all pairwise comparisons in one
// batch, ranks, one small-range round for the one-hot best and runner-up, one inner-product
// round for the values (preprocessing included). Per vector: best, runner-up, index.
Result<Shares> PairwiseArgmax(Engine& e, const OpsOptions& o, const Shares& sa, size_t k,
                              size_t width) {
  const Field& f = e.field();
  const std::vector<Shares> vecs = SplitVectors(sa, k, width);
  const int bits = o.ell + 1;
  const int degree = static_cast<int>(std::max<size_t>(width, 2));
  PA_ASSIGN_OR_RETURN(Preprocessed pre,
                      Preprocess(e, {MaskShape{PairwiseComparisons(std::vector<size_t>(k, width)),
                                               bits - 1, o.kappa + 1}},
                                 {PowerShape{k * width, degree}}));
  MaskPool masks(std::move(pre.masks[0]));
  PowerPool powers(std::move(pre.powers[0]));
  PA_ASSIGN_OR_RETURN(auto ranks, PairwiseRanks(e, vecs, Extremum::kMax, bits, masks));
  Shares flat;
  for (const auto& r : ranks) flat.insert(flat.end(), r.begin(), r.end());
  const int L = static_cast<int>(width);
  PA_ASSIGN_OR_RETURN(auto ind, EvalSmallRange(e, flat, powers,
                                               {IndicatorTable(f, degree, L - 1),
                                                IndicatorTable(f, degree, L - 2)}));
  std::vector<Shares> lhs, rhs;
  for (size_t i = 0; i < k; ++i) {
    Shares best_w(ind[0].begin() + i * width, ind[0].begin() + (i + 1) * width);
    Shares second_w(ind[1].begin() + i * width, ind[1].begin() + (i + 1) * width);
    lhs.push_back(best_w);
    rhs.push_back(vecs[i]);
    lhs.push_back(second_w);
    rhs.push_back(vecs[i]);
  }
  PA_ASSIGN_OR_RETURN(Shares vals, InnerProducts(e, lhs, rhs));
  const i128 half = static_cast<i128>(1) << (o.ell - 1);
  Shares out;
  for (size_t i = 0; i < k; ++i) {
    Fp index = f.Zero();
    for (size_t j = 0; j < width; ++j) {
      index = f.Add(index, f.Mul(f.FromInt(static_cast<int64_t>(j)), ind[0][i * width + j]));
    }
    out.push_back(vals[2 * i]);
    // Length 1: no runner-up; report the sentinel like the tournament does.
    out.push_back(width == 1 ? f.FromI128(-half) : vals[2 * i + 1]);
    out.push_back(index);
  }
  return out;
}

// The operation on the shared inputs (argmax: k vectors of `width` in sa).
Result<Shares> RunOp(Engine& e, const OpsOptions& o, const Shares& sa, const Shares& sb, size_t k,
                     size_t width) {
  const ComparisonParams params{o.ell, o.kappa};
  if (o.op == "mul") return e.Mul(sa, sb);
  if (o.op == "compare") return LessThan(e, sa, sb, params);
  if (o.op == "equal") return Equal(e, sa, sb, params);
  if (o.op == "argmax-pairwise") return PairwiseArgmax(e, o, sa, k, width);
  const std::vector<Shares> vecs = SplitVectors(sa, k, width);
  PA_ASSIGN_OR_RETURN(auto best, ArgBestTopTwo(e, vecs, Extremum::kMax, params));
  Shares out;
  for (const auto& r : best) {
    out.push_back(r.best);
    out.push_back(r.second);
    out.push_back(r.index);
  }
  return out;
}

// Every party's opened results against plaintext; the number of wrong results.
uint64_t CountMismatches(const Field& field, const OpsOptions& o,
                         const std::vector<std::vector<Fp>>& results,
                         const std::vector<int64_t>& a, const std::vector<int64_t>& b,
                         size_t k, size_t width) {
  uint64_t mismatches = 0;
  const i128 half = static_cast<i128>(1) << (o.ell - 1);
  for (int party = 0; party < o.parties; ++party) {
    const std::vector<Fp>& r = results[party];
    for (size_t i = 0; i < k; ++i) {
      bool ok = true;
      if (o.op == "mul") {
        ok = r[i] == field.FromI128(static_cast<i128>(a[i]) * b[i]);
      } else if (o.op == "compare") {
        ok = field.ToSigned(r[i]) == (a[i] < b[i] ? 1 : 0);
      } else if (o.op == "equal") {
        ok = field.ToSigned(r[i]) == (a[i] == b[i] ? 1 : 0);
      } else {
        const int64_t* v = a.data() + i * width;
        const size_t arg = static_cast<size_t>(std::max_element(v, v + width) - v);  // first max
        i128 second = -half;
        for (size_t j = 0; j < width; ++j) {
          if (j != arg) second = std::max<i128>(second, v[j]);
        }
        ok = field.ToSigned(r[3 * i]) == v[arg] && field.ToSigned(r[3 * i + 1]) == second &&
             field.ToSigned(r[3 * i + 2]) == static_cast<i128>(arg);
      }
      if (!ok) ++mismatches;
    }
  }
  return mismatches;
}

}  // namespace

Result<nlohmann::json> RunOps(const OpsOptions& o) {
  PA_RETURN_IF_ERROR(CheckOpsOptions(o));
  const bool is_argmax = o.op == "argmax" || o.op == "argmax-pairwise";
  Field field = Field::Mersenne127();
  if (!o.prime.empty()) {
    PA_ASSIGN_OR_RETURN(field, Field::FromString(o.prime));
  }
  if (o.op != "mul") {
    PA_RETURN_IF_ERROR(CheckComparisonParams(field, ComparisonParams{o.ell, o.kappa}));
  }

  // Plaintext instances: party 0 inputs the a values (or the argmax vectors), party 1 the b
  // values (party 0 again with one party).
  InstanceGen gen(o.seed, o.ell);
  const size_t k = o.count;
  const size_t width = is_argmax ? o.length : 1;
  std::vector<int64_t> a(k * width), b(is_argmax ? 0 : k);
  for (size_t i = 0; i < a.size(); ++i) a[i] = gen.Mixed();
  for (size_t i = 0; i < b.size(); ++i) {
    // A quarter of the pairs are equal, so equality and ties get exercised.
    b[i] = gen.Below(4) == 0 ? a[i] : gen.Mixed();
  }
  const int b_owner = o.parties > 1 ? 1 : 0;

  ClusterOptions copts;
  copts.parties = o.parties;
  copts.threshold = o.threshold;
  copts.seed = o.seed;
  copts.engine.randomness = o.randomness;
  copts.engine.prf = o.prf;
  copts.engine.session = o.seed;

  std::vector<std::vector<Fp>> results(o.parties);  // opened results, per party
  auto body = [&](PartyContext& ctx) -> Status {
    Engine& e = ctx.engine();
    const Field& f = e.field();
    std::vector<size_t> counts(o.parties, 0);
    counts[0] += a.size();
    counts[b_owner] += b.size();
    std::vector<Fp> mine;
    if (e.self() == 0) for (int64_t x : a) mine.push_back(f.FromInt(x));
    if (e.self() == b_owner) for (int64_t x : b) mine.push_back(f.FromInt(x));
    PA_ASSIGN_OR_RETURN(std::vector<Shares> in, e.Input(counts, mine));
    Shares sa(in[0].begin(), in[0].begin() + a.size());
    Shares sb(in[b_owner].begin() + (b_owner == 0 ? a.size() : 0), in[b_owner].end());
    ctx.BeginOp();
    PA_ASSIGN_OR_RETURN(Shares out, RunOp(e, o, sa, sb, k, width));
    ctx.EndOp();
    PA_ASSIGN_OR_RETURN(results[e.self()], e.Open(out, "result"));
    return Status::Ok();
  };
  PA_ASSIGN_OR_RETURN(std::vector<PartyOutcome> outs, RunLocalCluster(field, copts, body));
  for (const auto& out : outs) {
    if (!out.status.ok()) return out.status;
  }
  const uint64_t mismatches = CountMismatches(field, o, results, a, b, k, width);

  const int t = o.threshold >= 0 ? o.threshold : (o.parties - 1) / 2;
  nlohmann::json j = StatsJson(outs, true);
  j["op"] = o.op;
  j["parties"] = o.parties;
  j["threshold"] = t;
  j["count"] = k;
  if (is_argmax) j["length"] = o.length;
  j["ell"] = o.ell;
  j["kappa"] = o.kappa;
  j["field_bits"] = field.bits();
  j["randomness"] = outs[0].uses_prss ? "prss" : "interactive";
  j["prf"] = PrfKindName(o.prf);
  j["mismatches"] = mismatches;
  j["total"] = StatsJson(outs, false);
  const double ms = j["wall_ms"].get<double>();
  j["ops_per_second"] = ms > 0 ? static_cast<double>(k) * 1000.0 / ms : 0.0;
  return j;
}

}  // namespace privauction::sim
