// The live view's memory: the last 30 s of every channel (and up to STEP_S more: the plots' time
// axis steps by that, see live-plots.js), and a view of it decimated (per bucket the minimum and
// the maximum, in their order, as the server's decimate.py) to at most 2 000 points per trace —
// plotly's SVG traces slow down past that.

export const WINDOW_S = 30;
export const STEP_S = 1;
export const MAX_POINTS = 2000;

/** First index of sorted `t` with t[k] >= value. */
function lowerBound(t, value) {
  let low = 0;
  let high = t.length;
  while (low < high) {
    const mid = (low + high) >> 1;
    if (t[mid] < value) low = mid + 1;
    else high = mid;
  }
  return low;
}

function bucketExtremes(values, begin, end) {
  let low = -1;
  let high = -1;
  for (let k = begin; k < end; k += 1) {
    const v = values[k];
    if (v === null || v === undefined) continue;
    if (low < 0 || v < values[low]) low = k;
    if (high < 0 || v > values[high]) high = k;
  }
  if (low < 0) return [null, null];
  return low <= high ? [values[low], values[high]] : [values[high], values[low]];
}

/** Time `t` and `series` ({name: values}) reduced to at most `points` rows (points even); new
 * arrays always (plotly redraws a trace only when its arrays are new). */
function minmax(t, series, points) {
  if (t.length <= points) {
    return {
      t: t.slice(),
      series: Object.fromEntries(Object.entries(series).map(([n, v]) => [n, v.slice()])),
    };
  }
  const buckets = points / 2;
  const outT = new Array(points);
  const out = Object.fromEntries(Object.keys(series).map((n) => [n, new Array(points)]));
  for (let b = 0; b < buckets; b += 1) {
    const begin = Math.floor((b * t.length) / buckets);
    const end = Math.floor(((b + 1) * t.length) / buckets);
    outT[2 * b] = t[begin];
    outT[2 * b + 1] = t[end - 1];
    for (const [name, values] of Object.entries(series)) {
      const [first, second] = bucketExtremes(values, begin, end);
      out[name][2 * b] = first;
      out[name][2 * b + 1] = second;
    }
  }
  return { t: outT, series: out };
}

/** Channels over time, the last WINDOW_S + STEP_S seconds of them. */
export class ChannelWindow {
  constructor(names) {
    this.names = names;
    this.clear();
  }

  clear() {
    this.t = [];
    this.values = Object.fromEntries(this.names.map((n) => [n, []]));
  }

  /** Append rows: times `t` and {name: values} (a missing channel gives nulls). */
  push(t, columns) {
    for (const name of this.names) {
      const column = columns[name];
      const target = this.values[name];
      for (let k = 0; k < t.length; k += 1) target.push(column ? (column[k] ?? null) : null);
    }
    for (const time of t) this.t.push(time);
    const cut = lowerBound(this.t, this.newest() - WINDOW_S - STEP_S);
    if (cut > 0) {
      this.t.splice(0, cut);
      for (const name of this.names) this.values[name].splice(0, cut);
    }
  }

  newest() {
    return this.t.length ? this.t[this.t.length - 1] : 0;
  }

  /** The window decimated for drawing. */
  view(points = MAX_POINTS) {
    return minmax(this.t, this.values, points);
  }
}
