// The ballooncomp replay page: draws the data in #replay-data with Plotly (inlined above).
// Positions are kept in cube units and shown in the site's units (km, m MSL) where it has one.
"use strict";

const DATA = JSON.parse(document.getElementById("replay-data").textContent);
const COLOURS = ["#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2",
  "#17becf", "#bcbd22", "#7f7f7f"];
const AREA_COLOURS = { scoring: "rgba(44,160,44,0.18)", prohibited: "rgba(214,39,40,0.2)",
  airspace: "rgba(148,103,189,0.18)" };
const state = { scene: 0, step: 0, playing: false, timer: null, traces: null };

function current() { return DATA.scenes[state.scene]; }

// Plotly reads a few HTML tags in trace names (links among them): names from shared files are
// shown as text, never as markup. (Tables are filled with textContent.)
function plain(text) { return String(text).replace(/&/g, "&amp;").replace(/</g, "&lt;").replace(/>/g, "&gt;"); }

// ------------------------------------------------------------------ units
function units(scene) {
  const site = scene.site;
  if (!site) {
    return {
      x: (v) => v, y: (v) => v, z: (v) => v, wind: (w) => w,
      xLabel: "x", yLabel: "y", zLabel: "z", windUnit: "cube units/step",
      time: (k) => `step ${k}`, digits: 3,
    };
  }
  const depth = site.ceiling_m - site.floor_m;
  const windScale = site.size_m / site.step_s;
  return {
    x: (v) => (v * site.size_m) / 1000, y: (v) => (v * site.size_m) / 1000,
    z: (v) => site.floor_m + v * depth, wind: (w) => w * windScale,
    xLabel: "km east", yLabel: "km north", zLabel: "m above sea level", windUnit: "m/s",
    time: (k) => `step ${k} · ${((k * site.step_s) / 60).toFixed(1)} min`, digits: 2,
    site,
  };
}

// the position of balloon b at step k: its last point once its flight has ended
function pointAt(balloon, k) { return balloon.track[Math.min(k, balloon.track.length - 1)]; }

function windsAt(scene, k) {
  let index = 0;
  for (let i = 0; i < scene.wind_steps.length; i += 1) if (scene.wind_steps[i] <= k) index = i;
  return scene.winds[index];
}

// ------------------------------------------------------------------ traces
function windSegments(scene, winds, u, scale, project) {
  const xs = [], ys = [], zs = [];
  scene.stations.forEach((s, i) => {
    const [a, b, c] = project(s, [s[0] + winds[i][0] * scale, s[1] + winds[i][1] * scale, s[2]]);
    xs.push(a[0], b[0], null); ys.push(a[1], b[1], null); zs.push(a[2], b[2], null);
  });
  return { xs, ys, zs };
}

function windScale(scene) {
  let strongest = 1e-12;
  scene.winds.forEach((table) => table.forEach(([a, b]) => {
    strongest = Math.max(strongest, Math.hypot(a, b));
  }));
  return 0.1 / strongest; // the strongest wind as an arrow a tenth of the area long
}

function ringPoints(center, radius, z, u) {
  const xs = [], ys = [], zs = [];
  for (let i = 0; i <= 48; i += 1) {
    const t = (2 * Math.PI * i) / 48;
    xs.push(u.x(center[0] + radius * Math.cos(t)));
    ys.push(u.y(center[1] + radius * Math.sin(t)));
    zs.push(u.z(z));
  }
  xs.push(null); ys.push(null); zs.push(null);
  return { xs, ys, zs };
}

