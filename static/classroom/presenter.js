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
