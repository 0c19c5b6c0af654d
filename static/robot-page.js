// A robot's page: a formula, table or coefficient wider than its box scrolls sideways, and only then
// is it a tab stop (keyboard scrolling), named by its step's title. Re-checked on resize and toggle.

const SCROLLERS = ".formula, .table-box, .coef, .snippet pre";

function label(box) {
  if (box.dataset.title) return box.dataset.title;
  if (box.matches(".snippet pre")) return `${box.parentElement.querySelector(".snippet-head span").textContent} example`;
  return box.querySelector("caption")?.textContent || "formula";
}

function focusableOverflow() {
  for (const box of document.querySelectorAll(SCROLLERS)) {
    const scrolls = box.scrollWidth > box.clientWidth + 1 && box.getClientRects().length > 0;
    if (scrolls && !box.hasAttribute("tabindex")) {
      box.setAttribute("tabindex", "0");
      box.setAttribute("role", "group");
      box.setAttribute("aria-label", label(box));
    } else if (!scrolls && box.hasAttribute("tabindex")) {
      box.removeAttribute("tabindex");
      box.removeAttribute("role");
      box.removeAttribute("aria-label");
    }
  }
}

let timer = null;
const later = () => {
  clearTimeout(timer);
  timer = setTimeout(focusableOverflow, 100);
};
addEventListener("resize", later);
for (const details of document.querySelectorAll("details")) details.addEventListener("toggle", later);
focusableOverflow();
