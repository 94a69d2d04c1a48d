"use strict";
const ep = JSON.parse(document.getElementById("episode").textContent);
const view = ep.view, look = ep.look, col = ep.colours, fps = ep.frames_per_step;
const lastFrame = ep.frames.length - 1;
const road = document.getElementById("road"), ctx = road.getContext("2d");
road.width = view.width; road.height = view.height;
const slider = document.getElementById("slider"), playButton = document.getElementById("play");
const speedSelect = document.getElementById("speed"), timeline = document.getElementById("timeline");
slider.max = ep.steps.length;
let frame = 0, timer = null;

// The camera of frame f (origin [m], computed by the renderer) at the page's scaling.
function camera(f) { return { ox: ep.cameras[f][0], oy: ep.cameras[f][1], s: view.scaling }; }

function drawRoad(cam) {
  ctx.fillStyle = col.road;
  ctx.fillRect(0, 0, view.width, view.height);
  ctx.strokeStyle = col.marking;
  ctx.lineWidth = Math.max(1, Math.floor(look.stripe_width * cam.s));
  ctx.lineCap = "butt";
  ctx.beginPath();
  const m = ep.markings;
  for (let i = 0; i < m.length; i += 4) {
    ctx.moveTo((m[i] - cam.ox) * cam.s, (m[i + 1] - cam.oy) * cam.s);
    ctx.lineTo((m[i + 2] - cam.ox) * cam.s, (m[i + 3] - cam.oy) * cam.s);
  }
  ctx.stroke();
}

function drawVehicle(cam, v) {
  if (v.obstacle) return drawObstacle(cam, v);
  const body = v.crashed ? col.crashed : v.ego ? col.ego : v.linear ? col.linear : col.other;
  const light = v.crashed ? col.crashed_light : v.ego ? col.ego_light : v.linear ? col.linear_light : col.other_light;
  const hl = look.length / 2, hw = look.width / 2, px = 1 / cam.s;
  ctx.save();
  ctx.translate((v.x - cam.ox) * cam.s, (v.y - cam.oy) * cam.s);
  ctx.rotate(v.heading);
  ctx.scale(cam.s, cam.s);
  const rect = (f0, f1, r0, r1, c) => { ctx.fillStyle = c; ctx.fillRect(f0, r0, f1 - f0, r1 - r0); };
  rect(-hl, hl, -hw, hw, col.outline);
  rect(-hl + px, hl - px, -hw + px, hw - px, body);
  const back = hl - px - look.headlight_length, span = look.headlight_width * hw;
  rect(back, hl - px, -hw + px, -hw + px + span, light);
  rect(back, hl - px, hw - px - span, hw - px, light);
  ctx.restore();
}

function drawObstacle(cam, v) {
  const h = look.obstacle_size / 2, px = 1 / cam.s;
  ctx.save();
  ctx.translate((v.x - cam.ox) * cam.s, (v.y - cam.oy) * cam.s);
  ctx.rotate(v.heading);
  ctx.scale(cam.s, cam.s);
  ctx.fillStyle = col.outline; ctx.fillRect(-h, -h, 2 * h, 2 * h);
  ctx.fillStyle = v.crashed ? col.crashed : col.obstacle; ctx.fillRect(-h + px, -h + px, 2 * h - 2 * px, 2 * h - 2 * px);
  ctx.restore();
}

function vehicles(f) {
  const row = ep.frames[f], out = [];
  for (let i = 0; i < row.length; i += 4)
    out.push({ x: row[i], y: row[i + 1], heading: row[i + 2], ego: (row[i + 3] & 1) !== 0, crashed: (row[i + 3] & 2) !== 0,
               obstacle: (row[i + 3] & 4) !== 0, linear: (row[i + 3] & 8) !== 0 });
  return out;
}

// Decision k runs over frames k*fps+1 .. (k+1)*fps; frame 0 shows decision 0.
function decisionAt(f) { return Math.min(ep.steps.length - 1, Math.max(0, Math.ceil(f / fps) - 1)); }

