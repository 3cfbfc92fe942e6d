#include "encoder/second_reference.h"

#include <algorithm>
#include <array>

namespace ibrac {
namespace {

// A running estimate follows the scene's changes within a few frames, yet one frame slowed by
// another job on the machine moves it only part of the way.
constexpr double kNewSampleWeight = 0.3;

void follow(double sample, double* estimate) {
  *estimate = *estimate < 0 ? sample : *estimate + kNewSampleWeight * (sample - *estimate);
}

struct ShapePoint {
  double degrees, ns;
};
constexpr std::array<ShapePoint, 4> kShape = {{{0, 35}, {2, 39}, {10, 57}, {30, 171}}};

}  // namespace

std::string_view second_reference_name(SecondReference p) {
  switch (p) {
    case SecondReference::kAlways:
      return "always";
    case SecondReference::kNever:
      return "never";
    case SecondReference::kWhenItPays:
      return "pays";
  }
  return "?";
}

bool parse_second_reference(std::string_view word, SecondReference* out) {
  for (SecondReference p :
       {SecondReference::kAlways, SecondReference::kNever, SecondReference::kWhenItPays})
    if (word == second_reference_name(p)) {
      *out = p;
      return true;
    }
  return false;
}

double walk_cost_shape(double degrees) {
  const double d = std::max(degrees, 0.0);
  for (size_t k = 1; k < kShape.size(); ++k)
    if (d <= kShape[k].degrees || k + 1 == kShape.size()) {
      const ShapePoint& a = kShape[k - 1];
      const ShapePoint& b = kShape[k];
      return a.ns + (b.ns - a.ns) * (d - a.degrees) / (b.degrees - a.degrees);
    }
  return kShape.back().ns;
}

void SecondReferenceCosts::observe_render(double rm_ms, size_t bytes, uint32_t possible_hits) {
  if (possible_hits == 0) return;
  follow(rm_ms / possible_hits, &rm_ms_per_hit_);
  follow(static_cast<double>(bytes) / possible_hits, &bytes_per_hit_);
}

void SecondReferenceCosts::observe_second(const SecondReferenceInputs& in, double walk_ms,
                                          uint32_t left) {
  if (in.first_possible_hits > 0) {
    const double settled =
        1.0 - static_cast<double>(std::min(left, in.first_possible_hits)) / in.first_possible_hits;
    follow(settled, &settled_share_);
  }
  const double shaped =
      in.first_walk_ms * walk_cost_shape(in.second_degrees) / walk_cost_shape(in.first_degrees);
  if (shaped > 0 && walk_ms > 0) {
    const double scale = walk_ms / shaped;
    if (walk_scale_ >= 0 && scale < walk_scale_)
      walk_scale_ = scale;  // see the header: a faster walk is taken whole
    else
      follow(scale, &walk_scale_);
  }
  declined_in_a_row_ = 0;
}

double second_walk_estimate_ms(const SecondReferenceInputs& in, const SecondReferenceCosts& costs) {
  return in.first_walk_ms * costs.walk_scale() * walk_cost_shape(in.second_degrees) /
         walk_cost_shape(in.first_degrees);
}

double second_saving_estimate_ms(const SecondReferenceInputs& in,
                                 const SecondReferenceCosts& costs) {
  return in.first_possible_hits * std::max(costs.settled_share(), 0.0) *
         (std::max(costs.rm_ms_per_hit(), 0.0) +
          kByteWeightMs * std::max(costs.bytes_per_hit(), 0.0));
}

bool second_reference_pays(const SecondReferenceInputs& in, const SecondReferenceCosts& costs) {
  if (costs.rm_ms_per_hit() < 0 || costs.settled_share() < 0 || costs.due_for_measurement())
    return true;
  return second_saving_estimate_ms(in, costs) >
         (1.0 + kClientWalkWeight) * second_walk_estimate_ms(in, costs);
}

}  // namespace ibrac
