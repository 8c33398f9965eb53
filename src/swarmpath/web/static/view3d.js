/* swarmpath web app: the 3D view of a voxel world (a MovingAI .3dmap, or a 3D arena file).
 *
 * The world is drawn with plotly.js, which the server serves from the installed plotly package
 * (/static/vendor/plotly.min.js, loaded the first time a 3D world is opened): the blocked voxels
 * that face free space (a sample of them when there are very many), the start and goal voxels,
 * the robots of a run live from its event stream, the leader's trail, and the path at the end.
 * A run is started with the planners whose dims (GET /api/info) include 3, on the same
 * endpoints as a 2D run (POST /api/runs, GET /api/runs/{id}/events).
 */
(() => {
  "use strict";
  const $ = (id) => document.getElementById(id);
  const MAX_VOXELS = 20000; // blocked voxels drawn at most; more are sampled evenly
  const V = { open: false, arena: null, run: null, info: null, plotted: false, pending: false };

  function loadPlotly() {
    if (window.Plotly) return Promise.resolve(window.Plotly);
    if (!V.plotly) {
      V.plotly = new Promise((resolve, reject) => {
        const s = document.createElement("script");
        s.src = "/static/vendor/plotly.min.js";
        s.onload = () => resolve(window.Plotly);
        s.onerror = () => { V.plotly = null; reject(new Error("plotly.js is not available on this server (pip install 'swarmpath[3d]')")); };
        document.head.appendChild(s);
      });
    }
    return V.plotly;
  }

  function status(text, kind) {
    const el = $("run3d-status");
    el.textContent = text;
    el.className = "status" + (kind ? " " + kind : "");
  }

  async function api(path, body) {
    const init = body === undefined ? {} : { method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(body) };
    const res = await fetch(path, init);
    if (!res.ok) {
      let msg = `${res.status} ${res.statusText}`;
      try { msg = (await res.json()).detail || msg; } catch (e) { /* not JSON */ }
      throw new Error(msg);
    }
    return res.json();
  }

  /** The voxel counts (x, y, z) of a 3D arena document. */
  function dims(a) {
    const r = a.resolution || 1;
    return [Math.round(a.width * r), Math.round(a.height * r), Math.round(a.depth * r)];
  }

  /** The blocked voxels of the document's ``voxels`` obstacles that face a free voxel or the border. */
  function surfaceVoxels(a) {
    const [X, Y, Z] = dims(a), seen = new Set(), cells = [];
    const key = (x, y, z) => (z * Y + y) * X + x;
    for (const o of a.obstacles || []) {
      if (o.type !== "voxels") continue;
      for (const c of o.cells) { const k = key(c[0], c[1], c[2]); if (!seen.has(k)) { seen.add(k); cells.push(c); } }
    }
    const out = cells.filter(([x, y, z]) => [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]].some(([dx, dy, dz]) => {
      const u = x + dx, v = y + dy, w = z + dz;
      return u < 0 || v < 0 || w < 0 || u >= X || v >= Y || w >= Z || !seen.has(key(u, v, w));
    }));
    const stride = Math.max(1, Math.ceil(out.length / MAX_VOXELS));
    return { cells: stride > 1 ? out.filter((_, i) => i % stride === 0) : out, blocked: cells.length,
      others: (a.obstacles || []).filter((o) => o.type !== "voxels").length };
  }

  const cols = (pts) => [pts.map((p) => p[0]), pts.map((p) => p[1]), pts.map((p) => p[2])];

  function zoneCell(zone, r) {
    if (!zone) return null;
    if (zone.type === "sphere") return [zone.cx, zone.cy, zone.cz].map((v) => Math.floor(v * r));
    return [zone.x + zone.width / 2, zone.y + zone.height / 2, zone.z + zone.depth / 2].map((v) => Math.floor(v * r));
  }

  function cellInput(id) {
    const parts = $(id).value.split(",").map((s) => s.trim()).filter((s) => s !== "");
    if (!parts.length) return null;
    return parts.map((s) => (/^-?\d+$/.test(s) ? parseInt(s, 10) : s));
  }

  /** Start, goal: the inputs' voxels, else the zones' centres. */
  function endpoints() {
    const r = V.arena.resolution || 1;
    return [cellInput("v3-start") || zoneCell(V.arena.start, r), cellInput("v3-goal") || zoneCell(V.arena.goal, r)];
  }

  async function draw() {
    const Plotly = await loadPlotly();
    const [X, Y, Z] = dims(V.arena), S = surfaceVoxels(V.arena), [start, goal] = endpoints();
    const [bx, by, bz] = cols(S.cells), point = (c) => (c ? [[c[0]], [c[1]], [c[2]]] : [[], [], []]);
    const [sx, sy, sz] = point(start), [gx, gy, gz] = point(goal);
    const traces = [
      { type: "scatter3d", mode: "markers", name: "blocked", x: bx, y: by, z: bz, hoverinfo: "x+y+z",
        marker: { symbol: "square", size: 3, color: bz, colorscale: "Greys", opacity: 0.35 } },
      { type: "scatter3d", mode: "markers", name: "start", x: sx, y: sy, z: sz, marker: { size: 7, color: "#2e9d4c", symbol: "diamond" } },
      { type: "scatter3d", mode: "markers", name: "goal", x: gx, y: gy, z: gz, marker: { size: 7, color: "#d2372b", symbol: "diamond" } },
      { type: "scatter3d", mode: "markers", name: "robots", x: [], y: [], z: [], marker: { size: 4, color: "#2b6cd2" } },
      { type: "scatter3d", mode: "lines", name: "leader trail", x: [], y: [], z: [], line: { width: 3, color: "#7aa5e8" } },
      { type: "scatter3d", mode: "lines", name: "path", x: [], y: [], z: [], line: { width: 6, color: "#f08c00" } },
    ];
    const axis = (title, n) => ({ title, range: [-0.5, n - 0.5] });
    const layout = {
      margin: { l: 0, r: 0, t: 0, b: 0 }, showlegend: true, legend: { x: 0, y: 1 }, uirevision: "world",
      scene: { xaxis: axis("x", X), yaxis: axis("y", Y), zaxis: axis("z", Z), aspectmode: "data" },
    };
    await Plotly.react($("plot3d"), traces, layout, { displaylogo: false, responsive: true });
    V.plotted = true;
    const more = S.others ? `, and ${S.others} solid shape(s) not drawn` : "";
    $("v3-world").textContent = `${V.arena.name || "world"}: ${X} × ${Y} × ${Z} voxels, ${S.blocked} blocked`
      + (S.cells.length < S.blocked ? ` (${S.cells.length} drawn: those facing free space)` : "") + more + ".";
    $("plot3d").dataset.voxels = String(S.cells.length);
  }

  /** Robots, trail and path of run R into the plot, at most once a frame. */
  function schedule(R) {
    if (V.pending) return;
    V.pending = true;
    requestAnimationFrame(async () => {
      V.pending = false;
      if (!V.plotted || V.run !== R) return;
      const Plotly = window.Plotly, [rx, ry, rz] = cols(R.positions), [tx, ty, tz] = cols(R.trail), [px, py, pz] = cols(R.path || []);
      await Plotly.restyle($("plot3d"), { x: [rx, tx, px], y: [ry, ty, py], z: [rz, tz, pz] }, [3, 4, 5]);
      $("plot3d").dataset.step = String(R.step);
    });
  }

  function planners() {
    const info = V.info;
    if (!info) return ["pso"];
    return info.planners.filter((n) => (info.dims && info.dims[n] ? info.dims[n] : [2]).includes(3));
  }

  function syncPlanner() {
    const name = $("v3-planner").value, opt = V.info && V.info.planner_options[name];
    const agents = opt && opt.agents_option;
    $("v3-robots-box").hidden = !agents;
    if (agents) {
      const p = opt.schema.properties[agents] || {};
      $("v3-robots-label").textContent = p.title || agents;
      if ($("v3-robots").value === "") $("v3-robots").value = p.default ?? 1;
    }
  }

  function controls() {
    const R = V.run, active = R && ["starting", "running", "paused", "writing"].includes(R.state);
    $("v3-run").disabled = !!active;
    $("v3-cancel").disabled = !(R && ["running", "paused"].includes(R.state));
    $("v3-close").disabled = !!active;
  }

  function params() {
    const [start, goal] = [cellInput("v3-start"), cellInput("v3-goal")];
    const p = { planner: $("v3-planner").value, seed: parseInt($("v3-seed").value || "0", 10),
      delay_ms: parseFloat($("v3-delay").value || "0") };
    if (start) p.start = start;
    if (goal) p.goal = goal;
    const opt = V.info && V.info.planner_options[p.planner];
    if (opt && opt.agents_option && $("v3-robots").value !== "") p[opt.agents_option] = parseInt($("v3-robots").value, 10);
    return p;
  }

  function describe(res) {
    const len = res.path_length.toFixed(2), who = `${res.robots} robot${res.robots === 1 ? "" : "s"}, seed ${res.seed}`;
    if (res.success) return `Goal reached in ${res.steps} steps; path ${len} voxels long (${who}).`;
    return `Stopped (${res.reason}) after ${res.steps} steps without reaching the goal; path so far ${len} voxels (${who}).`;
  }

  function listen(R) {
    const es = new EventSource(`/api/runs/${R.id}/events`);
    R.es = es;
    es.addEventListener("hello", (ev) => { R.limit = JSON.parse(ev.data).step_limit; });
    es.addEventListener("step", (ev) => {
      if (V.run !== R) return;
      const s = JSON.parse(ev.data);
      R.state = s.state;
      if (s.positions.length) R.positions = s.positions;
      R.trail = s.trail_from === 0 ? s.trail : R.trail.concat(s.trail);
      R.step = s.step;
      if (s.state === "writing" && s.result) status(describe(s.result) + " Writing the result files…", s.result.success ? "ok" : "bad");
      else if (s.state === "paused") status(`Paused at step ${s.step}.`, "busy");
      else if (s.state === "running") status(`Running: step ${s.step} of at most ${R.limit}.`, "busy");
      schedule(R);
      controls();
    });
    es.addEventListener("done", (ev) => {
      es.close();
      if (V.run !== R) return;
      const info = JSON.parse(ev.data);
      R.state = info.state;
      R.path = info.path || [];
      R.result = info.result;
      if (info.state === "done") status(describe(info.result), info.result.success ? "ok" : "bad");
      else if (info.state === "cancelled") status(`Cancelled at step ${info.step}.`, "bad");
      else status(`Failed: ${info.error}`, "bad");
      const links = $("v3-files");
      links.textContent = "";
      for (const name of info.files || []) {
        const a = document.createElement("a");
        a.href = `/api/runs/${info.id}/files/${encodeURIComponent(name)}`;
        a.textContent = name; a.download = name;
        links.appendChild(a);
      }
      schedule(R);
      controls();
    });
    es.onerror = () => {
      if (V.run === R && es.readyState === EventSource.CLOSED && !["done", "cancelled", "failed"].includes(R.state)) {
        status("Lost the connection to the server.", "bad");
        R.state = "failed";
        controls();
      }
    };
  }

  function newRun(id, state) {
    if (V.run && V.run.es) V.run.es.close();
    V.run = { id, state, positions: [], trail: [], path: [], step: 0, result: null };
    $("v3-files").textContent = "";
    return V.run;
  }

  async function run() {
    const R = newRun(null, "starting");
    controls();
    status("Starting…", "busy");
    try {
      const info = await api("/api/runs", { arena: V.arena, params: params() });
      R.id = info.id; R.state = info.state; R.limit = info.step_limit;
      if ($("runs-refresh")) $("runs-refresh").click(); // the runs list shows it
      listen(R);
    } catch (e) {
      R.state = "failed";
      status(`Cannot run: ${e.message}`, "bad");
    }
    schedule(R);
    controls();
  }

  function show(on) {
    V.open = on;
    $("view3d").hidden = !on;
    document.querySelector(".stage").classList.toggle("mode3d", on);
    if (!on && V.run && V.run.es) V.run.es.close();
    if (!on) window.dispatchEvent(new Event("resize"));
  }

  /** Open a 3D world: an upload's document ({arena, start, goal}) or a 3D arena document. */
  async function open(doc) {
    V.info = V.info || (await api("/api/info").catch(() => null));
    const arena = doc.arena || doc;
    V.arena = arena;
    V.run = null;
    const sel = $("v3-planner"), keep = sel.value;
    sel.textContent = "";
    for (const n of planners()) { const o = document.createElement("option"); o.value = n; o.textContent = n; sel.appendChild(o); }
    if (keep && planners().includes(keep)) sel.value = keep;
    syncPlanner();
    $("v3-start").value = doc.start ? doc.start.join(",") : "";
    $("v3-goal").value = doc.goal ? doc.goal.join(",") : "";
    show(true);
    status("Loading the 3D view…", "busy");
    try {
      await draw();
      status("Ready to run.", "ok");
    } catch (e) {
      status(`Cannot show the 3D view: ${e.message}`, "bad");
    }
    $("v3-files").textContent = "";
    controls();
  }

  /** Watch a server's 3D run (from the runs list): its world, then its stream. */
  async function watch(info, arena) {
    await open({ arena });
    const R = newRun(info.id, info.state);
    R.limit = info.step_limit;
    status(`Watching run ${info.id.slice(0, 8)}…`, "busy");
    listen(R);
    controls();
  }

  async function cancel() {
    if (!V.run || !V.run.id) return;
    try { await api(`/api/runs/${V.run.id}/cancel`, {}); } catch (e) { status(`Cannot cancel: ${e.message}`, "bad"); }
  }

  $("v3-run").addEventListener("click", run);
  $("v3-cancel").addEventListener("click", cancel);
  $("v3-close").addEventListener("click", () => show(false));
  $("v3-planner").addEventListener("change", syncPlanner);
  for (const id of ["v3-start", "v3-goal"]) $(id).addEventListener("change", () => { if (V.open) draw().catch(() => {}); });

  window.swarmpath3d = {
    open, watch,
    isOpen: () => V.open,
    state: () => (V.run ? { id: V.run.id, state: V.run.state, step: V.run.step, robots: V.run.positions.length,
      trail: V.run.trail.length, path: (V.run.path || []).length, success: V.run.result ? V.run.result.success : null } : null),
  };
})();
