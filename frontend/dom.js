// Building the page from elements: text always goes in as text nodes (never parsed as HTML).

const PROPERTIES = new Set(["value", "checked", "disabled", "selected", "hidden", "open"]);
const SVG_NS = "http://www.w3.org/2000/svg";

function fill(el, props, children) {
  for (const [key, value] of Object.entries(props || {})) {
    if (value === undefined || value === null || value === false) continue;
    if (key === "class") el.setAttribute("class", value);
    else if (key === "dataset") {
      for (const [name, v] of Object.entries(value))
        if (v !== undefined && v !== null) el.dataset[name] = v;
    } else if (key.startsWith("on")) el.addEventListener(key.slice(2), value);
    else if (PROPERTIES.has(key)) el[key] = value;
    else el.setAttribute(key, value === true ? "" : String(value));
  }
  for (const child of children.flat(Infinity)) {
    if (child === null || child === undefined || child === false) continue;
    el.append(child instanceof Node ? child : document.createTextNode(String(child)));
  }
  return el;
}

/** An HTML element: h("td", {class: "pass"}, "text", otherElement). */
export function h(tag, props, ...children) {
  return fill(document.createElement(tag), props, children);
}

/** An SVG element, as h. */
export function s(tag, props, ...children) {
  return fill(document.createElementNS(SVG_NS, tag), props, children);
}

/** Replace an element's children. */
export function replace(el, ...children) {
  el.replaceChildren();
  return fill(el, null, children);
}

/**
 * A table: a header row and rows of cells (text or elements), under `className`.
 * @param {string} className
 * @param {unknown[]} headers
 * @param {unknown[][]} rows
 */
export function table(className, headers, rows) {
  return h(
    "table",
    { class: className },
    h(
      "thead",
      null,
      h(
        "tr",
        null,
        headers.map((x) => h("th", null, x)),
      ),
    ),
    h(
      "tbody",
      null,
      rows.map((cells) =>
        h(
          "tr",
          null,
          cells.map((c) => h("td", null, c)),
        ),
      ),
    ),
  );
}