function build() {
  const scene = current();
  const u = units(scene);
  const scale = windScale(scene);
  const project3d = (a, b) => [[u.x(a[0]), u.y(a[1]), u.z(a[2])], [u.x(b[0]), u.y(b[1]), u.z(b[2])]];
  const winds = windSegments(scene, windsAt(scene, 0), u, scale, project3d);
  const data3d = [
    { type: "scatter3d", mode: "markers", name: "wind stations", hoverinfo: "skip",
      x: scene.stations.map((s) => u.x(s[0])), y: scene.stations.map((s) => u.y(s[1])),
      z: scene.stations.map((s) => u.z(s[2])), marker: { size: 2, color: "#1f77b4" } },
    { type: "scatter3d", mode: "lines", name: "wind", x: winds.xs, y: winds.ys, z: winds.zs,
      line: { color: "#1f77b4", width: 3 }, hoverinfo: "skip" },
    { type: "scatter3d", mode: "markers", name: "goals",
      x: scene.goals.map((g) => u.x(g[0])), y: scene.goals.map((g) => u.y(g[1])),
      z: scene.goals.map((g) => u.z(g[2])), marker: { size: 5, color: "#2ca02c", symbol: "diamond" } },
  ];
  const rings = { xs: [], ys: [], zs: [] };
  scene.areas.forEach((area) => {
    const parts = area.kind === "cylinder"
      ? [ringPoints(area.center, area.radius, area.floor, u), ringPoints(area.center, area.radius, area.ceiling, u)]
      : [0, 1].map((level) => {
        const [x0, y0, z0] = area.low, [x1, y1, z1] = area.high, z = level ? z1 : z0;
        return { xs: [x0, x1, x1, x0, x0].map(u.x).concat([null]),
          ys: [y0, y0, y1, y1, y0].map(u.y).concat([null]), zs: Array(5).fill(u.z(z)).concat([null]) };
      });
    parts.forEach((p) => { rings.xs.push(...p.xs); rings.ys.push(...p.ys); rings.zs.push(...p.zs); });
  });
  data3d.push({ type: "scatter3d", mode: "lines", name: "areas", x: rings.xs, y: rings.ys, z: rings.zs,
    line: { color: "#9467bd", width: 2 }, hoverinfo: "skip" });
  const mapWinds = windSegments(scene, windsAt(scene, 0), u, scale, project3d);
  const dataMap = [
    { type: "scatter", mode: "lines", name: "wind", x: mapWinds.xs, y: mapWinds.ys,
      line: { color: "#1f77b4", width: 1.5 }, hoverinfo: "skip", showlegend: false },
    { type: "scatter", mode: "markers", name: "goals", showlegend: false,
      x: scene.goals.map((g) => u.x(g[0])), y: scene.goals.map((g) => u.y(g[1])),
      marker: { size: 11, color: "#2ca02c", symbol: "star" } },
  ];
  const first = { d3: data3d.length, map: dataMap.length };
  scene.balloons.forEach((b, i) => {
    const colour = COLOURS[i % COLOURS.length];
    data3d.push({ type: "scatter3d", mode: "lines", name: plain(b.name), x: [], y: [], z: [],
      line: { color: colour, width: 4 }, hoverinfo: "skip" });
    data3d.push({ type: "scatter3d", mode: "markers", name: plain(`${b.name} now`), x: [], y: [], z: [],
      marker: { size: 5, color: colour }, showlegend: false });
    data3d.push({ type: "scatter3d", mode: "markers", name: plain(`${b.name} marks`), x: [], y: [], z: [],
      marker: { size: 4, color: colour, symbol: "x" }, showlegend: false });
    dataMap.push({ type: "scatter", mode: "lines", name: plain(b.name), x: [], y: [],
      line: { color: colour, width: 2 }, hoverinfo: "skip" });
    dataMap.push({ type: "scatter", mode: "markers", name: plain(`${b.name} now`), x: [], y: [],
      marker: { size: 9, color: colour }, showlegend: false });
    dataMap.push({ type: "scatter", mode: "markers", name: plain(`${b.name} marks`), x: [], y: [],
      marker: { size: 9, color: colour, symbol: "x" }, showlegend: false });
  });
  state.traces = first;
  const shapes = [];
  (scene.radii || []).forEach((r, i) => {
    const g = scene.goals[i];
    shapes.push({ type: "circle", xref: "x", yref: "y", x0: u.x(g[0] - r), x1: u.x(g[0] + r),
      y0: u.y(g[1] - r), y1: u.y(g[1] + r), fillcolor: "rgba(44,160,44,0.25)", line: { width: 0 } });
  });
  scene.areas.forEach((area) => {
    const fill = AREA_COLOURS[area.role] || "rgba(127,127,127,0.18)";
    if (area.kind === "cylinder") {
      const [x, y] = area.center, r = area.radius;
      shapes.push({ type: "circle", x0: u.x(x - r), x1: u.x(x + r), y0: u.y(y - r), y1: u.y(y + r),
        fillcolor: fill, line: { width: 1, color: fill } });
    } else {
      shapes.push({ type: "rect", x0: u.x(area.low[0]), x1: u.x(area.high[0]), y0: u.y(area.low[1]),
        y1: u.y(area.high[1]), fillcolor: fill, line: { width: 1, color: fill } });
    }
  });
  const span = [u.x(-0.02), u.x(1.02)];
  const layout3d = {
    margin: { l: 0, r: 0, t: 30, b: 0 }, title: { text: "3-D (drag to turn, scroll to zoom)", font: { size: 13 } },
    showlegend: true, legend: { x: 0, y: 1 }, uirevision: "keep",
    scene: { xaxis: { title: { text: u.xLabel }, range: span }, yaxis: { title: { text: u.yLabel }, range: span },
      zaxis: { title: { text: u.zLabel }, range: [u.z(0), u.z(1)] }, aspectmode: "manual",
      aspectratio: { x: 1, y: 1, z: 0.6 } },
  };
  const layoutMap = {
    margin: { l: 50, r: 10, t: 30, b: 40 }, title: { text: "from above", font: { size: 13 } },
    xaxis: { title: { text: u.xLabel }, range: span, constrain: "domain" },
    yaxis: { title: { text: u.yLabel }, range: span, scaleanchor: "x" }, shapes, showlegend: false,
    uirevision: "keep",
  };
  const config = { responsive: true, displaylogo: false };
  Plotly.newPlot("view3d", data3d, layout3d, config);
  Plotly.newPlot("viewmap", dataMap, layoutMap, config);
  const slider = document.getElementById("step");
  slider.max = String(scene.steps);
  const notes = [];
  if (scene.randomised) notes.push("The wind is randomised per episode: shown as the scenario gives it, before the draw.");
  if (scene.members > 1) notes.push(`An ensemble of ${scene.members} winds: the arrows show member 1; each balloon's felt wind is the member it flew (found from its track).`);
  document.getElementById("note").textContent = notes.join(" ");
  buildTables(scene);
  show(Math.min(state.step, scene.steps));
}

