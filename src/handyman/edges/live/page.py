"""The live page: one HTML file with its style and a small plain-JS plot (no CDN: the page
must work offline). It polls ``state.json`` and, where there is a hand, ``frame.png``."""

from __future__ import annotations

__all__ = ["page_html"]

_PAGE = r"""<!doctype html>
<html lang="en"><head><meta charset="utf-8">
<title>handyman __ROLE__: live</title>
<style>
*{box-sizing:border-box}
body{margin:0;font:14px system-ui,sans-serif;background:#1b1d21;color:#e4e4e4}
header{display:flex;align-items:baseline;gap:1em;padding:8px 16px;background:#26292f}
header h1{font-size:18px;margin:0;font-weight:600}
header .note{color:#9aa0a6;font-size:12px}
#conn{margin-left:auto;font-size:12px;padding:2px 8px;border-radius:8px;background:#2e7d32}
#conn.bad{background:#b71c1c}
main{display:grid;grid-template-columns:repeat(4,1fr);gap:10px;padding:10px 16px}
.card{background:#26292f;border-radius:8px;padding:8px 12px;min-width:0}
.card h2{margin:0 0 2px;font-size:12px;font-weight:600;color:#9aa0a6;
  text-transform:uppercase;letter-spacing:.06em}
.big{font-size:30px;font-weight:700;line-height:1.15;white-space:nowrap;overflow:hidden;
  text-overflow:ellipsis}
.sub{color:#9aa0a6;font-size:12px;margin-top:2px}
.wide2{grid-column:span 2}.wide4{grid-column:span 4}
#hand{grid-column:span 2;display:flex;flex-direction:column}
#hand img{width:100%;height:auto;border-radius:4px;background:#000;aspect-ratio:__ASPECT__}
#plotcard{grid-column:span 2}
canvas{width:100%;display:block}
.plot{position:relative}.plot #plot{position:absolute;left:0;top:0}
table{border-collapse:collapse;width:100%}
td{padding:1px 6px 1px 0;white-space:nowrap}td.n{text-align:right;font-variant-numeric:tabular-nums}
.lost{color:#fff;background:#b71c1c;border-radius:6px;padding:0 6px}
.ok{color:#fff;background:#2e7d32;border-radius:6px;padding:0 6px}
.warn{color:#ffb74d}
</style></head><body>
<header><h1>handyman __ROLE__: live view</h1>
<span class="note">state __POLL__ times a second__FRAMENOTE__</span>
<span id="conn">connecting</span></header>
<main>
<div class="card"><h2>Master state</h2><div class="big" id="master">–</div>
<div class="sub" id="master-how"></div></div>
<div class="card"><h2 id="gesture-title">Gesture</h2><div class="big" id="gesture">–</div>
<div class="sub" id="gesture-how"></div></div>
<div class="card"><h2>Slave state</h2><div class="big" id="slave">–</div>
<div class="sub" id="slave-how"></div></div>
<div class="card"><h2>Glove time</h2><div class="big" id="glove">–</div>
<div class="sub" id="glove-how"></div></div>
<div class="card" id="hand"><h2>Hand</h2>__HAND__</div>
<div class="card" id="plotcard"><h2>Task position, last 10 s</h2>
<div class="plot"><canvas id="plotgrid" height="430"></canvas>
<canvas id="plot" height="430"></canvas></div>
<div class="sub">solid: commanded__HANDLINE__</div></div>
<div class="card wide2"><h2>Link</h2><table id="link"></table></div>
<div class="card wide2"><h2>Task position now</h2><table id="task"></table></div>
</main>
<script>
"use strict";
const POLL = __POLL_MS__, FRAME = __FRAME_MS__, WINDOW = 10;
const ROT = ["XR", "YR", "ZR"], TRA = ["XT", "YT", "ZT", "PG"];
const COLOR = {XR: "#ef5350", YR: "#66bb6a", ZR: "#42a5f5",
  XT: "#ef5350", YT: "#66bb6a", ZT: "#42a5f5", PG: "#ffa726"};
let hist = {t: [], task: {}, hand: {}}, next = null, now = 0;
const $ = id => document.getElementById(id);
function text(id, v) { const e = $(id); if (e.textContent !== v) e.textContent = v; }
function age(s) { return s === null ? "never" : s < 1 ? (s * 1000).toFixed(0) + " ms ago"
  : s.toFixed(1) + " s ago"; }
function ms(us) { return (us / 1000).toFixed(2); }
// A table keeps its rows and cells while its labels stay the same: a poll then changes
// only the text that changed (a browser on the robot's machine shares its cores, and
// rebuilding the rows 20 times a second was much of its work).
function table(id, rows) {  // rows: [label, value, class, extra, colour]
  const e = $(id), shape = rows.map(r => r[0] + (r[3] === undefined ? "" : "+")).join("|");
  if (e.dataset.shape !== shape) {
    e.innerHTML = rows.map(r => "<tr><td></td><td class='n'><span></span></td>"
      + (r[3] === undefined ? "" : "<td class='n sub'></td>") + "</tr>").join("");
    rows.forEach((r, i) => {
      const c = e.rows[i].cells[0]; c.textContent = r[0]; if (r[4]) c.style.color = r[4];
    });
    e.dataset.shape = shape;
  }
  rows.forEach((r, i) => {
    const cells = e.rows[i].cells, v = cells[1].firstChild, cls = r[2] || "";
    if (v.textContent !== String(r[1])) v.textContent = r[1];
    if (v.className !== cls) v.className = cls;
    if (r[3] !== undefined && cells[2].textContent !== r[3]) cells[2].textContent = r[3];
  });
}
function signed(v) { return (v >= 0 ? "+" : "") + v.toFixed(1); }
function show(s) {
  const m = s.master;
  text("master", m ? m.short : "–");
  text("master-how", m ? (m.mode_name ? m.mode_name + "; " : "") + m.how
    : "no state word heard yet");
  text("gesture", s.gesture.name || "none yet");
  text("gesture-title", s.gesture.exact ? "Recognised gesture" : "Gesture (implied)");
  text("gesture-how", s.gesture.how);
  if (s.slave) {
    const v = s.slave;
    text("slave", v.short);
    text("slave-how", (v.mode_name ? v.mode_name + "; " : "") + (v.holding
      ? "holding still (not in step with the master)" : "in step with the master")
      + (v.hand ? "; hand: " + v.hand : ""));
  } else {
    text("slave", "–"); text("slave-how", "not known on the master's side: see the slave's page");
  }
  const g = s.glove_time;
  text("glove", g.seconds === null ? "–" : g.seconds.toFixed(1) + " s");
  text("glove-how", (g.exact ? "" : "≈ ") + g.how);
  const l = s.link, warn = n => n ? "warn" : "";
  table("link", s.role === "slave" ? [
    ["datagrams received", l.datagrams],
    ["invalid (dropped)", l.invalid, warn(l.invalid)],
    ["from unknown senders (dropped)", l.unknown_peer, warn(l.unknown_peer)],
    ...(l.rejected === null ? [] : [["rejected (authentication)", l.rejected, warn(l.rejected)]]),
    ["last valid datagram", age(l.last_seen_s)],
    l.last_seen_s === null ? ["link", "no datagram yet"]
      : l.lost ? ["link", "LOST: holding", "lost"] : ["link", "up", "ok"],
    ["times lost", l.losses],
    ...(s.tick === null || s.tick.count === 0 ? [] : [["hand's 1 ms tick, p50 / p99",
      ms(s.tick.p50_us) + " / " + ms(s.tick.p99_us) + " ms", s.tick.p99_us > 1000 ? "warn" : ""]]),
  ] : [
    ["datagrams sent", l.datagrams],
    ["sends failed", l.invalid, warn(l.invalid)],
    s.armed ? ["guard", "armed", "ok"] : ["guard", "disarmed", "lost"],
  ]);
  table("task", ROT.concat(TRA).map(k => {
    const w = s.hand_task ? s.hand_task[k] : null;
    return [k, signed(s.task[k]) + " " + s.units[k], "",
      w === null ? undefined : "hand " + signed(w), COLOR[k]];
  }));
}
function merge(h) {
  now = h.now;
  hist.t = hist.t.concat(h.t);
  for (const k of ROT.concat(TRA)) {
    hist.task[k] = (hist.task[k] || []).concat(h.task[k]);
    if (h.hand_task) hist.hand[k] = (hist.hand[k] || []).concat(h.hand_task[k]);
  }
  let cut = 0;
  while (cut < hist.t.length && hist.t[cut] < now - WINDOW) cut++;
  if (cut) {
    hist.t = hist.t.slice(cut);
    for (const k in hist.task) hist.task[k] = hist.task[k].slice(cut);
    for (const k in hist.hand) hist.hand[k] = hist.hand[k].slice(cut);
  }
  next = h.next;
}
function span(keys) {
  let m = 5;
  for (const k of keys) for (const v of hist.task[k] || []) m = Math.max(m, Math.abs(v));
  for (const k of keys) for (const v of hist.hand[k] || []) m = Math.max(m, Math.abs(v));
  const step = m <= 5 ? 5 : m <= 10 ? 10 : m <= 20 ? 20 : 40;
  return Math.ceil(m / step) * step;
}
// The plot is two canvases: the grid, labels and legend (drawn again only when the size or
// a scale changes) under the lines (drawn every poll).
function grid(ctx, x0, y0, w, h, keys, unit, title, lim) {
  const y = v => y0 + h / 2 - v / lim * h / 2;
  ctx.strokeStyle = "#3a3e45"; ctx.fillStyle = "#9aa0a6"; ctx.lineWidth = 1;
  ctx.font = "11px system-ui,sans-serif"; ctx.textAlign = "right"; ctx.textBaseline = "middle";
  for (const v of [-lim, -lim / 2, 0, lim / 2, lim]) {
    ctx.beginPath(); ctx.moveTo(x0, y(v)); ctx.lineTo(x0 + w, y(v)); ctx.stroke();
    ctx.fillText((v > 0 ? "+" : "") + v, x0 - 4, y(v));
  }
  ctx.textAlign = "center"; ctx.textBaseline = "top";
  for (let s = 0; s <= WINDOW; s += 2) {
    const xs = x0 + w - s / WINDOW * w;
    ctx.beginPath(); ctx.moveTo(xs, y0); ctx.lineTo(xs, y0 + h); ctx.stroke();
    ctx.textAlign = s === WINDOW ? "left" : s ? "center" : "right";  // clear of the y labels
    ctx.fillText(s ? "−" + s + " s" : "now", xs, y0 + h + 3);
  }
  ctx.save(); ctx.translate(x0 - 46, y0 + h / 2); ctx.rotate(-Math.PI / 2);
  ctx.textBaseline = "middle"; ctx.fillText(title + " (" + unit + ")", 0, 0); ctx.restore();
  ctx.textAlign = "left"; ctx.textBaseline = "middle"; ctx.font = "12px system-ui,sans-serif";
  let lx = x0 + 8;
  for (const k of keys) {
    ctx.fillStyle = COLOR[k]; ctx.fillRect(lx, y0 + 8, 14, 3);
    ctx.fillStyle = "#e4e4e4"; ctx.fillText(k, lx + 18, y0 + 10); lx += 52;
  }
}
function lines(ctx, x0, y0, w, h, keys, lim) {
  const y = v => y0 + h / 2 - v / lim * h / 2, x = t => x0 + w + (t - now) / WINDOW * w;
  ctx.save(); ctx.beginPath(); ctx.rect(x0, y0, w, h); ctx.clip();
  for (const [src, dash, width] of [[hist.hand, [4, 3], 1.2], [hist.task, [], 2]]) {
    for (const k of keys) {
      const v = src[k]; if (!v || !v.length) continue;
      ctx.strokeStyle = COLOR[k]; ctx.lineWidth = width; ctx.setLineDash(dash); ctx.beginPath();
      for (let i = 0; i < v.length; i++) {
        const px = x(hist.t[i]), py = y(v[i]);
        if (i) ctx.lineTo(px, py); else ctx.moveTo(px, py);
      }
      ctx.stroke();
    }
  }
  ctx.restore(); ctx.setLineDash([]);
}
let drawn = "";
function canvas(id, w, h, r) {
  const c = $(id);
  if (c.width !== Math.round(w * r)) {
    c.width = Math.round(w * r); c.height = Math.round(h * r); c.style.height = h + "px";
  }
  const ctx = c.getContext("2d"); ctx.setTransform(r, 0, 0, r, 0, 0); ctx.clearRect(0, 0, w, h);
  return ctx;
}
function draw() {
  const r = window.devicePixelRatio || 1, w = $("plot").clientWidth, h = 430;
  const left = 64, pw = w - left - 12, ph = (h - 70) / 2, low = 8 + ph + 36;
  const rot = span(ROT), tra = span(TRA), key = [w, r, rot, tra].join();
  if (key !== drawn) {
    const g = canvas("plotgrid", w, h, r);
    grid(g, left, 8, pw, ph, ROT, "deg", "rotation", rot);
    grid(g, left, low, pw, ph, TRA, "mm", "translation, trigger", tra);
    drawn = key;
  }
  const ctx = canvas("plot", w, h, r);
  lines(ctx, left, 8, pw, ph, ROT, rot);
  lines(ctx, left, low, pw, ph, TRA, tra);
}
function poll() {
  const sent = performance.now();  // one request every POLL ms, however long answers take
  fetch("state.json" + (next === null ? "" : "?since=" + next), {cache: "no-store"})
    .then(r => r.json())
    .then(s => {
      $("conn").className = ""; text("conn", "live"); merge(s.history); show(s); draw();
    })
    .catch(() => { $("conn").className = "bad"; text("conn", "no answer"); })
    .finally(() => setTimeout(poll, Math.max(0, POLL - (performance.now() - sent))));
}
function frame() {
  const img = $("frame"); if (!img) return;
  const next = new Image();
  next.onload = () => { img.src = next.src; setTimeout(frame, FRAME); };
  next.onerror = () => setTimeout(frame, 1000);
  next.src = "frame.png?t=" + Date.now();
}
poll(); frame();
</script></body></html>
"""


def page_html(
    role: str, *, poll: float, frame: float | None, size: tuple[int, int] = (480, 360)
) -> str:
    """The page of ``role`` (``slave`` or ``master``): state polled ``poll`` times a second,
    the hand's frame ``frame`` times a second (None: no hand on this side) at ``size``."""
    w, h = size
    if frame is None:  # the plot takes the hand's place
        hand = "<style>#hand{display:none}#plotcard{grid-column:span 4}</style>"
        frame_note, frame_ms, hand_line = "", 0, ""
    else:
        hand = f'<img id="frame" src="frame.png" width="{w}" height="{h}" alt="the hand">'
        frame_note = f", the hand's picture {frame:g} times a second"
        frame_ms, hand_line = round(1000 / frame), "; dashed: what the hand gave the object"
    values = {
        "__ROLE__": role,
        "__POLL__": f"{poll:g}",
        "__POLL_MS__": str(round(1000 / poll)),
        "__FRAME_MS__": str(frame_ms),
        "__FRAMENOTE__": frame_note,
        "__HAND__": hand,
        "__HANDLINE__": hand_line,
        "__ASPECT__": f"{w}/{h}",
    }
    out = _PAGE
    for key, value in values.items():
        out = out.replace(key, value)
    return out
