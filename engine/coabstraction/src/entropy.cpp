// The co-abstraction objective (entropy.h; paper section 4.1, eq. 5-8; DESIGN.md section 6).
#include "coab/coabstraction/entropy.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <new>
#include <string>
#include <system_error>
#include <thread>
#include <utility>
#include <vector>

namespace coab::coabstraction {

namespace {

constexpr int kMaxLevels = 4096;
constexpr std::size_t kMaxPaperEntries = std::size_t{1} << 28;

int resolveThreads(int threads, std::size_t work) {
  int t = threads;
  if (t <= 0) {
    const unsigned hw = std::thread::hardware_concurrency();
    t = hw == 0 ? 1 : static_cast<int>(hw);
  }
  if (work < static_cast<std::size_t>(t)) t = static_cast<int>(std::max<std::size_t>(work, 1));
  return t;
}

// Runs fn(begin, end) over [0, count) in `threads` contiguous chunks. Every item is computed
// independently, so the result does not depend on the split.
template <typename Fn>
void parallelFor(std::size_t count, int threads, Fn&& fn) {
  const int t = resolveThreads(threads, count);
  if (t <= 1 || count < 2) {
    fn(std::size_t{0}, count);
    return;
  }
  std::vector<std::jthread> pool;  // joined on the way out, also if a later start throws
  pool.reserve(static_cast<std::size_t>(t) - 1);
  const std::size_t chunk = (count + static_cast<std::size_t>(t) - 1) / static_cast<std::size_t>(t);
  for (int w = 1; w < t; ++w) {
    const std::size_t b = std::min(count, chunk * static_cast<std::size_t>(w));
    const std::size_t e = std::min(count, b + chunk);
    if (b < e) pool.emplace_back([&fn, b, e] { fn(b, e); });
  }
  fn(std::size_t{0}, std::min(count, chunk));
}

Error invalid(const std::string& message) {
  return makeError(ErrorCode::kInvalidArgument, "co-abstraction objective: " + message);
}

bool finiteNonNegative(double v) {
  return std::isfinite(v) && v >= 0.0;
}

Status checkOptions(const EntropyOptions& o) {
  const std::pair<const char*, double> weights[] = {{"individual", o.weights.individual},
                                                    {"relative", o.weights.relative},
                                                    {"mutual", o.weights.mutual}};
  for (const auto& [name, w] : weights) {
    if (!finiteNonNegative(w)) {
      return invalid(std::string("weight ") + name + " = " + std::to_string(w) +
                     " (must be finite and >= 0)");
    }
  }
  const std::pair<const char*, double> scales[] = {
      {"individual", o.scales.individual},
      {"relative_paper", o.scales.relative_paper},
      {"relative_anchored", o.scales.relative_anchored},
      {"mutual", o.scales.mutual}};
  for (const auto& [name, s] : scales) {
    if (!std::isfinite(s) || !(s > 0.0)) {
      return invalid(std::string("fixed scale ") + name + " = " + std::to_string(s) +
                     " (must be finite and > 0)");
    }
  }
  if (o.relative != RelativeTerm::kPaper && o.relative != RelativeTerm::kAnchored) {
    return invalid("unknown relative term");
  }
  if (o.normalization != Normalization::kCollection && o.normalization != Normalization::kFixed) {
    return invalid("unknown normalization");
  }
  if (o.threads < 0) return invalid("threads " + std::to_string(o.threads) + " is negative");
  return Status::Ok();
}

Status checkIndividual(std::span<const std::vector<double>> individual) {
  if (individual.empty()) return invalid("no model");
  for (std::size_t i = 0; i < individual.size(); ++i) {
    const std::vector<double>& h = individual[i];
    if (h.empty()) return invalid("model " + std::to_string(i) + " has no level");
    if (h.size() > static_cast<std::size_t>(kMaxLevels)) {
      return invalid("model " + std::to_string(i) + " has " + std::to_string(h.size()) +
                     " levels (at most " + std::to_string(kMaxLevels) + ")");
    }
    for (std::size_t a = 0; a < h.size(); ++a) {
      if (!std::isfinite(h[a])) {
        return invalid("model " + std::to_string(i) + " level " + std::to_string(a + 1) +
                       ": individual entropy is not finite");
      }
    }
  }
  return Status::Ok();
}

Status checkPaperSize(std::span<const std::vector<double>> individual) {
  std::size_t entries = 0;
  for (std::size_t i = 0; i < individual.size(); ++i) {
    std::size_t rest = 0;
    for (std::size_t j = i + 1; j < individual.size(); ++j)
      rest += individual[j].size();
    entries += individual[i].size() * rest;
    if (entries > kMaxPaperEntries) {
      return makeError(ErrorCode::kLimitExceeded,
                       "co-abstraction objective: the paper relative term's pair tables exceed "
                       "2^28 entries (use the anchored term, or fewer models or levels)");
    }
  }
  return Status::Ok();
}

double clampDistance(double d) {
  return std::max(d, kMinAdDistance);
}

// sum_{i<j} |s_i - s_j| of sorted values, as the sum of gaps times the pairs straddling them.
double sortedPairSpread(const double* s, std::size_t k) {
  double sum = 0.0;
  for (std::size_t m = 1; m < k; ++m) {
    sum += (s[m] - s[m - 1]) * (static_cast<double>(m) * static_cast<double>(k - m));
  }
  return sum;
}

}  // namespace

struct CoabstractionObjective::Impl {
  EntropyOptions options;
  int k = 0;
  std::vector<int> levels;          // N_i
  std::vector<std::size_t> offset;  // k + 1: model i's levels at [offset[i], offset[i + 1])
  std::vector<double> individual;   // H^n, flat
  std::vector<double> anchored;     // kAnchored: u_i(a) C_i, flat
  // kPaper: 1 / D of every pair, laid out by rows so that one evaluation reads memory in
  // increasing order: model i's block starts at pair_base[i] and holds, for each level a of i,
  // a row of sum_{j > i} N_j values (for j = i + 1, ..., k - 1 in turn, N_j each); so pair
  // (i, j), cell (a, b) is at pair_base[i] + a B_i + (offset[j] - offset[i + 1]) + b with
  // B_i = offset[k] - offset[i + 1].
  std::vector<double> pair_data;
  std::vector<std::size_t> pair_base;  // k
  std::size_t pairs = 0;
  double inv_models = 0.0, inv_pairs = 0.0;
  // Normalization N(T) = (T - sub) * mul.
  double sub_n = 0.0, sub_r = 0.0, sub_m = 0.0;
  double mul_n = 0.0, mul_r = 0.0, mul_m = 0.0;
  EntropyTerms lower, upper;

