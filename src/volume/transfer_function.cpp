#include "volume/transfer_function.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <map>
#include <sstream>

#include "base/text.h"
#include "fileio/file_reader.h"

namespace ibrac {

namespace {

Status check_point(const TfPoint& p) {
  const double f[5] = {p.value, p.r, p.g, p.b, p.a};
  static const char* names[5] = {"value", "r", "g", "b", "a"};
  for (int i = 0; i < 5; ++i) {
    if (!(f[i] >= 0.0 && f[i] <= 1.0)) {
      return invalid_argument(std::string(names[i]) + " " + number_text(f[i]) +
                              " is outside [0, 1]");
    }
  }
  return Status::Ok();
}

// A band: transparent outside [lo, hi], ramping up to (r, g, b, a) over `ramp` at each side.
void add_band(std::vector<TfPoint>* pts, double lo, double hi, double ramp, double r, double g,
              double b, double a) {
  const double start = std::max(pts->empty() ? 0.0 : pts->back().value, lo - ramp);
  pts->push_back({std::max(0.0, start), r, g, b, 0});
  pts->push_back({lo, r, g, b, a});
  pts->push_back({hi, r, g, b, a});
  pts->push_back({std::min(1.0, hi + ramp), r, g, b, 0});
}

std::vector<TfPoint> preset_points(const std::string& name) {
  std::vector<TfPoint> p;
  if (name == "grayscale") {
    p = {{0.0, 0, 0, 0, 0}, {0.1, 0.1, 0.1, 0.1, 0}, {1.0, 1, 1, 1, 0.35}};
  } else if (name == "ct-bone") {
    // Normalized CT: air 0, soft tissue around 0.3 to 0.45, bone above about 0.55.
    p = {{0.0, 0, 0, 0, 0},
         {0.28, 0.75, 0.45, 0.35, 0},
         {0.35, 0.8, 0.5, 0.4, 0.004},
         {0.45, 0.85, 0.55, 0.45, 0.004},
         {0.52, 0.9, 0.85, 0.7, 0},
         {0.58, 0.95, 0.92, 0.82, 0.5},
         {1.0, 1, 1, 0.95, 0.8}};
  } else if (name == "mri-brain") {
    // 8-bit T1 MRI (values /255), tuned on brainsmall.den: air below 0.06, skin and brain
    // surfaces from 0.12, brighter tissue (fat, white matter) denser and paler; the gradient
    // ramp keeps boundaries and lets homogeneous tissue fade.
    p = {{0.0, 0, 0, 0, 0},           {0.06, 0.9, 0.7, 0.6, 0},    {0.12, 0.92, 0.72, 0.62, 0.15},
         {0.25, 0.95, 0.8, 0.7, 0.3}, {0.45, 1.0, 0.95, 0.9, 0.5}, {1.0, 1, 1, 1, 0.6}};
  } else if (name == "builtin") {
    // Iso-bands of the built-in volume (builtin_volume.cpp sets its features to these values).
    add_band(&p, 0.20, 0.30, 0.04, 0.35, 0.55, 0.95, 0.035);  // outer shell: translucent blue
    add_band(&p, 0.40, 0.50, 0.04, 0.3, 0.85, 0.4, 0.15);     // gyroid sheets: green
    add_band(&p, 0.57, 0.67, 0.03, 0.95, 0.85, 0.55, 0.5);    // tubes: gold, nearly opaque
    add_band(&p, 0.73, 0.83, 0.03, 1.0, 0.55, 0.2, 0.12);     // blob mantle: orange
    add_band(&p, 0.89, 1.00, 0.03, 0.9, 0.12, 0.15, 0.9);     // blob cores: red, opaque
  }
  return p;
}

}  // namespace

StatusOr<TransferFunction> TransferFunction::from_points(std::string name,
                                                         std::vector<TfPoint> points) {
  if (points.empty()) return invalid_argument(name + ": no control points");
  for (size_t i = 0; i < points.size(); ++i) {
    const Status s = check_point(points[i]);
    if (!s.ok()) return s.with_context(name + ": point " + std::to_string(i + 1));
    if (i > 0 && points[i].value < points[i - 1].value) {
      return invalid_argument(name + ": point " + std::to_string(i + 1) + ": value " +
                              number_text(points[i].value) + " is below the previous " +
                              number_text(points[i - 1].value) + " (values must not decrease)");
    }
  }
  TransferFunction tf;
  tf.name_ = std::move(name);
  tf.points_ = std::move(points);
  return tf;
}

Status TransferFunction::set_gradient_ramp(double lo, double hi) {
  if (!(lo >= 0 && hi > lo && hi <= 1e6)) {
    return invalid_argument("gradient ramp " + number_text(lo) + " " + number_text(hi) +
                            " must satisfy 0 <= lo < hi");
  }
  gradient_lo_ = lo;
  gradient_hi_ = hi;
  return Status::Ok();
}

StatusOr<TransferFunction> TransferFunction::parse(std::string_view text,
                                                   const std::string& source) {
  std::vector<TfPoint> points;
  bool has_ramp = false;
  double ramp[2] = {0, 0};
  int line_no = 0;
  size_t pos = 0;
  while (pos <= text.size()) {
    size_t eol = text.find('\n', pos);
    if (eol == std::string_view::npos) eol = text.size();
    std::string_view line = text.substr(pos, eol - pos);
    pos = eol + 1;
    ++line_no;
    if (const size_t hash = line.find('#'); hash != std::string_view::npos) {
      line = line.substr(0, hash);
    }
    double f[5];
    int count = 0;
    size_t i = 0;
    const std::string where = source + ":" + std::to_string(line_no);
    // "gradient lo hi": the one keyword line.
    bool gradient_line = false;
    {
      size_t b = line.find_first_not_of(" \t\r");
      if (b != std::string_view::npos && line.substr(b, 8) == "gradient") {
        gradient_line = true;
        i = b + 8;
      }
    }
    while (true) {
      while (i < line.size() &&
             (line[i] == ' ' || line[i] == '\t' || line[i] == '\r' || line[i] == ',')) {
        ++i;
      }
      if (i >= line.size()) break;
      size_t j = i;
      while (j < line.size() && line[j] != ' ' && line[j] != '\t' && line[j] != '\r' &&
             line[j] != ',') {
        ++j;
      }
      double v = 0;
      const auto res = std::from_chars(line.data() + i, line.data() + j, v);
      if (res.ec != std::errc() || res.ptr != line.data() + j) {
        return invalid_argument(where + ": \"" + std::string(line.substr(i, j - i)) +
                                "\" is not a number");
      }
      if (count < 5) f[count] = v;
      ++count;
      i = j;
    }
    if (gradient_line) {
      if (count != 2) {
        return invalid_argument(where + ": expected \"gradient lo hi\", got " +
                                std::to_string(count) + " numbers");
      }
      if (has_ramp) return invalid_argument(where + ": second gradient line");
      has_ramp = true;
      ramp[0] = f[0];
      ramp[1] = f[1];
      if (eol == text.size()) break;
      continue;
    }
    if (count == 0) continue;
    if (count != 5) {
      return invalid_argument(where + ": expected 5 numbers (value r g b a), got " +
                              std::to_string(count));
    }
    const TfPoint p{f[0], f[1], f[2], f[3], f[4]};
    const Status s = check_point(p);
    if (!s.ok()) return s.with_context(where);
    if (!points.empty() && p.value < points.back().value) {
      return invalid_argument(where + ": value " + number_text(p.value) +
                              " is below the previous " + number_text(points.back().value) +
                              " (values must not decrease)");
    }
    points.push_back(p);
    if (eol == text.size()) break;
  }
  if (points.empty()) return invalid_argument(source + ": no control points");
  IBRAC_ASSIGN_OR_RETURN(TransferFunction tf, from_points(source, std::move(points)));
  if (has_ramp) IBRAC_RETURN_IF_ERROR(tf.set_gradient_ramp(ramp[0], ramp[1]).with_context(source));
  return tf;
}

StatusOr<TransferFunction> TransferFunction::load(const std::string& path) {
  constexpr uint64_t kMaxTfFileBytes = uint64_t{1} << 20;  // a few hundred points take 10 KiB
  StatusOr<std::vector<uint8_t>> bytes = read_file(path, kMaxTfFileBytes);
  if (bytes.status().code() == StatusCode::kNotFound)
    return not_found(path +
                     ": no such transfer function file or preset (presets: " + preset_list() + ")");
  if (!bytes.ok()) return bytes.status();
  return parse(std::string_view(reinterpret_cast<const char*>(bytes->data()), bytes->size()), path);
}

const std::vector<std::string>& TransferFunction::preset_names() {
  static const std::vector<std::string> names = {"grayscale", "ct-bone", "mri-brain", "builtin"};
  return names;
}

std::string TransferFunction::preset_description(const std::string& name) {
  if (name == "auto") return "derived from the data's histogram (the default)";
  if (name == "grayscale") return "gray ramp, transparent below 0.1: a quick look at anything";
  if (name == "ct-bone") return "normalized CT: a faint reddish veil of soft tissue, ivory bone";
  if (name == "mri-brain") return "8-bit T1 MRI: warm skin and brain with boundary emphasis";
  if (name == "builtin") return "the built-in volume's five colored iso-bands";
  return "";
}

std::string TransferFunction::preset_list() {
  std::string names = "auto";
  for (const std::string& n : preset_names()) names += ", " + n;
  return names;
}

StatusOr<TransferFunction> TransferFunction::preset(const std::string& name) {
  std::vector<TfPoint> p = preset_points(name);
  if (p.empty())
    return not_found("unknown transfer function preset \"" + name +
                     "\" (presets: " + preset_list() + ")");
  IBRAC_ASSIGN_OR_RETURN(TransferFunction tf, from_points(name, std::move(p)));
  if (name == "mri-brain") IBRAC_RETURN_IF_ERROR(tf.set_gradient_ramp(0.01, 0.08));
  return tf;
}

TfPoint TransferFunction::evaluate(double v) const {
  if (points_.empty()) return {};
  v = std::clamp(v, 0.0, 1.0);
  // First point with value > v; the segment before it holds v (steps are right-continuous).
  const auto it = std::upper_bound(points_.begin(), points_.end(), v,
                                   [](double x, const TfPoint& p) { return x < p.value; });
  if (it == points_.begin()) return {v, it->r, it->g, it->b, it->a};
  if (it == points_.end()) {
    const TfPoint& q = points_.back();
    return {v, q.r, q.g, q.b, q.a};
  }
  const TfPoint& p0 = *(it - 1);
  const TfPoint& p1 = *it;
  const double f = (v - p0.value) / (p1.value - p0.value);  // p1.value > v >= p0.value
  const auto mix = [f](double a, double b) { return a + (b - a) * f; };
  return {v, mix(p0.r, p1.r), mix(p0.g, p1.g), mix(p0.b, p1.b), mix(p0.a, p1.a)};
}

std::string TransferFunction::to_text() const {
  std::ostringstream s;
  s << "# ibrac transfer function \"" << name_ << "\": value r g b a\n";
  // The shortest text that reads back to the same double, so parse(to_text()) is exact.
  const auto num = [](double v) {
    char buf[32];
    const auto end = std::to_chars(buf, buf + sizeof buf, v).ptr;
    return std::string(buf, end);
  };
  for (const TfPoint& p : points_) {
    s << num(p.value) << ' ' << num(p.r) << ' ' << num(p.g) << ' ' << num(p.b) << ' ' << num(p.a)
      << '\n';
  }
  if (has_gradient_ramp())
    s << "gradient " << num(gradient_lo_) << ' ' << num(gradient_hi_) << '\n';
  return s.str();
}

std::vector<double> value_histogram(const VolumeGrid& grid) {
  constexpr int kBins = kHistogramBins;
  using Hist = std::array<double, kBins>;
  const std::vector<float>& v = grid.values;
  const Hist hist = tbb::parallel_reduce(
      tbb::blocked_range<size_t>(0, v.size(), 1 << 16), Hist{},
      [&](const tbb::blocked_range<size_t>& r, Hist h) {
        for (size_t i = r.begin(); i != r.end(); ++i) {
          h[std::clamp(static_cast<int>(v[i] * (kBins - 1) + 0.5f), 0, kBins - 1)] += 1;
        }
        return h;
      },
      [](Hist a, const Hist& b) {
        for (int i = 0; i < kBins; ++i) a[i] += b[i];
        return a;
      });
  return std::vector<double>(hist.begin(), hist.end());
}

TransferFunction TransferFunction::automatic(const VolumeGrid& grid) {
  constexpr int kBins = kHistogramBins;
  const std::vector<double> hist = value_histogram(grid);
  // Otsu's threshold: the split that maximizes the between-class variance (air vs. object).
  double total = 0, sum = 0;
  for (int i = 0; i < kBins; ++i) {
    total += hist[i];
    sum += i * hist[i];
  }
  // Across an empty gap between two modes the variance is flat; take the gap's middle.
  std::array<double, kBins> between{};
  double best = -1, w0 = 0, s0 = 0;
  for (int t = 0; t < kBins - 1; ++t) {
    w0 += hist[t];
    s0 += t * hist[t];
    const double w1 = total - w0;
    between[t] = -1;
    if (w0 <= 0 || w1 <= 0) continue;
    const double m0 = s0 / w0, m1 = (sum - s0) / w1;
    between[t] = w0 * w1 * (m0 - m1) * (m0 - m1);
    best = std::max(best, between[t]);
  }
  int first = -1, last = -1;
  for (int t = 0; t < kBins - 1; ++t) {
    if (best >= 0 && between[t] >= best * (1 - 1e-9)) {
      if (first < 0) first = t;
      last = t;
    }
  }
  const int otsu = first < 0 ? 1 : (first + last) / 2 + 1;
  // Percentiles of the object (above the threshold) place the bands.
  double above = 0;
  for (int i = otsu; i < kBins; ++i) above += hist[i];
  const auto percentile = [&](double q) {
    double acc = 0;
    for (int i = otsu; i < kBins; ++i) {
      acc += hist[i];
      if (acc >= q * above) return static_cast<double>(i) / (kBins - 1);
    }
    return 1.0;
  };
  const double t1 = static_cast<double>(otsu) / (kBins - 1);
  const double t0 = 0.45 * t1;
  const double p60 = std::max(percentile(0.6), t1 + 0.02);
  const double p97 = std::max(percentile(0.97), p60 + 0.02);
  // The shape of mri-brain, placed by the data: transparent air below 0.45 x the threshold,
  // surfaces from the threshold on, denser and paler towards the brightest 3 percent.
  std::vector<TfPoint> pts = {{0.0, 0, 0, 0, 0},
                              {t0, 0.9, 0.7, 0.6, 0},
                              {t1, 0.92, 0.72, 0.62, 0.15},
                              {std::min(p60, 1.0), 0.95, 0.8, 0.7, 0.3},
                              {std::min(p97, 1.0), 1.0, 0.95, 0.9, 0.5},
                              {1.0, 1.0, 1.0, 1.0, 0.6}};
  StatusOr<TransferFunction> tf = from_points("auto", std::move(pts));
  if (!tf.ok()) {  // only for data whose threshold sits at the very top: fall back
    tf = preset("grayscale");
  }
  TransferFunction out = std::move(tf).value();
  out.name_ = "auto";
  (void)out.set_gradient_ramp(0.01, 0.08);
  return out;
}

StatusOr<TransferFunction> resolve_transfer_function(const std::string& spec,
                                                     const VolumeGrid& grid,
                                                     const std::string& auto_hint) {
  if (spec == "auto" || spec.empty()) {
    if (!auto_hint.empty()) return TransferFunction::preset(auto_hint);
    return TransferFunction::automatic(grid);
  }
  const auto& names = TransferFunction::preset_names();
  if (std::find(names.begin(), names.end(), spec) != names.end()) {
    return TransferFunction::preset(spec);
  }
  return TransferFunction::load(spec);
}

}  // namespace ibrac
