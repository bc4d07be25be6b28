// Form fields with their unit and range beside them, and a place for the server's message.

import { h } from "./dom.js";

let serial = 0;

/** A number input's value, or null when it is empty (the server then names the field). */
export const numberIn = (input) => (input.value === "" ? null : Number(input.value));

/**
 * @typedef {object} FieldSpec
 * @property {string} label
 * @property {string} [loc] where the server's 422 points (body.…)
 * @property {string} name
 * @property {unknown} [value]
 * @property {string} [unit]
 * @property {number[]} [range] [low, high]
 * @property {string | number} [step]
 * @property {boolean} [disabled]
 * @property {string} [hint]
 * @property {Array<Array<unknown>>} [options] [value, text] pairs
 */

/**
 * A labelled number input: {label, loc, name, value, unit, range: [low, high], step}.
 * @param {FieldSpec} spec
 */
export function numberField({ label, loc, name, value, unit, range, step = "any", disabled }) {
  serial += 1;
  const id = `f${serial}`;
  const input = h("input", {
    id,
    name,
    type: "number",
    step,
    min: range && range[0],
    max: range && range[1],
    value: value ?? "",
    disabled,
    "aria-describedby": `${id}-hint ${id}-error`,
  });
  const hint = [unit, range && `${range[0]} … ${range[1]}`].filter(Boolean).join(", ");
  return h(
    "div",
    { class: "field", dataset: { loc } },
    h("label", { for: id }, label),
    input,
    h("span", { class: "hint", id: `${id}-hint` }, hint),
    h("span", { class: "field-error", id: `${id}-error`, "aria-live": "polite" }),
  );
}

/**
 * A labelled select of [value, text] options.
 * @param {FieldSpec} spec
 */
export function selectField({ label, loc, name, options, value, disabled }) {
  serial += 1;
  const id = `f${serial}`;
  const select = h(
    "select",
    { id, name, disabled, "aria-describedby": `${id}-error` },
    options.map(([v, text]) =>
      h("option", { value: v, selected: String(v) === String(value) }, text),
    ),
  );
  return h(
    "div",
    { class: "field", dataset: { loc } },
    h("label", { for: id }, label),
    select,
    h("span", { class: "hint" }),
    h("span", { class: "field-error", id: `${id}-error`, "aria-live": "polite" }),
  );
}

/**
 * A labelled text input with a hint.
 * @param {FieldSpec} spec
 */
export function textField({ label, loc, name, value, hint, disabled }) {
  serial += 1;
  const id = `f${serial}`;
  return h(
    "div",
    { class: "field", dataset: { loc } },
    h("label", { for: id }, label),
    h("input", {
      id,
      name,
      value: value ?? "",
      disabled,
      "aria-describedby": `${id}-hint ${id}-error`,
    }),
    h("span", { class: "hint", id: `${id}-hint` }, hint),
    h("span", { class: "field-error", id: `${id}-error`, "aria-live": "polite" }),
  );
}
