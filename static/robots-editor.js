// "Describe a new robot": a DH table editor. The server validates (POST /api/robots/model); each
// error's loc names a cell, and its message is shown next to that cell. A valid robot gets its
// shareable link (POST /api/robots/share) and the browser goes to its page.

const presets = JSON.parse(document.getElementById("robot-presets").textContent);
const form = document.getElementById("describe");
const editor = document.getElementById("editor");
const status = document.getElementById("describe-status");

const DH = [
  ["alpha", "α", "rad"],
  ["a", "a", "m"],
  ["d", "d", "m"],
  ["theta", "θ", "rad"],
];
const INERTIA = ["xx", "yy", "zz", "xy", "xz", "yz"];
const XYZ = ["x", "y", "z"];
const NEW_JOINT = { type: "R", alpha: 0, a: 0.3, d: 0, theta: 0 };
const NEW_LINK = { mass: 1, com: [-0.15, 0, 0], inertia: { zz: 0.01 } };

let serial = 0;

function el(tag, attrs = {}, ...children) {
  const node = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === "text") node.textContent = v;
    else node.setAttribute(k, v);
  }
  node.append(...children);
  return node;
}

// One labelled cell: an input (or select) with its error slot, found by data-path.
function cell(path, label, value, { unit = "", options = null, extra = {} } = {}) {
  const id = `cell-${++serial}`;
  const control = options
    ? el("select", { id, "data-path": path }, ...options.map((o) => el("option", { value: o, text: o })))
    : el("input", {
        id,
        "data-path": path,
        type: "text",
        autocomplete: "off",
        autocapitalize: "off",
        spellcheck: "false",
        ...extra,
      });
  control.value = value ?? "";
  control.setAttribute("aria-describedby", `${id}-err`);
  const text = unit ? `${label} [${unit}]` : label;
  return el(
    "div",
    { class: "cell" },
    el("label", { for: id, text }),
    control,
    el("span", { class: "cell-error", id: `${id}-err` }),
  );
}

function group(title, path, ...cells) {
  return el(
    "fieldset",
    { class: "group", "data-path": path },
    el("legend", { text: title }),
    el("div", { class: "cells" }, ...cells),
    el("p", { class: "cell-error group-error", role: "status" }),
  );
}

function jointRow(i, joint, link, count) {
  const p = `joints[${i}]`;
  const l = `links[${i}]`;
  const remove = el("button", {
    type: "button",
    class: "remove",
    "data-remove": String(i),
    text: `Remove joint ${i + 1}`,
  });
  if (count <= 1) remove.disabled = true;
  const row = el(
    "fieldset",
    { class: "joint-row", "data-path": l },
    el("legend", { text: `Joint ${i + 1} and link ${i + 1}` }),
    el(
      "div",
      { class: "cells dh-cells", "data-path": p },
      cell(`${p}.type`, "type", joint.type, { options: ["R", "P"] }),
      ...DH.map(([key, label, unit]) => cell(`${p}.${key}`, `${label}${i + 1}`, joint[key], { unit })),
      cell(`${l}.mass`, `mass m`, link.mass, { unit: "kg" }),
    ),
    el(
      "div",
      { class: "cells com-cells", "data-path": `${l}.com` },
      ...XYZ.map((axis, k) => cell(`${l}.com[${k}]`, `COM ${axis}`, (link.com ?? [0, 0, 0])[k], { unit: "m" })),
    ),
    el(
      "div",
      { class: "cells inertia-cells", "data-path": `${l}.inertia` },
      ...INERTIA.map((key) =>
        cell(`${l}.inertia.${key}`, `I ${key}`, (link.inertia ?? {})[key] ?? 0, { unit: "kg m²" }),
      ),
    ),
    el("p", { class: "cell-error group-error", role: "status" }),
    remove,
  );
  return row;
}

function parameterRow(name, value) {
  const row = el("div", { class: "param-row" });
  const nameCell = cell("", "name", name, { extra: { "data-role": "param-name" } });
  const valueCell = cell(`parameters.${name}`, "value", value, { extra: { "data-role": "param-value" } });
  const remove = el("button", { type: "button", class: "remove-param", text: "Remove" });
  remove.setAttribute("aria-label", `Remove parameter ${name || "(unnamed)"}`);
  // The value cell's path follows its name, so errors about parameters.NAME land here.
  nameCell.querySelector("input").addEventListener("input", (e) => {
    valueCell.querySelector("input").dataset.path = `parameters.${e.target.value.trim()}`;
  });
  remove.addEventListener("click", () => {
    row.remove();
    form.querySelector("#add-param")?.focus();
  });
  row.append(nameCell, valueCell, remove);
  return row;
}

