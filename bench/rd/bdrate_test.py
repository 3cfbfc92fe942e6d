"""Checks bdrate.py on synthetic curves whose BD-rate is known in closed form (CTest bdrate)."""

import math
import os
import sys
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bdrate  # noqa: E402


def curve(psnrs, log_rate):
    return [math.exp(log_rate(p)) for p in psnrs], list(psnrs)


class BdRateTest(unittest.TestCase):
    def test_same_curve_is_zero(self):
        r, p = curve([30, 33, 36, 39, 42], lambda p: 0.2 * p - 9)
        self.assertAlmostEqual(bdrate.bd_rate(r, p, r, p), 0.0, places=9)

    def test_constant_rate_factor(self):
        # B spends 1.5x A's bits at every PSNR: +50%, whatever the shape (a cubic in log-rate).
        psnrs = [31, 34, 37, 40]
        ra, pa = curve(psnrs, lambda p: 1e-3 * (p - 35) ** 3 + 0.15 * p - 8)
        rb = [1.5 * x for x in ra]
        self.assertAlmostEqual(bdrate.bd_rate(ra, pa, rb, pa), 50.0, places=6)
        self.assertAlmostEqual(bdrate.bd_rate(rb, pa, ra, pa), (1 / 1.5 - 1) * 100, places=6)

    def test_shift_in_psnr(self):
        # log R = a + b P; B is A shifted 2 dB down in PSNR on other sample points: at equal
        # PSNR B needs exp(2 b) times the bits. Only the overlap [33, 40] counts.
        b = 0.23
        ra, pa = curve([31, 34, 37, 40, 43], lambda p: -7 + b * p)
        rb, pb = curve([33, 35.5, 38, 40], lambda p: -7 + b * (p + 2))
        self.assertAlmostEqual(bdrate.bd_rate(ra, pa, rb, pb), (math.exp(2 * b) - 1) * 100,
                               places=6)

    def test_overlap_and_lossless_points(self):
        ra, pa = curve([30, 32, 34, 36], lambda p: 0.1 * p)
        rb, pb = curve([37, 39, 41, 43], lambda p: 0.1 * p)
        self.assertIsNone(bdrate.bd_rate(ra, pa, rb, pb))
        self.assertEqual(bdrate.overlap(pa, [35, 50]), (35, 36))
        # An infinite-PSNR (lossless) point is dropped, not fitted.
        self.assertAlmostEqual(bdrate.bd_rate(ra + [1e9], pa + [math.inf], ra, pa), 0.0, places=9)

    def test_interpolation(self):
        self.assertAlmostEqual(bdrate.rate_at([1, 4], [30, 40], 35), 2.0)
        self.assertIsNone(bdrate.rate_at([1, 4], [30, 40], 41))
        self.assertAlmostEqual(bdrate.value_at([10, 20], [30, 40], 32.5), 12.5)


if __name__ == "__main__":
    unittest.main()
