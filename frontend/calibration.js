// #/benches/ID/calibration: a bench's sensors with their calibration state (GET
// /benches/{id}/calibration: "calibrate soon" at 90 % of the interval, "overdue" after), every
// record, newest first, and, for technicians and admins, a form for a new record (POST, audited)
// whose 422s stand beside their fields. The newest record's gain and offset apply to the raw
// readings of the bench's next run.

import { api } from "./api.js";
import { h, replace, table } from "./dom.js";
import { numberField, numberIn, selectField, textField } from "./fields.js";
import { clearErrors, showError } from "./form-errors.js";
import { dateTime, num } from "./format.js";

const DAY_MS = 86_400_000;
const STATE_CLASS = { overdue: "bad", "calibrate soon": "warn", "not calibrated": "muted" };

/** A date input's day as the ISO time the server takes (midnight UTC). */
const dayIn = (input) => (input.value ? `${input.value}T00:00:00Z` : null);
const day = (ms) => new Date(ms).toISOString().slice(0, 10);

function sensorRows(sensors) {
  return Object.entries(sensors).map(([name, c]) => [
    name,
    h("span", { class: STATE_CLASS[c.state] ?? "good", dataset: { sensor: name } }, c.state),
    c.calibrated_at ? dateTime(c.calibrated_at) : "—",
    c.due_at ? dateTime(c.due_at) : "—",
    c.certificate ?? "—",
    c.by ?? "—",
    c.gain === undefined ? "—" : `${num(c.gain, 4)} · raw + ${num(c.offset, 3)}`,
  ]);
}

function recordRows(records) {
  return records.map((r) => [
    r.sensor,
    dateTime(r.calibrated_at),
    dateTime(r.due_at),
    r.certificate,
    r.by,
    num(r.gain, 4),
    num(r.offset, 3),
  ]);
}

/** The form of a new record; `onSaved()` after the server took it. */
function recordForm(benchId, sensorNames, onSaved) {
  const now = Date.now();
  const form = h(
    "form",
    { class: "calibration-form", novalidate: true, "aria-label": "New calibration record" },
    selectField({
      label: "Sensor",
      loc: "sensor",
      name: "sensor",
      options: sensorNames.map((n) => [n, n]),
    }),
    h(
      "div",
      { class: "field", dataset: { loc: "calibrated_at" } },
      h("label", { for: "cal-done" }, "Calibrated on"),
      h("input", { id: "cal-done", name: "calibrated_at", type: "date", value: day(now) }),
      h("span", { class: "field-error", "aria-live": "polite" }),
    ),
    h(
      "div",
      { class: "field", dataset: { loc: "due_at" } },
      h("label", { for: "cal-due" }, "Due on"),
      h("input", { id: "cal-due", name: "due_at", type: "date", value: day(now + 365 * DAY_MS) }),
      h("span", { class: "field-error", "aria-live": "polite" }),
    ),
    textField({
      label: "Certificate",
      loc: "certificate",
      name: "certificate",
      hint: "the calibration certificate's reference",
    }),
    numberField({ label: "Gain", loc: "gain", name: "gain", value: 1, range: [0.5, 2] }),
    numberField({ label: "Offset", loc: "offset", name: "offset", value: 0, unit: "sensor unit" }),
    h("button", { type: "submit", class: "primary" }, "Add record"),
    h("p", { class: "form-message", role: "alert" }),
  );
  form.addEventListener("submit", async (event) => {
    event.preventDefault();
    clearErrors(form);
    const field = (name) => /** @type {HTMLInputElement} */ (form.elements.namedItem(name));
    const body = {
      sensor: field("sensor").value,
      calibrated_at: dayIn(field("calibrated_at")),
      due_at: dayIn(field("due_at")),
      certificate: field("certificate").value,
      gain: numberIn(field("gain")),
      offset: numberIn(field("offset")),
    };
    try {
      await api(`/benches/${benchId}/calibration`, { method: "POST", body });
      onSaved();
      const line = form.querySelector(".form-message");
      line.classList.add("good");
      line.textContent = `Recorded: ${body.sensor}, certificate ${body.certificate}.`;
    } catch (error) {
      showError(form, error);
    }
  });
  return form;
}

export async function calibrationView(root, { params, me }) {
  const benchId = Number(params.id);
  const bench = await api(`/benches/${benchId}`);
  const sensors = h("section", { class: "card" });
  const history = h("section", { class: "card" });
  const refresh = async () => {
    const found = await api(`/benches/${benchId}/calibration`);
    replace(
      sensors,
      h("h2", null, "Sensors"),
      table(
        "calibration-table",
        ["Sensor", "State", "Calibrated", "Due", "Certificate", "By", "Applied"],
        sensorRows(found.sensors),
      ),
    );
    replace(
      history,
      h("h2", null, "Records, newest first"),
      found.records.length
        ? table(
            "calibration-records",
            ["Sensor", "Calibrated", "Due", "Certificate", "By", "Gain", "Offset"],
            recordRows(found.records),
          )
        : h("p", { class: "muted" }, "No record yet."),
    );
    return found;
  };
  const found = await refresh();
  const mayRecord = me.rights.includes("launch");
  replace(
    root,
    h("h1", null, `Calibration of bench ${bench.name}`),
    sensors,
    mayRecord
      ? h(
          "section",
          { class: "card" },
          h("h2", null, "New record"),
          recordForm(benchId, Object.keys(found.sensors), refresh),
        )
      : null,
    history,
  );
}
