// `ibrac info`: the sequence header of a .ibrac stream and one line per frame.
#include <cstdio>
#include <string>

#include "cli/cli_stream_file.h"
#include "cli/cli_video.h"
#include "cli/command.h"
#include "decoder/bitstream.h"
#include "decoder/video_stream.h"

namespace ibrac::cli {
namespace {

// Section 6.9's limit as a factor, 64ths shown exactly ("1.25", "1.0625").
std::string magnification_text(int code) {
  if (code == 0) return "off";
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", code / 64.0);
  return text;
}

// What a frame's flags (section 3.1) say beyond its type: "  [reference, exact]" or "".
std::string frame_notes(const FrameHeader& f) {
  std::string notes;
  const auto add = [&notes](const char* what) {
    notes += (notes.empty() ? "" : ", ") + std::string(what);
  };
  if (f.hidden)
    add("hidden reference");
  else if (f.store)
    add("reference");
  if (f.exact) add("exact");
  if (f.view_dependent) add("view-dependent");
  return notes.empty() ? "" : "  [" + notes + "]";
}

Status run_info(const std::string& input, int* exit_code) {
  IBRAC_ASSIGN_OR_RETURN(std::vector<uint8_t> file, read_stream_file(input));
  if (is_video_stream(file)) return run_info_video(file, input, exit_code);
  StreamIndex index;
  IBRAC_RETURN_IF_ERROR(index_stream(file, &index).with_context(input));
  const SequenceHeader& h = index.header;
  std::printf("%s: ibrac stream version %u, %dx%d, %zu frames, %zu bytes\n", input.c_str(),
              static_cast<unsigned>(h.version), h.width, h.height, index.frames.size(),
              file.size());
  std::printf(
      "bounds (%g, %g, %g) .. (%g, %g, %g), background #%02x%02x%02x, tolerance %g, "
      "max references %d, near %d, depth bits %d, magnification limit %s\n",
      h.bounds.lo.x, h.bounds.lo.y, h.bounds.lo.z, h.bounds.hi.x, h.bounds.hi.y, h.bounds.hi.z,
      h.background.r, h.background.g, h.background.b, h.tolerance, h.max_references, h.near,
      h.depth_bits, magnification_text(h.magnification).c_str());
  std::printf("%6s %4s %9s %8s %10s %6s  %s\n", "frame", "type", "bytes", "bpp", "offset", "ref",
              "camera position");
  const double pixels = static_cast<double>(h.width) * h.height;
  int damaged = static_cast<int>(index.damage.size());
  for (const Status& s : index.damage)
    std::fprintf(stderr, "ibrac: %s: %s\n", input.c_str(), s.message().c_str());
  for (const RecordSpan& r : index.frames) {
    FrameHeader f;
    const Status s = parse_frame_record(r.bytes, r.offset, h, &f);
    if (!s.ok()) {
      std::fprintf(stderr, "ibrac: %s: %s\n", input.c_str(), s.message().c_str());
      ++damaged;
      continue;
    }
    std::string ref = f.references.empty() ? "-" : "";
    for (const ReferenceName& n : f.references)
      ref += (ref.empty() ? "" : "+") + std::to_string(n.frame_number);
    std::printf("%6u %4s %9zu %8.4f %10llu %6s  (%.4f, %.4f, %.4f)%s\n", f.frame_number,
                frame_type_name(f.type), r.bytes.size(), 8.0 * r.bytes.size() / pixels,
                static_cast<unsigned long long>(r.offset), ref.c_str(), f.camera.position.x,
                f.camera.position.y, f.camera.position.z, frame_notes(f).c_str());
  }
  *exit_code = damaged ? kExitFailure : kExitOk;
  return Status::Ok();
}

const bool registered = register_command(
    {40, [](CLI::App& app) -> std::function<int()> {
       auto input = std::make_shared<std::string>();
       CLI::App* sub = app.add_subcommand(
           "info", "Print a .ibrac or video stream's header and one line per frame.");
       sub->add_option("input", *input, "The .ibrac stream.")->required();
       return [input] {
         int code = kExitOk;
         const Status s = run_info(*input, &code);
         return s.ok() ? code : report(s, kExitFailure);
       };
     }});

}  // namespace
}  // namespace ibrac::cli
