"""The Bjontegaard delta rate (VCEG-M33, 2001): how many percent more bits curve B needs than
curve A at equal quality, averaged over the PSNR range both curves cover.

Each curve is fitted with a cubic polynomial of log-rate against PSNR (least squares; with
fewer than four points, the highest degree the points allow), both fits are integrated over
the overlapping PSNR interval, and the mean difference of log-rates is turned back into a
ratio. Plain Python, no numpy: the fit is a 4x4 linear system.
"""

import math


def _solve(a, b):
    """Solves the square system a x = b by Gaussian elimination with partial pivoting."""
    n = len(b)
    m = [row[:] + [b[i]] for i, row in enumerate(a)]
    for col in range(n):
        pivot = max(range(col, n), key=lambda r: abs(m[r][col]))
        if abs(m[pivot][col]) < 1e-300:
            raise ValueError("bdrate: the fit is singular (repeated PSNR values?)")
        m[col], m[pivot] = m[pivot], m[col]
        for r in range(col + 1, n):
            f = m[r][col] / m[col][col]
            for c in range(col, n + 1):
                m[r][c] -= f * m[col][c]
    x = [0.0] * n
    for r in range(n - 1, -1, -1):
        x[r] = (m[r][n] - sum(m[r][c] * x[c] for c in range(r + 1, n))) / m[r][r]
    return x


def polyfit(xs, ys, degree):
    """Least-squares polynomial; coefficients lowest power first. x is centred for stability."""
    if len(xs) != len(ys) or len(xs) <= degree:
        raise ValueError("bdrate: %d points cannot fit degree %d" % (len(xs), degree))
    centre = sum(xs) / len(xs)
    u = [x - centre for x in xs]
    a = [[sum(ui ** (i + j) for ui in u) for j in range(degree + 1)] for i in range(degree + 1)]
    b = [sum(yi * ui ** i for ui, yi in zip(u, ys)) for i in range(degree + 1)]
    return centre, _solve(a, b)


def _integral(fit, lo, hi):
    centre, coeffs = fit
    def primitive(x):
        u = x - centre
        return sum(c * u ** (i + 1) / (i + 1) for i, c in enumerate(coeffs))
    return primitive(hi) - primitive(lo)


def bd_rate(rate_a, psnr_a, rate_b, psnr_b):
    """Percent more bits B needs than A at equal PSNR (negative: B needs fewer).

    Rates in any unit (the same for both curves), PSNR in dB. Returns None when the PSNR ranges
    do not overlap. Points with non-finite PSNR (lossless) or non-positive rate are dropped.
    """
    def clean(rates, psnrs):
        pts = sorted((p, r) for r, p in zip(rates, psnrs) if r > 0 and math.isfinite(p))
        if len(pts) < 2:
            raise ValueError("bdrate: a curve needs at least two points, got %d" % len(pts))
        return [p for p, _ in pts], [math.log(r) for _, r in pts]
    pa, la = clean(rate_a, psnr_a)
    pb, lb = clean(rate_b, psnr_b)
    lo, hi = max(pa[0], pb[0]), min(pa[-1], pb[-1])
    if hi <= lo:
        return None
    fa = polyfit(pa, la, min(3, len(pa) - 1))
    fb = polyfit(pb, lb, min(3, len(pb) - 1))
    mean_diff = (_integral(fb, lo, hi) - _integral(fa, lo, hi)) / (hi - lo)
    return (math.exp(mean_diff) - 1.0) * 100.0


def overlap(psnr_a, psnr_b):
    """The PSNR interval both curves cover, (lo, hi), or None."""
    a = [p for p in psnr_a if math.isfinite(p)]
    b = [p for p in psnr_b if math.isfinite(p)]
    if not a or not b:
        return None
    lo, hi = max(min(a), min(b)), min(max(a), max(b))
    return (lo, hi) if hi > lo else None


def rate_at(rates, psnrs, psnr):
    """Rate of a curve at `psnr`, interpolated linearly in log-rate between the two nearest
    points; None outside the curve's range. For single-point comparisons (e.g. "times fewer
    bits at equal PSNR"), where a cubic fit would extrapolate."""
    pts = sorted((p, r) for r, p in zip(rates, psnrs) if r > 0 and math.isfinite(p))
    for (p0, r0), (p1, r1) in zip(pts, pts[1:]):
        if p0 <= psnr <= p1:
            t = 0.0 if p1 == p0 else (psnr - p0) / (p1 - p0)
            return math.exp(math.log(r0) + t * (math.log(r1) - math.log(r0)))
    return None


def value_at(values, psnrs, psnr):
    """Any per-point quantity (e.g. server time) interpolated linearly at `psnr`; None outside."""
    pts = sorted((p, v) for v, p in zip(values, psnrs) if math.isfinite(p))
    for (p0, v0), (p1, v1) in zip(pts, pts[1:]):
        if p0 <= psnr <= p1:
            t = 0.0 if p1 == p0 else (psnr - p0) / (p1 - p0)
            return v0 + t * (v1 - v0)
    return None
