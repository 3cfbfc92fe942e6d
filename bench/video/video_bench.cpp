// ibrac_video_bench: IBRAC against today's video codecs on one scene and camera path (the
// paper's Fig. 6 compared per-frame compression with MPEG-2; here MPEG-2, H.264, H.265 and AV1
// through ffmpeg). The source frames are R_M's full renders; every codec's decoded frames are
// judged against them by the same code (psnr_rgb), and its size is its whole stream.
//
// Writes one summary row per codec setting (--csv), optionally one row per frame
// (--frames-csv), and prints a table. Times are wall-clock on this machine and only indicative:
// R_M and IBRAC use every core (TBB), ffmpeg gets --threads.
#include <signal.h>
#include <unistd.h>

#include <CLI/CLI.hpp>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "bench/bench_scene.h"
#include "imageio/png.h"
#include "imageio/psnr.h"
#include "scene/camera_path.h"
#include "scene/scene.h"
#include "truth_cache.h"
#include "video_codec.h"
#ifdef IBRAC_BENCH_VIDEO_COLOUR
#include "video/i420.h"
#endif

namespace {

using namespace ibrac;
using namespace ibrac::video;
using Clock = std::chrono::steady_clock;

constexpr double kInf = std::numeric_limits<double>::infinity();

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// One codec setting's figures, computed from its report and the judge's per-frame MSE.
struct Summary {
  std::string codec, setting;
  CodingReport rep;
  std::vector<double> mse, psnr;
  double bpp = 0, mean_psnr = kInf, min_psnr = kInf, sequence_psnr = kInf;
  int lossless = 0, intra = -1;  // intra: -1 when frame types are unknown
  double intra_bpp = NAN, inter_bpp = NAN, inter_psnr = NAN;
};

// Mean of the finite values (lossless frames have infinite PSNR); +inf when there are none.
double finite_mean(const std::vector<double>& v) {
  double s = 0;
  int n = 0;
  for (double x : v)
    if (std::isfinite(x)) s += x, ++n;
  return n ? s / n : kInf;
}

void summarize(Summary* s, double pixels) {
  const size_t n = s->psnr.size();
  s->bpp = 8.0 * static_cast<double>(s->rep.total_bytes) / (pixels * static_cast<double>(n));
  s->mean_psnr = finite_mean(s->psnr);
  double mse_sum = 0;
  for (size_t i = 0; i < n; ++i) {
    s->min_psnr = std::min(s->min_psnr, s->psnr[i]);
    if (!std::isfinite(s->psnr[i])) ++s->lossless;
    mse_sum += s->mse[i];
  }
  s->sequence_psnr = mse_sum > 0 ? 10.0 * std::log10(255.0 * 255.0 / (mse_sum / n)) : kInf;
  if (s->rep.frame_types.size() != n || s->rep.frame_bytes.size() != n) return;
  size_t intra_bytes = 0, inter_bytes = 0;
  std::vector<double> inter_psnr;
  s->intra = 0;
  for (size_t i = 0; i < n; ++i) {
    if (s->rep.frame_types[i] == 'I') {
      ++s->intra;
      intra_bytes += s->rep.frame_bytes[i];
    } else {
      inter_bytes += s->rep.frame_bytes[i];
      inter_psnr.push_back(s->psnr[i]);
    }
  }
  if (s->intra > 0) s->intra_bpp = 8.0 * intra_bytes / (pixels * s->intra);
  if (!inter_psnr.empty()) {
    s->inter_bpp = 8.0 * inter_bytes / (pixels * inter_psnr.size());
    s->inter_psnr = finite_mean(inter_psnr);
  }
}

std::string num(double v, int digits) {
  if (std::isnan(v)) return "";
  if (std::isinf(v)) return "inf";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

constexpr const char* kSummaryHeader =
    "codec,setting,bits_per_pixel_per_frame,mean_psnr_db,min_psnr_db,encode_seconds,frames,"
    "lossless_frames,sequence_psnr_db,intra_frames,intra_bpp,inter_bpp,inter_mean_psnr_db,"
    "total_bytes,server_seconds,decode_seconds,rendered_fraction,server_ms_per_frame,"
    "decode_ms_per_frame,framing_bytes,depth_bytes";

// The rows of an earlier run's CSV (same columns), for --merge; empty when there is none.
std::vector<std::string> read_summary_rows(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::vector<std::string> rows;
  if (!std::getline(in, line) || line != kSummaryHeader) return rows;
  while (std::getline(in, line))
    if (!line.empty()) rows.push_back(line);
  return rows;
}

// "codec,setting" of a CSV row: the key --merge replaces rows by.
std::string row_key(const std::string& row) {
  const size_t a = row.find(',');
  const size_t b = a == std::string::npos ? a : row.find(',', a + 1);
  return row.substr(0, b);
}

// `earlier`: rows of a previous run kept unless this run measured the same codec and setting.
void write_summary_csv(const std::string& path, const std::vector<Summary>& rows,
                       const std::vector<std::string>& earlier = {}) {
  std::ofstream o(path);
  o << kSummaryHeader << '\n';
  for (const std::string& old : earlier) {
    const std::string key = row_key(old);
    if (std::none_of(rows.begin(), rows.end(),
                     [&](const Summary& s) { return s.codec + "," + s.setting == key; }))
      o << old << '\n';
  }
  for (const Summary& s : rows) {
    const double n = std::max<size_t>(1, s.psnr.size());
    o << s.codec << ',' << s.setting << ',' << num(s.bpp, 5) << ',' << num(s.mean_psnr, 3) << ','
      << num(s.min_psnr, 3) << ',' << num(s.rep.encode_seconds, 3) << ',' << s.psnr.size() << ','
      << s.lossless << ',' << num(s.sequence_psnr, 3) << ','
      << (s.intra >= 0 ? std::to_string(s.intra) : std::string()) << ',' << num(s.intra_bpp, 5)
      << ',' << num(s.inter_bpp, 5) << ',' << num(s.inter_psnr, 3) << ',' << s.rep.total_bytes
      << ',' << num(s.rep.server_seconds, 3) << ',' << num(s.rep.decode_seconds, 3) << ','
      << num(s.rep.rendered_fraction, 4) << ',' << num(1000 * s.rep.server_seconds / n, 2) << ','
      << num(1000 * s.rep.decode_seconds / n, 3) << ',' << s.rep.framing_bytes << ','
      << s.rep.depth_bytes << '\n';
  }
}

void write_frames_csv(const std::string& path, const std::vector<Summary>& rows, double pixels) {
  std::ofstream o(path);
  o << "codec,setting,frame,type,bytes,bpp,psnr_db\n";
  for (const Summary& s : rows) {
    const bool known = s.rep.frame_bytes.size() == s.psnr.size();
    for (size_t i = 0; i < s.psnr.size(); ++i) {
      o << s.codec << ',' << s.setting << ',' << i << ',';
      if (known) {
        o << s.rep.frame_types[i] << ',' << s.rep.frame_bytes[i] << ','
          << num(8.0 * s.rep.frame_bytes[i] / pixels, 5);
      } else {
        o << ",,";
      }
      o << ',' << num(s.psnr[i], 3) << '\n';
    }
  }
}

void print_table(const std::vector<Summary>& rows) {
  std::printf("%-10s %-20s %8s %7s %7s %4s %8s %8s %7s %8s %8s %7s\n", "codec", "setting", "bpp",
              "PSNR", "min", "I", "I bpp", "P/B bpp", "P/B dB", "encode s", "server s", "dec s");
  for (const Summary& s : rows) {
    std::printf("%-10s %-20s %8s %7s %7s %4s %8s %8s %7s %8s %8s %7s\n", s.codec.c_str(),
                s.setting.c_str(), num(s.bpp, 4).c_str(), num(s.mean_psnr, 2).c_str(),
                num(s.min_psnr, 2).c_str(), s.intra >= 0 ? std::to_string(s.intra).c_str() : "",
                num(s.intra_bpp, 3).c_str(), num(s.inter_bpp, 4).c_str(),
                num(s.inter_psnr, 2).c_str(), num(s.rep.encode_seconds, 2).c_str(),
                num(s.rep.server_seconds, 2).c_str(), num(s.rep.decode_seconds, 2).c_str());
  }
}

bool wanted(const std::string& filter, const std::string& name) {
  if (filter.empty()) return true;
  std::stringstream ss(filter);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty() && name.find(item) != std::string::npos) return true;
  return false;
}

std::vector<std::string> split(const std::string& list);

// rd: --codecs names whole curves ("av1 full" is not "svt-av1 full").
bool exact_match(const std::string& list, const std::string& name) {
  for (const std::string& item : split(list))
    if (item == name) return true;
  return false;
}

std::vector<std::string> split(const std::string& list) {
  std::vector<std::string> out;
  std::stringstream ss(list);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

std::vector<int> split_ints(const std::string& list) {
  std::vector<int> out;
  for (const std::string& s : split(list)) out.push_back(std::stoi(s));
  return out;
}

// The rate-distortion set (bench/rd/run.sh): curves of points, a curve's name in the codec
// column and its point in the setting column.
struct RdOptions {
  IbracProgram program;
  FfmpegOptions ffmpeg;
  std::vector<int> crf63, crf51, qscale;  // AV1 and VP9; H.264 and H.265; MPEG-2
  std::vector<std::string> transports, angles, stream_angles, tolerances;
};

std::vector<std::unique_ptr<VideoCodec>> make_rd_codecs(const RdOptions& o) {
  std::vector<std::unique_ptr<VideoCodec>> out;
  auto crfs_of = [&](const std::string& codec) { return codec == "h264" ? o.crf51 : o.crf63; };
  // A video transport on IBRAC's frames: one curve per transport and reference policy.
  // A policy is "A" (--max-angle A, references behind the frames they serve, as `serve`
  // places them), "cA" (--reference-placement centered: every frame within A degrees of its
  // reference on either side), either with "/S" (and --preview-spacing S).
  auto transport = [&](const std::string& t, const std::string& policy) {
    const size_t slash = policy.find('/');
    const bool centered = !policy.empty() && policy[0] == 'c';
    const std::string a = policy.substr(centered ? 1 : 0, slash - (centered ? 1 : 0));
    std::string curve = "ibrac-" + t + (centered ? " c" : " a") + a;
    std::vector<std::string> args = {"--transport",           t,
                                     "--max-angle",           a,
                                     "--reference-placement", centered ? "centered" : "behind"};
    if (slash != std::string::npos) {
      curve += " s" + policy.substr(slash + 1);
      args.insert(args.end(), {"--preview-spacing", policy.substr(slash + 1)});
    }
    for (int crf : crfs_of(t)) {
      std::vector<std::string> point = args;
      point.insert(point.end(), {"--crf", std::to_string(crf)});
      out.push_back(make_ibrac_program_codec(o.program, curve, "crf" + std::to_string(crf), point));
    }
  };
  // An encoder on the full renders, with the settings of the transport of the same name.
  auto full = [&](const std::string& curve) {
    const struct {
      const char* curve;
      LowDelayEncoder encoder;
      const std::vector<int>* values;
    } encoders[] = {
        {"av1 full", LowDelayEncoder::kLibaom, &o.crf63},
        {"vp9 full", LowDelayEncoder::kLibvpx, &o.crf63},
        {"h264 full", LowDelayEncoder::kX264, &o.crf51},
        {"svt-av1 full", LowDelayEncoder::kSvtAv1, &o.crf63},
        {"x265 full", LowDelayEncoder::kX265, &o.crf51},
        {"mpeg2 full", LowDelayEncoder::kMpeg2, &o.qscale},
    };
    for (const auto& e : encoders)
      if (curve == e.curve)
        for (int q : *e.values)
          out.push_back(make_lowdelay_ffmpeg_codec(o.ffmpeg, e.encoder, e.curve, q));
  };
  // In the order of what the targets need, so that a run cut short keeps the figures that
  // matter most (the CSV is written after every point): the first transport at the first
  // policy, its encoder and SVT-AV1 on the full renders, today's stream, then the rest.
  const std::string first = o.transports.empty() ? "av1" : o.transports[0];
  if (!o.transports.empty() && !o.angles.empty()) transport(first, o.angles[0]);
  full(first + " full");
  full("svt-av1 full");
  for (const std::string& a : o.stream_angles)
    for (const std::string& tol : o.tolerances)
      out.push_back(make_ibrac_program_codec(o.program, "ibrac a" + a, "tol" + tol,
                                             {"--tolerance", tol, "--max-angle", a}));
  for (size_t i = 1; i < o.angles.size() && !o.transports.empty(); ++i)
    transport(first, o.angles[i]);
  for (size_t k = 1; k < o.transports.size(); ++k) {
    for (const std::string& a : o.angles) transport(o.transports[k], a);
    full(o.transports[k] + " full");
  }
  for (const char* codec : {"av1", "vp9", "h264"})
    if (codec != first &&
        std::find(o.transports.begin(), o.transports.end(), codec) == o.transports.end())
      full(std::string(codec) + " full");
  full("x265 full");
  full("mpeg2 full");
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"IBRAC against video codecs (ffmpeg) on a camera path", "ibrac_video_bench"};
  std::string scene_spec = "builtin:mesh", label, path = "orbit", quality = "high", csv, frames_csv;
  std::string codecs, work_dir;
  int width = 512, height = 512, frames = 120, threads = 2;
  double step = 2.0;
  bool keep = false;
  int dump_frame = -1;
  std::string dump_dir;
  app.add_option("--scene", scene_spec, "Scene spec, as for ibrac")->capture_default_str();
  app.add_option("--label", label, "Name of the scene in the output (default: the spec)");
  app.add_option("--width", width)->capture_default_str();
  app.add_option("--height", height)->capture_default_str();
  app.add_option("--path", path)->capture_default_str();
  app.add_option("--frames", frames)->capture_default_str();
  app.add_option("--step", step, "Degrees per frame")->capture_default_str();
  app.add_option("--quality", quality, "Render quality: fast or high")->capture_default_str();
  app.add_option("--codecs", codecs, "Comma-separated parts of codec names to run (default: all)");
  app.add_option("--threads", threads, "ffmpeg threads")->capture_default_str();
  app.add_option("--work-dir", work_dir,
                 "Folder for coded files and ffmpeg logs (default: a temp folder)");
  app.add_flag("--keep", keep, "Keep the coded files");
  app.add_option("--csv", csv, "Write one row per codec setting to this file");
  bool merge = false;
  app.add_flag("--merge", merge,
               "Keep the rows --csv already holds, except those this run measures again");
  app.add_option("--frames-csv", frames_csv,
                 "Write one row per codec setting and frame to this file");
  app.add_option("--dump-frame", dump_frame,
                 "Write this frame of the source and of every codec as PNG");
  app.add_option("--dump-dir", dump_dir,
                 "Folder for --dump-frame's PNGs (default: the current one)");
  std::string truth_dir, set = "classic", ibrac_binary, transports, angles = "c4,6,20";
  std::string stream_angles = "6,12,20", tolerances = "0.02,0.05,0.3", crf63 = "20,28,36,44,52",
              crf51 = "16,22,28,34,40", qscale = "2,4,7,12,20";
  app.add_option("--truth-dir", truth_dir,
                 "Keep R_M's full renders in this folder and take them from there next time");
  app.add_option("--set", set,
                 "classic: IBRAC against ffmpeg's codecs at their defaults (bench/video/run.sh); "
                 "rd: the rate-distortion curves of bench/rd/run.sh")
      ->capture_default_str();
  app.add_option("--ibrac", ibrac_binary, "rd: the ibrac program (default: beside this one)");
  app.add_option("--transports", transports,
                 "rd: video transports of ibrac encode to run on IBRAC's frames (av1,vp9,h264)");
  app.add_option("--max-angles", angles,
                 "rd: reference policies of the transports: A (--max-angle A), cA (and "
                 "--reference-placement centered), either with /S (and "
                 "--preview-spacing S)")
      ->capture_default_str();
  app.add_option("--stream-angles", stream_angles,
                 "rd: reference policies (--max-angle) of today's IBRAC stream")
      ->capture_default_str();
  app.add_option("--tolerances", tolerances, "rd: tolerances of today's IBRAC stream")
      ->capture_default_str();
  app.add_option("--crf63", crf63, "rd: --crf values of AV1 and VP9 (0..63)")
      ->capture_default_str();
  app.add_option("--crf51", crf51, "rd: --crf values of H.264 and H.265 (0..51)")
      ->capture_default_str();
  app.add_option("--qscale", qscale, "rd: MPEG-2 quantizers (1..31)")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  if (set != "classic" && set != "rd") {
    std::fprintf(stderr, "ibrac_video_bench: --set must be classic or rd\n");
    return 2;
  }
  if (ibrac_binary.empty())
    ibrac_binary = (std::filesystem::path(argv[0]).parent_path() / "ibrac").string();
  if (label.empty()) label = scene_spec;
  signal(SIGPIPE, SIG_IGN);  // an encoder that dies must give an error, not kill the harness

  if (work_dir.empty())
    work_dir =
        (std::filesystem::temp_directory_path() / ("ibrac-video-" + std::to_string(getpid())))
            .string();
  std::error_code ec;
  std::filesystem::create_directories(work_dir, ec);
  if (ec) {
    std::fprintf(stderr, "ibrac_video_bench: %s: %s\n", work_dir.c_str(), ec.message().c_str());
    return 1;
  }

  PathSpec spec;
  spec.kind = path;
  spec.frames = frames;
  spec.step_degrees = step;
  auto loaded = load_bench_scene(scene_spec, quality, spec, width, height, [](RenderSettings*) {});
  if (!loaded.ok()) {
    std::fprintf(stderr, "ibrac_video_bench: %s\n", loaded.status().message().c_str());
    return 1;
  }

  Sequence seq;
  seq.renderer = loaded->renderer;
  seq.cameras = loaded->cameras;
  seq.width = width;
  seq.height = height;
  const std::string size = std::to_string(width) + "x" + std::to_string(height);
  std::ostringstream step_text;
  step_text << step;
  const std::vector<std::string> scene_args = {"--scene",   scene_spec,
                                               "--size",    size,
                                               "--path",    path,
                                               "--frames",  std::to_string(frames),
                                               "--step",    step_text.str(),
                                               "--quality", quality};
  std::string key;
  for (const std::string& a : scene_args) key += (key.empty() ? "" : " ") + a;
  Status truth = load_or_render_truth(truth_dir, key, label, &seq);
  if (!truth.ok()) {
    std::fprintf(stderr, "ibrac_video_bench: %s\n", truth.message().c_str());
    return 1;
  }
  const bool dumping = dump_frame >= 0 && dump_frame < frames;
  std::string dump_stem = label;
  for (char& c : dump_stem)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  dump_stem = (dump_dir.empty() ? std::string(".") : dump_dir) + "/" + dump_stem + "_" +
              std::to_string(dump_frame) + "_";
  if (dumping) {
    Status st = write_png(dump_stem + "source.png", seq.frames[dump_frame]);
    if (!st.ok()) std::fprintf(stderr, "ibrac_video_bench: %s\n", st.message().c_str());
  }

  std::vector<std::unique_ptr<VideoCodec>> all;
  FfmpegOptions ffmpeg{work_dir, threads, keep, {}, {}};
#ifdef IBRAC_BENCH_VIDEO_COLOUR
  // The rd set's ffmpeg codecs see the video transports' own conversion (src/video/i420.h),
  // so that a difference between two curves is the codecs', not the colour conversions'.
  ffmpeg.to_yuv420 = [](const ColorImage& rgb, std::vector<uint8_t>* planes) {
    I420Image yuv;
    rgb_to_i420(rgb, &yuv);
    planes->assign(yuv.y.begin(), yuv.y.end());
    planes->insert(planes->end(), yuv.u.begin(), yuv.u.end());
    planes->insert(planes->end(), yuv.v.begin(), yuv.v.end());
  };
  ffmpeg.from_yuv420 = [width, height](const std::vector<uint8_t>& planes, ColorImage* rgb) {
    I420Image yuv;
    yuv.width = width;
    yuv.height = height;
    const size_t luma = static_cast<size_t>(width) * height;
    const size_t chroma = static_cast<size_t>(yuv.chroma_width()) * yuv.chroma_height();
    yuv.y.assign(planes.begin(), planes.begin() + luma);
    yuv.u.assign(planes.begin() + luma, planes.begin() + luma + chroma);
    yuv.v.assign(planes.begin() + luma + chroma, planes.begin() + luma + 2 * chroma);
    i420_to_rgb(yuv, rgb);
  };
#endif
  if (set == "classic") {
    all.push_back(make_ibrac_codec());
    for (auto& c : make_ffmpeg_codecs(ffmpeg)) all.push_back(std::move(c));
  } else {
    RdOptions rd;
    rd.program = {ibrac_binary, scene_args, work_dir, keep};
    rd.ffmpeg = ffmpeg;
    rd.crf63 = split_ints(crf63);
    rd.crf51 = split_ints(crf51);
    rd.qscale = split_ints(qscale);
    rd.transports = split(transports);
    rd.angles = split(angles);
    rd.stream_angles = split(stream_angles);
    rd.tolerances = split(tolerances);
    all = make_rd_codecs(rd);
  }
  std::vector<VideoCodec*> run;
  for (auto& c : all)
    if (set == "rd" ? codecs.empty() || exact_match(codecs, c->name()) : wanted(codecs, c->name()))
      run.push_back(c.get());

  const double pixels = static_cast<double>(width) * height;
  const std::vector<std::string> earlier =
      merge && !csv.empty() ? read_summary_rows(csv) : std::vector<std::string>{};
  std::vector<Summary> rows;
  bool failed = false;
  for (size_t k = 0; k < run.size(); ++k) {
    VideoCodec* c = run[k];
    std::fprintf(stderr, "%s: [%zu/%zu] %s %s ... ", label.c_str(), k + 1, run.size(),
                 c->name().c_str(), c->setting().c_str());
    Summary s;
    s.codec = c->name();
    s.setting = c->setting();
    s.mse.assign(seq.frames.size(), 0);
    s.psnr.assign(seq.frames.size(), 0);
    // The judge: the same code for every codec.
    FrameSink judge = [&](size_t i, const ColorImage& decoded) -> Status {
      if (decoded.width != width || decoded.height != height)
        return corrupt("decoded frame has the wrong size");
      s.mse[i] = mse_rgb(decoded, seq.frames[i]);
      s.psnr[i] = psnr_rgb(decoded, seq.frames[i]);
      if (dumping && static_cast<int>(i) == dump_frame) {
        std::string name = s.codec + "_" + s.setting;
        for (char& ch : name)
          if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
        IBRAC_RETURN_IF_ERROR(write_png(dump_stem + name + ".png", decoded));
      }
      return Status::Ok();
    };
    const auto tc = Clock::now();
    auto rep = c->run(seq, judge);
    if (!rep.ok()) {
      std::fprintf(stderr, "failed: %s\n", rep.status().message().c_str());
      failed = true;
      continue;
    }
    s.rep = std::move(*rep);
    summarize(&s, pixels);
    std::fprintf(stderr, "%.4f bpp, %.2f dB (%.1f s)\n", s.bpp, s.sequence_psnr, seconds_since(tc));
    rows.push_back(std::move(s));
    // Written after every setting, so that a run cut short keeps what it measured.
    if (!csv.empty()) write_summary_csv(csv, rows, earlier);
  }
  if (!keep) std::filesystem::remove_all(work_dir, ec);

  std::printf(
      "scene %s, %dx%d, %s %d frames at %.1f deg, quality %s; ground truth rendered in %.1f s\n",
      label.c_str(), width, height, path.c_str(), frames, step, quality.c_str(),
      seq.render_seconds);
  print_table(rows);
  if (!csv.empty()) write_summary_csv(csv, rows, earlier);
  if (!frames_csv.empty()) write_frames_csv(frames_csv, rows, pixels);
  return failed ? 1 : 0;
}