// Friction, payloads, a base and the coordinates have no cells: they are edited as JSON, and kept as
// they are when the table is edited (so a description loaded with them keeps them).
const EXTRAS = ["friction", "payloads", "base", "coordinates"];

function extrasGroup(d) {
  const present = Object.fromEntries(EXTRAS.filter((k) => d[k] !== undefined && d[k] !== null).map((k) => [k, d[k]]));
  const id = `cell-${++serial}`;
  const area = el("textarea", {
    id,
    rows: "4",
    spellcheck: "false",
    "data-role": "extras",
    "aria-describedby": `${id}-err`,
  });
  area.value = Object.keys(present).length ? JSON.stringify(present, null, 1) : "";
  return el(
    "fieldset",
    { class: "group extras" },
    el("legend", { text: "Joint friction, payloads, base and coordinates (JSON, optional)" }),
    el("label", {
      for: id,
      text: 'e.g. {"friction": [{"viscous": "Fv1", "coulomb": 0.2}, …], "payloads": [{"link": 2, "mass": "mp", "at": [0, 0, 0]}], "base": {"rotation": [0, 0, "pi/2"], "translation": [0, 0, 0.5]}, "coordinates": "absolute"}',
    }),
    area,
    el("span", { class: "cell-error", id: `${id}-err` }),
    ...EXTRAS.map((k) => el("div", { "data-path": k }, el("p", { class: "cell-error group-error", role: "status" }))),
  );
}

// The extras' JSON as fields of the description; throws a SyntaxError naming what is wrong.
function extras() {
  const text = editor.querySelector('[data-role="extras"]')?.value.trim() ?? "";
  if (!text) return {};
  const parsed = JSON.parse(text);
  if (typeof parsed !== "object" || parsed === null || Array.isArray(parsed)) {
    throw new SyntaxError("an object with friction, payloads, base or coordinates");
  }
  const unknown = Object.keys(parsed).filter((k) => !EXTRAS.includes(k));
  if (unknown.length) throw new SyntaxError(`${unknown[0]} is not one of ${EXTRAS.join(", ")}`);
  return parsed;
}

function render(d) {
  editor.replaceChildren();
  editor.append(
    el("div", { class: "cells name-cell" }, cell("name", "Name of the robot", d.name ?? "robot")),
  );
  const joints = el("div", { class: "joints", "data-path": "joints" });
  d.joints.forEach((j, i) => joints.append(jointRow(i, j, d.links[i] ?? NEW_LINK, d.joints.length)));
  const add = el("button", { type: "button", id: "add-joint", text: "Add a joint" });
  if (d.joints.length >= 6) add.disabled = true;
  editor.append(
    el("h3", { text: "DH table and links" }),
    joints,
    el("p", { class: "cell-error group-error", "data-for": "joints", role: "status" }),
    add,
    el("h3", { text: "Gravity and tool" }),
    el(
      "div",
      { class: "pair" },
      group(
        "Gravity in frame 0 [m/s²]",
        "gravity",
        ...XYZ.map((axis, k) => cell(`gravity[${k}]`, `g ${axis}`, (d.gravity ?? [0, 0, 0])[k])),
      ),
      group(
        `Tool point in frame ${d.joints.length} [m]`,
        "tool",
        ...XYZ.map((axis, k) => cell(`tool[${k}]`, `tool ${axis}`, (d.tool ?? [0, 0, 0])[k])),
      ),
    ),
    el("h3", { text: "Parameter values (SI units)" }),
  );
  editor.append(extrasGroup(d));
  const params = el("div", { class: "params", "data-path": "parameters" });
  for (const [name, value] of Object.entries(d.parameters ?? {})) params.append(parameterRow(name, value));
  editor.append(
    params,
    el("p", { class: "cell-error group-error", "data-for": "parameters", role: "status" }),
    el("button", { type: "button", id: "add-param", text: "Add a parameter" }),
  );
}

// A cell's text as a description's entry: a number when it reads as one, else an expression.
function entry(text) {
  const t = String(text).trim();
  if (t === "") return 0;
  return /^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$/.test(t) ? Number(t) : t;
}