  double rawIndividual(std::span<const int> a) const {
    double sum = 0.0;
    for (int i = 0; i < k; ++i)
      sum += individual[offset[i] + static_cast<std::size_t>(a[i] - 1)];
    return sum * inv_models;
  }

  double rawRelative(std::span<const int> a) const {
    if (pairs == 0) return 0.0;
    double sum = 0.0;
    if (options.relative == RelativeTerm::kAnchored) {
      for (int i = 0; i < k; ++i)
        sum += anchored[offset[i] + static_cast<std::size_t>(a[i] - 1)];
    } else {
      thread_local std::vector<std::size_t> column;
      column.resize(static_cast<std::size_t>(k));
      for (int j = 0; j < k; ++j)
        column[j] = offset[j] + static_cast<std::size_t>(a[j] - 1);
      const std::size_t total = offset[static_cast<std::size_t>(k)];
      for (int i = 0; i < k - 1; ++i) {
        const std::size_t after = offset[static_cast<std::size_t>(i) + 1];
        // Row a_i of model i's block; pair (i, j)'s cell b sits at column[j] - offset[i + 1].
        const double* row =
            pair_data.data() + pair_base[i] + static_cast<std::size_t>(a[i] - 1) * (total - after);
        for (int j = i + 1; j < k; ++j)
          sum += row[column[j] - after];
      }
    }
    return sum * inv_pairs;
  }

