#include "output/viewer_page.h"

namespace tvcast {

namespace {

// The page; DATA_JSON is replaced by the animation's data.
const char* kPage = R"HTML(<!doctype html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<meta name="generator" content="tvcast">
<title>tvcast viewer</title>
<style>
  :root { color-scheme: dark; --fg: #e8e8e8; --dim: #9a9a9a; --bg: #111; --panel: #1c1c1c; --accent: #f0a030; }
  body { margin: 0; background: var(--bg); color: var(--fg); font: 14px/1.4 system-ui, sans-serif; }
  main { max-width: 980px; margin: 0 auto; padding: 16px; }
  h1 { font-size: 20px; margin: 0 0 12px; font-weight: 600; }
  #stage { background: #000; display: flex; justify-content: center; border-radius: 6px; overflow: hidden; }
  #frame { max-width: 100%; height: auto; image-rendering: auto; display: block; }
  #controls, #timeline { display: flex; align-items: center; gap: 10px; margin-top: 10px; flex-wrap: wrap; }
  button, select { background: var(--panel); color: var(--fg); border: 1px solid #444; border-radius: 4px;
                   padding: 5px 12px; font: inherit; cursor: pointer; }
  button:hover, select:hover { border-color: var(--accent); }
  #slider { flex: 1; min-width: 200px; accent-color: var(--accent); }
  #time { min-width: 210px; font-variant-numeric: tabular-nums; }
  #bars { display: flex; gap: 24px; flex-wrap: wrap; margin-top: 16px; }
  .bar { min-width: 220px; }
  .bar .ramp { height: 14px; border-radius: 3px; border: 1px solid #333; }
  .bar .ends { display: flex; justify-content: space-between; color: var(--dim); font-variant-numeric: tabular-nums; }
  table { border-collapse: collapse; margin-top: 16px; }
  td { padding: 2px 14px 2px 0; vertical-align: top; }
  td:first-child { color: var(--dim); }
  footer { margin-top: 18px; color: var(--dim); font-size: 12px; }
</style>
</head>
<body>
<main>
  <h1 id="title"></h1>
  <div id="stage"><img id="frame" alt="animation frame"></div>
  <div id="controls">
    <button id="prev" title="previous frame (left arrow)">&#9664; step</button>
    <button id="play" title="play or pause (space)">Play</button>
    <button id="next" title="next frame (right arrow)">step &#9654;</button>
    <label>speed <select id="speed">
      <option value="0.25">0.25&times;</option><option value="0.5">0.5&times;</option>
      <option value="1" selected>1&times;</option><option value="2">2&times;</option><option value="4">4&times;</option>
    </select></label>
    <label title="show each frame for a time proportional to its real duration">
      <input type="checkbox" id="truetime"> real frame durations</label>
  </div>
  <div id="timeline">
    <input type="range" id="slider" min="0" max="0" step="1" value="0" aria-label="frame">
    <output id="time" for="slider"></output>
  </div>
  <div id="bars"></div>
  <table id="settings"></table>
  <footer>Written by tvcast. Keys: space plays or pauses, left and right arrows step.</footer>
</main>
<script>
"use strict";
const DATA = DATA_JSON;
(function () {
  const $ = (id) => document.getElementById(id);
  const img = $("frame"), slider = $("slider"), time = $("time"), play = $("play"), speed = $("speed");
  const truetime = $("truetime");
  const n = DATA.frames.length;
  let current = 0, timer = null;
  document.title = DATA.title + " \u2014 tvcast viewer";
  $("title").textContent = DATA.title;
  slider.max = String(Math.max(n - 1, 0));
  // Preload every frame, so that playing does not stall on the first pass.
  const cache = DATA.frames.map((f) => { const i = new Image(); i.src = f.file; return i; });

  function bars(set) {
    const box = $("bars");
    box.replaceChildren();
    for (const b of DATA.bars[set] || []) {
      const div = document.createElement("div");
      div.className = "bar";
      const name = document.createElement("div");
      name.textContent = b.label + (b.units ? " (" + b.units + ")" : "");
      const ramp = document.createElement("div");
      ramp.className = "ramp";
      ramp.style.background = "linear-gradient(to right, " + b.gradient.join(", ") + ")";
      const ends = document.createElement("div");
      ends.className = "ends";
      const lo = document.createElement("span"), hi = document.createElement("span");
      lo.textContent = String(b.lo);
      hi.textContent = String(b.hi);
      ends.append(lo, hi);
      div.append(name, ramp, ends);
      box.append(div);
    }
  }
  let shownBars = -1;
  function show(k) {
    if (n === 0) return;
    current = ((k % n) + n) % n;
    const f = DATA.frames[current];
    img.src = cache[current].src;
    img.dataset.frame = String(current);
    slider.value = String(current);
    time.value = f.label;
    time.textContent = f.label;
    if (f.bars !== shownBars) { bars(f.bars); shownBars = f.bars; }
  }
  // How long frame k stays, in ms, at the chosen speed.
  function delay(k) {
    const base = 1000 / DATA.fps / Number(speed.value);
    if (!truetime.checked) return base;
    const mean = DATA.frames.reduce((s, f) => s + f.duration_s, 0) / n;
    return base * DATA.frames[k].duration_s / mean;
  }
  function tick() { show(current + 1); timer = setTimeout(tick, delay(current)); }
  function setPlaying(on) {
    if (on && timer === null && n > 1) { timer = setTimeout(tick, delay(current)); }
    if (!on && timer !== null) { clearTimeout(timer); timer = null; }
    play.textContent = timer !== null ? "Pause" : "Play";
    play.setAttribute("aria-pressed", String(timer !== null));
  }
  play.addEventListener("click", () => setPlaying(timer === null));
  $("prev").addEventListener("click", () => { setPlaying(false); show(current - 1); });
  $("next").addEventListener("click", () => { setPlaying(false); show(current + 1); });
  slider.addEventListener("input", () => { setPlaying(false); show(Number(slider.value)); });
  document.addEventListener("keydown", (e) => {
    if (e.target === speed) return;
    if (e.key === "ArrowRight") { setPlaying(false); show(current + 1); e.preventDefault(); }
    else if (e.key === "ArrowLeft") { setPlaying(false); show(current - 1); e.preventDefault(); }
    else if (e.key === " ") { setPlaying(timer === null); e.preventDefault(); }
  });

  const rows = DATA.settings.slice();
  if (DATA.video) rows.push(["video", DATA.video]);
  if (DATA.timings) {
    const t = DATA.timings, total = t.frames_s.reduce((s, x) => s + x, t.preprocess_s);
    rows.push(["pre-processing", t.preprocess_s.toFixed(3) + " s"]);
    rows.push(["frames", t.frames_s.length + " in " + (total - t.preprocess_s).toFixed(3) + " s (" +
               (t.frames_s.length > 1 ? "first " + t.frames_s[0].toFixed(3) + " s, then " +
                ((total - t.preprocess_s - t.frames_s[0]) / (t.frames_s.length - 1)).toFixed(4) + " s each" : "") + ")"]);
  }
  const table = $("settings");
  for (const [k, v] of rows) {
    const tr = document.createElement("tr"), a = document.createElement("td"), b = document.createElement("td");
    a.textContent = k;
    b.textContent = String(v);
    tr.append(a, b);
    table.append(tr);
  }
  show(0);
  window.tvcastViewer = { get frame() { return current; }, get playing() { return timer !== null; }, frames: n };
})();
</script>
</body>
</html>
)HTML";

}  // namespace

std::string viewerPage(const nlohmann::json& data) {
  // JSON inside <script>: "</" would end the element, so it is written "<\/".
  std::string json = data.dump();
  for (std::size_t p = 0; (p = json.find("</", p)) != std::string::npos; p += 3) json.replace(p, 2, "<\\/");
  std::string page = kPage;
  const std::string key = "DATA_JSON";
  page.replace(page.find(key), key.size(), json);
  return page;
}

}  // namespace tvcast
