// Options shared by the subcommands that encode (encode, and serve): the tolerance and the
// reference policy of EncoderConfig, spelled and validated the same way everywhere.
#pragma once

#include <CLI/CLI.hpp>

#include <string>

#include "base/text.h"
#include "cli/cli_scene_options.h"
#include "decoder/near_quantizer.h"
#include "encoder/encoder.h"

namespace ibrac::cli {

// Who the stream is for; it decides the default --max-angle.
enum class CodecUse {
  kRecordedPath,  // encode: a path turns a few degrees per frame
  kInteractive,   // serve: the latest camera wins, so the views of a drag arrive far apart
};

// serve's --max-angle: at encode's 6 degrees nearly every frame of a fast drag was an I-frame
// (docs/results.md), so serve starts new references mostly by residual fraction.
inline constexpr double kInteractiveMaxAngle = 20.0;

// serve's --near: a drag's frames lose at most 0.01 dB at 2 against lossless references, for 39%
// fewer bytes a step, and a view at rest is still sent lossless (docs/results.md).
inline constexpr int kInteractiveNear = 2;

// A CLI11 check that keeps its raw syntax ("INT in [0 - 256]") out of the help, whose text
// says the range in words.
inline CLI::Validator in_words(CLI::Validator v) {
  v.description("");
  return v;
}

// A range check whose error says the range as the help does ("must be within 0 to 360, got
// 400"); CLI::Range prints floating-point bounds as "0.000000 to 360.000000".
inline CLI::Validator within(double lo, double hi) {
  return CLI::Validator(
      [lo, hi](std::string& text) -> std::string {
        double v = 0;
        if (!CLI::detail::lexical_cast(text, v)) return "'" + text + "' is not a number";
        if (!(v >= lo && v <= hi))
          return "must be within " + number_text(lo) + " to " + number_text(hi) + ", got " + text;
        return {};
      },
      "");
}

// serve's --second-reference: with the references rendered half of --max-angle ahead, about half
// a drag's P-frames are offered two; listing the second only when it pays lowered the server's
// P-frame encode and the page's decode on all three scenes, for 5-8% more bytes a step
// (web_latency, docs/results.md). encode keeps `always`: there it cost 11-13% more bytes.
inline constexpr SecondReference kInteractiveSecondReference = SecondReference::kWhenItPays;

inline void add_codec_options(CLI::App* app, EncoderConfig* c, CodecUse use) {
  if (use == CodecUse::kInteractive) {
    c->max_angle = kInteractiveMaxAngle;
    c->near = kInteractiveNear;
    c->second_reference = kInteractiveSecondReference;
  }
  const char* group = "Codec (the image-based renderer and the reference policy)";
  app->add_option(
         "--tolerance", c->tolerance,
         wrap_help("Smoothness threshold of the image-based renderer, in (0, 1]: the relative "
                   "jump in inverse depth between neighbouring reference pixels that still "
                   "counts as one surface. Larger: fewer residual pixels, lower PSNR. Default: " +
                   number_text(c->tolerance)))
      ->type_name("T")
      ->check(within(1e-6, 1.0))
      ->group(group);
  app->add_option("--max-residual", c->max_residual,
                  wrap_help("Send a new I-frame when the residual fraction of a frame would "
                            "exceed this, in (0, 1]. Default: " +
                            number_text(c->max_residual)))
      ->type_name("FRACTION")
      ->check(within(1e-6, 1.0))
      ->group(group);
  const std::string why =
      use == CodecUse::kInteractive
          ? "Default: " + number_text(c->max_angle) +
                ", wider than encode's: the latest camera wins, so the views of a drag arrive "
                "far apart and a narrow angle would make nearly every frame an I-frame "
                "(docs/results.md)"
          : "Default: " + number_text(c->max_angle) +
                " (a path turns a few degrees per frame; `ibrac serve` uses " +
                number_text(kInteractiveMaxAngle) +
                " because a drag's views arrive far apart, docs/results.md)";
  app->add_option("--max-angle", c->max_angle,
                  wrap_help("Also send an I-frame when the view has turned more than this many "
                            "degrees from the reference's (R_I's error grows with it), 0..360; "
                            "0: off. " +
                            why))
      ->type_name("DEG")
      ->check(within(0.0, 360.0))
      ->group(group);
  app->add_option("--iframe-interval", c->iframe_interval,
                  wrap_help("Also send an I-frame every K frames; 0: not by count. Default: " +
                            std::to_string(c->iframe_interval)))
      ->type_name("K")
      ->check(in_words(CLI::NonNegativeNumber))
      ->group(group);
  app->add_option("--depth-bits", c->depth_bits,
                  wrap_help("Bits per reference depth code, 8..16: inverse depth over the "
                            "scene's depth range. Default: " +
                            std::to_string(c->depth_bits)))
      ->type_name("BITS")
      ->check(in_words(CLI::Range(8, 16)))
      ->group(group);
  app->add_option("--near", c->near,
                  wrap_help("Near-lossless colors: every channel of every coded pixel within +-N "
                            "of the render, 0.." +
                            std::to_string(kMaxNear) +
                            "; 0: lossless. Depth stays exact. The .ibrac transport only; a "
                            "server's view at rest is sent lossless whatever N. Default: " +
                            std::to_string(c->near) +
                            (use == CodecUse::kInteractive
                                 ? " (a drag's frames lose at most 0.01 dB against 0, for 39% "
                                   "fewer bytes a step, docs/results.md)"
                                 : "")))
      ->type_name("N")
      ->check(in_words(CLI::Range(0, kMaxNear)))
      ->group(group);
  app->add_option(
         "--max-magnification", c->max_magnification,
         wrap_help("Sharp zooms: render a pixel instead of resampling the reference where the "
                   "reference is magnified more than M times (one reference pixel spread over M "
                   "frame pixels across, as when the camera comes closer), 1..3.98 in steps of "
                   "1/64; 0: never (bitstream version 2, docs/bitstream.md 6.9). Default: " +
                   number_text(c->max_magnification)))
      ->type_name("M")
      ->check([](const std::string& text) -> std::string {
        double v = 0;
        if (!CLI::detail::lexical_cast(text, v)) return "'" + text + "' is not a number";
        if (!(v == 0 || (v >= 1 && v <= kMaxMagnification)))
          return "must be 0 or within 1 to 3.98, got " + text;
        return {};
      })
      ->group(group);
  app->add_option_function<std::string>(
         "--second-reference",
         [c](const std::string& word) { parse_second_reference(word, &c->second_reference); },
         wrap_help("When a P-frame that could be predicted from two references lists the "
                   "second, which server and client each walk on every pixel: always; never; "
                   "pays: when the R_M and bytes (5 ms a kB) it saves on the first walk's "
                   "possible hits outweigh those two walks, as measured on the stream's earlier "
                   "frames (so two runs may differ). "
                   "Default: " +
                   std::string(second_reference_name(c->second_reference))))
      ->type_name("always|never|pays")
      ->check(in_words(CLI::IsMember({"always", "never", "pays"})))
      ->group(group);
  app->add_flag(
         "--derived-references", c->derived_references,
         wrap_help("Keep each derived frame as the reference for the next (its residual then also "
                   "carries depth); default: predict every P-frame from the last I-frame. Each "
                   "derived frame resamples the last, so detail blurs away over a long chain."))
      ->group(group);
}

// --threads of encode and decode; `what` says what runs on them.
inline void add_threads_option(CLI::App* app, int* threads, const std::string& what) {
  app->add_option("--threads", *threads,
                  wrap_help("Threads for " + what + ", 0..256; 0: all cores. Default: 0"))
      ->type_name("N")
      ->check(in_words(CLI::Range(0, 256)));
}

}  // namespace ibrac::cli
