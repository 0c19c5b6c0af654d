// The students' switch: the frame shows the shared session (follow) or the student's own lab (explore).
// The explore lab is created fresh on each switch, starting from the presenter's current values.
const PATHS = { follow: "/classroom/follow/", explore: "/classroom/explore/" };
const HINTS = {
  follow: "You see what the presenter shows.",
  explore: "Your own lab, started from the presenter's values. Nothing you do reaches anyone else.",
};
const view = document.getElementById("view");
const hint = document.getElementById("hint");

function show(mode) {
  for (const name of Object.keys(PATHS)) {
    document.getElementById(name).setAttribute("aria-pressed", String(name === mode));
  }
  hint.textContent = HINTS[mode];
  view.title = mode === "follow" ? "The shared lab" : "My own lab";
  view.src = PATHS[mode];
  history.replaceState(null, "", mode === "explore" ? "#explore" : "#");
}

for (const name of Object.keys(PATHS)) {
  document.getElementById(name).addEventListener("click", () => show(name));
}
if (location.hash === "#explore") show("explore");
