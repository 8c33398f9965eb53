/* swarmpath: the runs on this server, running and finished, listed so that none is lost when the
 * page is reloaded or closed. Each can be watched on the canvas (its arena, then its live stream,
 * through window.swarmpath.watchRun of app.js) and a running one cancelled. The list is the
 * server's (GET /api/runs), read every POLL_MS while the page is visible.
 */
"use strict";

(() => {
  const POLL_MS = 1500;
  const ACTIVE = ["running", "paused", "writing"];
  const $ = (id) => document.getElementById(id);
  let timer = null;
  let busy = false;

  async function getJSON(path, method = "GET") {
    const res = await fetch(path, { method });
    if (!res.ok) {
      let msg = `${res.status} ${res.statusText}`;
      try { msg = (await res.json()).message || msg; } catch (e) { /* not JSON */ }
      throw new Error(msg);
    }
    return res.json();
  }

  function say(text, kind) {
    const el = $("runs-status");
    el.textContent = text;
    el.className = "status small" + (kind ? " " + kind : "");
    el.hidden = !text;
  }

  function describe(r) {
    const when = new Date(r.created * 1000).toLocaleTimeString();
    const steps = r.state === "done" && r.result ? `${r.result.steps} steps` : `step ${r.step} of ${r.step_limit}`;
    const outcome = r.state === "done" && r.result ? (r.result.success ? ", goal reached" : `, ${r.result.reason}`) : "";
    return `${r.planner}, ${r.robots} robot${r.robots === 1 ? "" : "s"}, ${steps}${outcome}; started ${when}`;
  }

  function button(label, testid, title, onClick) {
    const b = document.createElement("button");
    b.textContent = label;
    b.dataset.testid = testid;
    b.title = title;
    b.className = "small";
    b.addEventListener("click", onClick);
    return b;
  }

  function render(runs) {
    const ul = $("runs-list");
    const watching = window.swarmpath && window.swarmpath.watching ? window.swarmpath.watching() : null;
    ul.innerHTML = "";
    for (const r of runs.slice().reverse()) { // newest first
      const li = document.createElement("li");
      li.dataset.testid = `run-item-${r.id}`;
      li.dataset.state = r.state;
      li.classList.toggle("watching", r.id === watching);
      const state = document.createElement("span");
      state.className = `run-state ${r.state}`;
      state.dataset.testid = `run-state-${r.id}`;
      state.textContent = r.state;
      const text = document.createElement("span");
      text.className = "run-text";
      text.textContent = describe(r);
      if (r.error) text.title = r.error;
      const buttons = document.createElement("span");
      buttons.className = "run-buttons";
      buttons.append(button(r.id === watching ? "Watching" : "Watch", `run-watch-${r.id}`,
        "Show this run on the canvas: its arena and its robots", () => watch(r.id)));
      if (ACTIVE.includes(r.state)) {
        buttons.append(button("Cancel", `run-cancel-${r.id}`, "Stop this run on the server", () => cancel(r.id)));
      }
      li.append(state, text, buttons);
      ul.appendChild(li);
    }
    $("runs-empty").hidden = runs.length > 0;
  }

  async function refresh() {
    if (busy) return;
    busy = true;
    try {
      render(await getJSON("/api/runs"));
    } catch (e) {
      say(`Cannot list the runs: ${e.message}`, "bad");
    } finally {
      busy = false;
    }
  }

  async function watch(id) {
    try {
      const [info, arena] = await Promise.all([getJSON(`/api/runs/${id}`), getJSON(`/api/runs/${id}/arena`)]);
      window.swarmpath.watchRun(info, arena);
      say("");
    } catch (e) {
      say(`Cannot watch the run: ${e.message}`, "bad");
    }
    refresh();
  }

  async function cancel(id) {
    try {
      await getJSON(`/api/runs/${id}/cancel`, "POST");
      say("");
    } catch (e) {
      say(`Cannot cancel the run: ${e.message}`, "bad");
    }
    refresh();
  }

  function schedule() {
    clearInterval(timer);
    timer = document.hidden ? null : setInterval(refresh, POLL_MS);
  }

  document.addEventListener("visibilitychange", () => { schedule(); if (!document.hidden) refresh(); });
  $("runs-refresh").addEventListener("click", refresh);
  $("run").addEventListener("click", () => setTimeout(refresh, 300)); // a run started here joins the list
  schedule();
  refresh();
})();
