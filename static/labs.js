// Only the lab of the exercise being read is live: its iframe gets its src, the others are unloaded
// (about:blank), so one Viser client at most runs in the page. The navigation marks that exercise.

const SETTLE_MS = 400; // wait for scrolling to settle before starting a lab

export function initLabs() {
  const sections = [...document.querySelectorAll("section.exercise")];
  const navLinks = new Map(
    [...document.querySelectorAll('nav[aria-label="Exercises"] a')].map((a) => [a.hash.slice(1), a]),
  );
  const visible = new Map(sections.map((s) => [s, 0]));
  let current = null;
  let timer = null;

  function activate(section) {
    for (const other of sections) {
      const lab = other.querySelector("aside.lab");
      const frame = lab?.querySelector("iframe");
      if (!frame) continue;
      if (other === section) {
        if (frame.getAttribute("src") !== frame.dataset.src) frame.src = frame.dataset.src;
        lab.classList.add("live");
      } else if (frame.hasAttribute("src") && frame.getAttribute("src") !== "about:blank") {
        frame.src = "about:blank";
        lab.classList.remove("live");
      }
    }
  }

  function choose() {
    let best = null;
    let bestShare = 0;
    for (const [section, share] of visible) {
      if (share > bestShare) [best, bestShare] = [section, share];
    }
    if (!best || best === current) return;
    current = best;
    for (const [id, link] of navLinks) link.setAttribute("aria-current", String(id === best.id));
    clearTimeout(timer);
    timer = setTimeout(() => activate(current), SETTLE_MS);
  }

  // The share of the viewport each exercise covers, updated as the reader scrolls.
  const observer = new IntersectionObserver(
    (entries) => {
      for (const entry of entries) {
        const covered = entry.intersectionRect.height / Math.max(1, innerHeight);
        visible.set(entry.target, entry.isIntersecting ? covered : 0);
      }
      choose();
    },
    { threshold: [0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1] },
  );
  sections.forEach((s) => observer.observe(s));

  // A hidden tab needs no live lab.
  document.addEventListener("visibilitychange", () => {
    if (document.hidden) activate(null);
    else if (current) activate(current);
  });
}
