// Bench status, polled once a second while logged in; views subscribe to it.

import { api } from "./api.js";
import { problem } from "./banner.js";

const POLL_MS = 1000;
/** A heartbeat older than this means the link is stale (the monitor probes once a second). */
const STALE_S = 3;

let benches = null;
let timer = null;
const listeners = new Set();

export function latest() {
  return benches;
}

/** Call fn(benches) on every poll (and now, if known); returns the unsubscribe function. */
export function subscribe(fn) {
  listeners.add(fn);
  if (benches) fn(benches);
  return () => listeners.delete(fn);
}

/** Why a bench's link is lost, or "" when it is fine. */
export function linkProblem(bench) {
  const status = bench.status;
  if (!status.connected) return `no link to the bench${status.detail ? `: ${status.detail}` : ""}`;
  const age = status.heartbeat_age_s;
  if (age === null || age === undefined || age > STALE_S) {
    return `no heartbeat from the bench for ${age === null || age === undefined ? "ever" : `${age.toFixed(1)} s`}`;
  }
  return "";
}

async function poll() {
  try {
    benches = await api("/benches");
    problem("service", null);
    for (const bench of benches) {
      const why = linkProblem(bench);
      problem(`bench-${bench.id}`, why && `Bench link lost — ${bench.name}: ${why}.`);
    }
    for (const fn of listeners) fn(benches);
  } catch (error) {
    if (error.status === 401) return;
    problem("service", `Bench status unavailable — ${error.message}`);
  } finally {
    if (timer !== null) timer = setTimeout(poll, POLL_MS);
  }
}

export function startPolling() {
  if (timer === null) {
    timer = 0;
    poll();
  }
}

/** Poll now (after a change the page made), then go on once a second. */
export function pollNow() {
  if (timer === null) return;
  clearTimeout(timer);
  timer = 0;
  poll();
}

export function stopPolling() {
  clearTimeout(timer);
  timer = null;
  benches = null;
}
