// The limit panel of a motion page (planner/motion_page.py): plots of the embedded
// utilization data with a time cursor tied to Meshcat's animation, and links tinted by the
// utilization of their joint. It runs after Meshcat's own script, whose global `viewer`
// (MeshCat.Viewer) owns `viewer.animator`: `time` [s] is the playback time (updated on
// every frame while playing, and by Meshcat's own time scrubber), `duration` [s],
// `playing`, `play()`, `pause()`, `reset()`, `seek(t)` and `display_progress(t)`.
(function () {
  "use strict";
  const data = JSON.parse(document.getElementById("motion-page-data").textContent);
  const panel = document.getElementById("motion-panel");
  const SVG = "http://www.w3.org/2000/svg"; // the SVG namespace (a name, nothing is fetched)
  const PALETTE = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b",
                   "#e377c2", "#7f7f7f", "#bcbd22", "#17becf", "#393b79", "#637939"];
  const SHORT = {motor_torque: "tau", motor_velocity: "theta_dot", spring_torque: "u",
                 deflection: "defl.", position: "q"};
  const GHOST_OPACITY = 0.3;  // of the ghost arm's meshes
  const W = 400, H = 100, LEFT = 34, RIGHT = 8, TOP = 8, BOTTOM = 18;
  const end = data.end > 0 ? data.end : 1;
  const t = data.t;
  const cursors = [];
  const cells = [];  // [{quantity index, series, td}]
  let mode = "cursor";
  let shown = null;

  function color(j) { return PALETTE[j % PALETTE.length]; }

  function element(tag, attributes, parent, text) {
    const e = document.createElement(tag);
    for (const [k, v] of Object.entries(attributes || {})) e.setAttribute(k, v);
    if (text !== undefined) e.textContent = text;
    if (parent) parent.appendChild(e);
    return e;
  }

  function svgElement(tag, attributes, parent) {
    const e = document.createElementNS(SVG, tag);
    for (const [k, v] of Object.entries(attributes || {})) e.setAttribute(k, v);
    if (parent) parent.appendChild(e);
    return e;
  }

  // value of a curve (sampled at t) at time s: linear interpolation, held at the ends
  function valueAt(values, s) {
    if (s <= t[0]) return values[0];
    const last = t.length - 1;
    if (s >= t[last]) return values[last];
    let lo = 0, hi = last;
    while (hi - lo > 1) {
      const mid = (lo + hi) >> 1;
      if (t[mid] <= s) lo = mid; else hi = mid;
    }
    const w = t[hi] > t[lo] ? (s - t[lo]) / (t[hi] - t[lo]) : 0;
    return values[lo] + w * (values[hi] - values[lo]);
  }

  // green (0) through yellow to red (at the allowed level and above), as [h, s, l]
  function tintOf(ratio) {
    const r = Math.min(Math.max(ratio, 0), 1);
    return [(1 - r) / 3, 0.85, ratio > 1 ? 0.42 : 0.5];
  }

  function cssOf(ratio) {
    const [h, s, l] = tintOf(ratio);
    return `hsl(${Math.round(360 * h)}, ${Math.round(100 * s)}%, ${Math.round(100 * l)}%)`;
  }

  function niceStep(span, count) {
    const raw = span / count, power = Math.pow(10, Math.floor(Math.log10(raw)));
    for (const m of [1, 2, 2.5, 5, 10]) if (m * power >= raw) return m * power;
    return 10 * power;
  }

  function xOf(s) { return LEFT + (W - LEFT - RIGHT) * Math.min(Math.max(s / end, 0), 1); }

  // ---- animation --------------------------------------------------------------------

  function animator() {
    return typeof viewer !== "undefined" && viewer.animator ? viewer.animator : null;
  }

  function loaded() { const a = animator(); return a !== null && a.duration > 0; }

  function time() { return loaded() ? animator().time : 0; }

  function seek(s) {
    if (!loaded()) return;
    const a = animator();
    s = Math.min(Math.max(s, 0), a.duration);
    a.seek(s);
    a.display_progress(s);
    update(true);
  }

  function togglePlay() {
    if (!loaded()) return;
    const a = animator();
    if (a.playing) {
      a.pause();
    } else {
      if (a.time >= a.duration - 1e-9) a.reset();
      a.play();
    }
  }

  function findNode(path) {
    let node = typeof viewer !== "undefined" ? viewer.scene_tree : null;
    for (const part of path.split("/").filter(Boolean)) {
      node = node && node.children ? node.children[part] : null;
    }
    return node || null;
  }

  // meshes drawn so far (Meshcat loads them asynchronously)
  function meshCount() {
    const node = findNode(data.scene);
    let n = 0;
    if (node && node.object) node.object.traverse(o => { if (o.isMesh) n += 1; });
    return n;
  }

  // tint (or restore) the meshes of every link; ratios[j] is joint j's utilization
  // relative to its allowed level, or null for the model's own colors
  function tintLinks(ratios) {
    if (typeof MeshCat === "undefined" || !MeshCat.THREE) return;
    let changed = false;
    for (const link of data.links) {
      const node = findNode(link.path);
      if (!node || !node.object) continue;
      const ratio = ratios ? ratios[link.joint] : null;
      const key = ratio === null ? "own" : tintOf(ratio).map(x => x.toFixed(3)).join();
      node.object.traverse(o => {
        if (!o.isMesh || !o.material) return;
        let state = o.userData.motionPage;
        if (!state) {  // own copies of the materials, and their colors to restore
          o.material = Array.isArray(o.material) ? o.material.map(m => m.clone()) : o.material.clone();
          const materials = Array.isArray(o.material) ? o.material : [o.material];
          state = o.userData.motionPage = {own: materials.map(m => m.color ? m.color.clone() : null), key: "own"};
        }
        if (state.key === key) return;
        const materials = Array.isArray(o.material) ? o.material : [o.material];
        materials.forEach((m, k) => {
          if (!m.color) return;
          if (ratio === null) m.color.copy(state.own[k]);
          else m.color.setHSL(...tintOf(ratio));
        });
        state.key = key;
        changed = true;
      });
    }
    if (changed && typeof viewer !== "undefined") viewer.set_dirty();
  }

  // the ghost arm (data.ghost: its Meshcat path, or null) drawn translucent, each mesh once
  function fadeGhost() {
    const node = data.ghost ? findNode(data.ghost) : null;
    if (!node || !node.object) return;
    let changed = false;
    node.object.traverse(o => {
      if (!o.isMesh || !o.material || o.userData.motionPageGhost) return;
      o.material = Array.isArray(o.material) ? o.material.map(m => m.clone()) : o.material.clone();
      for (const m of Array.isArray(o.material) ? o.material : [o.material]) {
        m.transparent = true;
        m.opacity = GHOST_OPACITY;
        m.depthWrite = false;
      }
      o.userData.motionPageGhost = true;
      changed = true;
    });
    if (changed && typeof viewer !== "undefined") viewer.set_dirty();
  }

  // ---- panel ------------------------------------------------------------------------

  element("h1", {}, panel, data.title);
  // the report's summary: its verdict, the details (a long list of violations folded away)
  const colon = data.summary.indexOf(": ");
  const verdict = element("details", {class: data.feasible ? "verdict ok" : "verdict bad"}, panel);
  if (data.summary.length < 160) verdict.setAttribute("open", "");
  element("summary", {}, verdict, colon > 0 ? data.summary.slice(0, colon) : data.summary);
  if (colon > 0) element("div", {}, verdict, data.summary.slice(colon + 2));
  const controls = element("div", {class: "controls"}, panel);
  const button = element("button", {type: "button", id: "motion-play"}, controls, "Play");
  button.addEventListener("click", togglePlay);
  const clock = element("span", {class: "clock", id: "motion-time"}, controls, "");
  const colors = element("label", {class: "colors"}, controls, "links: ");
  const select = element("select", {id: "motion-colors"}, colors);
  for (const [value, text] of [["cursor", "utilization at the cursor"],
                               ["peak", "peak utilization"], ["own", "model colors"]]) {
    element("option", {value}, select, text);
  }
  select.addEventListener("change", () => { mode = select.value; update(true); });
  const key = element("div", {class: "tint-key"}, panel, "link color: ");
  element("span", {class: "ramp"}, key);
  key.appendChild(document.createTextNode(
    " 0 to the allowed level of the joint's most used limit"));

  const legend = element("div", {class: "legend"}, panel);
  data.joints.forEach((name, j) => {
    const item = element("span", {class: "item"}, legend);
    element("span", {class: "swatch", style: `background:${color(j)}`}, item);
    item.appendChild(document.createTextNode(name));
  });

  data.quantities.forEach(q => {
    const box = element("div", {class: "plot", "data-quantity": q.quantity}, panel);
    const worst = q.series.reduce((a, b) => (b.peak_percent > a.peak_percent ? b : a));
    element("div", {class: "plot-title"}, box,
            `${q.label}: ${q.definition} [%]`);
    element("div", {class: "plot-peak"}, box,
            `peak ${worst.peak_percent.toFixed(1)} % (${worst.joint} at ${worst.time.toFixed(3)} s)` +
            (q.allowed_percent < 100 ? `, allowed ${q.allowed_percent.toFixed(3).replace(/\.?0+$/, "")} %` : ""));
    const top = Math.max(100, ...q.series.map(s => Math.max(s.peak_percent, ...s.percent)));
    const yStep = niceStep(top, 4), yMax = Math.ceil(top * 1.04 / yStep) * yStep;
    const yOf = v => TOP + (H - TOP - BOTTOM) * (1 - Math.min(Math.max(v / yMax, 0), 1));
    const svg = svgElement("svg", {viewBox: `0 0 ${W} ${H}`, class: "chart"}, box);
    svgElement("rect", {x: LEFT, y: TOP, width: W - LEFT - RIGHT, height: H - TOP - BOTTOM,
                        class: "frame"}, svg);
    for (let v = 0; v <= yMax + 1e-9; v += yStep) {
      svgElement("line", {x1: LEFT, x2: W - RIGHT, y1: yOf(v), y2: yOf(v), class: "grid"}, svg);
      svgElement("text", {x: LEFT - 3, y: yOf(v) + 3, class: "tick y"}, svg).textContent = `${+v.toFixed(6)}`;
    }
    const xStep = niceStep(end, 6);
    for (let s = 0; s <= end + 1e-9; s += xStep) {
      svgElement("line", {x1: xOf(s), x2: xOf(s), y1: TOP, y2: H - BOTTOM, class: "grid"}, svg);
      svgElement("text", {x: xOf(s), y: H - 5, class: "tick x"}, svg).textContent = `${+s.toFixed(6)}`;
    }
    for (const s of q.series) {
      for (const [t0, t1] of s.violations) {
        svgElement("rect", {x: xOf(t0), y: TOP, width: Math.max(xOf(t1) - xOf(t0), 1),
                            height: H - TOP - BOTTOM, class: "violation"}, svg);
      }
    }
    svgElement("line", {x1: LEFT, x2: W - RIGHT, y1: yOf(100), y2: yOf(100), class: "limit"}, svg);
    if (q.allowed_percent < 100) {
      svgElement("line", {x1: LEFT, x2: W - RIGHT, y1: yOf(q.allowed_percent),
                          y2: yOf(q.allowed_percent), class: "limit allowed"}, svg);
    }
    for (const s of q.series) {
      const points = s.percent.map((v, i) => `${xOf(t[i]).toFixed(2)},${yOf(v).toFixed(2)}`);
      svgElement("polyline", {points: points.join(" "), class: "curve", stroke: color(s.index),
                              "data-joint": s.joint}, svg);
    }
    const cursor = svgElement("line", {x1: LEFT, x2: LEFT, y1: TOP - 2, y2: H - BOTTOM + 2,
                                       class: "cursor"}, svg);
    cursors.push(cursor);
    const seekAt = event => {
      const box = svg.getBoundingClientRect();
      const x = (event.clientX - box.left) / box.width * W;
      seek((x - LEFT) / (W - LEFT - RIGHT) * end);
    };
    svg.addEventListener("pointerdown", event => {
      svg.setPointerCapture(event.pointerId);
      seekAt(event);
    });
    svg.addEventListener("pointermove", event => { if (event.buttons & 1) seekAt(event); });
  });

  const table = element("table", {class: "now"}, panel);
  const head = element("tr", {}, element("thead", {}, table));
  element("th", {}, head, "at cursor [%]");
  data.quantities.forEach(q => element("th", {title: q.label}, head, SHORT[q.quantity] || q.quantity));
  const body = element("tbody", {}, table);
  data.joints.forEach((name, j) => {
    const row = element("tr", {}, body);
    element("th", {style: `color:${color(j)}`}, row, name);
    data.quantities.forEach((q, k) => {
      const series = q.series.find(s => s.index === j);
      const td = element("td", {}, row, series ? "" : "-");
      if (series) cells.push({k, series, td});
    });
  });

  if (data.notes.length) {
    const notes = element("ul", {class: "notes"}, panel);
    for (const note of data.notes) element("li", {}, notes, note);
  }

  // ---- the cursor follows the animation -----------------------------------------------

  function update(force) {
    const s = time();
    const playing = loaded() && animator().playing;
    const key = `${s}|${mode}|${playing}|${meshCount()}`;
    if (!force && key === shown) return;
    shown = key;
    const x = xOf(s).toFixed(2);
    for (const cursor of cursors) { cursor.setAttribute("x1", x); cursor.setAttribute("x2", x); }
    clock.textContent = `t = ${s.toFixed(3)} s of ${data.end.toFixed(3)} s`;
    button.textContent = playing ? "Pause" : "Play";
    const now = data.joints.map(() => 0), peak = data.joints.map(() => 0);
    for (const {k, series, td} of cells) {
      const q = data.quantities[k], v = valueAt(series.percent, s);
      td.textContent = v.toFixed(1);
      td.style.background = cssOf(v / q.allowed_percent);
      now[series.index] = Math.max(now[series.index], v / q.allowed_percent);
      peak[series.index] = Math.max(peak[series.index], series.peak_percent / q.allowed_percent);
    }
    tintLinks(mode === "own" ? null : (mode === "peak" ? peak : now));
    fadeGhost();
  }

  function loop() {
    update(false);
    requestAnimationFrame(loop);
  }
  requestAnimationFrame(loop);

  window.motionPage = {data, time, seek, togglePlay, loaded, meshCount, xOf,
                       cursorX: () => parseFloat(cursors.length ? cursors[0].getAttribute("x1") : NaN)};
})();
