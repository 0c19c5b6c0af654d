// The presenter's header: how many students follow or explore, refreshed every few seconds.
const room = document.getElementById("room");

async function refresh() {
  try {
    const r = await fetch("/classroom/status", { cache: "no-store" });
    const s = await r.json();
    room.textContent = `${s.followers} following · ${s.explorers} exploring · ${s.connections} of ${s.max_connections} places taken`;
  } catch {
    room.textContent = "room status unavailable";
  }
}
refresh();
setInterval(refresh, 5000);

// The address box stays as the presenter left it (collapsed once the room has joined).
const box = document.getElementById("join-box");
if (box) {
  if (localStorage.getItem("rplab.classroom.join") === "closed") box.open = false;
  box.addEventListener("toggle", () => localStorage.setItem("rplab.classroom.join", box.open ? "open" : "closed"));
}
