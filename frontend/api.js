// The REST API under /api/v1: JSON in and out, the session cookie (HttpOnly, set by the server at
// login) sent with every call; no token is ever kept by the page.

export class ApiError extends Error {
  /** status: HTTP status; detail: the 422 list of {loc, msg} (or the server's detail); code:
   * a refusal's kind (a 409's "latched", "calibration_overdue"…: api/errors.py), or null. */
  constructor(status, message, detail, code = null) {
    super(message);
    this.status = status;
    this.detail = detail;
    this.code = code;
  }
}

function sentence(body, response) {
  if (body && typeof body.message === "string") return body.message;
  if (body && typeof body.detail === "string") return body.detail;
  return `${response.status} ${response.statusText || "error"}`;
}

/** The URL of an API path with a query ({key: value | [values]}; empty values left out). */
export function apiUrl(path, query = {}) {
  const url = new URL(`/api/v1${path}`, location.origin);
  for (const [key, value] of Object.entries(query)) {
    for (const v of Array.isArray(value) ? value : [value]) {
      if (v !== undefined && v !== null && v !== "") url.searchParams.append(key, v);
    }
  }
  return url;
}

let onSessionEnded = () => {};

/** What to do when the service no longer knows the session (app.js: back to the login). */
export function whenSessionEnds(handler) {
  onSessionEnded = handler;
}

/** The session is gone (a 401, or the live socket closed as unauthorized). */
export function sessionEnded() {
  onSessionEnded();
}

/**
 * Call the API; resolves to the JSON answer (null for 204), rejects with an ApiError.
 * @param {string} path
 * @param {{method?: string, body?: unknown, query?: Record<string, unknown>}} [options]
 */
export async function api(path, { method = "GET", body, query } = {}) {
  /** @type {RequestInit & {headers: Record<string, string>}} */
  const init = { method, credentials: "same-origin", headers: { Accept: "application/json" } };
  if (body !== undefined) {
    init.headers["Content-Type"] = "application/json";
    init.body = JSON.stringify(body);
  }
  let response;
  try {
    response = await fetch(apiUrl(path, query), init);
  } catch (error) {
    throw new ApiError(0, `The service does not answer (${error.message}).`, null);
  }
  if (response.status === 204) return null;
  const data = await response.json().catch(() => null);
  if (!response.ok) {
    if (response.status === 401 && path !== "/auth/login") sessionEnded();
    throw new ApiError(
      response.status,
      sentence(data, response),
      data && data.detail,
      data && data.code,
    );
  }
  return data;
}
