// The live view's link and state, apart from its drawing (live.js draws): `LiveSession` keeps
// the WebSocket to /api/v1/runs/{id}/live open, reconnecting with back-off, and `reduce` turns
// each message ("window", then "frame"s, then "end") into the view's state.

export const CLOSE_UNAUTHORIZED = 4401; // the session ended (api/routers/live.py)
export const CLOSE_NOT_FOUND = 4404;
// assumption: the first retry soon (a service restart takes ≈ 1 s), then doubling to a retry
// every 30 s, so that many open consoles do not hammer a service that is down
export const RETRY_FIRST_MS = 1000;
export const RETRY_MAX_MS = 30_000;

/** The wait before reconnect attempt `attempt` (0, 1, …): 1 s doubling, at most 30 s. */
export function retryMs(attempt) {
  return Math.min(RETRY_FIRST_MS * 2 ** attempt, RETRY_MAX_MS);
}

/**
 * @typedef {object} LiveState
 * @property {string} status the run's status
 * @property {string | null} verdict
 * @property {object | null} progress {step, steps, step_kind, elapsed_s, remaining_s}
 * @property {object | null} end the "end" message, once it came
 * @property {object[]} events every event so far, oldest first, each once
 * @property {object[]} added the events the last message added
 * @property {number | null} wallS the UNIX time the newest sample was handed on
 */

/** @returns {LiveState} */
export function initialState(run) {
  return {
    status: run.status,
    verdict: null,
    progress: run.progress ?? null,
    end: null,
    events: [],
    added: [],
    wallS: null,
  };
}

const eventKey = (e) => `${e.t_s}|${e.kind}|${e.cause}`;

/**
 * One message applied: its samples into `windows.channels`, its E into `windows.errors` (a
 * window message starts both afresh), the rest into a new state.
 * @param {LiveState} state
 * @param {{channels: import("./live-buffer.js").ChannelWindow,
 *   errors: import("./live-buffer.js").ChannelWindow}} windows
 * @returns {LiveState}
 */
export function reduce(state, message, windows) {
  if (message.type === "end") {
    return { ...state, status: message.status, verdict: message.verdict ?? null, end: message };
  }
  if (message.type !== "window" && message.type !== "frame") return state;
  if (message.type === "window") {
    windows.channels.clear();
    windows.errors.clear();
  }
  const t = message.t_s || [];
  if (t.length) windows.channels.push(t, message.channels || {});
  const history = message.e_history; // the window's: E as it was at each of its frames
  if (history && history.t_s.length) {
    windows.errors.push(history.t_s, history);
  } else if (t.length) {
    const e = message.e || {};
    const now = Object.fromEntries(windows.errors.names.map((key) => [key, [e[key] ?? null]]));
    windows.errors.push([t[t.length - 1]], now);
  }
  const known = new Set(state.events.map(eventKey));
  const added = (message.events || []).filter((e) => !known.has(eventKey(e)));
  return {
    ...state,
    status: message.type === "window" ? message.status : state.status,
    progress: message.progress ?? state.progress,
    events: [...state.events, ...added],
    added,
    wallS: message.wall_s ?? state.wallS,
  };
}

/** The socket of one run's live stream, reopened after a drop until the run ends or the view
 * closes; `handlers` get each message, and why the link went (unauthorized, gone, lost). */
export class LiveSession {
  /**
   * @param {string} url
   * @param {{onMessage: (message: any) => void, onUnauthorized: () => void,
   *   onGone: (reason: string) => void, onLost: (waitMs: number) => void,
   *   alive: () => boolean}} handlers
   */
  constructor(url, { onMessage, onUnauthorized, onGone, onLost, alive }) {
    this.url = url;
    this.onMessage = onMessage;
    this.onUnauthorized = onUnauthorized;
    this.onGone = onGone;
    this.onLost = onLost;
    this.alive = alive;
    this.attempt = 0;
    this.ended = false;
    /** @type {WebSocket | null} */
    this.socket = null;
    this.connect();
  }

  connect() {
    const socket = new WebSocket(this.url);
    this.socket = socket;
    socket.onmessage = (event) => {
      const message = JSON.parse(event.data);
      if (message.type === "window") this.attempt = 0; // a link that works again
      if (message.type === "end") this.ended = true;
      this.onMessage(message);
    };
    socket.onclose = (event) => {
      if (this.ended || !this.alive()) return;
      if (event.code === CLOSE_UNAUTHORIZED) this.onUnauthorized();
      else if (event.code === CLOSE_NOT_FOUND) this.onGone(event.reason);
      else {
        const wait = retryMs(this.attempt);
        this.attempt += 1;
        this.onLost(wait);
        setTimeout(() => this.alive() && this.connect(), wait);
      }
    };
  }

  close() {
    this.ended = true;
    if (this.socket) this.socket.close();
  }
}