// ------------------------------------------------------------------ tables
function cell(row, text, cls) {
  const td = document.createElement("td");
  td.textContent = text;
  if (cls) td.className = cls;
  row.appendChild(td);
  return td;
}

function tableOf(id, header, rows) {
  const table = document.getElementById(id);
  table.innerHTML = "";
  const head = table.createTHead().insertRow();
  header.forEach((h) => { const th = document.createElement("th"); th.textContent = h; head.appendChild(th); });
  const body = table.createTBody();
  rows.forEach((r) => { const tr = body.insertRow(); r.forEach((v) => cell(tr, v)); });
  return table;
}

function buildTables(scene) {
  const u = units(scene);
  tableOf("balloons", ["balloon", "status", `position (${u.site ? "km E, km N" : "x, y"})`,
    `altitude (${u.site ? "m" : "z"})`, `wind felt (${u.windUnit})`, "result"],
  scene.balloons.map((b) => [b.name, "", "", "", "", ""]));
  const flight = document.getElementById("flight-block");
  if (scene.table) {
    flight.hidden = false;
    tableOf("flight-table", ["rank", ...scene.table.header], scene.table.rows.map((r, i) => [
      String(i + 1), r[0], "", ""]));
  } else {
    flight.hidden = true;
  }
  const standings = document.getElementById("standings-block");
  if (DATA.standings) {
    standings.hidden = false;
    tableOf("standings", DATA.standings.header, DATA.standings.rows);
  } else {
    standings.hidden = true;
  }
}

function direction(u, v) { return ((Math.atan2(-u, -v) * 180) / Math.PI + 360) % 360; }