function value(path) {
  return form.querySelector(`[data-path="${CSS.escape(path)}"]`)?.value ?? "";
}

function collect() {
  const rows = [...editor.querySelectorAll(".joint-row")];
  const joints = rows.map((_, i) => {
    const p = `joints[${i}]`;
    return {
      type: value(`${p}.type`),
      ...Object.fromEntries(DH.map(([k]) => [k, entry(value(`${p}.${k}`))])),
    };
  });
  const links = rows.map((_, i) => {
    const l = `links[${i}]`;
    const inertia = {};
    for (const k of INERTIA) {
      const v = entry(value(`${l}.inertia.${k}`));
      if (v !== 0) inertia[k] = v;
    }
    const mass = value(`${l}.mass`).trim();
    return {
      mass: mass === "" ? "" : entry(mass),
      com: XYZ.map((_, k) => entry(value(`${l}.com[${k}]`))),
      inertia,
    };
  });
  const parameters = {};
  for (const row of editor.querySelectorAll(".param-row")) {
    const name = row.querySelector('[data-role="param-name"]').value.trim();
    const raw = row.querySelector('[data-role="param-value"]').value.trim();
    if (name) parameters[name] = raw === "" ? "" : entry(raw);
  }
  let more = {};
  try {
    more = extras();
  } catch {
    more = {}; // shown by submit(), which reads the JSON again
  }
  return {
    name: value("name").trim() || "robot",
    joints,
    links,
    gravity: XYZ.map((_, k) => entry(value(`gravity[${k}]`))),
    tool: XYZ.map((_, k) => entry(value(`tool[${k}]`))),
    parameters,
    ...more,
  };
}

function clearErrors() {
  for (const slot of editor.querySelectorAll(".cell-error")) slot.textContent = "";
  for (const bad of editor.querySelectorAll("[aria-invalid]")) bad.removeAttribute("aria-invalid");
}

// ["body", "robot", ("description",) "links", 1, "mass"] -> "links[1].mass"
function pathOf(loc) {
  let parts = (loc || []).slice(2);
  if (parts[0] === "description") parts = parts.slice(1);
  return parts.reduce((out, p) => (typeof p === "number" ? `${out}[${p}]` : out ? `${out}.${p}` : p), "");
}

// A loc without pydantic's name of the union branch that failed (…, "mass", "constrained-float"):
// both branches of one cell are one field.
function fieldOf(loc) {
  const parts = [...(loc || [])];
  const last = parts[parts.length - 1];
  if (typeof last === "string" && /^(constrained-|function-)|^(str|float|int)$/.test(last)) parts.pop();
  return parts;
}

// The error slot for a path: the cell's own, else the nearest group's, else the form's status.
function slotFor(path) {
  let p = path;
  while (p) {
    const target = editor.querySelector(`[data-path="${CSS.escape(p)}"]`);
    if (target?.matches("input, select")) {
      target.setAttribute("aria-invalid", "true");
      return { slot: document.getElementById(target.getAttribute("aria-describedby")), focus: target };
    }
    if (target) {
      const slot =
        target.querySelector(":scope > .group-error") ??
        editor.querySelector(`.group-error[data-for="${CSS.escape(p)}"]`);
      if (slot) return { slot, focus: target.querySelector("input, select") };
    }
    const cut = Math.max(p.lastIndexOf("."), p.lastIndexOf("["));
    p = cut > 0 ? p.slice(0, cut) : "";
  }
  return { slot: null, focus: null };
}

// The server's 422s speak JSON Schema: a cell takes a number OR an expression, so an empty one fails
// both ("Input should be a valid number", "String should have at least 1 character"), and an unknown
// name lists every allowed function. A student reads one sentence per cell, in the editor's words.
function parameterNames() {
  return [...editor.querySelectorAll('[data-role="param-name"]')].map((i) => i.value.trim()).filter(Boolean);
}

function sentence(items) {
  if (items.some((i) => i.input === "" || i.type === "string_too_short" || i.type === "missing")) {
    return "Empty: type a number, or the name of a parameter.";
  }
  const unknown = items.map((i) => /unknown name '([^']+)'/.exec(String(i.msg ?? ""))).find(Boolean);
  if (unknown) {
    const names = parameterNames();
    const known = names.length ? `, or use one of ${names.join(", ")}` : "";
    return `“${unknown[1]}” is not a parameter of this robot: give it a value under Parameter values${known}.`;
  }
  if (items.length > 1 && items.every((i) => /_(type|parsing)$/.test(String(i.type ?? "")))) {
    return "Type a number, or an expression of the parameters (e.g. l1/2).";
  }
  return String(items[0].msg ?? "").replace(/^Value error, /, "");
}

