// #/plans and #/plans/NAME: the stored plans with their newest version, and one plan in the
// editor (plan-editor.js) with its versions, each diffable with the one before it (GET
// /plans/NAME/diff) and openable in the editor. A new plan starts from one brake stop.

import { api } from "./api.js";
import { h, replace, table } from "./dom.js";
import { count, dateTime } from "./format.js";
import { changeLine } from "./plan-diff.js";
import { planEditor } from "./plan-editor.js";

const path = (name) => `/plans/${encodeURIComponent(name)}`;

/** A new plan: a spin-up, a brake on Table 2's horizontal road, a wait (the server's defaults). */
function newPlan({ stepDefaults }) {
  return { name: "new plan", steps: ["spin_up", "brake", "wait"].map((k) => stepDefaults[k]) };
}

function planList(plans) {
  return table(
    "plans-table",
    ["Plan", "Version", "Stops", "By", ""],
    plans.map((p) => [
      h("a", { href: `#${path(p.name)}` }, p.name),
      `version ${p.version}`,
      String(p.stops),
      p.builtin ? "built in (read only)" : p.created_by,
      p.builtin ? "" : h("a", { href: `#/console?plan=${encodeURIComponent(p.name)}` }, "Launch"),
    ]),
  );
}

function diffView(diff) {
  const changes = diff.changes.map((c) => h("li", { class: c.change }, changeLine(c)));
  return h(
    "div",
    { class: "plan-diff" },
    h("h3", null, `Version ${diff.from_version} → ${diff.to_version}`),
    changes.length ? h("ul", null, changes) : h("p", null, "The same steps."),
  );
}

function versionsSection(name, versions, openVersion) {
  const diffPanel = h("div", { "aria-live": "polite" });
  const showDiff = async (v) => {
    const diff = await api(`${path(name)}/diff`, { query: { from: v - 1, to: v } });
    replace(diffPanel, diffView(diff));
  };
  const rows = versions.map((v) => [
    `version ${v.version}`,
    v.created_by,
    dateTime(v.created_at),
    `${count(v.steps, "step")}, ${count(v.stops, "stop")}`,
    h(
      "span",
      null,
      h(
        "button",
        { type: "button", class: "secondary small", onclick: () => openVersion(v.version) },
        `Open version ${v.version}`,
      ),
      v.version > 1
        ? h(
            "button",
            { type: "button", class: "secondary small", onclick: () => showDiff(v.version) },
            `Diff version ${v.version} with previous`,
          )
        : null,
    ),
  ]);
  return h(
    "section",
    { class: "card plan-versions" },
    h("h2", null, "Versions"),
    table("versions-table", ["Version", "By", "When", "Steps", ""], rows),
    diffPanel,
  );
}

export async function plansView(root, context) {
  const { params, constants, me } = context;
  const [plans, roads] = await Promise.all([api("/plans"), api("/roads")]);
  const builtIn = new Set(plans.filter((p) => p.builtin).map((p) => p.name));
  const list = h("section", { class: "card" });
  const editorArea = h("div", { class: "plan-editor-area" });
  const versionsArea = h("div");
  replace(root, h("h1", null, "Plans"), list, editorArea, versionsArea);

  const open = (body, readOnly) => {
    const [form, preview] = planEditor(body, {
      ...context,
      roads,
      readOnly,
      onSaved: async (out) => Promise.all([drawList(await api("/plans")), drawVersions(out.name)]),
      onCopy: () => {
        open({ ...body, name: `${body.name} copy` }, false);
        replace(versionsArea);
      },
    });
    const title = readOnly ? `${body.name}: built in, read only` : "Editor";
    replace(editorArea, h("section", { class: "card" }, h("h2", null, title), form), preview);
  };
  const openVersion = async (name, number) => {
    open((await api(`${path(name)}/versions/${number}`)).body, builtIn.has(name));
  };
  async function drawVersions(name) {
    const versions = await api(`${path(name)}/versions`);
    replace(
      versionsArea,
      versionsSection(name, versions, (n) => openVersion(name, n)),
    );
  }
  function drawList(current) {
    const start = () => {
      open(newPlan(constants), false);
      replace(versionsArea);
    };
    replace(
      list,
      h("h2", null, "Plans"),
      planList(current),
      me.rights.includes("configure")
        ? h("button", { type: "button", class: "primary", onclick: start }, "New plan")
        : null,
    );
  }

  drawList(plans);
  if (params.name) {
    open((await api(path(params.name))).body, builtIn.has(params.name));
    await drawVersions(params.name);
  }
}
