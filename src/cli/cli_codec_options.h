// Options shared by the subcommands that encode (encode, and serve): the tolerance and the
// reference policy of EncoderConfig, spelled and validated the same way everywhere.
#pragma once

#include <CLI/CLI.hpp>

#include "cli/cli_scene_options.h"
#include "encoder/encoder.h"

namespace ibrac::cli {

inline void add_codec_options(CLI::App* app, EncoderConfig* c) {
  const char* group = "Codec (the image-based renderer and the reference policy)";
  app->add_option(
         "--tolerance", c->tolerance,
         wrap_help("Smoothness threshold of the image-based renderer: the relative jump in "
                   "inverse depth between neighbouring reference pixels that still counts as "
                   "one surface. Larger: fewer residual pixels, lower PSNR."))
      ->capture_default_str()
      ->check(CLI::Range(1e-6, 1.0))
      ->group(group);
  app->add_option(
         "--max-residual", c->max_residual,
         wrap_help("Send a new I-frame when the residual fraction of a frame would exceed this."))
      ->capture_default_str()
      ->check(CLI::Range(1e-6, 1.0))
      ->group(group);
  app->add_option(
         "--max-angle", c->max_angle,
         wrap_help("Also send an I-frame when the view has turned more than this many degrees "
                   "from the reference's (R_I's error grows with it); 0: off."))
      ->capture_default_str()
      ->check(CLI::Range(0.0, 360.0))
      ->group(group);
  app->add_option("--iframe-interval", c->iframe_interval,
                  wrap_help("Also send an I-frame every K frames; 0: not by count."))
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber)
      ->group(group);
  app->add_option(
         "--depth-bits", c->depth_bits,
         wrap_help("Bits per reference depth code: inverse depth over the scene's depth range."))
      ->capture_default_str()
      ->check(CLI::Range(8, 16))
      ->group(group);
  app->add_flag(
         "--derived-references", c->derived_references,
         wrap_help("Keep each derived frame as the reference for the next (its residual then also "
                   "carries depth); default: predict every P-frame from the last I-frame. Each "
                   "derived frame resamples the last, so detail blurs away over a long chain."))
      ->group(group);
}

}  // namespace ibrac::cli
