// Blending where a natural continuity is found (blending.h): Yumer and Kara 2012, section 3.3.2;
// the blend is the quadratic smooth minimum of geometry.h.
#include "coab/abstraction/blending.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace coab::abstraction {

Status validateBlendOptions(const BlendOptions& o) {
  auto bad = [](const char* what) {
    return Status(makeError(ErrorCode::kInvalidArgument, std::string("blend options: ") + what));
  };
  for (double c : o.ladder) {
    if (!(c > 0.0 && c <= 16.0)) return bad("every ladder radius must be in (0, 16]");
  }
  if (!(o.min_improvement >= 0.0 && o.min_improvement < 1.0)) {
    return bad("minimum improvement must be in [0, 1)");
  }
  if (o.min_junction_points < 1 || o.min_junction_points > 1000000) {
    return bad("minimum junction points must be in [1, 1000000]");
  }
  return Status::Ok();
}

namespace {

// Whether x may lie within `reach` of the subvolume's surface: F_s >= the distance to its clip box
// outside it (subvolume.h) and the first-order distance is at least F_s / L_s, so a point farther
// than L_s * reach from the clip box along some local axis is farther than `reach`.
bool mayReach(const implicit::CompiledSubvolume& cs, const glm::dvec3& x, double reach) {
  const glm::dvec3 local = cs.frame.toLocal(x) - cs.clip.center;
  const double margin = cs.lipschitz * reach;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(local[a]) - cs.clip.half[a] > margin) return false;
  }
  return true;
}

}  // namespace

Result<BlendChoice> chooseBlendRadius(std::span<const glm::dvec3> points,
                                      std::span<const double> radius,
                                      std::span<const FieldSample> before,
                                      const implicit::Element& element, const BlendOptions& options,
                                      std::span<const FieldSample> direct) {
  COAB_TRY(validateBlendOptions(options));
  if (radius.size() != points.size() || before.size() != points.size() ||
      (!direct.empty() && direct.size() != points.size())) {
    return makeError(ErrorCode::kInvalidArgument,
                     "chooseBlendRadius: points, radii and values differ in length");
  }
  Result<FoldElement> fold = FoldElement::make(element);
  if (!fold.ok()) return fold.error();
  BlendChoice choice;
  if (!options.enabled) return choice;

  // The junction: points within R_i of both surfaces, with the element's values there.
  struct Junction {
    std::size_t index;
    FoldElement::Values values;
  };
  std::vector<Junction> junction;
  double radius_sum = 0.0;
  const double inf = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < points.size(); ++i) {
    const double r = radius[i];
    if (before[i].f == inf || !(before[i].distance() <= r)) continue;
    // A half is evaluated only where it may reach (a given direct half is known exactly), and
    // then exactly, so the junction's values do not depend on whether `direct` was given.
    const glm::dvec3& x = points[i];
    const glm::dvec3 y = fold->mirrored() ? element.mirror.reflect(x) : x;
    const bool near_direct =
        direct.empty() ? mayReach(fold->subvolume(), x, r) : direct[i].distance() <= r;
    const bool near_image = fold->mirrored() && mayReach(fold->subvolume(), y, r);
    if (!near_direct && !near_image) continue;
    FoldElement::Values v;
    v.direct = direct.empty() ? subvolumeSample(fold->subvolume(), x) : direct[i];
    if (fold->mirrored()) v.image = subvolumeSample(fold->subvolume(), y);
    const double d =
        fold->mirrored() ? std::min(v.direct.distance(), v.image.distance()) : v.direct.distance();
    if (!(d <= r)) continue;
    junction.push_back({i, v});
    radius_sum += r;
  }
  choice.junction_points = static_cast<int>(junction.size());
  auto error = [&](double k) {
    double e = 0.0;
    for (const Junction& j : junction) {
      const double d = fold->combine(before[j.index], j.values, k).distance();
      e += 1.0 - std::exp(-d / radius[j.index]);
    }
    return e;
  };
  choice.sharp_error = error(0.0);
  choice.error = choice.sharp_error;
  if (choice.junction_points < options.min_junction_points) return choice;

  const double mean_radius = radius_sum / static_cast<double>(junction.size());
  double best_k = 0.0, best_e = choice.sharp_error;
  for (double c : options.ladder) {
    const double k = c * mean_radius;
    const double e = error(k);
    if (e < best_e) {
      best_e = e;
      best_k = k;
    }
  }
  if (best_k > 0.0 && best_e <= (1.0 - options.min_improvement) * choice.sharp_error) {
    choice.radius = best_k;
    choice.error = best_e;
  }
  return choice;
}

}  // namespace coab::abstraction
