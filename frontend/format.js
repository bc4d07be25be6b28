// Numbers, fractions and times as an engineer reads them; a dash for what is not known.

const DASH = "—";

export function num(value, digits = 1) {
  if (value === null || value === undefined || !Number.isFinite(Number(value))) return DASH;
  return Number(value).toFixed(digits);
}

/** A fraction (0.0123) as a percentage ("1.23 %"). */
export function pct(fraction, digits = 2) {
  if (fraction === null || fraction === undefined) return DASH;
  return `${(fraction * 100).toFixed(digits)} %`;
}

export function dateTime(iso) {
  if (!iso) return DASH;
  const date = new Date(iso);
  return Number.isNaN(date.getTime()) ? String(iso) : date.toLocaleString();
}

export function seconds(value) {
  if (value === null || value === undefined) return DASH;
  if (value < 60) return `${value.toFixed(value < 10 ? 1 : 0)} s`;
  return `${Math.floor(value / 60)} min ${Math.round(value % 60)} s`;
}

/** "1 stop", "3 stops". */
export function count(n, noun) {
  return `${n} ${noun}${n === 1 ? "" : "s"}`;
}

/** Any value as short text: objects as JSON. */
export function text(value) {
  if (value === null || value === undefined) return DASH;
  if (typeof value === "number")
    return Number.isInteger(value) ? String(value) : String(+value.toPrecision(6));
  if (typeof value === "object") return JSON.stringify(value);
  return String(value);
}

/** A run's clock as the operator reads it: "lockstep, paced to real time, seed 0". */
export function clockOf(settings) {
  const clock = settings.clock || "realtime";
  if (clock !== "lockstep") return "realtime (the bench's own clock)";
  const pace = settings.pace === "max" ? "as fast as the link allows" : "paced to real time";
  return `lockstep, ${pace}, seed ${settings.seed ?? 0}`;
}
