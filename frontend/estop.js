// The e-stop: one button in the top bar on every page while logged in, and the Escape key
// anywhere. It stops the run on each bench (POST /runs/{id}/estop) or, with no run, tells the
// bench itself (POST /benches/{id}/estop); any logged-in user may press it. In a lab of benches
// each bench's card has its own (`estopBench`: that bench and its run only).

import { api } from "./api.js";
import { latest } from "./benches.js";
import { h, replace } from "./dom.js";

let watchedRun = null; // the run a live view shows (a dry run holds no bench)

export function watchRun(runId) {
  watchedRun = runId;
}

function targets(benches) {
  const runs = new Set(watchedRun ? [watchedRun] : []);
  const paths = [];
  for (const bench of benches) {
    const run = bench.status.current_run_id;
    if (run) runs.add(run);
    else paths.push([`/benches/${bench.id}/estop`, bench.name]);
  }
  return [...[...runs].map((id) => [`/runs/${id}/estop`, `run ${id}`]), ...paths];
}

function statusLine() {
  const out = document.getElementById("estop-status");
  out.hidden = false;
  replace(out, "E-stop pressed…");
  return out;
}

/** Send each [path, label] e-stop order at once; the line says what each answered. */
async function order(out, list) {
  const answers = await Promise.all(
    list.map(([path, label]) =>
      api(path, { method: "POST" }).then(
        (order) =>
          h(
            "div",
            { class: order.status.startsWith("estop_unconfirmed") ? "bad" : "" },
            `E-stop ${label}: ${order.detail}`,
          ),
        (error) => h("div", { class: "bad" }, `E-stop ${label} failed: ${error.message}`),
      ),
    ),
  );
  replace(out, ...answers);
}

/** One bench's e-stop: the bench itself at once, then whatever runs on it (the server's
 * POST /benches/{id}/estop does both). */
export function estopBench(bench) {
  return order(statusLine(), [[`/benches/${bench.id}/estop`, bench.name]]);
}

async function press() {
  const out = statusLine();
  let benches = latest() || [];
  if (benches.length === 0) {
    // pressed before the first bench poll came back: ask now rather than do nothing
    benches = await api("/benches").catch(() => []);
  }
  const list = targets(benches);
  if (list.length === 0) {
    replace(
      out,
      h("span", { class: "bad" }, "E-stop: no bench known yet — use the bench's own e-stop."),
    );
    return;
  }
  await order(out, list);
}

/** Wire the top-bar button and the Escape key (capture phase: no field can swallow it). */
export function installEstop() {
  const button = document.getElementById("estop");
  button.addEventListener("click", press);
  document.addEventListener(
    "keydown",
    (event) => {
      if (event.key === "Escape" && !button.hidden) {
        event.preventDefault();
        press();
      }
    },
    true,
  );
}