  double rawMutual(std::span<const int> a) const {
    if (pairs == 0) return 0.0;
    thread_local std::vector<double> scratch;
    scratch.resize(static_cast<std::size_t>(k));
    for (int i = 0; i < k; ++i)
      scratch[i] = individual[offset[i] + static_cast<std::size_t>(a[i] - 1)];
    std::sort(scratch.begin(), scratch.end());
    return sortedPairSpread(scratch.data(), scratch.size()) * inv_pairs;
  }

  EntropyTerms termsOf(std::span<const int> a) const {
    assert(a.size() == static_cast<std::size_t>(k));
#ifndef NDEBUG
    for (int i = 0; i < k; ++i)
      assert(a[i] >= 1 && a[i] <= levels[i]);
#endif
    EntropyTerms t;
    t.individual = rawIndividual(a);
    t.relative = rawRelative(a);
    t.mutual = rawMutual(a);
    t.individual_normalized = (t.individual - sub_n) * mul_n;
    t.relative_normalized = (t.relative - sub_r) * mul_r;
    t.mutual_normalized = (t.mutual - sub_m) * mul_m;
    const EntropyWeights& w = options.weights;
    t.total = w.individual * t.individual_normalized + w.relative * t.relative_normalized +
              w.mutual * t.mutual_normalized;
    return t;
  }
};

namespace {

// The builder shared by build() and buildFromDistances(): `distances` is consumed (its pair
// tables become the objective's 1 / D tables in place).
Result<std::shared_ptr<CoabstractionObjective::Impl>> makeImpl(
    std::span<const std::vector<double>> individual, CoabstractionObjective::Distances&& d,
    const EntropyOptions& options) {
  using Impl = CoabstractionObjective::Impl;
  auto impl = std::make_shared<Impl>();
  Impl& m = *impl;
  m.options = options;
  m.k = static_cast<int>(individual.size());
  const std::size_t k = individual.size();
  m.levels.resize(k);
  m.offset.assign(k + 1, 0);
  for (std::size_t i = 0; i < k; ++i) {
    m.levels[i] = static_cast<int>(individual[i].size());
    m.offset[i + 1] = m.offset[i] + individual[i].size();
  }
  m.individual.reserve(m.offset[k]);
  for (const std::vector<double>& h : individual)
    m.individual.insert(m.individual.end(), h.begin(), h.end());
  m.pairs = k * (k - 1) / 2;
  m.inv_models = 1.0 / static_cast<double>(k);
  m.inv_pairs = m.pairs == 0 ? 0.0 : 1.0 / static_cast<double>(m.pairs);

  // Individual bounds: exact.
  double lo_n = 0.0, hi_n = 0.0;
  for (std::size_t i = 0; i < k; ++i) {
    const auto [mn, mx] = std::minmax_element(individual[i].begin(), individual[i].end());
    lo_n += *mn;
    hi_n += *mx;
  }
  lo_n *= m.inv_models;
  hi_n *= m.inv_models;

  // Relative term tables and per-pair bounds.
  double lo_r = 0.0, hi_r = 0.0;
  if (options.relative == RelativeTerm::kAnchored) {
    if (d.level_to_original.size() != k) {
      return invalid("level_to_original has " + std::to_string(d.level_to_original.size()) +
                     " models, expected " + std::to_string(k));
    }
    for (std::size_t i = 0; i < k; ++i) {
      if (d.level_to_original[i].size() != individual[i].size()) {
        return invalid("level_to_original of model " + std::to_string(i) + " has " +
                       std::to_string(d.level_to_original[i].size()) + " levels, expected " +
                       std::to_string(individual[i].size()));
      }
      for (double v : d.level_to_original[i]) {
        if (!finiteNonNegative(v)) {
          return invalid("level_to_original of model " + std::to_string(i) +
                         " holds a negative or non-finite distance");
        }
      }
    }
    if (k > 1 && d.original_distance.size() != k * k) {
      return invalid("original_distance has " + std::to_string(d.original_distance.size()) +
                     " entries, expected " + std::to_string(k * k));
    }
    // C_i = sum_{j != i} 1 / D(o_i, o_j), from the upper triangle, in j order.
    std::vector<double> c(k, 0.0);
    for (std::size_t i = 0; i < k; ++i) {
      for (std::size_t j = 0; j < k; ++j) {
        if (j == i) continue;
        const double v = i < j ? d.original_distance[i * k + j] : d.original_distance[j * k + i];
        if (!finiteNonNegative(v)) {
          return invalid("original_distance (" + std::to_string(std::min(i, j)) + ", " +
                         std::to_string(std::max(i, j)) + ") is negative or not finite");
        }
        c[i] += 1.0 / clampDistance(v);
      }
    }
    m.anchored.resize(m.offset[k]);
    for (std::size_t i = 0; i < k; ++i) {
      const std::vector<double>& u = d.level_to_original[i];
      const auto [mn, mx] = std::minmax_element(u.begin(), u.end());
      lo_r += *mn * c[i];
      hi_r += *mx * c[i];
      for (std::size_t a = 0; a < u.size(); ++a)
        m.anchored[m.offset[i] + a] = u[a] * c[i];
    }
    lo_r *= m.inv_pairs;
    hi_r *= m.inv_pairs;
  } else {
    COAB_TRY(checkPaperSize(individual));
    if (d.pair_tables.size() != m.pairs) {
      return invalid("pair_tables has " + std::to_string(d.pair_tables.size()) +
                     " tables, expected " + std::to_string(m.pairs));
    }
    std::vector<std::pair<std::size_t, std::size_t>> pair_models(m.pairs);
    {
      std::size_t p = 0;
      for (std::size_t i = 0; i < k; ++i) {
        for (std::size_t j = i + 1; j < k; ++j, ++p) {
          const std::size_t expected = individual[i].size() * individual[j].size();
          if (d.pair_tables[p].size() != expected) {
            return invalid("pair table (" + std::to_string(i) + ", " + std::to_string(j) +
                           ") has " + std::to_string(d.pair_tables[p].size()) +
                           " entries, expected " + std::to_string(expected));
          }
          pair_models[p] = {i, j};
        }
      }
    }
    const std::size_t total = m.offset[k];
    m.pair_base.assign(k, 0);
    std::size_t size = 0;
    for (std::size_t i = 0; i < k; ++i) {
      m.pair_base[i] = size;
      size += individual[i].size() * (total - m.offset[i + 1]);
    }
    m.pair_data.resize(size);
    std::vector<double> pmin(m.pairs, 0.0), pmax(m.pairs, 0.0);
    std::vector<unsigned char> bad(m.pairs, 0);
    parallelFor(m.pairs, options.threads, [&](std::size_t b, std::size_t e) {
      for (std::size_t p = b; p < e; ++p) {
        std::vector<double>& table = d.pair_tables[p];
        const auto [i, j] = pair_models[p];
        const std::size_t ni = individual[i].size(), nj = individual[j].size();
        const std::size_t row_length = total - m.offset[i + 1];
        double* out = m.pair_data.data() + m.pair_base[i] + (m.offset[j] - m.offset[i + 1]);
        double mn = std::numeric_limits<double>::infinity(), mx = 0.0;
        for (std::size_t a = 0; a < ni; ++a) {
          for (std::size_t c = 0; c < nj; ++c) {
            const double v = table[a * nj + c];
            if (!finiteNonNegative(v)) bad[p] = 1;
            const double h = 1.0 / clampDistance(finiteNonNegative(v) ? v : 0.0);
            out[a * row_length + c] = h;
            mn = std::min(mn, h);
            mx = std::max(mx, h);
          }
        }
        std::vector<double>().swap(table);  // release the input as we go
        pmin[p] = mn;
        pmax[p] = mx;
      }
    });
    for (std::size_t p = 0; p < m.pairs; ++p) {
      if (bad[p]) {
        return invalid("pair table (" + std::to_string(pair_models[p].first) + ", " +
                       std::to_string(pair_models[p].second) +
                       ") holds a negative or non-finite distance");
      }
      lo_r += pmin[p];
      hi_r += pmax[p];
    }
    lo_r *= m.inv_pairs;
    hi_r *= m.inv_pairs;
  }

  // Mutual bounds: per pair, min |x - y| by merging the sorted entropy lists, and
  // max |x - y| = max(max_i - min_j, max_j - min_i). Row sums in parallel, added in row order.
  double lo_m = 0.0, hi_m = 0.0;
  if (m.pairs > 0) {
    std::vector<std::vector<double>> sorted(k);
    for (std::size_t i = 0; i < k; ++i) {
      sorted[i] = individual[i];
      std::sort(sorted[i].begin(), sorted[i].end());
    }
    std::vector<double> row_lo(k, 0.0), row_hi(k, 0.0);
    parallelFor(k, options.threads, [&](std::size_t b, std::size_t e) {
      for (std::size_t i = b; i < e; ++i) {
        const std::vector<double>& x = sorted[i];
        double slo = 0.0, shi = 0.0;
        for (std::size_t j = i + 1; j < k; ++j) {
          const std::vector<double>& y = sorted[j];
          double best = std::numeric_limits<double>::infinity();
          std::size_t p = 0, q = 0;
          while (p < x.size() && q < y.size()) {
            const double diff = x[p] - y[q];
            best = std::min(best, std::fabs(diff));
            if (diff < 0.0) {
              ++p;
            } else {
              ++q;
            }
          }
          slo += best;
          shi += std::max(x.back() - y.front(), y.back() - x.front());
        }
        row_lo[i] = slo;
        row_hi[i] = shi;
      }
    });
    for (std::size_t i = 0; i < k; ++i) {
      lo_m += row_lo[i];
      hi_m += row_hi[i];
    }
    lo_m *= m.inv_pairs;
    hi_m *= m.inv_pairs;
  }

  // Normalization.
  const EntropyWeights& w = options.weights;
  if (options.normalization == Normalization::kCollection) {
    auto set = [](double lo, double hi, double& sub, double& mul) {
      sub = lo;
      mul = hi > lo ? 1.0 / (hi - lo) : 0.0;
    };
    set(lo_n, hi_n, m.sub_n, m.mul_n);
    set(lo_r, hi_r, m.sub_r, m.mul_r);
    set(lo_m, hi_m, m.sub_m, m.mul_m);
    m.lower.individual = lo_n;
    m.lower.relative = lo_r;
    m.lower.mutual = lo_m;
    m.upper.individual = hi_n;
    m.upper.relative = hi_r;
    m.upper.mutual = hi_m;
    m.upper.individual_normalized = hi_n > lo_n ? 1.0 : 0.0;
    m.upper.relative_normalized = hi_r > lo_r ? 1.0 : 0.0;
    m.upper.mutual_normalized = hi_m > lo_m ? 1.0 : 0.0;
  } else {
    const double s_r = options.relative == RelativeTerm::kPaper ? options.scales.relative_paper
                                                                : options.scales.relative_anchored;
    m.mul_n = 1.0 / options.scales.individual;
    m.mul_r = 1.0 / s_r;
    m.mul_m = 1.0 / options.scales.mutual;
    m.upper.individual = options.scales.individual;
    m.upper.relative = s_r;
    m.upper.mutual = options.scales.mutual;
    m.upper.individual_normalized = 1.0;
    m.upper.relative_normalized = 1.0;
    m.upper.mutual_normalized = 1.0;
  }
  m.upper.total = w.individual * m.upper.individual_normalized +
                  w.relative * m.upper.relative_normalized + w.mutual * m.upper.mutual_normalized;
  return impl;
}

// Runs a builder, turning the exceptions of allocation and thread start into errors.
template <typename Fn>
Result<CoabstractionObjective> guarded(Fn&& fn) {
  try {
    return fn();
  } catch (const std::bad_alloc&) {
    return makeError(ErrorCode::kLimitExceeded, "co-abstraction objective: out of memory");
  } catch (const std::system_error& e) {
    return makeError(ErrorCode::kInternal,
                     std::string("co-abstraction objective: cannot start a thread: ") + e.what());
  }
}

}  // namespace

Result<CoabstractionObjective> CoabstractionObjective::build(
    std::span<const ModelEntropyInput> models, const EntropyOptions& options) {
  return guarded([&]() -> Result<CoabstractionObjective> {
    COAB_TRY(checkOptions(options));
    std::vector<std::vector<double>> individual(models.size());
    for (std::size_t i = 0; i < models.size(); ++i)
      individual[i] = models[i].individual;
    COAB_TRY(checkIndividual(individual));
    const std::size_t k = models.size();
    const bool anchored = options.relative == RelativeTerm::kAnchored;
    auto histogramOk = [](const AdHistogram& h) {
      return h.bins.size() == static_cast<std::size_t>(kAdBins);
    };
    for (std::size_t i = 0; i < k; ++i) {
      const ModelEntropyInput& in = models[i];
      if (in.histograms.size() != in.individual.size()) {
        return invalid("model " + std::to_string(i) + " has " +
                       std::to_string(in.histograms.size()) + " histograms for " +
                       std::to_string(in.individual.size()) + " levels");
      }
      for (std::size_t a = 0; a < in.histograms.size(); ++a) {
        if (!histogramOk(in.histograms[a])) {
          return invalid("model " + std::to_string(i) + " level " + std::to_string(a + 1) +
                         ": histogram has " + std::to_string(in.histograms[a].bins.size()) +
                         " bins, expected " + std::to_string(kAdBins));
        }
      }
      if (anchored && !histogramOk(in.original)) {
        return invalid("model " + std::to_string(i) + ": the original's histogram has " +
                       std::to_string(in.original.bins.size()) + " bins, expected " +
                       std::to_string(kAdBins) + " (the anchored relative term needs it)");
      }
    }

    Distances d;
    if (anchored) {
      // Level-to-original distances, flattened over (model, level).
      std::vector<std::pair<std::size_t, std::size_t>> items;
      d.level_to_original.resize(k);
      for (std::size_t i = 0; i < k; ++i) {
        d.level_to_original[i].assign(models[i].histograms.size(), 0.0);
        for (std::size_t a = 0; a < models[i].histograms.size(); ++a)
          items.emplace_back(i, a);
      }
      parallelFor(items.size(), options.threads, [&](std::size_t b, std::size_t e) {
        for (std::size_t t = b; t < e; ++t) {
          const auto [i, a] = items[t];
          d.level_to_original[i][a] = adDistance(models[i].histograms[a], models[i].original);
        }
      });
      d.original_distance.assign(k * k, 0.0);
      std::vector<std::pair<std::size_t, std::size_t>> pairs;
      for (std::size_t i = 0; i < k; ++i)
        for (std::size_t j = i + 1; j < k; ++j)
          pairs.emplace_back(i, j);
      parallelFor(pairs.size(), options.threads, [&](std::size_t b, std::size_t e) {
        for (std::size_t t = b; t < e; ++t) {
          const auto [i, j] = pairs[t];
          const double v = adDistance(models[i].original, models[j].original);
          d.original_distance[i * k + j] = v;
          d.original_distance[j * k + i] = v;
        }
      });
    } else {
      COAB_TRY(checkPaperSize(individual));
      // One work item per (pair, row a) so that pairs of long spectra spread over the threads.
      std::vector<std::pair<std::size_t, std::size_t>> pairs;
      for (std::size_t i = 0; i < k; ++i)
        for (std::size_t j = i + 1; j < k; ++j)
          pairs.emplace_back(i, j);
      d.pair_tables.resize(pairs.size());
      std::vector<std::pair<std::size_t, std::size_t>> items;  // (pair, row)
      for (std::size_t p = 0; p < pairs.size(); ++p) {
        const auto [i, j] = pairs[p];
        d.pair_tables[p].assign(models[i].histograms.size() * models[j].histograms.size(), 0.0);
        for (std::size_t a = 0; a < models[i].histograms.size(); ++a)
          items.emplace_back(p, a);
      }
      parallelFor(items.size(), options.threads, [&](std::size_t b, std::size_t e) {
        for (std::size_t t = b; t < e; ++t) {
          const auto [p, a] = items[t];
          const auto [i, j] = pairs[p];
          const std::vector<AdHistogram>& hj = models[j].histograms;
          double* row = d.pair_tables[p].data() + a * hj.size();
          for (std::size_t c = 0; c < hj.size(); ++c)
            row[c] = adDistance(models[i].histograms[a], hj[c]);
        }
      });
    }
    Result<std::shared_ptr<Impl>> impl = makeImpl(individual, std::move(d), options);
    if (!impl.ok()) return impl.error();
    CoabstractionObjective out;
    out.impl_ = std::move(*impl);
    return out;
  });
}

Result<CoabstractionObjective> CoabstractionObjective::buildFromDistances(
    std::span<const std::vector<double>> individual, const Distances& distances,
    const EntropyOptions& options) {
  return guarded([&]() -> Result<CoabstractionObjective> {
    Distances d;  // a copy of the inputs the relative term reads, and only those
    if (options.relative == RelativeTerm::kAnchored) {
      d.level_to_original = distances.level_to_original;
      d.original_distance = distances.original_distance;
    } else {
      d.pair_tables = distances.pair_tables;
    }
    return buildFromDistances(individual, std::move(d), options);
  });
}

Result<CoabstractionObjective> CoabstractionObjective::buildFromDistances(
    std::span<const std::vector<double>> individual, Distances&& distances,
    const EntropyOptions& options) {
  return guarded([&]() -> Result<CoabstractionObjective> {
    COAB_TRY(checkOptions(options));
    COAB_TRY(checkIndividual(individual));
    if (options.relative == RelativeTerm::kPaper) COAB_TRY(checkPaperSize(individual));
    Result<std::shared_ptr<Impl>> impl = makeImpl(individual, std::move(distances), options);
    if (!impl.ok()) return impl.error();
    CoabstractionObjective out;
    out.impl_ = std::move(*impl);
    return out;
  });
}

int CoabstractionObjective::modelCount() const {
  return impl_->k;
}

int CoabstractionObjective::levelCount(int model) const {
  assert(model >= 0 && model < impl_->k);
  return impl_->levels[static_cast<std::size_t>(model)];
}

double CoabstractionObjective::evaluate(std::span<const int> levels) const {
  return impl_->termsOf(levels).total;
}

EntropyTerms CoabstractionObjective::terms(std::span<const int> levels) const {
  return impl_->termsOf(levels);
}

EntropyTerms CoabstractionObjective::lowerBounds() const {
  return impl_->lower;
}
EntropyTerms CoabstractionObjective::upperBounds() const {
  return impl_->upper;
}

const EntropyOptions& CoabstractionObjective::options() const {
  return impl_->options;
}

std::size_t CoabstractionObjective::pairIndex(int i, int j, int model_count) {
  assert(0 <= i && i < j && j < model_count);
  const auto ii = static_cast<std::size_t>(i), jj = static_cast<std::size_t>(j),
             kk = static_cast<std::size_t>(model_count);
  return ii * (2 * kk - ii - 1) / 2 + (jj - ii - 1);
}

std::size_t CoabstractionObjective::pairCount() const {
  return impl_->pairs;
}

std::string relativeTermName(RelativeTerm term) {
  return term == RelativeTerm::kPaper ? "paper" : "anchored";
}

std::string normalizationName(Normalization normalization) {
  return normalization == Normalization::kFixed ? "fixed" : "collection";
}

}  // namespace coab::coabstraction
