#include "truth_cache.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "imageio/png.h"

namespace ibrac::video {
namespace {

std::string frame_path(const std::string& dir, size_t i) {
  char name[32];
  std::snprintf(name, sizeof name, "/frame_%04zu.png", i);
  return dir + name;
}

// The cached frames, or an error saying why they cannot be used.
Status load(const std::string& dir, const std::string& key, Sequence* seq) {
  std::ifstream meta(dir + "/truth.txt");
  std::string stored_key, word;
  double seconds = 0;
  if (!std::getline(meta, stored_key) || !(meta >> word >> seconds) || word != "render_seconds")
    return not_found(dir + ": no truth.txt");
  if (stored_key != key) return not_found(dir + ": rendered for another key");
  ColorImage check;
  render_frame(*seq->renderer, seq->cameras.at(0), &check, nullptr);
  seq->frames.clear();
  for (size_t i = 0; i < seq->cameras.size(); ++i) {
    IBRAC_ASSIGN_OR_RETURN(ColorImage img, read_png(frame_path(dir, i)));
    if (img.width != seq->width || img.height != seq->height)
      return corrupt(frame_path(dir, i) + ": wrong size");
    seq->frames.push_back(std::move(img));
  }
  if (seq->frames[0].pixels != check.pixels)
    return not_found(dir + ": frame 0 renders differently today (the renderer changed)");
  seq->render_seconds = seconds;
  return Status::Ok();
}

}  // namespace

Status load_or_render_truth(const std::string& dir, const std::string& key,
                            const std::string& label, Sequence* seq) {
  if (!dir.empty()) {
    Status st = load(dir, key, seq);
    if (st.ok()) {
      std::fprintf(stderr, "%s: ground truth from %s (rendered in %.1f s)\n", label.c_str(),
                   dir.c_str(), seq->render_seconds);
      return st;
    }
    std::fprintf(stderr, "%s: rendering the ground truth (%s)\n", label.c_str(),
                 st.message().c_str());
  }
  seq->frames.clear();
  const auto t0 = std::chrono::steady_clock::now();
  for (const Camera& cam : seq->cameras) {
    ColorImage full;
    render_frame(*seq->renderer, cam, &full, nullptr);
    seq->frames.push_back(std::move(full));
    std::fprintf(stderr, "\r%s: ground truth %zu/%zu", label.c_str(), seq->frames.size(),
                 seq->cameras.size());
  }
  seq->render_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::fprintf(stderr, " (%.1f s)\n", seq->render_seconds);
  if (dir.empty()) return Status::Ok();
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return io_error(dir + ": " + ec.message());
  for (size_t i = 0; i < seq->frames.size(); ++i)
    IBRAC_RETURN_IF_ERROR(write_png(frame_path(dir, i), seq->frames[i]));
  std::ofstream meta(dir + "/truth.txt");
  meta << key << "\nrender_seconds " << seq->render_seconds << "\n";
  if (!meta) return io_error(dir + "/truth.txt: cannot write");
  return Status::Ok();
}

}  // namespace ibrac::video