function showErrors(detail) {
  const items = Array.isArray(detail) ? detail : [{ loc: [], msg: String(detail) }];
  const byCell = new Map(); // one entry per field at fault, with all its errors
  for (const item of items) {
    const path = pathOf(fieldOf(item.loc));
    if (!byCell.has(path)) byCell.set(path, []);
    byCell.get(path).push(item);
  }
  let first = null;
  let count = 0;
  const general = [];
  for (const [path, found] of byCell) {
    const message = sentence(found);
    const { slot, focus } = slotFor(path);
    if (!slot) {
      general.push(path ? `${path}: ${message}` : message);
      continue;
    }
    slot.textContent = slot.textContent ? `${slot.textContent} ${message}` : message;
    first ??= focus;
    count += 1;
  }
  status.className = "feedback error";
  status.textContent = [
    count ? `The server found ${count} problem${count > 1 ? "s" : ""}; see the marked cell${count > 1 ? "s" : ""}.` : "",
    ...general,
  ]
    .filter(Boolean)
    .join(" ");
  first?.focus();
}

async function post(url, body) {
  const response = await fetch(url, {
    method: "POST",
    headers: { "Content-Type": "application/json" },
    body: JSON.stringify(body),
  });
  return { response, body: await response.json().catch(() => null) };
}

async function submit() {
  clearErrors();
  try {
    extras();
  } catch (error) {
    const area = editor.querySelector('[data-role="extras"]');
    area.setAttribute("aria-invalid", "true");
    document.getElementById(area.getAttribute("aria-describedby")).textContent =
      `Not JSON the editor can read: ${error.message}`;
    status.className = "feedback error";
    status.textContent = "The friction, payloads and base field is not JSON the editor can read; see it marked.";
    area.focus();
    return;
  }
  const robot = collect();
  status.className = "feedback";
  status.textContent = "Deriving the model…";
  try {
    const model = await post("/api/robots/model", { robot });
    // Valid but too large to derive symbolically: its page and lab compute numerically (Newton–Euler).
    const numeric = model.response.status === 422 && model.body?.detail?.[0]?.type === "intractable";
    if (model.response.status === 422 && !numeric) return showErrors(model.body?.detail);
    if (!model.response.ok && !numeric) {
      status.className = "feedback error";
      status.textContent = model.body?.detail ?? `The server answered HTTP ${model.response.status}.`;
      return;
    }
    const link = await post("/api/robots/share", { robot });
    if (!link.response.ok) return showErrors(link.body?.detail);
    status.textContent = numeric
      ? "Too large to derive symbolically: opening its page, computed numerically…"
      : "Derived: opening its page…";
    location.assign(link.body.page);
  } catch {
    status.className = "feedback error";
    status.textContent = "Could not reach the server.";
  }
}

form.addEventListener("submit", (event) => {
  event.preventDefault();
  submit();
});

editor.addEventListener("click", (event) => {
  const button = event.target.closest("button");
  if (!button) return;
  const d = collect();
  if (button.id === "add-joint" && d.joints.length < 6) {
    d.joints.push({ ...NEW_JOINT });
    d.links.push(structuredClone(NEW_LINK));
    render(d);
    editor.querySelectorAll(".joint-row").item(d.joints.length - 1).querySelector("select").focus();
  } else if (button.dataset.remove !== undefined && d.joints.length > 1) {
    const i = Number(button.dataset.remove);
    d.joints.splice(i, 1);
    d.links.splice(i, 1);
    render(d);
    document.getElementById("add-joint").focus();
    status.className = "feedback";
    status.textContent = `Joint ${i + 1} removed.`;
  } else if (button.id === "add-param") {
    const row = parameterRow("", "");
    editor.querySelector(".params").append(row);
    row.querySelector("input").focus();
  }
});

document.getElementById("load-preset").addEventListener("click", () => {
  const name = document.getElementById("start-from").value;
  render(structuredClone(presets[name]));
  clearErrors();
  status.className = "feedback";
  status.textContent = `Loaded the ${name} preset.`;
});

render(structuredClone(presets[document.getElementById("start-from").value]));
