// A bench's latched e-stop, on every page while logged in: what latched it and since when, and
// for those who may launch the only way out, a reset with its reason (POST
// /benches/{id}/estop/reset, audited). The bench itself confirms the reset: the panel goes only
// when the bench's status says so.

import { api } from "./api.js";
import { pollNow, subscribe } from "./benches.js";
import { h, replace } from "./dom.js";
import { dateTime } from "./format.js";

let mayReset = false;
// bench id → its reset form, kept while the bench stays latched: a poll redraws the panel
// around the same form, so the reason typed and the server's answer outlive it (a redraw
// once wiped "at least 3 characters" the moment the disabled button lost the focus)
const forms = new Map();

function resetForm(bench) {
  const reason = h("input", {
    name: "reason",
    required: true,
    minlength: 3,
    maxlength: 500,
    "aria-label": `Reason for resetting the e-stop of ${bench.name}`,
    placeholder: "why the bench may move again",
  });
  const message = h("span", { class: "form-message", role: "alert" });
  const button = h("button", { type: "submit", class: "primary" }, "Reset e-stop");
  return h(
    "form",
    {
      class: "latch-reset",
      novalidate: true, // the server's sentence, beside the field, as everywhere
      onsubmit: async (event) => {
        event.preventDefault();
        button.disabled = true;
        message.textContent = "";
        try {
          await api(`/benches/${bench.id}/estop/reset`, {
            method: "POST",
            body: { reason: reason.value },
          });
          message.textContent = "Reset: the bench confirms it.";
          button.blur(); // the panel may redraw now, without this bench
          pollNow();
        } catch (error) {
          message.textContent = error.message;
        } finally {
          button.disabled = false;
        }
      },
    },
    reason,
    button,
    message,
  );
}

function formOf(bench) {
  if (!forms.has(bench.id)) forms.set(bench.id, resetForm(bench));
  return forms.get(bench.id);
}

function show(benches) {
  const panel = document.getElementById("latched");
  const latched = benches.filter((b) => b.status.estop && b.status.estop.latched);
  for (const id of [...forms.keys()]) {
    if (!latched.some((b) => b.id === id)) forms.delete(id); // a later latch starts afresh
  }
  const focused = panel.contains(document.activeElement); // never redraw under the typing hand
  if (!focused) {
    replace(
      panel,
      latched.map((bench) =>
        h(
          "div",
          { class: "latch", dataset: { bench: bench.id } },
          h("strong", null, `E-stop latched — ${bench.name}`),
          ` ${bench.status.estop.by}, since ${dateTime(bench.status.estop.since)}. No run starts until it is reset.`,
          mayReset
            ? formOf(bench)
            : h("span", { class: "muted" }, " A technician or an admin may reset it."),
        ),
      ),
    );
  }
  panel.hidden = latched.length === 0;
}

/** Show latched e-stops for this user (`rights`: may they reset?); returns the unsubscribe. */
export function watchLatches(rights) {
  mayReset = rights.includes("launch");
  return subscribe(show);
}

export function hideLatches() {
  forms.clear();
  const panel = document.getElementById("latched");
  replace(panel);
  panel.hidden = true;
}
