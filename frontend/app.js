// The dashboard's shell: who is logged in (GET /auth/me decides what is shown), the top bar with
// the e-stop, the banner, and the hash routes.

import { alarmsView } from "./alarms.js";
import { api, whenSessionEnds } from "./api.js";
import { calibrationView } from "./calibration.js";
import { clearProblems } from "./banner.js";
import { startPolling, stopPolling } from "./benches.js";
import { compareView } from "./compare.js";
import { consoleView } from "./console.js";
import { loadConstants } from "./constants.js";
import { h, replace } from "./dom.js";
import { installEstop } from "./estop.js";
import { hideLatches, watchLatches } from "./estop-latch.js";
import { liveView } from "./live.js";
import { loginView } from "./login.js";
import { plansView } from "./plans.js";
import { reportView } from "./report.js";
import { current, match, route } from "./router.js";
import { runsView } from "./runs.js";

route("/console", consoleView);
route("/live/:id", liveView);
route("/runs", runsView);
route("/runs/:id", reportView);
route("/compare", compareView);
route("/alarms", alarmsView);
route("/benches/:id/calibration", calibrationView);
route("/plans", plansView);
route("/plans/:name", plansView);

const PAGES = [
  ["/console", "Console"],
  ["/runs", "Runs and reports"],
  ["/alarms", "Alarms"],
  ["/plans", "Plans"],
];

let me = null;
/** @type {import("./constants.js").Constants | null} */
let constants = null;
const leaving = [];
let serial = 0;
let unwatchLatches = null;

function home() {
  return me.rights.includes("launch") ? "/console" : "/runs";
}

function shell(loggedIn) {
  for (const id of ["nav", "logout", "estop"]) document.getElementById(id).hidden = !loggedIn;
  document.getElementById("who").textContent = loggedIn ? `${me.username} (${me.role})` : "";
  document.body.dataset.role = loggedIn ? me.role : "";
  if (loggedIn) {
    replace(
      document.getElementById("nav"),
      PAGES.map(([path, label]) => h("a", { href: `#${path}`, dataset: { path } }, label)),
    );
  }
}

async function render() {
  for (const fn of leaving.splice(0)) fn();
  serial += 1;
  const token = serial;
  // a fresh element per navigation: a view still awaiting its data when the user moves on
  // writes into its own detached element, never over the next view (a late runs list once
  // replaced the console a test had just opened)
  const root = h("div", { class: "view-root" });
  replace(document.getElementById("view"), root);
  if (!me) {
    loginView(root, start);
    return;
  }
  const { path, query } = current();
  const found = match(path);
  if (!found) {
    location.replace(`#${home()}`); // no history entry for a route that is not there
    return;
  }
  for (const link of document.querySelectorAll("#nav a")) {
    if (!(link instanceof HTMLElement)) continue;
    link.toggleAttribute("aria-current", path.startsWith(link.dataset.path));
  }
  const context = {
    me,
    constants,
    params: found.params,
    query,
    alive: () => token === serial,
    onLeave: (fn) => (token === serial ? leaving.push(fn) : fn()),
  };
  try {
    await found.view(root, context);
  } catch (error) {
    if (token === serial) replace(root, h("p", { class: "bad" }, error.message));
  }
}

function loggedOut() {
  me = null;
  constants = null;
  if (unwatchLatches) unwatchLatches();
  hideLatches();
  stopPolling();
  clearProblems();
  shell(false);
  render();
}

async function start() {
  try {
    me = await api("/auth/me");
    constants = await loadConstants();
  } catch {
    me = null;
    constants = null;
  }
  shell(Boolean(me));
  if (me) {
    unwatchLatches = watchLatches(me.rights);
    startPolling();
  }
  render();
}

window.addEventListener("hashchange", render);
whenSessionEnds(() => me && loggedOut());
document.getElementById("logout").addEventListener("click", async () => {
  await api("/auth/logout", { method: "POST" }).catch(() => null);
  loggedOut();
});
installEstop();
start();
