#include "imageio/psnr.h"

#include <cmath>
#include <cstdint>
#include <limits>

#include "base/check.h"

namespace ibrac {

double mse_rgb(const ColorImage& a, const ColorImage& b) {
  IBRAC_CHECK_EQ(a.width, b.width);
  IBRAC_CHECK_EQ(a.height, b.height);
  if (a.size() == 0) return 0.0;
  // Integer sum: exact, and independent of summation order.
  uint64_t sum = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    const int dr = a[i].r - b[i].r, dg = a[i].g - b[i].g, db = a[i].b - b[i].b;
    sum += static_cast<uint64_t>(dr * dr + dg * dg + db * db);
  }
  return static_cast<double>(sum) / (3.0 * static_cast<double>(a.size()));
}

double psnr_rgb(const ColorImage& a, const ColorImage& b) {
  const double mse = mse_rgb(a, b);
  if (mse == 0.0) return std::numeric_limits<double>::infinity();
  return 10.0 * std::log10(255.0 * 255.0 / mse);
}

}  // namespace ibrac
