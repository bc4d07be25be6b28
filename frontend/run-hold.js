// Hold and resume in the live view (POST /runs/{id}/hold and /resume, worker/hold.py): Hold
// while a bench run runs; once held, Resume, enabled when the spindles rest. The server's answer,
// or its 409 reason, is shown beside the buttons.

import { api } from "./api.js";
import { h } from "./dom.js";

const SAYS = {
  hold: "Holding: motor torque off, brakes on, the spindles coming to rest…",
  held: "Held at rest: the test time stands. Resume repeats the step from its start.",
};

/** The buttons for run `id`; `update(status, progress)` keeps them in step with the run. */
export function holdControls(id) {
  const hold = h("button", { type: "button", dataset: { action: "hold" } }, "Hold");
  const resume = h("button", { type: "button", dataset: { action: "resume" } }, "Resume");
  const note = h("span", { class: "muted", role: "status", dataset: { field: "hold" } });
  let shown = null;

  async function order(what) {
    try {
      note.textContent = (await api(`/runs/${id}/${what}`, { method: "POST" })).detail;
      note.className = "muted";
    } catch (error) {
      note.textContent = error.message;
      note.className = "bad";
    }
  }
  hold.addEventListener("click", () => order("hold"));
  resume.addEventListener("click", () => order("resume"));

  function update(status, progress) {
    const held = progress?.held ?? null;
    const running = status === "running";
    hold.hidden = !running || held !== null;
    resume.hidden = !running || held === null;
    resume.disabled = held !== "held";
    if (held !== shown) {
      note.textContent = held ? SAYS[held] : "";
      note.className = "muted";
      shown = held;
    }
  }
  return { element: h("div", { class: "hold-controls" }, hold, resume, note), update };
}
