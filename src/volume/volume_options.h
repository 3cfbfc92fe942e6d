// What the volume layer takes from its callers: the ray caster's quality knobs
// (VolumeSettings) and how to read a raw voxel file, which carries no header of its own
// (RawVolumeOptions). The scene layer above (scene/render_settings.h, scene/scene.h) fills them
// from quality presets and command-line options; nothing here knows about either.
#pragma once

#include <string>

#include "base/up_axis.h"
#include "render/clip.h"

namespace ibrac {

struct VolumeSettings {
  double step_voxels = 0.5;  // ray-marching step, in voxels of the finest axis
  // A pixel's depth is where accumulated opacity first crosses this level; pixels that never
  // reach it have no depth. docs/paper-notes.md suggests 0.5; 0.05 gives the image-based renderer a
  // depth for translucent tissue too, which on brainsmall.den costs 3.5x fewer bits for the same
  // camera path (docs/results.md, "Depth level").
  double depth_opacity = 0.05;
  double termination_opacity = 0.99;  // early ray termination
  bool shading = true;                // gradient (central differences) Blinn-Phong shading
  bool empty_space_skipping = true;
  std::string transfer_function = "auto";  // preset name or path of a .tf file
  UpAxis up = UpAxis::kPlusY;              // the data's up axis (after the file's orientation)
  // A light that turns with the camera (above and left of the eye) instead of the fixed
  // overhead one; see kLightRight in volume_renderer.cpp for what that costs the codec.
  bool headlight = false;
  ClipSettings clip;  // cut away part of the volume (render/clip.h); none by default
};

enum class RawType { kUint8, kUint16, kFloat32 };

// The layout of a raw voxel file (x fastest), which the file itself cannot say.
struct RawVolumeOptions {
  bool given = false;  // dims were given: any file may then be read as raw voxels
  int dims[3] = {0, 0, 0};
  RawType type = RawType::kUint8;
  bool big_endian = false;
};

}  // namespace ibrac
