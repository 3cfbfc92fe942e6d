// IbracStats: the live numbers of the stats panel over a sliding time window: frames per
// second, bandwidth, and the per-frame series the bits-per-frame plot draws. Plain data, no
// DOM, so node tests check the arithmetic.
(function (root, factory) {
  if (typeof module === 'object' && module.exports) module.exports = factory();
  else root.IbracStats = factory();
})(typeof self !== 'undefined' ? self : this, function () {
  'use strict';

  class IbracStats {
    // `historyMs`: how far back the plot reaches; `rateMs`: the window of fps and bandwidth.
    constructor(historyMs = 10000, rateMs = 2000) {
      this.historyMs = historyMs;
      this.rateMs = rateMs;
      this.frames = [];  // {t, bytes, bits, type}
    }

    add(t, bytes, type) {
      this.frames.push({ t, bytes, bits: bytes * 8, type });
      const cut = t - this.historyMs;
      let drop = 0;
      while (drop < this.frames.length && this.frames[drop].t < cut) ++drop;
      if (drop) this.frames.splice(0, drop);
    }

    _recent(now) {
      const cut = now - this.rateMs;
      return this.frames.filter((f) => f.t >= cut && f.t <= now);
    }

    // Frames per second over the last rateMs (0 when idle).
    fps(now) {
      return (this._recent(now).length * 1000) / this.rateMs;
    }

    // Bytes per second over the last rateMs.
    bytesPerSecond(now) {
      let sum = 0;
      for (const f of this._recent(now)) sum += f.bytes;
      return (sum * 1000) / this.rateMs;
    }

    // The frames of the last historyMs, oldest first.
    series(now) {
      const cut = now - this.historyMs;
      return this.frames.filter((f) => f.t >= cut);
    }
  }

  // "12.3 kB", "1.20 MB": powers of 1000, as network speeds are quoted.
  IbracStats.formatBytes = function (n) {
    if (n < 1000) return n.toFixed(0) + ' B';
    if (n < 1e6) return (n / 1e3).toFixed(n < 1e4 ? 2 : 1) + ' kB';
    return (n / 1e6).toFixed(2) + ' MB';
  };

  return IbracStats;
});
