// Fixed-window columnar buffer for the plots (uPlot's streaming pattern): frames' `samples`
// are appended column by column; `view()` returns zero-copy subarrays of the last `window`
// seconds, ready for `setData`. Storage is 2x capacity so appends are O(1) amortised: when
// the end is reached, the newest half is moved to the front with one copyWithin per column.

export class SeriesBuffer {
  /** `columns`: names to keep (besides `t`); `capacity`: samples per window at most. */
  /** `scale`: optional {column: factor} applied on append (radians to degrees for display). */
  constructor(columns, capacity, scale = {}) {
    this.columns = ['t', ...columns.filter((c) => c !== 't')];
    this.scale = scale;
    this.resize(capacity);
  }

  resize(capacity) {
    this.capacity = Math.max(16, Math.ceil(capacity));
    this.data = {};
    for (const c of this.columns) this.data[c] = new Float64Array(this.capacity * 2).fill(NaN);
    this.start = 0;
    this.end = 0;
  }

  clear() { this.start = 0; this.end = 0; }

  get length() { return this.end - this.start; }

  lastT() { return this.end > this.start ? this.data.t[this.end - 1] : -Infinity; }

  /**
   * Appends one vehicle's columnar samples `{t: [...], x: [...], ...}`. Samples not later than
   * the last one are dropped (a reconnect may resend them); a jump back in time (reset,
   * scenario load) clears the buffer first.
   */
  append(cols) {
    const t = cols.t;
    if (!t || !t.length) return;
    if (t[t.length - 1] < this.lastT() - 1e-9 && t[0] < this.lastT() - 0.5) this.clear();
    let i0 = 0;
    const last = this.lastT();
    while (i0 < t.length && t[i0] <= last) i0++;
    const n = t.length - i0;
    if (n <= 0) return;
    if (this.end + n > this.capacity * 2) this.compact(n);
    for (const c of this.columns) {
      const src = cols[c];
      const dst = this.data[c];
      if (!src) { dst.fill(NaN, this.end, this.end + n); continue; }
      const f = this.scale[c] || 1;
      for (let k = 0; k < n; k++) {
        const v = src[i0 + k];
        dst[this.end + k] = v === null || v === undefined ? NaN : v * f;
      }
    }
    this.end += n;
    if (this.end - this.start > this.capacity) this.start = this.end - this.capacity;
  }

  compact(incoming) {
    const keep = Math.min(this.length, Math.max(0, this.capacity - incoming));
    const from = this.end - keep;
    for (const c of this.columns) this.data[c].copyWithin(0, from, this.end);
    this.start = 0;
    this.end = keep;
  }

  /** Index range of samples with t >= tMin. */
  firstIndexFrom(tMin) {
    const t = this.data.t;
    let lo = this.start, hi = this.end;
    while (lo < hi) {
      const mid = (lo + hi) >> 1;
      if (t[mid] < tMin) lo = mid + 1; else hi = mid;
    }
    return lo;
  }

  /** Zero-copy column of the last `n` samples from index `i0`. */
  column(name, i0, i1 = this.end) {
    const col = this.data[name];
    return col ? col.subarray(i0, i1) : null;
  }
}