const sourceColour = { agent: "#6a8caf", expert: "#9b59b6", memory: "#e67e22", shield: "#c0392b" };
function drawTimeline() {
  const n = Math.max(1, ep.steps.length), w = Math.max(view.width, n), h = timeline.height;
  timeline.width = w;
  const tc = timeline.getContext("2d");
  tc.fillStyle = "#fff"; tc.fillRect(0, 0, w, h);
  ep.steps.forEach((s, k) => {
    const x0 = Math.floor(k * w / n), x1 = Math.floor((k + 1) * w / n);
    const risk = s.risk === null ? 1 : Math.min(1, Math.max(0.08, s.risk));
    tc.fillStyle = sourceColour[s.source] || "#999";
    tc.fillRect(x0, h - 4 - risk * (h - 6), Math.max(1, x1 - x0 - 1), risk * (h - 6));
    if (s.crashed) { tc.fillStyle = "#000"; tc.fillRect(x0, h - 3, Math.max(1, x1 - x0), 3); }
  });
  const k = decisionAt(frame);
  tc.strokeStyle = "#000"; tc.lineWidth = 2;
  tc.strokeRect(Math.floor(k * w / n), 1, Math.max(2, Math.floor(w / n)), h - 2);
}

function fmt(v, d) { return v === null || v === undefined ? "\u2014" : v.toFixed(d); }
function show(id, text) { document.getElementById(id).textContent = text; }

function draw() {
  const vs = vehicles(frame), cam = camera(frame);
  drawRoad(cam);
  for (let i = vs.length - 1; i >= 0; i--) drawVehicle(cam, vs[i]);
  slider.value = Math.floor(frame / fps);
  const seconds = frame / ep.sim_hz;
  show("position", "t = " + seconds.toFixed(2) + " s, frame " + frame + " / " + lastFrame);
  drawTimeline();
  if (ep.steps.length === 0) return;
  const k = decisionAt(frame), s = ep.steps[k];
  let total = 0;
  for (let i = 0; i <= k; i++) total += ep.steps[i].reward;
  show("i-step", (k + 1) + " / " + ep.steps.length);
  show("i-action", s.action + (s.proposed ? "  (proposed " + s.proposed + ")" : ""));
  show("i-source", s.source + (s.note ? ": " + s.note : ""));
  show("i-risk", fmt(s.risk, 3));
  show("i-reward", fmt(s.reward, 3) + "  (episode so far " + total.toFixed(2) + ")");
  show("i-speed", fmt(s.speed, 1) + " m/s");
  const last = ep.steps[ep.steps.length - 1];
  show("i-outcome", ep.steps.length + " steps, " + (last.crashed ? "ends in a collision" : "no collision") +
       ", total reward " + ep.steps.reduce((a, x) => a + x.reward, 0).toFixed(2));
  show("scene", s.scene || "(none recorded)");
}

function pause() { clearTimeout(timer); timer = null; playButton.textContent = "Play"; }
function tick() {
  if (frame >= lastFrame) { pause(); return; }
  frame++;
  draw();
  timer = setTimeout(tick, 1000 / (ep.sim_hz * Number(speedSelect.value)));
}
function play() {
  if (frame >= lastFrame) frame = 0;
  playButton.textContent = "Pause";
  clearTimeout(timer);
  timer = setTimeout(tick, 1000 / (ep.sim_hz * Number(speedSelect.value)));
}
function seek(f) { frame = Math.max(0, Math.min(lastFrame, f)); draw(); }

playButton.addEventListener("click", () => (timer === null ? play() : pause()));
slider.addEventListener("input", () => { pause(); seek(Number(slider.value) * fps); });
timeline.addEventListener("click", (e) => {
  const r = timeline.getBoundingClientRect();
  pause();
  seek(Math.floor((e.clientX - r.left) / r.width * ep.steps.length) * fps);
});
document.addEventListener("keydown", (e) => {
  if (e.key === " ") { e.preventDefault(); timer === null ? play() : pause(); }
  else if (e.key === "ArrowRight") { pause(); seek(frame + 1); }
  else if (e.key === "ArrowLeft") { pause(); seek(frame - 1); }
});

const start = /frame=(\d+)/.exec(location.hash);
seek(start ? Number(start[1]) : 0);
if (/play/.test(location.hash)) play();