function show(k) {
  const scene = current();
  const u = units(scene);
  state.step = k;
  document.getElementById("step").value = String(k);
  document.getElementById("time").textContent = `${u.time(k)} of ${scene.steps}`;
  const winds = windsAt(scene, k);
  const scale = windScale(scene);
  const project = (a, b) => [[u.x(a[0]), u.y(a[1]), u.z(a[2])], [u.x(b[0]), u.y(b[1]), u.z(b[2])]];
  const segments = windSegments(scene, winds, u, scale, project);
  const up3 = { x: [segments.xs], y: [segments.ys], z: [segments.zs] };
  const upMap = { x: [segments.xs], y: [segments.ys] };
  const idx3 = [1], idxMap = [0];
  const rows = document.getElementById("balloons").tBodies[0].rows;
  scene.balloons.forEach((b, i) => {
    const upto = b.track.slice(0, Math.min(k, b.track.length - 1) + 1);
    const p = pointAt(b, k);
    const marks = b.marks.filter((m) => m.step <= k);
    const base3 = state.traces.d3 + 3 * i, baseMap = state.traces.map + 3 * i;
    up3.x.push(upto.map((q) => u.x(q[0])), [u.x(p[0])], marks.map((m) => u.x(m.point[0])));
    up3.y.push(upto.map((q) => u.y(q[1])), [u.y(p[1])], marks.map((m) => u.y(m.point[1])));
    up3.z.push(upto.map((q) => u.z(q[2])), [u.z(p[2])], marks.map((m) => u.z(m.point[2])));
    upMap.x.push(upto.map((q) => u.x(q[0])), [u.x(p[0])], marks.map((m) => u.x(m.point[0])));
    upMap.y.push(upto.map((q) => u.y(q[1])), [u.y(p[1])], marks.map((m) => u.y(m.point[1])));
    idx3.push(base3, base3 + 1, base3 + 2);
    idxMap.push(baseMap, baseMap + 1, baseMap + 2);
    const ended = k >= b.end;
    const felt = b.felt[Math.min(k, b.felt.length - 1)];
    const [wu, wv] = [u.wind(felt[0]), u.wind(felt[1])];
    const r = rows[i].cells;
    r[1].textContent = ended ? b.outcome.replace("_", " ") : "flying";
    r[2].textContent = `${u.x(p[0]).toFixed(u.digits)}, ${u.y(p[1]).toFixed(u.digits)}`;
    r[2].dataset.x = String(p[0]); r[2].dataset.y = String(p[1]); r[2].dataset.z = String(p[2]);
    r[3].textContent = u.site ? u.z(p[2]).toFixed(0) : p[2].toFixed(3);
    r[4].textContent = ended ? "—" : `from ${direction(wu, wv).toFixed(0)}° at ${Math.hypot(wu, wv).toFixed(u.site ? 1 : 4)}`;
    r[5].textContent = ended ? b.result_text : "";
  });
  Plotly.restyle("view3d", up3, idx3);
  Plotly.restyle("viewmap", upMap, idxMap);
  if (scene.table) {
    const body = document.getElementById("flight-table").tBodies[0].rows;
    scene.table.rows.forEach((row, i) => {
      const balloon = scene.balloons.find((b) => b.name === row[0]);
      const ended = !balloon || k >= balloon.end;
      body[i].cells[2].textContent = ended ? row[2] : "flying";
      body[i].cells[3].textContent = ended ? String(row[3]) : "";
    });
  }
}

// ------------------------------------------------------------------ controls
function play() {
  const button = document.getElementById("play");
  if (state.playing) {
    clearInterval(state.timer); state.playing = false; button.textContent = "▶ play"; return;
  }
  state.playing = true; button.textContent = "❚❚ pause";
  if (state.step >= current().steps) show(0);
  const speed = Number(document.getElementById("speed").value);
  state.timer = setInterval(() => {
    if (state.step >= current().steps) { play(); return; }
    show(state.step + 1);
  }, 200 / speed);
}

function setup() {
  document.getElementById("title").textContent = DATA.title;
  const select = document.getElementById("scene");
  DATA.scenes.forEach((s, i) => {
    const option = document.createElement("option");
    option.value = String(i);
    option.textContent = `${s.name} (${s.task})`;
    select.appendChild(option);
  });
  select.addEventListener("change", () => { state.scene = Number(select.value); state.step = 0; build(); });
  document.getElementById("step").addEventListener("input", (e) => show(Number(e.target.value)));
  document.getElementById("play").addEventListener("click", play);
  document.getElementById("speed").addEventListener("change", () => { if (state.playing) { play(); play(); } });
  build();
  // For tests and scripts: move the replay, read what is drawn.
  window.replay = {
    setScene: (i) => { select.value = String(i); state.scene = i; state.step = 0; build(); },
    setStep: (k) => show(k),
    step: () => state.step,
    drawn: () => {
      const gd = document.getElementById("viewmap"), g3 = document.getElementById("view3d");
      return current().balloons.map((b, i) => {
        const t = state.traces;
        const m = gd.data[t.map + 3 * i + 1], d = g3.data[t.d3 + 3 * i + 1];
        return [m.x[0], m.y[0], d.z[0]];
      });
    },
  };
  document.body.dataset.ready = "true";
}

setup();
