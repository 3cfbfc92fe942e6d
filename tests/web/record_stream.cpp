// ibrac_web_record: records an .ibrac stream with the Encoder and writes the hash of every frame
// as the native Decoder derives it, for the WebAssembly decoder test (wasm_decode_test.js).
// It fails when the native decoder's frames differ from the encoder's, so the hashes it writes
// are the ones both native sides agree on.
//
//   ibrac_web_record --scene builtin:volume --size 96x80 --frames 12 --step 7
//                    [--tolerance T] [--max-residual F] [--max-angle DEG] [--iframe-interval K]
//                    [--derived-references]
//                    -o seq.ibrac --hashes seq.hashes
//
// Hash lines are "<frame number> <16 hex digits>", the format of `ibrac encode --hashes`.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "base/hash.h"
#include "decoder/decoder.h"
#include "encoder/encoder.h"
#include "scene/camera_path.h"
#include "scene/render_settings.h"
#include "scene/scene.h"

namespace {

int fail(const std::string& message) {
  std::fprintf(stderr, "ibrac_web_record: %s\n", message.c_str());
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace ibrac;
  std::string scene_name = "builtin:volume", output, hashes_path;
  int width = 96, height = 80, frames = 12;
  double step = 7;
  EncoderConfig config;
  CLI::App app{"Records an .ibrac stream and the native decoder's frame hashes"};
  app.add_option("--scene", scene_name);
  app.add_option("--width", width);
  app.add_option("--height", height);
  app.add_option("--frames", frames);
  app.add_option("--step", step, "degrees of orbit per frame");
  app.add_option("--tolerance", config.tolerance);
  app.add_option("--max-residual", config.max_residual);
  app.add_option("--max-angle", config.max_angle);
  app.add_option("--iframe-interval", config.iframe_interval);
  app.add_flag("--derived-references", config.derived_references);
  app.add_option("-o", output)->required();
  app.add_option("--hashes", hashes_path)->required();
  CLI11_PARSE(app, argc, argv);

  SceneOptions options;
  options.render = settings_for_quality(Quality::kFast);
  StatusOr<Scene> scene = load_scene(scene_name, options);
  if (!scene.ok()) return fail(scene.status().message());
  PathSpec path;
  path.kind = "orbit";
  path.frames = frames;
  path.step_degrees = step;
  StatusOr<std::vector<Camera>> cameras =
      make_camera_path(path, scene->renderer->bounds(), width, height);
  if (!cameras.ok()) return fail(cameras.status().message());
  StatusOr<std::unique_ptr<Encoder>> encoder =
      Encoder::create(scene->renderer, width, height, config);
  if (!encoder.ok()) return fail(encoder.status().message());

  std::vector<uint8_t> stream = (*encoder)->sequence_header();
  Decoder decoder;
  if (Status s = decoder.set_sequence_header(stream); !s.ok()) return fail(s.message());
  std::ofstream hashes(hashes_path);
  int intra = 0;
  for (const Camera& camera : *cameras) {
    StatusOr<EncodedFrame> frame = (*encoder)->encode(camera);
    if (!frame.ok()) return fail(frame.status().message());
    const uint64_t offset = stream.size();
    stream.insert(stream.end(), frame->record.begin(), frame->record.end());
    DecodedFrame decoded;
    if (Status s = decoder.decode_frame(frame->record, offset, &decoded); !s.ok())
      return fail(s.message());
    const uint64_t h = frame_hash(decoded.color);
    if (h != frame_hash(frame->derived))
      return fail("frame " + std::to_string(decoded.frame_number) +
                  ": native decoder and encoder disagree");
    hashes << decoded.frame_number << ' ' << hex64(h) << '\n';
    intra += frame->stats.type == FrameType::kIntra;
  }
  std::ofstream out(output, std::ios::binary);
  out.write(reinterpret_cast<const char*>(stream.data()),
            static_cast<std::streamsize>(stream.size()));
  if (!out || !hashes) return fail("cannot write " + output + " or " + hashes_path);
  std::printf("wrote %s: %zu frames (%d I-frames), %zu bytes\n", output.c_str(), cameras->size(),
              intra, stream.size());
  return 0;
}
