// PSNR as the paper measures it: 10 * log10(255^2 / MSE), the MSE taken over the R, G and B
// values of every pixel together (docs/paper-notes.md). Every quality figure of ibrac uses this one
// function, so all codecs are judged by the same code.
#pragma once

#include "base/image.h"

namespace ibrac {

// +infinity when the images are identical. The images must have the same size (checked).
double psnr_rgb(const ColorImage& a, const ColorImage& b);

// The mean squared error behind it, over R, G and B.
double mse_rgb(const ColorImage& a, const ColorImage& b);

}  // namespace ibrac
