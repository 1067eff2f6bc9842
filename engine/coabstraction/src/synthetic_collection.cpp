// Synthetic collections (synthetic_collection.h).
#include "coab/coabstraction/synthetic_collection.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "coab/core/random.h"

namespace coab::coabstraction {

namespace {

Error invalid(const std::string& message) {
  return makeError(ErrorCode::kInvalidArgument, "synthetic collection: " + message);
}

Status checkOptions(const SyntheticCollectionOptions& o) {
  if (o.models < 1 || o.models > 100000) {
    return invalid("models " + std::to_string(o.models) + " outside [1, 100000]");
  }
  if (o.min_levels < 1 || o.max_levels < o.min_levels || o.max_levels > 4096) {
    return invalid("levels [" + std::to_string(o.min_levels) + ", " + std::to_string(o.max_levels) +
                   "] not within 1 <= min <= max <= 4096");
  }
  if (o.clusters < 1 || o.clusters > o.models) {
    return invalid("clusters " + std::to_string(o.clusters) + " outside [1, models]");
  }
  if (o.dimensions < 1 || o.dimensions > 64) {
    return invalid("dimensions " + std::to_string(o.dimensions) + " outside [1, 64]");
  }
  if (!std::isfinite(o.cluster_distance) || !(o.cluster_distance > 0.0)) {
    return invalid("cluster_distance must be finite and > 0");
  }
  if (!std::isfinite(o.cluster_radius) || o.cluster_radius < 0.0) {
    return invalid("cluster_radius must be finite and >= 0");
  }
  if (!std::isfinite(o.abstraction_distance) || !(o.abstraction_distance > 0.0)) {
    return invalid("abstraction_distance must be finite and > 0");
  }
  if (!(o.shared_direction >= 0.0 && o.shared_direction <= 1.0)) {
    return invalid("shared_direction outside [0, 1]");
  }
  return Status::Ok();
}

// A unit vector from a uniform draw in the cube [-1, 1]^d (redrawn while too short).
std::vector<double> unitVector(int d, Rng& rng) {
  std::vector<double> v(static_cast<std::size_t>(d));
  for (;;) {
    double n2 = 0.0;
    for (double& x : v) {
      x = rng.uniform(-1.0, 1.0);
      n2 += x * x;
    }
    if (n2 > 1e-4) {
      const double inv = 1.0 / std::sqrt(n2);
      for (double& x : v)
        x *= inv;
      return v;
    }
  }
}

double distance(const double* a, const double* b, int d) {
  double s = 0.0;
  for (int m = 0; m < d; ++m) {
    const double t = a[m] - b[m];
    s += t * t;
  }
  return std::sqrt(s);
}

}  // namespace

Result<SyntheticCollection> makeSyntheticCollection(const SyntheticCollectionOptions& o) {
  COAB_TRY(checkOptions(o));
  const int k = o.models, d = o.dimensions;
  const auto ks = static_cast<std::size_t>(k), ds = static_cast<std::size_t>(d);
  Rng rng(o.seed);
  SyntheticCollection c;
  c.dimensions = d;

  // Uniform coordinates in [-h, h]: E|x - y|^2 = d (2h)^2 / 6, so h = D sqrt(6 / d) / 2 gives an
  // RMS distance D between two centres; an offset uniform in [-r, r]^d has RMS length
  // r sqrt(d / 3).
  const double h = o.cluster_distance * std::sqrt(6.0 / d) / 2.0;
  const double r = o.cluster_radius * std::sqrt(3.0 / d);
  std::vector<std::vector<double>> centres(static_cast<std::size_t>(o.clusters)),
      shared(static_cast<std::size_t>(o.clusters));
  for (int q = 0; q < o.clusters; ++q) {
    centres[q].resize(ds);
    for (double& x : centres[q])
      x = rng.uniform(-h, h);
    shared[q] = unitVector(d, rng);
  }

  c.individual.resize(ks);
  c.cluster.resize(ks);
  c.original_points.resize(ks);
  c.level_points.resize(ks);
  for (int i = 0; i < k; ++i) {
    const int q = i % o.clusters;
    c.cluster[i] = q;
    const int n =
        o.min_levels +
        static_cast<int>(rng.below(static_cast<std::uint64_t>(o.max_levels - o.min_levels + 1)));
    // Individual entropies and subvolume volumes.
    std::vector<double>& hn = c.individual[i];
    hn.resize(static_cast<std::size_t>(n));
    std::vector<double> volume(static_cast<std::size_t>(n));
    const int first = 1 + static_cast<int>(rng.below(3));
    double h1 = 0.0, v1 = 0.0;
    for (int s = 0; s < first; ++s) {
      const double v = rng.uniform(0.15, 0.6);
      h1 -= std::log(v);
      v1 += v;
    }
    hn[0] = h1;
    volume[0] = v1;
    for (int a = 1; a < n; ++a) {
      const double v = std::exp(rng.uniform(std::log(1e-3), std::log(0.2)));
      volume[a] = v;
      hn[a] = hn[a - 1] - std::log(v);
    }
    // Original and abstraction path.
    std::vector<double>& o_i = c.original_points[i];
    o_i.resize(ds);
    for (int m = 0; m < d; ++m)
      o_i[m] = centres[q][m] + rng.uniform(-r, r);
    const std::vector<double> own = unitVector(d, rng);
    std::vector<double> e(ds);
    double n2 = 0.0;
    for (int m = 0; m < d; ++m) {
      e[m] = o.shared_direction * shared[q][m] + (1.0 - o.shared_direction) * own[m];
      n2 += e[m] * e[m];
    }
    const double en = n2 > 1e-12 ? 1.0 / std::sqrt(n2) : 0.0;
    if (en == 0.0) e = own;  // opposite directions cancelled exactly
    const double g = o.abstraction_distance * rng.uniform(0.7, 1.3);
    const double residual = rng.uniform(0.02, 0.1);
    // r_1 = 1; r_N = residual; steps proportional to sqrt(V) of levels 2..N.
    std::vector<double> ratio(static_cast<std::size_t>(n), 1.0);
    double steps = 0.0;
    for (int a = 1; a < n; ++a)
      steps += std::sqrt(volume[a]);
    double done = 0.0;
    for (int a = 1; a < n; ++a) {
      done += std::sqrt(volume[a]);
      ratio[a] = 1.0 - (1.0 - residual) * (done / steps);
    }
    std::vector<double>& pts = c.level_points[i];
    pts.resize(static_cast<std::size_t>(n) * ds);
    for (int a = 0; a < n; ++a) {
      for (int m = 0; m < d; ++m) {
        pts[static_cast<std::size_t>(a) * ds + m] =
            o_i[m] + ratio[a] * g * (en == 0.0 ? e[m] : e[m] * en);
      }
    }
  }

  // Distances.
  CoabstractionObjective::Distances& dist = c.distances;
  dist.level_to_original.resize(ks);
  for (std::size_t i = 0; i < ks; ++i) {
    const std::size_t n = c.individual[i].size();
    dist.level_to_original[i].resize(n);
    for (std::size_t a = 0; a < n; ++a) {
      dist.level_to_original[i][a] =
          distance(&c.level_points[i][a * ds], c.original_points[i].data(), d);
    }
  }
  dist.original_distance.assign(ks * ks, 0.0);
  for (std::size_t i = 0; i < ks; ++i) {
    for (std::size_t j = i + 1; j < ks; ++j) {
      const double v = distance(c.original_points[i].data(), c.original_points[j].data(), d);
      dist.original_distance[i * ks + j] = v;
      dist.original_distance[j * ks + i] = v;
    }
  }
  if (o.pair_tables) {
    std::size_t entries = 0;
    for (std::size_t i = 0; i < ks; ++i) {
      for (std::size_t j = i + 1; j < ks; ++j) {
        entries += c.individual[i].size() * c.individual[j].size();
      }
    }
    if (entries > (std::size_t{1} << 28)) {
      return makeError(ErrorCode::kLimitExceeded,
                       "synthetic collection: pair tables of " + std::to_string(entries) +
                           " entries (over 2^28; set pair_tables = false)");
    }
    dist.pair_tables.reserve(ks * (ks - 1) / 2);
    for (std::size_t i = 0; i < ks; ++i) {
      const std::size_t ni = c.individual[i].size();
      for (std::size_t j = i + 1; j < ks; ++j) {
        const std::size_t nj = c.individual[j].size();
        std::vector<double> table(ni * nj);
        for (std::size_t a = 0; a < ni; ++a) {
          for (std::size_t b = 0; b < nj; ++b) {
            table[a * nj + b] = distance(&c.level_points[i][a * ds], &c.level_points[j][b * ds], d);
          }
        }
        dist.pair_tables.push_back(std::move(table));
      }
    }
  }
  return c;
}

std::vector<ModelEntropyInput> syntheticModelInputs(const SyntheticCollection& collection) {
  const int d = collection.dimensions;
  const auto ds = static_cast<std::size_t>(d);
  // Basis bump m: centred at distance bin (m + 0.5) 128 / d and angle bin chosen by a fixed
  // stride, Gaussian with sigma 4 bins (distance) and 3 bins (angle), normalized to mass 1.
  std::vector<std::vector<double>> basis(ds, std::vector<double>(kAdBins, 0.0));
  for (int m = 0; m < d; ++m) {
    const double cx = (m + 0.5) * kAdDistanceBins / d;
    const double cy = (m * 11 % kAdAngleBins) + 0.5;
    double mass = 0.0;
    for (int x = 0; x < kAdDistanceBins; ++x) {
      for (int y = 0; y < kAdAngleBins; ++y) {
        const double dx = (x + 0.5 - cx) / 4.0, dy = (y + 0.5 - cy) / 3.0;
        const double v = std::exp(-0.5 * (dx * dx + dy * dy));
        basis[m][static_cast<std::size_t>(x) * kAdAngleBins + y] = v;
        mass += v;
      }
    }
    for (double& v : basis[m])
      v /= mass;
  }
  auto histogramOf = [&](const double* point) {
    std::vector<double> w(ds);
    double top = point[0];
    for (int m = 1; m < d; ++m)
      top = std::max(top, point[m]);
    double sum = 0.0;
    for (int m = 0; m < d; ++m) {
      w[m] = std::exp(2.0 * (point[m] - top));
      sum += w[m];
    }
    AdHistogram h;
    h.bins.assign(kAdBins, 0.0f);
    for (int b = 0; b < kAdBins; ++b) {
      double v = 0.0;
      for (int m = 0; m < d; ++m)
        v += w[m] / sum * basis[m][static_cast<std::size_t>(b)];
      h.bins[static_cast<std::size_t>(b)] = static_cast<float>(v);
    }
    return h;
  };
  std::vector<ModelEntropyInput> out(collection.individual.size());
  for (std::size_t i = 0; i < out.size(); ++i) {
    ModelEntropyInput& in = out[i];
    in.individual = collection.individual[i];
    const std::size_t n = in.individual.size();
    in.histograms.reserve(n);
    for (std::size_t a = 0; a < n; ++a)
      in.histograms.push_back(histogramOf(&collection.level_points[i][a * ds]));
    in.original = histogramOf(collection.original_points[i].data());
  }
  return out;
}

}  // namespace coab::coabstraction
