// An exam exercise whose type the page does not compute itself: opening its solution posts the
// exercise's own API call (the one shown to copy) to this server and shows the answer, with units.

const SHOWN = [
  ["dq", "q̇", "velocity"],
  ["ddq", "q̈", "acceleration"],
  ["tau", "τ", "torque"],
];

function number(value, unit) {
  const span = document.createElement("span");
  span.className = "number";
  span.dataset.value = String(value);
  span.textContent = String(Number(value.toPrecision(6)));
  return [span, ` ${unit}`];
}

async function ask(box) {
  const body = document.getElementById(box.dataset.body).textContent;
  const units = JSON.parse(box.dataset.units);
  box.textContent = "Asking the server…";
  try {
    const response = await fetch(box.dataset.route, {
      method: "POST",
      headers: { "Content-Type": "application/json" },
      body,
    });
    const answer = await response.json().catch(() => null);
    if (!response.ok || !answer) {
      box.textContent = `The server refused this call (HTTP ${response.status}).`;
      return;
    }
    const list = document.createElement("ul");
    for (const [key, symbol, kind] of SHOWN) {
      if (!Array.isArray(answer[key])) continue;
      const item = document.createElement("li");
      item.dataset.key = key;
      item.append(`${symbol} (${kind}): `);
      answer[key].forEach((v, i) => {
        if (i) item.append(", ");
        item.append(...number(v, units[key][i]));
      });
      list.append(item);
    }
    box.replaceChildren(list);
  } catch {
    box.textContent = "Could not reach the server.";
  }
}

for (const box of document.querySelectorAll(".computed[data-route]")) {
  const details = box.closest("details");
  details.addEventListener("toggle", () => {
    if (details.open && !box.dataset.asked) {
      box.dataset.asked = "1";
      ask(box);
    }
  });
}
