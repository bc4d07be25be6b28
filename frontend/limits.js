// A bench's safety settings: its limits (each critical level below the bench's rating) and its
// link timeout; read-only for most, editable by an admin (PUT /benches/{id}/limits).

import { api } from "./api.js";
import { h } from "./dom.js";
import { clearErrors, showError } from "./form-errors.js";
import { numberField } from "./fields.js";

const KEYS = [
  ["warning", "Warning"],
  ["critical", "Critical"],
  ["delay_s", "Delay"],
];

function readOnly(bench) {
  return [
    h(
      "table",
      { class: "limits" },
      h(
        "thead",
        null,
        h(
          "tr",
          null,
          h("th", null, "Limit"),
          KEYS.map(([, t]) => h("th", null, t)),
          h("th", null, "Rating"),
        ),
      ),
      h(
        "tbody",
        null,
        bench.limits.map((l) =>
          h(
            "tr",
            null,
            h("td", null, l.name, h("span", { class: "note" }, l.channel)),
            h("td", null, `${l.warning} ${l.unit}`),
            h("td", null, `${l.critical} ${l.unit}`),
            h("td", null, `${l.delay_s} s`),
            h("td", null, `${+l.rating.toPrecision(6)} ${l.unit}`),
          ),
        ),
      ),
    ),
    h(
      "p",
      { dataset: { field: "link-timeout" } },
      `Link timeout: ${bench.link_timeout_s * 1e3} ms without a bench frame → safe state`,
    ),
  ];
}

function input(form, name, key) {
  return form.querySelector(`[name="${CSS.escape(`${name}.${key}`)}"]`);
}

function editor(bench) {
  const form = h("form", { class: "limits-form", novalidate: true });
  const rows = bench.limits.map((l) =>
    h(
      "fieldset",
      { class: "limit", dataset: { name: l.name } },
      h("legend", null, `${l.name} (${l.channel})`),
      KEYS.map(([key, label]) =>
        numberField({
          label,
          loc: `limits.${l.name}.${key}`,
          name: `${l.name}.${key}`,
          value: l[key],
          unit: key === "delay_s" ? "s" : l.unit,
          range:
            key === "delay_s" ? [0, 1] : key === "critical" ? [0, +l.rating.toPrecision(6)] : null,
        }),
      ),
    ),
  );
  const timeout = numberField({
    label: "Link timeout",
    loc: "link_timeout_s",
    name: "link_timeout_s",
    value: bench.link_timeout_s,
    unit: "s without a bench frame",
    range: [0.002, 0.05],
    step: 0.001,
  });
  form.append(
    ...rows,
    timeout,
    h("button", { type: "submit" }, "Save limits"),
    h("p", { class: "form-message", role: "alert" }),
  );
  form.addEventListener("submit", async (event) => {
    event.preventDefault();
    clearErrors(form);
    const limits = {};
    for (const l of bench.limits) {
      limits[l.name] = {};
      for (const [key] of KEYS) {
        const value = input(form, l.name, key).value;
        limits[l.name][key] = value === "" ? null : Number(value);
      }
    }
    try {
      const linkTimeout = Number(form.querySelector('[name="link_timeout_s"]').value);
      const saved = await api(`/benches/${bench.id}/limits`, {
        method: "PUT",
        body: { limits, link_timeout_s: linkTimeout },
      });
      for (const l of saved) for (const [key] of KEYS) input(form, l.name, key).value = l[key];
      form.querySelector(".form-message").textContent = "Saved: the next run uses these limits.";
    } catch (error) {
      showError(form, error);
    }
  });
  return form;
}

/** The limits section of a bench; `admin` makes it editable. */
export function limitsSection(bench, admin) {
  return h(
    "section",
    { class: "card" },
    h("h2", null, `Limits of ${bench.name}`),
    admin ? editor(bench) : readOnly(bench),
  );
}
