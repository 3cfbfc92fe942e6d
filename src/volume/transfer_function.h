// TransferFunction: maps a normalized data value in [0, 1] to color and opacity.
//
// A transfer function is a list of control points (value, r, g, b, a), linear in between and
// constant beyond the ends; two points at the same value make a step. Opacity `a` is the
// opacity of a layer kTfReferenceLength thick (1/256 of the largest side of the volume's
// world box), so a transfer function means the same at any step size and for the same data
// at any resolution; the renderer corrects it for its step. It comes from a preset
// ("grayscale", "ct-bone", "mri-brain", "builtin"), from a .tf text file
// (docs/transfer-functions.md), or is derived from the data's histogram ("auto"). Optionally
// the opacity is also scaled by a ramp over the gradient magnitude, which shows boundaries and
// lets homogeneous tissue fade (Levoy's boundary emphasis).
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "base/status.h"
#include "volume/volume_scene.h"

namespace ibrac {

// World length over which a transfer function's opacity `a` applies: the world box's largest
// side is 2.0 units (volume_scene.h), so this is 1/256 of it.
inline constexpr double kTfReferenceLength = 2.0 / 256.0;

struct TfPoint {
  double value = 0;
  double r = 0, g = 0, b = 0, a = 0;
};

class TransferFunction {
 public:
  TransferFunction() = default;

  // Points must have values in [0, 1], non-decreasing; colors and opacities in [0, 1].
  static StatusOr<TransferFunction> from_points(std::string name, std::vector<TfPoint> points);
  // Parses .tf text; `source` names it in messages ("skin.tf:3: expected 5 numbers").
  static StatusOr<TransferFunction> parse(std::string_view text, const std::string& source);
  static StatusOr<TransferFunction> load(const std::string& path);
  // One of preset_names(); not_found otherwise.
  static StatusOr<TransferFunction> preset(const std::string& name);
  static const std::vector<std::string>& preset_names();
  // One line saying what a preset is for ("" for an unknown name).
  static std::string preset_description(const std::string& name);
  // "auto, grayscale, ct-bone, ...": every name --tf accepts besides a file.
  static std::string preset_list();
  // Derived from the data's histogram: air below an Otsu threshold is transparent, tissue
  // above it gets faint warm colors, the brightest percent becomes nearly opaque.
  static TransferFunction automatic(const VolumeGrid& grid);

  // Opacity is scaled by a linear ramp from 0 at gradient magnitude lo to 1 at hi, measured as
  // the value change over kTfReferenceLength; 0 <= lo < hi. Off by default (factor 1).
  Status set_gradient_ramp(double lo, double hi);
  bool has_gradient_ramp() const { return gradient_hi_ > 0; }
  double gradient_lo() const { return gradient_lo_; }
  double gradient_hi() const { return gradient_hi_; }

  // Linear interpolation between the control points around v (v clamped to [0, 1]).
  TfPoint evaluate(double v) const;
  const std::string& name() const { return name_; }
  const std::vector<TfPoint>& points() const { return points_; }

  // The .tf text of this function; parse(to_text()) gives it back.
  std::string to_text() const;

 private:
  std::string name_;
  std::vector<TfPoint> points_;
  double gradient_lo_ = 0, gradient_hi_ = 0;
};

// Bins of value_histogram(): 8-bit data keeps one bin per level.
inline constexpr int kHistogramBins = 256;

// Voxel counts of the normalized values in kHistogramBins bins; bin i holds the values nearest
// to i / (kHistogramBins - 1). What automatic() thresholds, and what the page's transfer
// function editor draws.
std::vector<double> value_histogram(const VolumeGrid& grid);

// "auto" gives the preset named by auto_hint, or automatic(grid) when the hint is empty; a
// preset name gives the preset; anything else is read as a .tf file path.
StatusOr<TransferFunction> resolve_transfer_function(const std::string& spec,
                                                     const VolumeGrid& grid,
                                                     const std::string& auto_hint);

}  // namespace ibrac
