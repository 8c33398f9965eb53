/* swarmpath arena builder: plain JavaScript, no build step.
 *
 * The arena is kept as a document of the arena file schema (the same JSON the
 * CLI reads): {version, name, width, height, resolution, min_gap, start, goal,
 * obstacles}. All coordinates are arena units, x to the right, y downwards;
 * cell (x, y) covers [x, x+1) / resolution. The server validates, runs and
 * streams; this file only draws and edits.
 */
"use strict";

(() => {
  const COLOURS = {
    obstacle: "#2846c8", start: "#28aa3c", goal: "#dc2828", robot: "#141414",
    leader: "#e600c8", path: "#ff8c00", trail: "#9a9a9a", grid: "#eef0f4", select: "#ff8c00",
    mover: "#8c5014",
  };
  const FOG_RGBA = [200, 200, 204, 170]; // cells not known yet: the figures' fog grey, the truth faintly through
  const STORAGE_KEY = "swarmpath.arena.v1";
  const POINTS_KEY = "swarmpath.points.v1"; // the start and goal cells that replace the zones, if any
  const HANDLE = 5; // half size of a resize handle, px
  const MARKER_PX = 14; // a zone smaller than this on screen is drawn (and grabbed) as a ring this wide
  const FILE_LABELS = {
    "result.json": "Result", "trajectory.npz": "Trajectory", "swarm.gif": "Animation",
    "path.png": "Path figure", "arena.png": "Arena figure", "obstacle_matrix.png": "Obstacle matrix",
    "power_matrix.png": "Power matrix", "arena.toml": "Arena file", "convergence.png": "Convergence",
    "swarm.mp4": "Video", "belief.png": "What was known",
  };
  const TOOL_HINTS = {
    select: "Click a shape to select it; drag it to move, drag a corner handle to resize. Delete removes it.",
    rectangle: "Drag from one corner to the opposite corner to add a rectangle.",
    circle: "Drag from the centre outwards to add a circle.",
    triangle: "Drag a box to add a triangle (apex at the top).",
    polygon: "Drag for a regular polygon, or click vertex by vertex and double-click / Enter to close (Esc cancels).",
    start: "Drag to place the green start zone; the robots start there.",
    goal: "Drag to place the red goal zone the swarm must reach.",
    paint: "Drag to block cells (the brush size is beside the tool); works on drawn arenas and loaded maps alike.",
    erase: "Drag to free cells; shapes under the eraser are turned into cells first (Ctrl+Z undoes).",
    view: "Drag to pan the view; nothing is edited. The wheel zooms.",
  };
  //: the colours of the planners' paths in a comparison, in the order of the table
  const COMPARE_COLOURS = ["#ff8c00", "#7a3cdc", "#0a8f7a", "#d6246e", "#2d6fd6", "#8a6d00", "#5a5a5a", "#b0440c", "#2aa0c8"];
  const plural = (n, one, many = one + "s") => `${n} ${n === 1 ? one : many}`;

  const DEFAULT_ARENA = () => ({
    version: 1, name: "my arena", width: 60, height: 40, resolution: 1, min_gap: 2,
    start: { type: "rectangle", x: 2, y: 30, width: 7, height: 7 },
    goal: { type: "circle", cx: 54, cy: 6, radius: 3 },
    obstacles: [],
  });
  const EXAMPLE_ARENA = () => ({
    version: 1, name: "paper figure 1", width: 60, height: 40, resolution: 1, min_gap: 2,
    start: { type: "rectangle", x: 2, y: 30, width: 7, height: 7 },
    goal: { type: "circle", cx: 54, cy: 6, radius: 3 },
    obstacles: [
      { type: "rectangle", x: 14, y: 14, width: 6, height: 14 },
      { type: "circle", cx: 17, cy: 14, radius: 5 },
      { type: "triangle", vertices: [[28, 40], [40, 40], [34, 26]] },
      { type: "circle", cx: 40, cy: 14, radius: 4 },
      { type: "rectangle", x: 44, y: 22, width: 10, height: 4 },
      { type: "triangle", vertices: [[44, 22], [54, 22], [49, 16]] },
    ],
  });

  const $ = (id) => document.getElementById(id);
  const canvas = $("arena-canvas");
  const ctx = canvas.getContext("2d");

  const S = {
    arena: DEFAULT_ARENA(),
    tool: "rectangle",
    selected: null, // {kind: "obstacle", index} | {kind: "start"} | {kind: "goal"}
    undo: [], redo: [],
    drag: null,
    draft: null, // vertices of a polygon being clicked
    preview: null, // a shape being dragged out
    hover: null,
    view: { scale: 10, ox: 0, oy: 0, cssW: 0, cssH: 0, fit: 10 },
    cam: { zoom: 1, cx: 30, cy: 20, key: "" }, // the view: zoom over the fitted scale, the centre in units
    pan: null, // a pan being dragged: {x, y, cx, cy} (client px and the centre it started from)
    touches: new Map(), // touch pointers down: id -> [clientX, clientY] (two of them pinch)
    spaceHeld: false,
    overCanvas: false,
    minimap: { key: "", base: null, scale: 1 }, // the mini-map's layers, drawn once an arena
    minimapDrag: false,
    run: null,
    points: { start: null, goal: null }, // cells that replace the zones (a .scen row), or null
    scen: null, // the rows of a loaded .scen file
    compare: null, // {rows: [{planner, colour, path, result}], ...} of the last comparison
    check: null, // the last check of the arena: goal cell and tolerance
    overlay: { obstacle: null, power: null },
    raster: { rows: null, image: null },
    info: null,
  };

  // ------------------------------------------------------------------ geometry
  const clone = (o) => JSON.parse(JSON.stringify(o));
  const round6 = (v) => Math.round(v * 1e6) / 1e6;
  const cellStep = () => 1 / S.arena.resolution;
  function snap(v) {
    if (!$("snap").checked) return round6(v);
    const s = cellStep();
    return round6(Math.round(v / s) * s);
  }
  const clampX = (x) => Math.min(Math.max(x, 0), S.arena.width);
  const clampY = (y) => Math.min(Math.max(y, 0), S.arena.height);

  function rectCorners(r) {
    const cx = r.x + r.width / 2, cy = r.y + r.height / 2, hw = r.width / 2, hh = r.height / 2;
    const t = ((r.rotation || 0) * Math.PI) / 180, c = Math.cos(t), s = Math.sin(t);
    return [[-hw, -hh], [hw, -hh], [hw, hh], [-hw, hh]].map(([x, y]) => [cx + x * c - y * s, cy + x * s + y * c]);
  }
  function bounds(sh) {
    if (sh.type === "circle") return [sh.cx - sh.radius, sh.cy - sh.radius, sh.cx + sh.radius, sh.cy + sh.radius];
    const pts = sh.type === "rectangle" ? rectCorners(sh) : sh.vertices;
    const xs = pts.map((p) => p[0]), ys = pts.map((p) => p[1]);
    return [Math.min(...xs), Math.min(...ys), Math.max(...xs), Math.max(...ys)];
  }
  function inPolygon(x, y, pts) {
    let inside = false;
    for (let i = 0, j = pts.length - 1; i < pts.length; j = i++) {
      const [xi, yi] = pts[i], [xj, yj] = pts[j];
      if ((yi > y) !== (yj > y) && x < ((xj - xi) * (y - yi)) / (yj - yi) + xi) inside = !inside;
    }
    return inside;
  }
  function contains(sh, x, y) {
    if (sh.type === "circle") return (x - sh.cx) ** 2 + (y - sh.cy) ** 2 <= sh.radius ** 2;
    if (sh.type === "rectangle") return inPolygon(x, y, rectCorners(sh));
    if (sh.vertices) return inPolygon(x, y, sh.vertices);
    return false;
  }
  function translate(sh, dx, dy) {
    const o = clone(sh);
    if (o.type === "circle") { o.cx = round6(o.cx + dx); o.cy = round6(o.cy + dy); }
    else if (o.type === "rectangle") { o.x = round6(o.x + dx); o.y = round6(o.y + dy); }
    else if (o.vertices) o.vertices = o.vertices.map(([x, y]) => [round6(x + dx), round6(y + dy)]);
    return o;
  }
  /** The shape mapped from its bounding box b0 onto box b1 (both [x0, y0, x1, y1]). */
  function fitTo(sh, b0, b1) {
    const o = clone(sh);
    const sx = (b1[2] - b1[0]) / Math.max(b0[2] - b0[0], 1e-9), sy = (b1[3] - b1[1]) / Math.max(b0[3] - b0[1], 1e-9);
    const mx = (x) => round6(b1[0] + (x - b0[0]) * sx), my = (y) => round6(b1[1] + (y - b0[1]) * sy);
    if (o.type === "circle") {
      o.radius = round6(Math.min(b1[2] - b1[0], b1[3] - b1[1]) / 2);
      o.cx = round6((b1[0] + b1[2]) / 2); o.cy = round6((b1[1] + b1[3]) / 2);
    } else if (o.type === "rectangle" && !o.rotation) {
      o.x = round6(b1[0]); o.y = round6(b1[1]); o.width = round6(b1[2] - b1[0]); o.height = round6(b1[3] - b1[1]);
    } else if (o.type === "rectangle") {
      o.width = round6(o.width * sx); o.height = round6(o.height * sy);
      const cx = (b1[0] + b1[2]) / 2, cy = (b1[1] + b1[3]) / 2;
      o.x = round6(cx - o.width / 2); o.y = round6(cy - o.height / 2);
    } else if (o.vertices) o.vertices = o.vertices.map(([x, y]) => [mx(x), my(y)]);
    return o;
  }
  function regularPolygon(cx, cy, r, n) {
    const pts = [];
    for (let k = 0; k < n; k++) {
      const t = -Math.PI / 2 + (2 * Math.PI * k) / n;
      pts.push([round6(clampX(cx + r * Math.cos(t))), round6(clampY(cy + r * Math.sin(t)))]);
    }
    return pts;
  }

  // ------------------------------------------------------------------ view: zoom and pan
  // The view maps arena units to canvas pixels: px = o + units * scale. "Fit" shows the whole
  // arena; the camera zooms over it (S.cam.zoom, 1 = fit) about a centre S.cam.cx, cy (units).
  const ZOOM_MIN = 0.5, CELL_PX_MAX = 80; // the largest zoom shows a cell this many pixels wide
  const MINIMAP_CELLS = 256; // a grid with a side longer than this gets a mini-map
  const MINIMAP_PX = 180;

  function layout() {
    const wrap = $("canvas-wrap");
    const w = wrap.clientWidth, h = wrap.clientHeight, dpr = window.devicePixelRatio || 1;
    canvas.width = Math.max(1, Math.round(w * dpr));
    canvas.height = Math.max(1, Math.round(h * dpr));
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    const m = 18, A = S.arena;
    S.view.cssW = w; S.view.cssH = h;
    S.view.fit = Math.max(0.01, Math.min((w - 2 * m) / A.width, (h - 2 * m) / A.height));
    const key = `${A.width}x${A.height}`;
    if (S.cam.key !== key) fitView(false);
    applyView();
  }
  function zoomMax() {
    return Math.max(1, (CELL_PX_MAX * S.arena.resolution) / S.view.fit);
  }
  /** Back to the whole arena in view. */
  function fitView(redraw = true) {
    const A = S.arena;
    S.cam = { zoom: 1, cx: A.width / 2, cy: A.height / 2, key: `${A.width}x${A.height}` };
    if (redraw) applyView();
  }
  /** The view from the camera (zoom and centre clamped); draws unless told not to. */
  function applyView(redraw = true) {
    const A = S.arena, v = S.view, c = S.cam;
    c.zoom = Math.min(Math.max(c.zoom, ZOOM_MIN), zoomMax());
    c.cx = Math.min(Math.max(c.cx, 0), A.width);
    c.cy = Math.min(Math.max(c.cy, 0), A.height);
    v.scale = v.fit * c.zoom;
    if (c.zoom <= 1) { c.cx = A.width / 2; c.cy = A.height / 2; } // fitted or smaller: centred
    v.ox = v.cssW / 2 - c.cx * v.scale;
    v.oy = v.cssH / 2 - c.cy * v.scale;
    canvas.dataset.scale = String(v.scale);
    canvas.dataset.zoom = String(c.zoom);
    canvas.dataset.originX = String(v.ox);
    canvas.dataset.originY = String(v.oy);
    $("zoom-level").textContent = `${Math.round(c.zoom * 100)}%`;
    $("zoom-in").disabled = c.zoom >= zoomMax() - 1e-9;
    $("zoom-out").disabled = c.zoom <= ZOOM_MIN + 1e-9;
    if (redraw) draw();
  }
  /** Zoom by `factor` keeping the arena point under canvas pixel (px, py) where it is. */
  function zoomAt(px, py, factor) {
    const v = S.view, c = S.cam;
    const ux = (px - v.ox) / v.scale, uy = (py - v.oy) / v.scale;
    const zoom = Math.min(Math.max(c.zoom * factor, ZOOM_MIN), zoomMax());
    const scale = v.fit * zoom;
    c.zoom = zoom;
    c.cx = ux - (px - v.cssW / 2) / scale;
    c.cy = uy - (py - v.cssH / 2) / scale;
    applyView();
  }
  const zoomCentre = (factor) => zoomAt(S.view.cssW / 2, S.view.cssH / 2, factor);
  function panBy(dxPx, dyPx) {
    S.cam.cx -= dxPx / S.view.scale;
    S.cam.cy -= dyPx / S.view.scale;
    applyView();
  }
  /** A pan by hand during a run takes the view back from the swarm. */
  function stopFollowing() { if (isRunning()) $("follow-swarm").checked = false; }

  function onWheel(ev) {
    ev.preventDefault(); // the page does not scroll under the canvas
    const r = canvas.getBoundingClientRect();
    const unit = ev.deltaMode === 1 ? 16 : ev.deltaMode === 2 ? 400 : 1;
    // a trackpad pinch comes as a wheel with ctrlKey and small deltas
    const k = ev.ctrlKey ? 0.01 : 0.0015;
    zoomAt(ev.clientX - r.left, ev.clientY - r.top, Math.exp(-ev.deltaY * unit * k));
  }
  /** Touch: two fingers pinch (zoom about their midpoint) and pan together. */
  function pinch(ev) {
    const before = [...S.touches.values()];
    S.touches.set(ev.pointerId, [ev.clientX, ev.clientY]);
    const after = [...S.touches.values()];
    if (before.length !== 2 || after.length !== 2) return;
    const r = canvas.getBoundingClientRect();
    const mid = (t) => [(t[0][0] + t[1][0]) / 2 - r.left, (t[0][1] + t[1][1]) / 2 - r.top];
    const dist = (t) => Math.hypot(t[0][0] - t[1][0], t[0][1] - t[1][1]) || 1;
    const [m0, m1] = [mid(before), mid(after)];
    S.cam.cx -= (m1[0] - m0[0]) / S.view.scale;
    S.cam.cy -= (m1[1] - m0[1]) / S.view.scale;
    applyView(false);
    zoomAt(m1[0], m1[1], dist(after) / dist(before));
  }
  /** Keep the swarm in view while a run is followed (and shown zoomed in): the box of the leader
   * and the robots near it (stragglers far behind do not drag the view) stays inside margins
   * of the view, moved the least that does it; the zoom stays the user's. */
  function followSwarm(R) {
    if (!$("follow-swarm").checked || S.cam.zoom <= 1 || !R.positions.length) return;
    const res = S.arena.resolution, v = S.view;
    const vw = v.cssW / v.scale, vh = v.cssH / v.scale, mx = 0.28 * vw, my = 0.28 * vh; // clear of the mini-map
    const L = R.positions[R.leader] || R.positions[0];
    const near = (0.22 * Math.min(vw, vh)) * res; // cells
    let x0 = L[0], y0 = L[1], x1 = L[0] + 1, y1 = L[1] + 1;
    for (const [x, y] of R.positions) {
      if (Math.abs(x - L[0]) > near || Math.abs(y - L[1]) > near) continue;
      x0 = Math.min(x0, x); y0 = Math.min(y0, y); x1 = Math.max(x1, x + 1); y1 = Math.max(y1, y + 1);
    }
    [x0, y0, x1, y1] = [x0 / res, y0 / res, x1 / res, y1 / res];
    const l = S.cam.cx - vw / 2 + mx, r = S.cam.cx + vw / 2 - mx, t = S.cam.cy - vh / 2 + my, b = S.cam.cy + vh / 2 - my;
    if (x0 < l) S.cam.cx -= l - x0; else if (x1 > r) S.cam.cx += x1 - r;
    if (y0 < t) S.cam.cy -= t - y0; else if (y1 > b) S.cam.cy += y1 - b;
    applyView(false);
  }

  const toPx = (x, y, v = S.view) => [v.ox + x * v.scale, v.oy + y * v.scale];
  function toUnits(ev) {
    const r = canvas.getBoundingClientRect();
    return [(ev.clientX - r.left - S.view.ox) / S.view.scale, (ev.clientY - r.top - S.view.oy) / S.view.scale];
  }

  // ------------------------------------------------------------------ drawing
  function shapePath(sh, c = ctx, v = S.view) {
    c.beginPath();
    if (sh.type === "circle") {
      const [x, y] = toPx(sh.cx, sh.cy, v);
      c.arc(x, y, sh.radius * v.scale, 0, 2 * Math.PI);
      return;
    }
    const pts = sh.type === "rectangle" ? rectCorners(sh) : sh.vertices;
    pts.forEach(([x, y], i) => { const p = toPx(x, y, v); i ? c.lineTo(p[0], p[1]) : c.moveTo(p[0], p[1]); });
    c.closePath();
  }

  function rasterImage(rows) {
    if (S.raster.rows === rows && S.raster.image) return S.raster.image;
    const h = rows.length, w = rows[0].length;
    const off = document.createElement("canvas");
    off.width = w; off.height = h;
    const c = off.getContext("2d"), img = c.createImageData(w, h);
    for (let y = 0; y < h; y++) {
      const row = rows[y];
      for (let x = 0; x < w; x++) {
        if (row.charCodeAt(x) === 64) { // '@'
          const i = 4 * (y * w + x);
          img.data[i] = 40; img.data[i + 1] = 70; img.data[i + 2] = 200; img.data[i + 3] = 255;
        }
      }
    }
    c.putImageData(img, 0, 0);
    S.raster = { rows, image: off };
    return off;
  }

  function drawImageOverArena(img, alpha, c = ctx, v = S.view) {
    const A = S.arena, [x0, y0] = toPx(0, 0, v);
    c.save();
    c.globalAlpha = alpha;
    c.imageSmoothingEnabled = false;
    c.drawImage(img, x0, y0, A.width * v.scale, A.height * v.scale);
    c.restore();
  }
  /** The obstacles and the zones on context `c` through view `v`. */
  function drawLayers(c, v) {
    const A = S.arena;
    for (const ob of A.obstacles) {
      if (ob.type === "raster") { drawImageOverArena(rasterImage(ob.rows), 1, c, v); continue; }
      shapePath(ob, c, v); c.fillStyle = COLOURS.obstacle; c.fill();
    }
    for (const [name, colour] of [["start", COLOURS.start], ["goal", COLOURS.goal]]) {
      if (!A[name]) continue;
      shapePath(A[name], c, v);
      c.fillStyle = colour; c.globalAlpha = 0.75; c.fill(); c.globalAlpha = 1;
      c.strokeStyle = colour; c.lineWidth = 1.5; c.stroke();
      const [x0, y0, x1, y1] = bounds(A[name]);
      if (v === S.view && Math.max(x1 - x0, y1 - y0) * v.scale < MARKER_PX) { // too small to see or grab: a ring
        const [px, py] = toPx((x0 + x1) / 2, (y0 + y1) / 2, v);
        c.beginPath(); c.arc(px, py, MARKER_PX / 2, 0, 2 * Math.PI);
        c.lineWidth = 2.5; c.stroke();
      }
    }
  }

  function draw() {
    const A = S.arena, v = S.view;
    ctx.clearRect(0, 0, v.cssW, v.cssH);
    const [x0, y0] = toPx(0, 0), W = A.width * v.scale, H = A.height * v.scale;
    ctx.fillStyle = "#fff";
    ctx.fillRect(x0, y0, W, H);
    // grid lines when cells are large enough to see (only the visible ones)
    const cellPx = v.scale / A.resolution;
    if (cellPx >= 7) {
      ctx.strokeStyle = COLOURS.grid; ctx.lineWidth = 1; ctx.beginPath();
      const nx = Math.round(A.width * A.resolution), ny = Math.round(A.height * A.resolution);
      const top = Math.max(y0, 0), bottom = Math.min(y0 + H, v.cssH), left = Math.max(x0, 0), right = Math.min(x0 + W, v.cssW);
      for (let i = Math.max(1, Math.floor(-x0 / cellPx)); i < Math.min(nx, Math.ceil((v.cssW - x0) / cellPx) + 1); i++) {
        const x = Math.round(x0 + i * cellPx) + 0.5; ctx.moveTo(x, top); ctx.lineTo(x, bottom);
      }
      for (let j = Math.max(1, Math.floor(-y0 / cellPx)); j < Math.min(ny, Math.ceil((v.cssH - y0) / cellPx) + 1); j++) {
        const y = Math.round(y0 + j * cellPx) + 0.5; ctx.moveTo(left, y); ctx.lineTo(right, y);
      }
      ctx.stroke();
    }
    drawLayers(ctx, v);
    // overlays
    if ($("overlay-power").checked && S.overlay.power) drawImageOverArena(S.overlay.power, 0.85);
    if ($("overlay-obstacle").checked && S.overlay.obstacle) drawImageOverArena(S.overlay.obstacle, 0.9);
    // frame
    ctx.strokeStyle = "#2d3440"; ctx.lineWidth = 2; ctx.strokeRect(x0 - 1, y0 - 1, W + 2, H + 2);
    drawRun();
    drawEditing();
    drawMinimap();
  }

  function cellCentrePx(c) {
    const r = S.arena.resolution;
    return toPx((c[0] + 0.5) / r, (c[1] + 0.5) / r);
  }

  function drawPolyline(cells, colour, width, dash) {
    if (!cells || cells.length < 2) return;
    ctx.save();
    ctx.strokeStyle = colour; ctx.lineWidth = width; ctx.lineJoin = "round"; ctx.lineCap = "round";
    if (dash) ctx.setLineDash(dash);
    ctx.beginPath();
    cells.forEach((c, i) => { const [x, y] = cellCentrePx(c); i ? ctx.lineTo(x, y) : ctx.moveTo(x, y); });
    ctx.stroke();
    ctx.restore();
  }

  // the fog of local planning: one pixel a cell, fogged until the cell is known
  function makeFog(w, h) {
    const off = document.createElement("canvas");
    off.width = w; off.height = h;
    const c = off.getContext("2d"), img = c.createImageData(w, h), d = img.data;
    for (let i = 0; i < d.length; i += 4) { d[i] = FOG_RGBA[0]; d[i + 1] = FOG_RGBA[1]; d[i + 2] = FOG_RGBA[2]; d[i + 3] = FOG_RGBA[3]; }
    c.putImageData(img, 0, 0);
    return { w, h, canvas: off, ctx: c, img, known: 0 };
  }
  /** Uncover the cells of `runs` ([start, length, ...] of flat indices y * w + x); redraw only their rows. */
  function liftFog(fog, runs) {
    if (!runs.length) return;
    const d = fog.img.data;
    let y0 = Infinity, y1 = -1;
    for (let k = 0; k < runs.length; k += 2) {
      const a = runs[k], n = runs[k + 1];
      for (let i = a; i < a + n; i++) d[4 * i + 3] = 0;
      fog.known += n;
      y0 = Math.min(y0, Math.floor(a / fog.w)); y1 = Math.max(y1, Math.floor((a + n - 1) / fog.w));
    }
    fog.ctx.putImageData(fog.img, 0, 0, 0, y0, fog.w, y1 - y0 + 1);
  }

  /** The dashed circle of the goal tolerance round the goal cell (cells), when it is over 0. */
  function drawTolerance(goalCell, tolerance) {
    S.drawnTolerance = null;
    if (!goalCell || !(tolerance > 0)) return;
    const cellPx = S.view.scale / S.arena.resolution, [gx, gy] = cellCentrePx(goalCell), r = tolerance * cellPx;
    ctx.save(); ctx.setLineDash([4, 4]); ctx.strokeStyle = COLOURS.goal; ctx.lineWidth = 1.5;
    ctx.beginPath(); ctx.arc(gx, gy, r, 0, 2 * Math.PI); ctx.stroke(); ctx.restore();
    S.drawnTolerance = { x: gx, y: gy, r, cell: goalCell.slice() };
  }

  /** What the canvas shows of run R: live, or at the replay's step. */
  function runFrame(R) {
    const P = R.replay;
    if (!P || P.at === null || P.at === undefined) {
      return { positions: R.positions, leader: R.leader, trail: R.trail, fog: R.fog, movers: R.movers, path: R.path, step: R.step };
    }
    const k = P.at, step = P.data.steps[k];
    const trail = P.data.trail.slice(0, step + 1);
    const last = k === P.data.steps.length - 1;
    return {
      positions: P.data.frames[k], leader: P.data.leader[step] || 0, trail,
      fog: P.fog, movers: P.data.movers ? P.data.movers[step] || [] : [], path: last ? R.path : null, step,
    };
  }

  function drawRun() {
    const R = S.run;
    if (!R) {
      drawCompare();
      if (S.check) drawTolerance(S.check.goal_cell, S.check.goal_tolerance);
      return;
    }
    const cellPx = S.view.scale / S.arena.resolution;
    const F = runFrame(R);
    if (R.search && R.search.img && $("show-search").checked) drawImageOverArena(R.search.img, 1);
    if (F.fog) drawImageOverArena(F.fog.canvas, 1);
    if (F.movers && F.movers.length) {
      const side = Math.max(3, cellPx);
      ctx.fillStyle = COLOURS.mover;
      for (const c of F.movers) {
        const [x, y] = cellCentrePx(c);
        ctx.fillRect(x - side / 2, y - side / 2, side, side);
      }
    }
    drawTolerance(R.goalCell, R.tolerance);
    if (F.path && F.path.length) {
      drawPolyline(F.trail, COLOURS.trail, Math.max(1, cellPx * 0.15), [2, 3]);
      drawPolyline(F.path, COLOURS.path, Math.max(2.5, cellPx * 0.35));
    } else {
      drawPolyline(F.trail, COLOURS.path, Math.max(2, cellPx * 0.3));
    }
    const rr = Math.max(1.8, cellPx * 0.38);
    ctx.fillStyle = COLOURS.robot;
    ctx.beginPath();
    (F.positions || []).forEach((c, i) => {
      if (i === F.leader) return;
      const [x, y] = cellCentrePx(c);
      ctx.moveTo(x + rr, y); ctx.arc(x, y, rr, 0, 2 * Math.PI);
    });
    ctx.fill();
    const L = (F.positions || [])[F.leader];
    if (L) {
      const [x, y] = cellCentrePx(L);
      ctx.beginPath(); ctx.arc(x, y, rr * 1.7, 0, 2 * Math.PI);
      ctx.fillStyle = COLOURS.leader; ctx.fill();
      ctx.lineWidth = 2; ctx.strokeStyle = "#fff"; ctx.stroke();
    }
  }

  /** The paths of the last comparison, each in its planner's colour. */
  function drawCompare() {
    const C = S.compare;
    if (!C) return;
    const cellPx = S.view.scale / S.arena.resolution;
    C.rows.forEach((row, i) => {
      if (row.path && row.path.length) drawPolyline(row.path, row.colour, Math.max(2, cellPx * (0.45 - 0.06 * Math.min(i, 4))));
    });
  }

  function selectedShape() {
    const s = S.selected;
    if (!s) return null;
    if (s.kind === "obstacle") return S.arena.obstacles[s.index] || null;
    return S.arena[s.kind];
  }

  function handlesOf(sh) {
    const [a, b, c, d] = bounds(sh);
    return [[a, b, "nw"], [c, b, "ne"], [c, d, "se"], [a, d, "sw"]];
  }

  function drawEditing() {
    const sh = selectedShape();
    if (sh && !S.run) {
      const [a, b, c, d] = bounds(sh), [x0, y0] = toPx(a, b), [x1, y1] = toPx(c, d);
      ctx.save();
      ctx.setLineDash([5, 4]); ctx.strokeStyle = COLOURS.select; ctx.lineWidth = 1.5;
      ctx.strokeRect(x0, y0, x1 - x0, y1 - y0);
      ctx.setLineDash([]); ctx.fillStyle = "#fff";
      for (const [hx, hy] of handlesOf(sh)) {
        const [px, py] = toPx(hx, hy);
        ctx.fillRect(px - HANDLE, py - HANDLE, 2 * HANDLE, 2 * HANDLE);
        ctx.strokeRect(px - HANDLE, py - HANDLE, 2 * HANDLE, 2 * HANDLE);
      }
      ctx.restore();
    }
    if (S.preview) {
      shapePath(S.preview.shape);
      ctx.save();
      ctx.fillStyle = S.preview.colour; ctx.globalAlpha = 0.45; ctx.fill();
      ctx.globalAlpha = 1; ctx.setLineDash([5, 4]); ctx.strokeStyle = S.preview.colour; ctx.lineWidth = 1.5; ctx.stroke();
      ctx.restore();
    }
    if (S.draft && S.draft.length) {
      ctx.save();
      ctx.strokeStyle = COLOURS.obstacle; ctx.setLineDash([5, 4]); ctx.lineWidth = 1.5; ctx.beginPath();
      S.draft.forEach(([x, y], i) => { const p = toPx(x, y); i ? ctx.lineTo(p[0], p[1]) : ctx.moveTo(p[0], p[1]); });
      if (S.hover) { const p = toPx(S.hover[0], S.hover[1]); ctx.lineTo(p[0], p[1]); }
      ctx.stroke();
      ctx.fillStyle = COLOURS.obstacle;
      S.draft.forEach(([x, y]) => { const p = toPx(x, y); ctx.fillRect(p[0] - 3, p[1] - 3, 6, 6); });
      ctx.restore();
    }
  }

  // ------------------------------------------------------------------ mini-map
  // For a grid with a side over MINIMAP_CELLS cells: the whole arena small, the swarm, and the
  // part in view as a rectangle; a click or a drag on it moves the view there.
  function minimapView() {
    const A = S.arena, scale = Math.min(MINIMAP_PX / A.width, MINIMAP_PX / A.height);
    return { scale, ox: 0, oy: 0, w: Math.max(1, Math.round(A.width * scale)), h: Math.max(1, Math.round(A.height * scale)) };
  }
  function drawMinimap() {
    const mm = $("minimap"), A = S.arena;
    const big = Math.max(A.width, A.height) * A.resolution > MINIMAP_CELLS;
    mm.hidden = !big;
    if (!big) return;
    const v = minimapView(), dpr = window.devicePixelRatio || 1;
    const key = `${S.version}:${v.w}x${v.h}:${dpr}`;
    if (S.minimap.key !== key) { // the layers, drawn again only when the arena changed
      const base = document.createElement("canvas");
      base.width = Math.round(v.w * dpr); base.height = Math.round(v.h * dpr);
      const b = base.getContext("2d");
      b.setTransform(dpr, 0, 0, dpr, 0, 0);
      b.fillStyle = "#fff"; b.fillRect(0, 0, v.w, v.h);
      drawLayers(b, v);
      S.minimap = { key, base, scale: v.scale };
      mm.width = base.width; mm.height = base.height;
      mm.style.width = `${v.w}px`; mm.style.height = `${v.h}px`;
    }
    const c = mm.getContext("2d");
    c.setTransform(1, 0, 0, 1, 0, 0);
    c.drawImage(S.minimap.base, 0, 0);
    c.setTransform(dpr, 0, 0, dpr, 0, 0);
    const R = S.run, res = A.resolution;
    if (R) {
      if (R.fog) drawImageOverArena(R.fog.canvas, 1, c, v);
      if (R.movers && R.movers.length) {
        c.fillStyle = COLOURS.mover;
        for (const p of R.movers) c.fillRect((p[0] / res) * v.scale - 1, (p[1] / res) * v.scale - 1, 2.5, 2.5);
      }
      c.strokeStyle = COLOURS.path; c.lineWidth = 1.5; c.beginPath();
      (R.path && R.path.length ? R.path : R.trail).forEach((p, i) => {
        const x = ((p[0] + 0.5) / res) * v.scale, y = ((p[1] + 0.5) / res) * v.scale;
        i ? c.lineTo(x, y) : c.moveTo(x, y);
      });
      c.stroke();
      c.fillStyle = COLOURS.robot;
      for (const p of R.positions) c.fillRect((p[0] / res) * v.scale - 1, (p[1] / res) * v.scale - 1, 2.5, 2.5);
    }
    // the part of the arena in view
    const w = S.view, x0 = -w.ox / w.scale, y0 = -w.oy / w.scale;
    c.strokeStyle = "#111"; c.lineWidth = 1.5;
    c.strokeRect(x0 * v.scale, y0 * v.scale, (w.cssW / w.scale) * v.scale, (w.cssH / w.scale) * v.scale);
    mm.dataset.view = [x0, y0, w.cssW / w.scale, w.cssH / w.scale].map((t) => t.toFixed(2)).join(",");
  }
  function minimapPointer(ev) {
    if (ev.type === "pointerdown") { $("minimap").setPointerCapture?.(ev.pointerId); S.minimapDrag = true; }
    if (ev.type === "pointerup") { S.minimapDrag = false; return; }
    if (!S.minimapDrag) return;
    const r = $("minimap").getBoundingClientRect(), v = minimapView();
    S.cam.cx = (ev.clientX - r.left) / v.scale;
    S.cam.cy = (ev.clientY - r.top) / v.scale;
    if (S.cam.zoom <= 1) S.cam.zoom = Math.min(4, zoomMax()); // a click on the whole arena zooms in there
    stopFollowing();
    applyView();
    ev.preventDefault();
  }

  // ------------------------------------------------------------------ editing state
  function commit(before, { keepRun = false } = {}) {
    const now = JSON.stringify(S.arena);
    if (before === now) return;
    S.undo.push(before);
    if (S.undo.length > 100) S.undo.shift();
    S.redo = [];
    changed(keepRun);
  }
  function changed(keepRun = false) {
    S.version = (S.version || 0) + 1;
    if (!keepRun && S.run && !isActive(S.run)) {
      clearRun();
      setStatus("run-status", "The arena changed since the last run; press Run to run it again.");
      $("downloads-title").textContent = "Files of the last run";
    }
    if (S.selected && !selectedShape()) S.selected = null;
    if (S.compare && !S.comparing) clearCompare();
    syncInputs();
    try {
      localStorage.setItem(STORAGE_KEY, JSON.stringify(S.arena));
      localStorage.setItem(POINTS_KEY, JSON.stringify(S.points));
    } catch (e) { /* private mode */ }
    layout();
    scheduleCheck();
  }
  function edit(fn) {
    const before = JSON.stringify(S.arena);
    fn(S.arena);
    commit(before);
  }
  function undo() {
    if (!S.undo.length || isRunning()) return;
    S.redo.push(JSON.stringify(S.arena));
    S.arena = JSON.parse(S.undo.pop());
    changed();
  }
  function redo() {
    if (!S.redo.length || isRunning()) return;
    S.undo.push(JSON.stringify(S.arena));
    S.arena = JSON.parse(S.redo.pop());
    changed();
  }
  function replaceArena(doc) {
    const before = JSON.stringify(S.arena);
    S.arena = doc;
    S.selected = null;
    S.points = { start: null, goal: null }; // a scenario's cells belong to the map it was loaded for
    S.scen = null; S.scenRow = null;
    $("scen-section").hidden = true;
    syncScen();
    commit(before);
    layout();
  }
  function deleteSelected() {
    const s = S.selected;
    if (!s || isRunning()) return;
    if (s.kind !== "obstacle") { setStatus("arena-status", "The start and goal zones cannot be deleted; move or resize them instead.", "bad"); return; }
    edit((a) => a.obstacles.splice(s.index, 1));
    S.selected = null;
    syncSelection();
    draw();
  }

  function hasRaster() { return S.arena.obstacles.some((o) => o.type === "raster"); }

  function syncInputs() {
    const A = S.arena;
    $("arena-name").value = A.name || "";
    $("arena-width").value = A.width;
    $("arena-height").value = A.height;
    $("arena-resolution").value = A.resolution;
    $("arena-min-gap").value = A.min_gap;
    const raster = A.obstacles.find((o) => o.type === "raster");
    for (const id of ["arena-width", "arena-height", "arena-resolution"]) {
      $(id).disabled = !!raster;
      $(id).title = raster ? "The map layer fixes the size; remove it to change the size" : $(id).parentElement.title;
    }
    $("map-layer").hidden = !raster;
    if (raster) $("map-layer-text").textContent = `Map layer: ${raster.rows[0].length} × ${raster.rows.length} cells.`;
    const w = Math.round(A.width * A.resolution), h = Math.round(A.height * A.resolution);
    $("grid-size").textContent = `Grid ${w} × ${h} cells · ${A.obstacles.length} obstacle${A.obstacles.length === 1 ? "" : "s"}`;
    if ($("arena-doc").open) $("arena-json").textContent = JSON.stringify(A, null, 2);
    $("undo").disabled = !S.undo.length;
    $("redo").disabled = !S.redo.length;
    syncSelection();
  }

  const FIELD_KEYS = {
    circle: ["cx", "cy", "radius"], rectangle: ["x", "y", "width", "height", "rotation"],
  };
  function syncSelection() {
    const sh = selectedShape(), box = $("selection-fields");
    box.innerHTML = "";
    $("selection-empty").hidden = !!sh;
    $("selection-buttons").hidden = !(sh && S.selected.kind === "obstacle");
    if (!sh) return;
    const title = document.createElement("p");
    title.className = "small";
    title.style.gridColumn = "1 / -1";
    title.style.margin = "0";
    const what = S.selected.kind === "obstacle" ? `obstacle ${S.selected.index}` : `${S.selected.kind} zone`;
    title.textContent = `${sh.type}, ${what}`;
    box.appendChild(title);
    let keys = FIELD_KEYS[sh.type] || [];
    if (S.selected.kind !== "obstacle" && sh.type === "rectangle") keys = keys.filter((k) => k !== "rotation");
    for (const k of keys) {
      const lab = document.createElement("label");
      lab.title = k === "rotation" ? "Rotation in degrees, clockwise, about the centre" : `${k} in units`;
      const span = document.createElement("span"); span.textContent = k;
      const inp = document.createElement("input");
      inp.type = "number"; inp.step = "any"; inp.value = sh[k] ?? 0;
      inp.dataset.testid = `sel-${k}`;
      inp.addEventListener("change", () => {
        const v = parseFloat(inp.value);
        if (!Number.isFinite(v)) return;
        edit(() => { selectedShape()[k] = v; });
      });
      lab.append(span, inp);
      box.appendChild(lab);
    }
    if (sh.vertices) {
      const p = document.createElement("p");
      p.className = "small muted"; p.style.gridColumn = "1 / -1";
      p.textContent = `${sh.vertices.length} vertices: ` + sh.vertices.map((q) => `(${q[0]}, ${q[1]})`).join(" ");
      box.appendChild(p);
    }
  }

  // ------------------------------------------------------------------ pointer
  function hitTest(x, y) {
    for (const name of ["goal", "start"]) if (S.arena[name] && contains(S.arena[name], x, y)) return { kind: name };
    for (let i = S.arena.obstacles.length - 1; i >= 0; i--) {
      if (contains(S.arena.obstacles[i], x, y)) return { kind: "obstacle", index: i };
    }
    return null;
  }
  function handleAt(ev) {
    const sh = selectedShape();
    if (!sh) return null;
    const r = canvas.getBoundingClientRect(), px = ev.clientX - r.left, py = ev.clientY - r.top;
    for (const [hx, hy, name] of handlesOf(sh)) {
      const [qx, qy] = toPx(hx, hy);
      if (Math.abs(px - qx) <= HANDLE + 2 && Math.abs(py - qy) <= HANDLE + 2) return name;
    }
    return null;
  }

  function dragShape(tool, a, b) {
    const [x0, y0] = a, [x1, y1] = b;
    const lx = Math.min(x0, x1), ly = Math.min(y0, y1), hx = Math.max(x0, x1), hy = Math.max(y0, y1);
    const zoneShape = $("zone-shape").value;
    const kind = tool === "start" || tool === "goal" ? zoneShape : tool;
    if (kind === "rectangle") {
      if (hx - lx <= 0 || hy - ly <= 0) return null;
      return { type: "rectangle", x: lx, y: ly, width: round6(hx - lx), height: round6(hy - ly) };
    }
    if (kind === "circle") {
      let r = Math.hypot(x1 - x0, y1 - y0);
      r = Math.min(r, x0, y0, S.arena.width - x0, S.arena.height - y0);
      r = $("snap").checked ? Math.floor(r / cellStep()) * cellStep() : r;
      if (r <= 0) return null;
      return { type: "circle", cx: x0, cy: y0, radius: round6(r) };
    }
    if (kind === "triangle") {
      if (hx - lx <= 0 || hy - ly <= 0) return null;
      return { type: "triangle", vertices: [[lx, hy], [hx, hy], [round6((lx + hx) / 2), ly]] };
    }
    if (kind === "polygon") {
      const n = Math.min(24, Math.max(3, parseInt($("polygon-sides").value, 10) || 6));
      const r = Math.hypot(x1 - x0, y1 - y0);
      if (r <= 0) return null;
      return { type: "polygon", vertices: regularPolygon(x0, y0, r, n) };
    }
    return null;
  }

  function onPointerDown(ev) {
    if (ev.pointerType === "touch") {
      S.touches.set(ev.pointerId, [ev.clientX, ev.clientY]);
      if (S.touches.size === 2) { // a second finger: a pinch, not a drawing
        S.drag = null; S.preview = null; S.pan = null;
        canvas.setPointerCapture?.(ev.pointerId);
        draw();
        return;
      }
    }
    const viewing = S.tool === "view" || isRunning(); // the view tool, and any tool while a run goes on
    if (ev.button === 1 || (ev.button === 0 && (S.spaceHeld || viewing))) { // pan: the middle button, space and drag, view
      ev.preventDefault();
      S.pan = { x: ev.clientX, y: ev.clientY, cx: S.cam.cx, cy: S.cam.cy };
      canvas.classList.add("panning");
      canvas.setPointerCapture?.(ev.pointerId);
      stopFollowing();
      return;
    }
    if (ev.button !== 0 || isRunning()) return;
    canvas.focus({ preventScroll: true }); // the page must not scroll under the pointer mid-drag
    const [ux, uy] = toUnits(ev);
    const p = [snap(clampX(ux)), snap(clampY(uy))];
    const before = JSON.stringify(S.arena);
    const zone = zoneAt(ev, ux, uy);
    if (zone && !["select", "start", "goal"].includes(S.tool)) { // the drawing tools drag the start and the goal (the zone tools place them anew)
      S.selected = { kind: zone };
      syncSelection();
      S.drag = { mode: "move", start: [ux, uy], before, orig: clone(S.arena[zone]) };
      canvas.setPointerCapture?.(ev.pointerId);
      draw();
      return;
    }
    if (S.tool === "paint" || S.tool === "erase") {
      S.drag = { mode: "paint", before, value: S.tool === "paint", last: null, queue: [], pending: false, finished: false };
      paintTo(S.drag, ux, uy);
      canvas.setPointerCapture?.(ev.pointerId);
      return;
    }
    if (S.tool === "select") {
      const h = handleAt(ev);
      if (h) {
        S.drag = { mode: "resize", handle: h, before, orig: clone(selectedShape()), box: bounds(selectedShape()) };
      } else {
        const hit = zone ? { kind: zone } : hitTest(ux, uy);
        S.selected = hit;
        syncSelection();
        if (hit) S.drag = { mode: "move", start: [ux, uy], before, orig: clone(selectedShape()) };
      }
      draw();
    } else {
      S.drag = { mode: "draw", start: p, startPx: [ev.clientX, ev.clientY], before, moved: false };
    }
    if (S.drag) canvas.setPointerCapture?.(ev.pointerId);
  }

  function onPointerMove(ev) {
    if (ev.pointerType === "touch" && S.touches.has(ev.pointerId) && S.touches.size === 2) { pinch(ev); return; }
    if (S.pan) {
      S.cam.cx = S.pan.cx - (ev.clientX - S.pan.x) / S.view.scale;
      S.cam.cy = S.pan.cy - (ev.clientY - S.pan.y) / S.view.scale;
      applyView();
      return;
    }
    const [ux, uy] = toUnits(ev);
    S.hover = [snap(clampX(ux)), snap(clampY(uy))];
    const inside = ux >= 0 && uy >= 0 && ux <= S.arena.width && uy <= S.arena.height;
    $("cursor-pos").textContent = inside
      ? `x ${ux.toFixed(1)}, y ${uy.toFixed(1)} units · cell (${Math.floor(ux * S.arena.resolution)}, ${Math.floor(uy * S.arena.resolution)})`
      : "";
    const D = S.drag;
    if (!D) {
      if (S.tool === "select" && !isRunning()) {
        setCursor(handleAt(ev) ? "resizing" : hitTest(ux, uy) ? "moving" : "tool-select");
      }
      if (S.draft) draw();
      return;
    }
    if (D.mode === "paint") {
      paintTo(D, ux, uy);
    } else if (D.mode === "draw") {
      if (Math.hypot(ev.clientX - D.startPx[0], ev.clientY - D.startPx[1]) > 4) D.moved = true;
      if (!D.moved) return;
      const sh = dragShape(S.tool, D.start, S.hover);
      const colour = S.tool === "start" ? COLOURS.start : S.tool === "goal" ? COLOURS.goal : COLOURS.obstacle;
      S.preview = sh ? { shape: sh, colour } : null;
      draw();
    } else if (D.mode === "move") {
      const [a, b, c, d] = bounds(D.orig);
      let dx = ux - D.start[0], dy = uy - D.start[1];
      if ($("snap").checked) { dx = snap(dx); dy = snap(dy); }
      dx = Math.min(Math.max(dx, -a), S.arena.width - c);
      dy = Math.min(Math.max(dy, -b), S.arena.height - d);
      setSelected(translate(D.orig, dx, dy));
      draw();
    } else if (D.mode === "resize") {
      const [a, b, c, d] = D.box, px = S.hover[0], py = S.hover[1], m = cellStep();
      let box;
      if (D.handle === "nw") box = [Math.min(px, c - m), Math.min(py, d - m), c, d];
      else if (D.handle === "ne") box = [a, Math.min(py, d - m), Math.max(px, a + m), d];
      else if (D.handle === "se") box = [a, b, Math.max(px, a + m), Math.max(py, b + m)];
      else box = [Math.min(px, c - m), b, c, Math.max(py, b + m)];
      setSelected(fitTo(D.orig, D.box, box));
      draw();
    }
  }

  /** The start or goal zone under the pointer ("start", "goal" or null); a zone too small to
   * see is grabbed within its ring. */
  function zoneAt(ev, ux, uy) {
    const r = canvas.getBoundingClientRect(), px = ev.clientX - r.left, py = ev.clientY - r.top;
    for (const name of ["goal", "start"]) {
      const z = S.arena[name];
      if (!z) continue;
      if (contains(z, ux, uy)) return name;
      const [x0, y0, x1, y1] = bounds(z), [cx, cy] = toPx((x0 + x1) / 2, (y0 + y1) / 2);
      if (Math.hypot(px - cx, py - cy) <= MARKER_PX / 2 + 2) return name;
    }
    return null;
  }

  // ------------------------------------------------------------------ painting cells
  const gridCells = () => [Math.round(S.arena.width * S.arena.resolution), Math.round(S.arena.height * S.arena.resolution)];
  /** The arena's raster layer, made (all free) when it has none. */
  function ensureRaster() {
    let ras = S.arena.obstacles.find((o) => o.type === "raster");
    if (!ras) {
      const [w, h] = gridCells();
      ras = { type: "raster", rows: Array.from({ length: h }, () => ".".repeat(w)) };
      S.arena.obstacles.unshift(ras);
      if (S.selected && S.selected.kind === "obstacle") S.selected = { kind: "obstacle", index: S.selected.index + 1 };
    }
    return ras;
  }
  /** Whether a shape other than the raster may cover cell (x, y). */
  function shapeOver(x, y) {
    const r = S.arena.resolution, a = x / r, b = y / r, c = (x + 1) / r, d = (y + 1) / r;
    return S.arena.obstacles.some((o) => {
      if (o.type === "raster") return false;
      const [x0, y0, x1, y1] = bounds(o);
      return x0 < c && x1 > a && y0 < d && y1 > b;
    });
  }
  /** The cells a brush stroke from the last point to (ux, uy) covers (units). */
  function strokeCells(D, ux, uy) {
    const r = S.arena.resolution, [w, h] = gridCells();
    const size = Math.min(25, Math.max(1, parseInt($("brush-size").value, 10) || 1)), lo = Math.floor((size - 1) / 2);
    const to = [Math.floor(ux * r), Math.floor(uy * r)], from = D.last || to;
    D.last = to;
    const n = Math.max(Math.abs(to[0] - from[0]), Math.abs(to[1] - from[1]), 1), out = [], seen = new Set();
    for (let k = 0; k <= n; k++) {
      const cx = Math.round(from[0] + ((to[0] - from[0]) * k) / n), cy = Math.round(from[1] + ((to[1] - from[1]) * k) / n);
      for (let y = cy - lo; y < cy - lo + size; y++) {
        for (let x = cx - lo; x < cx - lo + size; x++) {
          if (x < 0 || y < 0 || x >= w || y >= h || seen.has(y * w + x)) continue;
          seen.add(y * w + x); out.push([x, y]);
        }
      }
    }
    return out;
  }
  function paintTo(D, ux, uy) {
    const cells = strokeCells(D, ux, uy);
    if (cells.length) paintCells(D, cells);
  }
  function paintCells(D, cells) {
    if (D.pending) { D.queue.push(...cells); return; }
    if (!D.value && S.arena.obstacles.some((o) => o.type !== "raster") && cells.some(([x, y]) => shapeOver(x, y))) {
      D.pending = true; D.queue = cells.slice();
      flattenArena().then(() => {
        setStatus("notice", "The shapes were turned into cells so that they can be erased; Ctrl+Z brings them back.", "ok");
      }).catch((e) => {
        setStatus("notice", `Cannot erase the shapes: ${e.message}`, "bad");
      }).finally(() => {
        D.pending = false;
        const q = D.queue; D.queue = [];
        if (q.length) paintCells(D, q);
        if (D.finished) finishPaint(D);
      });
      return;
    }
    const ras = ensureRaster(), ch = D.value ? "@" : ".";
    const img = S.raster.rows === ras.rows ? S.raster.image : null, c = img && img.getContext("2d");
    if (c) c.fillStyle = COLOURS.obstacle;
    for (const [x, y] of cells) {
      const row = ras.rows[y];
      if (row[x] === ch) continue;
      ras.rows[y] = row.slice(0, x) + ch + row.slice(x + 1);
      if (c) { if (D.value) c.fillRect(x, y, 1, 1); else c.clearRect(x, y, 1, 1); }
    }
    draw();
  }
  function finishPaint(D) {
    const ras = S.arena.obstacles.find((o) => o.type === "raster");
    if (ras && !ras.rows.join("").includes("@") && !JSON.parse(D.before).obstacles.some((o) => o.type === "raster")) {
      S.arena.obstacles = S.arena.obstacles.filter((o) => o !== ras); // a stroke that blocked nothing leaves no layer
    }
    commit(D.before);
    S.raster.rows = null; // the layer's image is drawn again from its rows
    draw();
  }
  /** Every obstacle as one raster layer of cells, as the server rasterises them. */
  async function flattenArena() {
    const j = await (await api("/api/arena/flatten", { arena: S.arena, params: params() })).json();
    S.arena.obstacles = j.arena.obstacles;
    S.selected = null;
    syncSelection();
  }

  function setSelected(sh) {
    const s = S.selected;
    if (s.kind === "obstacle") S.arena.obstacles[s.index] = sh;
    else S.arena[s.kind] = sh;
  }

  function onPointerUp(ev) {
    if (ev.pointerType === "touch") S.touches.delete(ev.pointerId);
    if (S.pan) { S.pan = null; canvas.classList.remove("panning"); return; }
    const D = S.drag;
    S.drag = null;
    if (!D) return;
    if (D.mode === "paint") {
      D.finished = true;
      if (!D.pending) finishPaint(D);
      return;
    }
    if (D.mode === "move" && S.selected && S.points[S.selected.kind]) { // a point moves with its zone
      const [a, b, c, d] = bounds(S.arena[S.selected.kind]), r = S.arena.resolution;
      S.points[S.selected.kind] = [Math.floor(((a + c) / 2) * r), Math.floor(((b + d) / 2) * r)];
      syncScen();
    }
    if (D.mode === "draw") {
      S.preview = null;
      if (!D.moved) {
        if (S.tool === "polygon") polygonClick(D.start);
        draw();
        return;
      }
      const sh = dragShape(S.tool, D.start, S.hover);
      if (!sh) { draw(); return; }
      if (S.tool === "start" || S.tool === "goal") {
        S.arena[S.tool] = sh;
        S.selected = { kind: S.tool };
        if (S.points[S.tool]) { S.points[S.tool] = null; syncScen(); } // a new zone replaces the scenario's cell
      } else {
        S.arena.obstacles.push(sh);
        S.selected = { kind: "obstacle", index: S.arena.obstacles.length - 1 };
      }
      commit(D.before);
    } else {
      commit(D.before);
      syncSelection();
      draw();
    }
  }

  function polygonClick(p) {
    if (!S.draft) S.draft = [];
    const first = S.draft[0];
    if (first && S.draft.length >= 3) {
      const [a, b] = toPx(first[0], first[1]), [c, d] = toPx(p[0], p[1]);
      if (Math.hypot(a - c, b - d) < 8) { closePolygon(); return; }
    }
    const last = S.draft[S.draft.length - 1];
    if (!last || last[0] !== p[0] || last[1] !== p[1]) S.draft.push(p);
    setHint(`Polygon: ${S.draft.length} vertices. Double-click, Enter or click the first vertex to close; Esc cancels.`);
  }
  function closePolygon() {
    const pts = S.draft;
    S.draft = null;
    setHint(TOOL_HINTS[S.tool]);
    if (!pts || pts.length < 3) { draw(); return; }
    edit((a) => a.obstacles.push({ type: "polygon", vertices: pts }));
    S.selected = { kind: "obstacle", index: S.arena.obstacles.length - 1 };
    syncSelection();
    draw();
  }

  function setTool(tool) {
    if (isRunning()) return;
    S.tool = tool;
    S.draft = null;
    for (const b of document.querySelectorAll(".tool")) b.classList.toggle("active", b.dataset.tool === tool);
    setCursor(tool === "select" ? "tool-select" : tool === "view" ? "tool-view" : "drawing");
    for (const b of document.querySelectorAll(".tool")) b.setAttribute("aria-pressed", String(b.dataset.tool === tool));
    setHint(TOOL_HINTS[tool]);
    draw();
  }
  const setHint = (t) => { $("tool-hint").textContent = t; };
  function setCursor(name) { // the tool's cursor; panning and a held space bar keep theirs
    canvas.classList.remove("tool-select", "tool-view", "drawing", "moving", "resizing");
    canvas.classList.add(name);
  }

  /** Space held over the canvas (or with the canvas focused) turns a left drag into a pan. */
  function onSpace(ev) {
    const typing = ["INPUT", "SELECT", "TEXTAREA"].includes(document.activeElement?.tagName);
    if (ev.key !== " " || typing) return false;
    if (!S.overCanvas && document.activeElement !== canvas && !(ev.type === "keyup" && S.spaceHeld)) return false;
    ev.preventDefault(); // no page scroll
    S.spaceHeld = ev.type === "keydown";
    canvas.classList.toggle("grab", S.spaceHeld);
    return true;
  }

  function onKey(ev) {
    if (onSpace(ev)) return;
    const typing = ["INPUT", "SELECT", "TEXTAREA"].includes(document.activeElement?.tagName);
    const mod = ev.ctrlKey || ev.metaKey;
    if (mod && ev.key.toLowerCase() === "z" && !typing) { ev.preventDefault(); ev.shiftKey ? redo() : undo(); return; }
    if (mod && ev.key.toLowerCase() === "y" && !typing) { ev.preventDefault(); redo(); return; }
    if (typing || mod) return;
    if (ev.key === "Delete" || ev.key === "Backspace") { ev.preventDefault(); deleteSelected(); return; }
    if (ev.key === "Escape") { S.draft = null; S.selected = null; setHint(TOOL_HINTS[S.tool]); syncSelection(); draw(); return; }
    if (ev.key === "Enter" && S.draft) { closePolygon(); return; }
    if (document.activeElement === canvas && ev.key.startsWith("Arrow")) { // the arrow keys pan the focused canvas
      ev.preventDefault();
      const d = 60, k = { ArrowLeft: [d, 0], ArrowRight: [-d, 0], ArrowUp: [0, d], ArrowDown: [0, -d] }[ev.key];
      stopFollowing();
      panBy(k[0], k[1]);
      return;
    }
    const tools = { v: "select", r: "rectangle", c: "circle", t: "triangle", p: "polygon", s: "start", g: "goal",
      b: "paint", e: "erase", h: "view" };
    if (tools[ev.key.toLowerCase()]) setTool(tools[ev.key.toLowerCase()]);
    if (ev.key === "+" || ev.key === "=") zoomCentre(1.5);
    else if (ev.key === "-") zoomCentre(1 / 1.5);
    else if (ev.key === "0") fitView();
  }

  // ------------------------------------------------------------------ server
  async function api(path, body, opts = {}) {
    const init = body instanceof FormData ? { method: "POST", body }
      : body !== undefined ? { method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(body) }
        : { method: opts.method || "GET" };
    const res = await fetch(path, init);
    if (!res.ok) {
      let msg = `${res.status} ${res.statusText}`;
      try { const j = await res.json(); msg = j.detail || msg; } catch (e) { /* not JSON */ }
      const err = new Error(msg); err.status = res.status; throw err;
    }
    return res;
  }

  function setStatus(id, text, kind) {
    const el = $(id);
    el.textContent = text;
    el.className = "status" + (kind ? " " + kind : "");
    el.hidden = !text;
  }

  // the planner's options form, generated from the JSON Schema of its declaration
  function plannerInfo() {
    const name = $("p-planner").value;
    return (S.info && S.info.planner_options && S.info.planner_options[name]) || null;
  }

  function buildPlannerForm() {
    const box = $("planner-options");
    const pi = plannerInfo();
    const old = S.optionValues || {};
    box.replaceChildren();
    $("planner-description").textContent = pi ? pi.description : "";
    $("sensing-note").textContent = !pi ? "" : pi.local
      ? `${$("p-planner").value} plans locally: with a sensing range its robots know only what they have sensed; the fog lifts as they move.`
      : `${$("p-planner").value} plans with full knowledge of a static map: leave the sensing range and movers at 0.`;
    if (!pi) return;
    const props = pi.schema.properties || {};
    for (const [key, prop] of Object.entries(props)) {
      const label = document.createElement("label");
      label.title = prop.description || key;
      const span = document.createElement("span");
      span.textContent = prop.title || key;
      let input;
      const choices = prop.enum || (prop.anyOf ? null : null);
      if (choices) {
        input = document.createElement("select");
        for (const c of choices) {
          const o = document.createElement("option"); o.value = c; o.textContent = c; input.appendChild(o);
        }
      } else if (prop.type === "boolean") {
        input = document.createElement("input"); input.type = "checkbox";
      } else {
        input = document.createElement("input");
        input.type = (prop.type === "integer" || prop.type === "number") ? "number" : "text";
        if (prop.type === "integer") input.step = "1";
        if (prop.type === "number") input.step = "any";
        const lo = prop.minimum !== undefined ? prop.minimum : prop.exclusiveMinimum;
        const hi = prop.maximum !== undefined ? prop.maximum : prop.exclusiveMaximum;
        if (lo !== undefined) input.min = lo;
        if (hi !== undefined) input.max = hi;
      }
      input.id = "p-opt-" + key;
      input.dataset.testid = "param-" + key.replace(/_/g, "-");
      input.dataset.option = key;
      input.dataset.kind = prop.type || (choices ? "string" : "string");
      const value = key in old ? old[key] : prop.default;
      if (input.type === "checkbox") input.checked = !!value; else if (value !== undefined && value !== null) input.value = value;
      if (pi.agents_option === key && S.info) input.max = Math.min(Number(input.max || Infinity), S.info.limits.max_robots);
      input.addEventListener("change", () => { S.optionValues = plannerOptions(); scheduleCheck(); });
      label.append(span, input);
      box.appendChild(label);
    }
  }

  function plannerOptions() {
    const out = {};
    for (const el of document.querySelectorAll("#planner-options [data-option]")) {
      const k = el.dataset.option;
      if (el.type === "checkbox") { out[k] = el.checked; continue; }
      const raw = el.value.trim();
      if (raw === "") continue;
      if (el.dataset.kind === "integer") { const v = parseInt(raw, 10); out[k] = Number.isFinite(v) ? v : raw; }
      else if (el.dataset.kind === "number") { const v = parseFloat(raw); out[k] = Number.isFinite(v) ? v : raw; }
      else out[k] = raw;
    }
    return out;
  }

  function params() {
    const num = (id, int) => {
      const raw = $("p-" + id).value.trim();
      if (raw === "") return null;
      const v = int ? parseInt(raw, 10) : parseFloat(raw);
      return Number.isFinite(v) ? v : raw;
    };
    const p = { planner: $("p-planner").value, options: plannerOptions() };
    for (const k of ["seed", "steps", "vicinity_depth", "movers"]) p[k] = num(k, true);
    for (const k of ["goal_tolerance", "delay_ms", "sensing"]) p[k] = num(k, false);
    p.sensor_model = $("p-sensor_model").value || undefined;
    const defaults = S.info ? S.info.defaults : {};
    for (const k of Object.keys(p)) if (p[k] === null && !["steps", "goal_tolerance"].includes(k) && k in defaults) p[k] = defaults[k];
    for (const k of ["steps", "goal_tolerance"]) if (p[k] === null) delete p[k];
    for (const k of ["start", "goal"]) if (S.points[k]) p[k] = S.points[k];
    return p;
  }

  let checkTimer = null, checkSeq = 0;
  function scheduleCheck() {
    clearTimeout(checkTimer);
    checkTimer = setTimeout(checkArena, 250);
  }
  async function checkArena() {
    const seq = ++checkSeq;
    try {
      const res = await api("/api/arena/check", { arena: S.arena, params: params() });
      const j = await res.json();
      if (seq !== checkSeq) return;
      S.check = j;
      const tol = j.goal_tolerance > 0 ? `goal tolerance ${+j.goal_tolerance.toFixed(2)} cells (the dashed circle)` : "the exact goal cell";
      const start = S.points.start ? "a start cell" : plural(j.start_cells, "start cell");
      setStatus("arena-status", `Ready to run: ${j.grid.width} × ${j.grid.height} cells, ${start}, step limit ${j.step_limit}, ${tol}.`, "ok");
    } catch (e) {
      if (seq !== checkSeq) return;
      S.check = null;
      setStatus("arena-status", e.message, "bad");
    }
    if (!S.run) draw();
    refreshOverlays();
  }

  let overlaySeq = 0;
  async function refreshOverlays() {
    const seq = ++overlaySeq;
    for (const layer of ["obstacle", "power"]) {
      if (!$("overlay-" + layer).checked) { S.overlay[layer] = null; continue; }
      try {
        const res = await api(`/api/overlays/${layer}`, { arena: S.arena, params: params() });
        const blob = await res.blob();
        const img = await createImageBitmap(blob);
        if (seq === overlaySeq) S.overlay[layer] = img;
      } catch (e) {
        if (seq === overlaySeq) { S.overlay[layer] = null; setStatus("arena-status", `${layer} overlay: ${e.message}`, "bad"); }
      }
    }
    draw();
  }

  async function saveArena() {
    const fmt = $("save-format").value;
    try {
      const res = await api(`/api/arena/export?format=${fmt}`, { arena: S.arena });
      const blob = await res.blob();
      const m = /filename="([^"]+)"/.exec(res.headers.get("Content-Disposition") || "");
      const a = document.createElement("a");
      a.href = URL.createObjectURL(blob);
      a.download = m ? m[1] : `arena.${fmt}`;
      document.body.appendChild(a); a.click(); a.remove();
      setTimeout(() => URL.revokeObjectURL(a.href), 10000);
      setStatus("notice", `Saved ${a.download}. Run it with: swarmpath run ${a.download}`, "ok");
    } catch (e) {
      setStatus("notice", `Cannot save: ${e.message}`, "bad");
    }
  }

  async function loadFiles(files) {
    if (!files.length) return;
    const fd = new FormData();
    for (const f of files) fd.append("files", f, f.name);
    setStatus("notice", `Reading ${[...files].map((f) => f.name).join(", ")}…`, "busy");
    try {
      const j = await (await api("/api/import", fd)).json();
      if (j.kind === "scen") {
        loadScen(j);
      } else if (j.arena && j.arena.depth !== undefined && window.swarmpath3d) { // a voxel world: the 3D view
        setStatus("notice", `Loaded the 3D world ${j.name}; it is shown and run in the 3D view.`, "ok");
        await window.swarmpath3d.open(j);
      } else if (j.arena) {
        replaceArena(j.arena);
        setStatus("notice", `Loaded the arena ${j.name}.`, "ok");
      } else {
        const L = j.layer, A = S.arena;
        const doc = {
          version: 1, name: j.name.replace(/\.[^.]+$/, ""), width: L.width, height: L.height,
          resolution: L.resolution, min_gap: 0,
          start: L.start || A.start, goal: L.goal || A.goal, obstacles: [L.raster],
        };
        replaceArena(doc);
        setStatus("notice", `Loaded the ${j.kind} map ${j.name} as the obstacle layer (${L.cells[0]} × ${L.cells[1]} cells); the zones were placed in free space: move them as you like.`, "ok");
      }
    } catch (e) {
      setStatus("notice", `Cannot load the file: ${e.message}`, "bad");
    }
  }

  // ------------------------------------------------------------------ MovingAI scenarios
  /** A .scen file's rows for the loaded map: a row picker that sets the start and goal cells. */
  function loadScen(j) {
    const [w, h] = gridCells(), rows = j.scenarios;
    if (!rows.length) { setStatus("notice", `${j.name} holds no problem.`, "bad"); return; }
    const bad = rows.find((r) => r.width !== w || r.height !== h);
    if (bad) {
      setStatus("notice", `${j.name} is for a ${bad.width} × ${bad.height} map (${bad.map}); the arena here is ${w} × ${h} cells: load its map first.`, "bad");
      return;
    }
    S.scen = { name: j.name, rows };
    const sel = $("scen-row");
    sel.replaceChildren();
    const none = document.createElement("option");
    none.value = ""; none.textContent = "choose a problem…";
    sel.appendChild(none);
    for (const r of rows) {
      const o = document.createElement("option");
      o.value = String(r.row);
      o.textContent = `row ${r.row} · bucket ${r.bucket} · (${r.start}) → (${r.goal}) · optimal ${r.optimal.toFixed(2)}`;
      sel.appendChild(o);
    }
    $("scen-label").textContent = `Row of ${j.name}`;
    $("scen-section").hidden = false;
    setStatus("notice", `Loaded ${plural(rows.length, "problem")} from ${j.name}: pick one in Scenario.`, "ok");
    syncScen();
  }
  /** Set the start and goal cells of scenario row `i`; their zones become those cells. */
  function pickScen(i) {
    const r = S.scen && S.scen.rows.find((q) => q.row === i);
    if (!r) return;
    const res = S.arena.resolution, cell = ([x, y]) => ({ type: "rectangle", x: x / res, y: y / res, width: 1 / res, height: 1 / res });
    S.points = { start: r.start.slice(), goal: r.goal.slice() };
    S.scenRow = r;
    $("p-goal_tolerance").value = "0"; // a benchmark's goal is its cell
    edit((a) => { a.start = cell(r.start); a.goal = cell(r.goal); });
    syncScen();
  }
  function clearPoints() {
    S.points = { start: null, goal: null };
    S.scenRow = null;
    $("scen-row").value = "";
    syncScen();
    scheduleCheck();
  }
  /** Whether the start and goal cells are those of the picked .scen row. */
  function scenMatches() {
    const P = S.points, r = S.scenRow, same = (a, b) => a && b && a[0] === b[0] && a[1] === b[1];
    return !!(r && same(P.start, r.start) && same(P.goal, r.goal));
  }
  function syncScen() {
    const P = S.points, r = S.scenRow;
    const parts = [];
    if (P.start) parts.push(`start cell (${P.start.join(", ")})`);
    if (P.goal) parts.push(`goal cell (${P.goal.join(", ")})`);
    let note = parts.length ? `Uses the ${parts.join(" and the ")}; drag them to move them.` : "The start and goal zones are used.";
    if (scenMatches()) {
      note += ` Optimal length ${r.optimal.toFixed(2)} cells.`;
    }
    $("scen-note").textContent = note;
    $("scen-clear").hidden = !(P.start || P.goal);
    if (!S.scen) $("scen-section").hidden = !(P.start || P.goal);
  }

  // ------------------------------------------------------------------ comparison of planners
  function buildComparePlanners() {
    const box = $("compare-planners");
    for (const el of box.querySelectorAll("label")) el.remove();
    const names = S.info ? S.info.planners : [];
    for (const name of names) {
      const pi = S.info.planner_options[name] || {};
      const lab = document.createElement("label");
      lab.className = "check";
      lab.title = pi.description || name;
      const box2 = document.createElement("input");
      box2.type = "checkbox"; box2.value = name; box2.dataset.testid = `compare-${name}`;
      box2.checked = ["pso", "astar", "dstar-lite"].includes(name);
      lab.append(box2, document.createTextNode(" " + name));
      box.appendChild(lab);
    }
  }
  async function waitForRun(id) {
    for (;;) {
      const info = await (await api(`/api/runs/${id}`)).json();
      if (["done", "cancelled", "failed"].includes(info.state)) return info;
      await new Promise((r) => setTimeout(r, 150));
    }
  }
  /** Run every ticked planner on the arena, one after another, with the same run parameters. */
  async function runCompare() {
    const names = [...$("compare-planners").querySelectorAll("input:checked")].map((el) => el.value);
    if (!names.length) { setStatus("compare-status", "Tick at least one planner.", "bad"); return; }
    if (isRunning() || S.comparing) return;
    clearRun();
    S.comparing = true; S.compare = null;
    $("compare").disabled = true; $("run").disabled = true;
    const base = params(), chosen = base.planner, rows = [];
    try {
      for (const [i, name] of names.entries()) {
        setStatus("compare-status", `Running ${name} (${i + 1} of ${names.length})…`, "busy");
        const p = { ...base, planner: name, delay_ms: 0, options: name === chosen ? base.options : {} };
        const row = { planner: name, colour: COMPARE_COLOURS[i % COMPARE_COLOURS.length], path: null, result: null, error: null };
        try {
          const started = await (await api("/api/runs", { arena: S.arena, params: p })).json();
          const info = await waitForRun(started.id);
          if (info.state === "done") { row.result = info.result; row.path = info.path; } else row.error = info.error || info.state;
        } catch (e) { row.error = e.message; }
        rows.push(row);
        S.compare = { rows };
        showCompare();
        draw();
      }
      const ok = rows.filter((r) => r.result && r.result.success).length;
      const starts = new Set(rows.filter((r) => r.result).map((r) => String(r.result.start)));
      const fair = starts.size <= 1 ? "" : " They started from different cells of the start zone, so their lengths do not compare: give them one start cell (a .scen row).";
      const opt = scenMatches() ? ` The optimal length is ${S.scenRow.optimal.toFixed(2)} cells.` : "";
      setStatus("compare-status", `Compared ${plural(rows.length, "planner")}: ${ok} reached the goal.${opt}${fair}`, fair ? "bad" : "ok");
    } finally {
      S.comparing = false;
      $("compare").disabled = false;
      runControls();
    }
  }
  function showCompare() {
    const C = S.compare, table = $("compare-table"), body = table.querySelector("tbody");
    body.replaceChildren();
    $("compare-clear").hidden = !C;
    table.hidden = !C;
    if (!C) return;
    for (const row of C.rows) {
      const tr = document.createElement("tr");
      tr.dataset.testid = `compare-row-${row.planner}`;
      const r = row.result;
      const cells = r
        ? [r.success ? "goal" : r.reason, String(r.steps), r.path_length.toFixed(2), `${r.wall_time_s.toFixed(2)} s`]
        : [`failed: ${row.error}`, "", "", ""];
      const th = document.createElement("th");
      th.scope = "row";
      const sw = document.createElement("span");
      sw.className = "swatch"; sw.style.background = row.colour; sw.setAttribute("aria-hidden", "true");
      th.append(sw, document.createTextNode(row.planner));
      tr.appendChild(th);
      for (const c of cells) { const td = document.createElement("td"); td.textContent = c; tr.appendChild(td); }
      body.appendChild(tr);
    }
  }
  function clearCompare() {
    S.compare = null;
    showCompare();
    $("compare-status").hidden = true;
    draw();
  }

  // ------------------------------------------------------------------ runs
  const isActive = (R) => R && ["starting", "running", "paused", "writing"].includes(R.state);
  const isRunning = () => !!(S.run && ["starting", "running", "paused"].includes(S.run.state));

  function clearRun() {
    if (S.run && S.run.es) S.run.es.close();
    S.run = null;
    $("clear-run").hidden = true;
    $("replay-box").hidden = true;
    $("progress-bar").style.width = "0";
    draw();
  }

  function runControls() {
    const R = S.run, running = isRunning();
    $("run").disabled = running || (R && R.state === "writing") || !!S.comparing;
    $("compare").disabled = running || !!S.comparing;
    $("pause").disabled = !(R && ["running", "paused"].includes(R.state));
    $("cancel").disabled = !(R && ["running", "paused"].includes(R.state));
    $("pause").innerHTML = R && R.state === "paused" ? "&#x25b6; Resume" : "&#10074;&#10074; Pause";
    $("pause").dataset.state = R && R.state === "paused" ? "paused" : "running";
    for (const b of document.querySelectorAll(".tool, #undo, #redo, #new-arena, #example-arena")) b.disabled = running;
    if (!running) { $("undo").disabled = !S.undo.length; $("redo").disabled = !S.redo.length; }
    canvas.classList.toggle("locked", running);
  }

  function describeResult(res) {
    if (!res) return "";
    const len = res.path_length.toFixed(2), robots = plural(res.robots, "robot");
    const wall = Number.isFinite(res.wall_time_s) ? `, ${res.wall_time_s.toFixed(2)} s` : "";
    if (res.success) {
      const off = res.end && res.goal ? Math.hypot(res.end[0] - res.goal[0], res.end[1] - res.goal[1]) : 0;
      const where = off > 0 && S.run && S.run.tolerance > 0
        ? ` It ended ${off.toFixed(1)} cells from the goal cell, inside the goal tolerance of ${+S.run.tolerance.toFixed(2)} (the dashed circle).` : "";
      return `Goal reached in ${plural(res.steps, "step")}; path ${len} cells long (${robots}, seed ${res.seed}${wall}).${where}`;
    }
    const why = res.reason === "step_limit" ? "at the step limit" : `(${res.reason})`;
    return `Stopped ${why} after ${plural(res.steps, "step")} without reaching the goal; path so far ${len} cells (${robots}${wall}). Try other planner options, more steps or a larger goal tolerance.`;
  }

  /** How far run R is: its step, against the step limit when that is the planner's budget, else
   * the planner's own progress (an ant colony counts iterations: its steps may pass the map's limit). */
  function progressText(R, step) {
    const P = R.progress, own = P && P[1] > 0 && P[1] !== R.limit;
    if (own) return `step ${step}, ${Math.min(100, Math.round((100 * P[0]) / P[1]))}% of the planner's budget`;
    if (R.limit && step <= R.limit) return `step ${step} of at most ${R.limit}`;
    return `step ${step}`;
  }
  function progressFraction(R, step) {
    const P = R.progress;
    if (P && P[1] > 0 && P[1] !== R.limit) return P[0] / P[1];
    return step / (R.limit || 1);
  }

  async function startRun() {
    if (isRunning()) return;
    clearRun();
    S.selected = null; syncSelection();
    S.run = { id: null, state: "starting", positions: [], leader: 0, trail: [], path: null, goalCell: null, tolerance: 0,
      fog: null, movers: [], progress: null, search: null, replay: null };
    runControls();
    setStatus("run-status", "Starting…", "busy");
    $("downloads-section").hidden = true;
    try {
      const info = await (await api("/api/runs", { arena: S.arena, params: params() })).json();
      Object.assign(S.run, { id: info.id, state: info.state, goalCell: info.goal_cell, tolerance: info.goal_tolerance, limit: info.step_limit });
      listen(S.run);
    } catch (e) {
      S.run = null;
      setStatus("run-status", `Cannot run: ${e.message}`, "bad");
    }
    runControls();
    draw();
  }

  /** The planner's search layer of run R (expanded cells, pheromone), fetched again at most every
   * SEARCH_MS while it runs, once more when it ends. */
  const SEARCH_ORDER = ["expanded", "pheromone", "visits"], SEARCH_MS = 150;
  async function refreshSearch(R, names, final = false) {
    const name = SEARCH_ORDER.find((n) => names.includes(n));
    if (!name || !R.id) return;
    const now = performance.now();
    if (R.searchBusy || (!final && R.searchAt && now - R.searchAt < SEARCH_MS)) return;
    R.searchBusy = true; R.searchAt = now;
    try {
      const blob = await (await api(`/api/runs/${R.id}/layers/${name}`)).blob();
      const img = await createImageBitmap(blob);
      if (S.run === R) { R.search = { name, img, count: (R.search ? R.search.count : 0) + 1 }; draw(); }
    } catch (e) { /* the next step asks again */ }
    R.searchBusy = false;
  }

  function listen(R) {
    const es = new EventSource(`/api/runs/${R.id}/events`);
    R.es = es;
    es.addEventListener("hello", (ev) => {
      const h = JSON.parse(ev.data);
      R.limit = h.step_limit; R.goalCell = h.goal_cell; R.tolerance = h.goal_tolerance;
      R.grid = h.grid;
      R.fog = h.sensing ? makeFog(h.grid.width, h.grid.height) : null;
    });
    es.addEventListener("step", (ev) => {
      if (S.run !== R) return;
      const s = JSON.parse(ev.data);
      R.state = s.state;
      if (s.positions.length) R.positions = s.positions;
      R.leader = s.leader;
      R.trail = s.trail_from === 0 ? s.trail : R.trail.concat(s.trail);
      if (R.fog && s.known) liftFog(R.fog, s.known);
      R.movers = s.movers || [];
      R.step = s.step;
      if (s.progress) R.progress = s.progress;
      if (s.layers && s.layers.length) { R.layers = s.layers; refreshSearch(R, s.layers); }
      followSwarm(R);
      $("progress-bar").style.width = `${Math.min(100, 100 * progressFraction(R, s.step))}%`;
      if (s.state === "writing" && s.result) {
        setStatus("run-status", describeResult(s.result) + " Writing the result files…", s.result.success ? "ok" : "bad");
      } else if (s.state === "paused") {
        setStatus("run-status", `Paused at ${progressText(R, s.step)}.`, "busy");
      } else if (s.state === "running" && !s.positions.length && s.layers && s.layers.length) {
        setStatus("run-status", "Running: the search spreads, in the order the planner expanded the cells.", "busy");
      } else if (s.state === "running") {
        const known = R.fog ? ` ${((100 * R.fog.known) / (R.fog.w * R.fog.h)).toFixed(1)}% of the map known.` : "";
        setStatus("run-status", `Running: ${progressText(R, s.step)}.${known}`, "busy");
      }
      runControls();
      draw();
    });
    es.addEventListener("done", (ev) => {
      es.close();
      if (S.run !== R) return;
      const info = JSON.parse(ev.data);
      R.state = info.state;
      if (info.path && info.path.length) R.path = info.path;
      if (info.state === "done") {
        $("progress-bar").style.width = "100%";
        setStatus("run-status", describeResult(info.result), info.result.success ? "ok" : "bad");
        showDownloads(info);
        if (R.layers) refreshSearch(R, R.layers, true);
        loadReplay(R);
      } else if (info.state === "cancelled") {
        setStatus("run-status", `Cancelled at step ${info.step}.${info.error ? " " + info.error : ""}`, "bad");
      } else {
        setStatus("run-status", `Failed: ${info.error}`, "bad");
      }
      $("clear-run").hidden = false;
      runControls();
      draw();
    });
    es.onerror = () => {
      if (S.run === R && isActive(R) && es.readyState === EventSource.CLOSED) {
        setStatus("run-status", "Lost the connection to the server.", "bad");
        R.state = "failed";
        runControls();
      }
    };
  }

  // ------------------------------------------------------------------ replay of a finished run
  async function loadReplay(R) {
    try {
      const data = await (await api(`/api/runs/${R.id}/replay`)).json();
      if (S.run !== R || !data.steps.length) return;
      R.replay = { data, at: null, fog: null };
      const slider = $("replay"), last = data.steps.length - 1;
      slider.max = String(last); slider.value = String(last);
      $("replay-box").hidden = false;
      showReplayStep(R, last, false);
    } catch (e) { /* a run without a replay keeps its last frame */ }
  }
  /** Show frame k of the replay (the last frame shows the run as it ended). */
  function showReplayStep(R, k, redraw = true) {
    const P = R.replay;
    if (!P) return;
    const last = P.data.steps.length - 1;
    k = Math.min(Math.max(0, k | 0), last);
    P.at = k === last ? null : k;
    const step = P.data.steps[k];
    if (P.data.known_at && R.grid) {
      if (!P.fog) P.fog = makeFog(R.grid.width, R.grid.height);
      const d = P.fog.img.data, known = P.data.known_at;
      let n = 0;
      for (let i = 0; i < known.length; i++) {
        const on = known[i] >= 0 && known[i] <= step;
        d[4 * i + 3] = on ? 0 : FOG_RGBA[3];
        n += on;
      }
      P.fog.known = n;
      P.fog.ctx.putImageData(P.fog.img, 0, 0);
      if (P.at === null) R.fog = R.fog || P.fog; // the end: the live fog as it was
    }
    const total = P.data.steps[last];
    const searchNote = R.search && P.at !== null && $("show-search").checked ? " (the search as it ended)" : "";
    $("replay-step").textContent = `step ${step} of ${total}${searchNote}`;
    $("replay").setAttribute("aria-valuetext", `step ${step} of ${total}`);
    if (redraw) draw();
  }

  // watch a run the server already has (runs.js lists them): its arena, then its stream from the start
  function watchRun(info, arena) {
    if ((info.dims === 3 || (arena && arena.depth !== undefined)) && window.swarmpath3d) return window.swarmpath3d.watch(info, arena);
    if (window.swarmpath3d && window.swarmpath3d.isOpen()) $("v3-close").click();
    clearRun();
    if (arena) replaceArena(arena);
    S.run = { id: info.id, state: info.state, positions: [], leader: 0, trail: [], path: null, goalCell: info.goal_cell,
      tolerance: info.goal_tolerance, limit: info.step_limit, fog: null, movers: [], progress: null, search: null, replay: null };
    $("downloads-section").hidden = true;
    setStatus("run-status", `Watching run ${info.id.slice(0, 8)}…`, "busy");
    listen(S.run);
    runControls();
    draw();
  }

  async function control(action) {
    const R = S.run;
    if (!R || !R.id) return;
    if (action === "toggle") action = R.state === "paused" ? "resume" : "pause";
    try {
      const info = await (await api(`/api/runs/${R.id}/${action}`, {})).json();
      if (action !== "cancel" && S.run === R && ["running", "paused"].includes(R.state)) {
        R.state = info.state;
        if (info.state === "paused") setStatus("run-status", `Paused at ${progressText(R, info.step)}.`, "busy");
        runControls();
      }
    } catch (e) {
      if (e.status !== 409) setStatus("run-status", e.message, "bad");
    }
  }

  function showDownloads(info) {
    const ul = $("downloads");
    ul.innerHTML = "";
    for (const name of info.files) {
      const li = document.createElement("li");
      const a = document.createElement("a");
      a.href = `/api/runs/${info.id}/files/${encodeURIComponent(name)}`;
      a.download = name;
      a.textContent = FILE_LABELS[name] || name;
      a.title = `Download ${name}`;
      a.dataset.testid = `download-${name}`;
      const small = document.createElement("span");
      small.className = "size"; small.textContent = name;
      li.append(a, small);
      ul.appendChild(li);
    }
    $("downloads-section").hidden = !info.files.length;
    $("downloads-title").textContent = "Result files";
  }

  // ------------------------------------------------------------------ wiring
  function bindArenaInput(id, key, parse) {
    $(id).addEventListener("change", () => {
      const v = parse($(id).value);
      if (parse !== String && !(Number.isFinite(v) && v >= 0)) { syncInputs(); return; }
      edit((a) => { a[key] = v; });
    });
  }

  async function init() {
    try {
      const saved = JSON.parse(localStorage.getItem(STORAGE_KEY) || "null");
      if (saved && typeof saved === "object" && saved.width && saved.start && saved.goal) {
        S.arena = saved;
        const pts = JSON.parse(localStorage.getItem(POINTS_KEY) || "null");
        const cell = (c) => (Array.isArray(c) && c.length === 2 && c.every(Number.isInteger) ? c : null);
        if (pts && typeof pts === "object") S.points = { start: cell(pts.start), goal: cell(pts.goal) };
      }
    } catch (e) { /* ignore a broken store */ }
    try {
      S.info = await (await api("/api/info")).json();
    } catch (e) {
      S.info = null;
    }
    const sel = $("p-planner");
    for (const f of S.info ? S.info.planners : ["pso"]) {
      const o = document.createElement("option"); o.value = f; o.textContent = f; sel.appendChild(o);
    }
    const d = S.info ? S.info.defaults : {};
    for (const m of S.info ? S.info.sensor_models : ["los", "disc"]) {
      const o = document.createElement("option"); o.value = m; o.textContent = m; $("p-sensor_model").appendChild(o);
    }
    for (const k of ["seed", "vicinity_depth", "delay_ms", "sensing", "sensor_model", "movers"]) {
      if (k in d) $("p-" + k).value = d[k];
    }
    if (d.planner) sel.value = d.planner;
    sel.addEventListener("change", () => { S.optionValues = {}; buildPlannerForm(); scheduleCheck(); });
    buildPlannerForm();
    buildComparePlanners();
    if (S.info) {
      $("file-input").accept = S.info.upload_extensions.join(",");
      $("p-steps").max = S.info.limits.max_steps;
      $("p-movers").max = S.info.limits.max_movers;
    }

    bindArenaInput("arena-name", "name", String);
    bindArenaInput("arena-width", "width", parseFloat);
    bindArenaInput("arena-height", "height", parseFloat);
    bindArenaInput("arena-resolution", "resolution", parseFloat);
    bindArenaInput("arena-min-gap", "min_gap", parseFloat);
    for (const b of document.querySelectorAll(".tool")) b.addEventListener("click", () => setTool(b.dataset.tool));
    $("undo").addEventListener("click", undo);
    $("redo").addEventListener("click", redo);
    $("delete-shape").addEventListener("click", deleteSelected);
    $("new-arena").addEventListener("click", () => replaceArena(DEFAULT_ARENA()));
    $("example-arena").addEventListener("click", () => replaceArena(EXAMPLE_ARENA()));
    $("remove-map").addEventListener("click", () => edit((a) => { a.obstacles = a.obstacles.filter((o) => o.type !== "raster"); }));
    $("save-arena").addEventListener("click", saveArena);
    $("file-input").addEventListener("change", (ev) => { loadFiles(ev.target.files); ev.target.value = ""; });
    $("load-file").addEventListener("click", () => $("file-input").click());
    $("scen-row").addEventListener("change", () => { if ($("scen-row").value !== "") pickScen(parseInt($("scen-row").value, 10)); });
    $("scen-clear").addEventListener("click", clearPoints);
    $("compare").addEventListener("click", runCompare);
    $("compare-clear").addEventListener("click", clearCompare);
    $("show-search").addEventListener("change", draw);
    $("replay").addEventListener("input", () => { if (S.run) showReplayStep(S.run, parseInt($("replay").value, 10)); });
    $("run").addEventListener("click", startRun);
    $("pause").addEventListener("click", () => control("toggle"));
    $("cancel").addEventListener("click", () => control("cancel"));
    $("clear-run").addEventListener("click", () => { clearRun(); setStatus("run-status", "Not run yet."); runControls(); });
    $("overlay-obstacle").addEventListener("change", refreshOverlays);
    $("overlay-power").addEventListener("change", refreshOverlays);
    $("snap").addEventListener("change", draw);
    $("arena-doc").addEventListener("toggle", syncInputs);
    for (const el of document.querySelectorAll(".panel.right input, .panel.right select")) el.addEventListener("change", scheduleCheck);
    canvas.addEventListener("pointerdown", onPointerDown);
    window.addEventListener("pointermove", onPointerMove);
    window.addEventListener("pointerup", onPointerUp);
    window.addEventListener("pointercancel", onPointerUp);
    canvas.addEventListener("wheel", onWheel, { passive: false });
    canvas.addEventListener("mousedown", (ev) => { if (ev.button === 1) ev.preventDefault(); }); // no autoscroll
    canvas.addEventListener("auxclick", (ev) => ev.preventDefault());
    canvas.addEventListener("pointerenter", () => { S.overCanvas = true; });
    canvas.addEventListener("pointerleave", () => { S.overCanvas = false; });
    window.addEventListener("keyup", onSpace);
    window.addEventListener("blur", () => { S.spaceHeld = false; canvas.classList.remove("grab"); });
    $("zoom-in").addEventListener("click", () => zoomCentre(1.5));
    $("zoom-out").addEventListener("click", () => zoomCentre(1 / 1.5));
    $("zoom-fit").addEventListener("click", () => fitView());
    $("follow-swarm").addEventListener("change", () => { if (S.run) { followSwarm(S.run); draw(); } });
    for (const t of ["pointerdown", "pointermove", "pointerup"]) $("minimap").addEventListener(t, minimapPointer);
    canvas.addEventListener("dblclick", () => { if (S.draft) closePolygon(); });
    canvas.addEventListener("pointerleave", () => { $("cursor-pos").textContent = ""; });
    window.addEventListener("keydown", onKey);
    new ResizeObserver(layout).observe($("canvas-wrap"));

    setTool("rectangle");
    syncInputs();
    syncScen();
    layout();
    runControls();
    scheduleCheck();
    document.body.dataset.ready = "true";
  }

  // a small hook for tests and the curious: the arena document and the view transform
  window.swarmpath = {
    arena: () => clone(S.arena),
    watchRun,
    watching: () => (S.run ? S.run.id : null),
    fog: () => (S.run && S.run.fog ? { known: S.run.fog.known, cells: S.run.fog.w * S.run.fog.h } : null),
    movers: () => (S.run ? S.run.movers.length : 0),
    tolerance: () => { // the goal tolerance's circle as drawn, in client pixels
      if (!S.drawnTolerance) return null;
      const r = canvas.getBoundingClientRect(), t = S.drawnTolerance;
      return { x: r.left + t.x, y: r.top + t.y, r: t.r, cell: t.cell, cellPx: S.view.scale / S.arena.resolution };
    },
    points: () => clone(S.points),
    search: () => (S.run && S.run.search ? { name: S.run.search.name, fetched: S.run.search.count } : null),
    frame: () => {
      if (!S.run) return null;
      const F = runFrame(S.run);
      return { step: F.step, positions: clone(F.positions || []), leader: F.leader, trail: F.trail.length,
        known: F.fog ? F.fog.known : null, path: !!(F.path && F.path.length) };
    },
    compare: () => (S.compare ? S.compare.rows.map((r) => ({ planner: r.planner, colour: r.colour, path: r.path, result: r.result, error: r.error })) : null),
    view: () => ({ zoom: S.cam.zoom, cx: S.cam.cx, cy: S.cam.cy, scale: S.view.scale, cellPx: S.view.scale / S.arena.resolution }),
    unitsToClient: (x, y) => {
      const r = canvas.getBoundingClientRect(), [px, py] = toPx(x, y);
      return [r.left + px, r.top + py];
    },
  };
  init();
})();
