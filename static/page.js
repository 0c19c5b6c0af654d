// The exam page's behaviour: the lab follows the exercise being read, answers go to /api/check,
// code examples carry this server's origin and copy with one click. No other host is contacted.

import { initLabs } from "./labs.js";
import { initAnswers } from "./answers.js";

const RENDERED_ORIGIN = document.querySelector("script[data-origin]")?.dataset.origin;

function localizeExamples() {
  if (!RENDERED_ORIGIN || RENDERED_ORIGIN === location.origin) return;
  for (const code of document.querySelectorAll("code.origin")) {
    code.textContent = code.textContent.replaceAll(RENDERED_ORIGIN, location.origin);
  }
}

async function copyText(text) {
  try {
    await navigator.clipboard.writeText(text);
    return true;
  } catch {
    // Clipboard API refused (e.g. not a secure context): select the text for Ctrl+C.
    return false;
  }
}

function initCopyButtons() {
  for (const button of document.querySelectorAll("button.copy")) {
    button.addEventListener("click", async () => {
      const code = document.getElementById(button.dataset.copy);
      if (await copyText(code.textContent)) {
        button.textContent = "Copied";
      } else {
        const range = document.createRange();
        range.selectNodeContents(code);
        const selection = getSelection();
        selection.removeAllRanges();
        selection.addRange(range);
        button.textContent = "Selected: press Ctrl+C";
      }
      setTimeout(() => (button.textContent = "Copy"), 2000);
    });
  }
}

function initPrinting() {
  // Print every solution, then restore what the reader had open.
  let wasOpen = [];
  addEventListener("beforeprint", () => {
    const all = [...document.querySelectorAll("details.solution")];
    wasOpen = all.map((d) => d.open);
    all.forEach((d) => (d.open = true));
  });
  addEventListener("afterprint", () => {
    document.querySelectorAll("details.solution").forEach((d, i) => (d.open = wasOpen[i] ?? d.open));
  });
}

function openSolutionForHash() {
  // A link to a formula inside a closed solution opens that solution.
  const target = location.hash && document.getElementById(location.hash.slice(1));
  const details = target?.closest?.("details.solution");
  if (details) {
    details.open = true;
    target.scrollIntoView();
  }
}

// A formula wider than its box scrolls sideways: only then is it a tab stop (keyboard scrolling),
// named by its step's title. Re-checked when the width changes or a solution opens.
function focusableOverflow() {
  for (const box of document.querySelectorAll(".formula, .minimality, .printed-diff dd")) {
    const scrolls = box.scrollWidth > box.clientWidth + 1 && box.getClientRects().length > 0;
    if (scrolls && !box.hasAttribute("tabindex")) {
      box.setAttribute("tabindex", "0");
      if (box.tagName !== "DD") {
        // A <dd> keeps its own role; a formula box is a named group.
        box.setAttribute("role", "group");
        box.setAttribute("aria-label", box.dataset.title || "table");
      }
    } else if (!scrolls && box.hasAttribute("tabindex")) {
      box.removeAttribute("tabindex");
      box.removeAttribute("role");
      box.removeAttribute("aria-label");
    }
  }
}

function initOverflow() {
  let timer = null;
  const later = () => {
    clearTimeout(timer);
    timer = setTimeout(focusableOverflow, 100);
  };
  addEventListener("resize", later);
  for (const details of document.querySelectorAll("details")) details.addEventListener("toggle", later);
  focusableOverflow();
}

localizeExamples();
initOverflow();
initCopyButtons();
initPrinting();
initAnswers();
initLabs();
addEventListener("hashchange", openSolutionForHash);
openSolutionForHash();
