// Probe workbench: inputs -> calibration, solvability, residuals, GUM budget, verdict,
// downloads; drift history from the store.
"use strict";

(() => {
  const { h, $, api, fmt, status, messages, table, plot } = honed;
  const state = { workspace: null, files: [], result: null };
  window.honedProbe = state;

  function pick(select, names, pattern, optional) {
    const opts = names.map((n) => h("option", { value: n, text: n }));
    if (optional) opts.unshift(h("option", { value: "", text: "none (not judged)" }));
    select.replaceChildren(...opts);
    const hit = names.find((n) => pattern.test(n));
    if (hit) select.value = hit;
  }

  function pickInputs() {
    const csv = state.files.filter((n) => /\.(csv|txt)$/i.test(n));
    if ($("artifact-type").value === "sphere") {
      pick($("measurements"), csv, /^sphere_readings\.csv$|sphere.*read|read/i);
      pick($("artifact"), csv, /^sphere\.csv$|sphere/i);
    } else {
      pick($("measurements"), csv, /^measurements\.csv$|meas|read/i);
      pick($("artifact"), csv, /^artifact\.csv$|artifact/i);
    }
  }

  function setFiles(files) {
    state.files = files.map((f) => f.name);
    pickInputs();
    pick($("limits"), state.files.filter((n) => /\.toml$/i.test(n)), /limit/i, true);
  }

  async function loadExample() {
    status($("data-status"), "simulating a calibration…");
    try {
      const ws = await honed.newWorkspace("probe-simulated");
      state.workspace = ws.workspace;
      setFiles(ws.files);
      if (!$("meta-probe").value) $("meta-probe").value = "PLT_B";
      status($("data-status"), `example loaded: ${state.files.length} files`, "ok");
    } catch (e) { status($("data-status"), e.message, "error"); }
  }

  async function upload(event) {
    const files = Array.from(event.target.files || []);
    if (!files.length) return;
    try {
      if (!state.workspace) state.workspace = (await honed.newWorkspace()).workspace;
      const done = await honed.uploadFiles(state.workspace, files, (i, n) =>
        status($("data-status"), `uploading ${i} of ${n}…`));
      setFiles(done.files);
      status($("data-status"), `${files.length} file(s) uploaded`, "ok");
    } catch (e) { status($("data-status"), e.message, "error"); }
    event.target.value = "";
  }

  async function calibrate() {
    if (!state.workspace) { status($("cal-status"), "load the example or upload files first", "error"); return; }
    const body = {
      workspace: state.workspace,
      measurements: $("measurements").value, artifact: $("artifact").value,
      limits: $("limits").value || null, method: $("method").value, loss: $("loss").value,
      artifact_type: $("artifact-type").value,
      trials: Number($("trials").value), record: $("record").checked,
      meta: { probe: $("meta-probe").value.trim(), cmm: $("meta-cmm").value.trim(),
        artifact: $("meta-artifact").value.trim(), operator: $("meta-operator").value.trim() },
    };
    $("calibrate").disabled = true;
    status($("cal-status"), "calibrating and budgeting…");
    try {
      const r = await api("POST", "/api/probe/qualify", body);
      state.result = r;
      show(r);
      const stored = r.stored ? `; stored (${r.stored.inserted} new, ${r.stored.skipped} already there)` : "";
      status($("cal-status"), `calibrated from ${r.calibration.n_points} readings${stored}`, "ok");
      if (r.stored && body.meta.probe) $("history-probe").value = body.meta.probe;
    } catch (e) { status($("cal-status"), e.message, "error"); }
    $("calibrate").disabled = false;
  }

  const um = (mm) => fmt(mm * 1000, 4);

  function show(r) {
    $("result-card").classList.remove("hidden");
    const cal = r.calibration, b = r.budget, q = r.qualification;
    const kp = (label, value, sub) => h("div", { class: "kpi" }, [h("div", { class: "label", text: label }),
      h("div", { class: "value", text: value }), sub ? h("div", { class: "sub", text: sub }) : null]);
    const Ut = b ? b.expanded_t : cal.t_stderr.map((s) => 2 * s);
    const kpis = [
      kp("t_x [mm]", fmt(cal.t[0], 7), `U = ${um(Ut[0])} µm`),
      kp("t_y [mm]", fmt(cal.t[1], 7), `U = ${um(Ut[1])} µm`),
      kp("t_z [mm]", fmt(cal.t[2], 7), `U = ${um(Ut[2])} µm`),
      kp("a (beam direction)", cal.a.map((v) => fmt(v, 5)).join(", ")),
      kp("scale |a|", fmt(cal.scale, 6), b ? `U = ${fmt(b.expanded_scale, 3)}` : `± ${fmt(cal.scale_stderr, 3)} (1 s.e.)`),
      kp("residual rms [µm]", um(cal.residual_rms)),
    ];
    $("kpis").replaceChildren(...kpis);
    const cls = q.verdict === "pass" ? "pass" : q.verdict === "fail" ? "fail" : "none";
    const checks = table([
      { label: "check", text: true, value: (c) => c.label },
      { label: "value", value: (c) => fmt(c.value, 4) },
      { label: "limit", value: (c) => fmt(c.limit, 4) },
      { label: "unit", text: true, value: (c) => c.unit },
      { label: "result", text: true, value: (c) => (c.passed ? "pass" : "FAIL") },
    ], q.checks || []);
    $("verdict").replaceChildren(
      h("p", {}, ["Qualification: ", h("span", { class: `badge ${cls}`, dataset: { verdict: q.verdict }, text: q.verdict }),
        " ", h("span", { class: "hint", text: q.uncertainty_basis || "" })]),
      (q.checks || []).length ? checks : h("p", { class: "hint", text: "No limits given: the calibration is reported, not judged." }));
    messages($("cal-warnings"), [...new Set([...(cal.warnings || []), ...(q.warnings || []), ...((b && b.warnings) || [])])]);
    const s = r.solvability;
    $("solvability").replaceChildren(table([
      { label: "quantity", text: true, value: (x) => x[0] }, { label: "value", value: (x) => x[1] },
    ], [
      ["rank of G (6 = solvable)", String(s.rank)],
      ["condition number κ(G), t at the quill", fmt(s.condition_number, 4)],
      ["condition number, t at mid-range", fmt(s.condition_number_mid, 4)],
      ["readings", String(cal.n_points)],
    ]));
    if (cal.artifact === "sphere") {
      $("artifact-title").textContent = "Reference sphere";
      const ang = cal.approach_angles_deg || [];
      $("facets").replaceChildren(table([
        { label: "quantity", text: true, value: (x) => x[0] }, { label: "value", value: (x) => x[1] },
      ], [
        ["centre c [mm]", cal.center.map((v) => fmt(v, 9)).join(", ")],
        [`radius R [mm] (${cal.radius_mode})`, fmt(cal.radius, 8)],
        ["u(R) [µm]", um(cal.radius_stderr)],
        ["approach angles [°]", ang.length ? `${fmt(Math.min(...ang), 3)} … ${fmt(Math.max(...ang), 3)}` : "–"],
      ]));
    } else {
      $("artifact-title").textContent = "Facets";
      $("facets").replaceChildren(table([
        { label: "facet", value: (f) => String(f.facet) },
        { label: "readings", value: (f) => String(f.n_points) },
        { label: "residual rms [µm]", value: (f) => um(f.residual_rms) },
        { label: "approach angle [°]", value: (f) => fmt(f.approach_angle_deg, 3) },
        { label: "γ range [mm]", value: (f) => `${fmt(f.gamma_min, 3)} … ${fmt(f.gamma_max, 3)}` },
      ], cal.facets));
    }
    drawResiduals(r.residuals, cal.artifact === "sphere");
    drawOutliers(r);
    showBudget(b);
    const dl = (key, label) => h("a", {
      href: `/api/workspaces/${state.workspace}/results/${r.files[key]}`, download: r.files[key],
      class: "secondary", dataset: { download: key },
    }, h("button", { type: "button", class: "secondary", text: label }));
    $("downloads").replaceChildren(dl("qif", "QIF 3.0 document"), dl("sheet", "Qualification sheet (HTML)"),
      dl("calibration", "Calibration (JSON)"));
  }

  function drawOutliers(r) {
    const cal = r.calibration, lim = r.outlier_limit;
    const pts = r.residuals.flatMap((g) => g.index.map((i, k) => ({
      i, z: g.studentized[k], flagged: g.flagged[k], facet: g.facet })));
    const ok = pts.filter((p) => !p.flagged), bad = pts.filter((p) => p.flagged);
    const traces = [
      { x: ok.map((p) => p.i), y: ok.map((p) => p.z), mode: "markers", name: "reading",
        marker: { size: 5, color: "#1f5fa8" } },
      { x: bad.map((p) => p.i), y: bad.map((p) => p.z), mode: "markers+text", name: "flagged outlier",
        text: bad.map((p) => String(p.i)), textposition: "top right",
        marker: { size: 9, symbol: "x", color: "#b3261e" } },
    ];
    if (lim !== null && lim !== undefined) {
      const xs = [0, pts.length + 1];
      for (const s of [1, -1]) {
        traces.push({ x: xs, y: [s * lim, s * lim], mode: "lines", name: s > 0 ? "outlier limit" : "",
          showlegend: s > 0, hoverinfo: "skip", line: { color: "#b3261e", dash: "dash", width: 1 } });
      }
    }
    plot($("outlier-plot"), traces, { height: 300, showlegend: true,
      xaxis: { title: { text: "reading (data row of the readings file)" } },
      yaxis: { title: { text: "studentized residual [1]" }, zeroline: true } });
    const rows = cal.outliers || [];
    $("outliers").replaceChildren(rows.length ? table([
      { label: "data row", value: (o) => String(o.index) },
      { label: "facet", value: (o) => (cal.artifact === "sphere" || o.facet === null ? "–" : String(o.facet)) },
      { label: "residual [µm]", value: (o) => um(o.residual) },
      { label: "studentized [1]", value: (o) => fmt(o.studentized, 3) },
      { label: "leverage [1]", value: (o) => fmt(o.leverage, 3) },
      { label: "weight [1]", value: (o) => fmt(o.weight, 3) },
    ], rows) : h("p", { class: "hint", text: `No reading was flagged by the outlier test (loss ${cal.loss}).` }));
  }

  function drawResiduals(facets, sphere) {
    const n = facets.length;
    const cols = Math.min(n, window.innerWidth < 720 ? 2 : 4);
    const rows = Math.ceil(n / cols);
    const traces = facets.map((f, i) => ({
      x: f.gamma, y: f.residual_um, mode: "markers", name: sphere ? "sphere" : `facet ${f.facet}`,
      xaxis: `x${i ? i + 1 : ""}`, yaxis: `y${i ? i + 1 : ""}`, marker: { size: 6 },
    }));
    const layout = { height: 200 * rows + 60, showlegend: false,
      grid: { rows, columns: cols, pattern: "independent", xgap: 0.15, ygap: 0.35 }, annotations: [] };
    facets.forEach((f, i) => {
      const s = i ? i + 1 : "";
      layout[`xaxis${s}`] = { title: { text: "γ [mm]", standoff: 2 } };
      layout[`yaxis${s}`] = { title: { text: "residual [µm]", standoff: 2 }, zeroline: true };
      layout.annotations.push({ text: sphere ? "sphere" : `facet ${f.facet}`, xref: `x${s} domain`, yref: `y${s} domain`,
        x: 0.5, y: 1.12, showarrow: false, font: { size: 11 } });
    });
    plot($("residual-plot"), traces, layout);
  }

  function showBudget(b) {
    if (!b) {
      $("budget-tabs").replaceChildren();
      $("budget").replaceChildren(h("p", { class: "hint", text: "The GUM budget is computed for a least-squares linear calibration on a polyhedron; otherwise U = 2 × the calibration's standard uncertainties (the verdict line says which)." }));
      return;
    }
    const names = Object.keys(b.budgets);
    const render = (q) => {
      const bud = b.budgets[q];
      const scale = bud.unit === "mm" ? 1000 : 1e6, unit = bud.unit === "mm" ? "µm" : "×10⁻⁶";
      const t = table([
        { label: "source", text: true, value: (c) => c.name },
        { label: "type", text: true, value: (c) => c.kind },
        { label: "u(xᵢ)", value: (c) => fmt(c.standard_uncertainty, 3) },
        { label: "unit of xᵢ", text: true, value: (c) => c.unit },
        { label: "|cᵢ|", value: (c) => fmt(Math.abs(c.sensitivity), 3) },
        { label: `uᵢ(y) [${unit}]`, value: (c) => fmt(c.contribution * scale, 3) },
        { label: "ν", value: (c) => (c.dof === null ? "∞" : fmt(c.dof, 3)) },
      ], bud.components);
      const sum = h("div", { class: "kpis" }, [
        ["estimate", `${fmt(bud.estimate, 8)} ${bud.unit}`],
        [`u_c [${unit}]`, fmt(bud.combined_uncertainty * scale, 4)],
        ["ν_eff", bud.effective_dof === null ? "∞" : fmt(bud.effective_dof, 3)],
        ["k", fmt(bud.coverage_factor, 3)],
        [`U (${Math.round(100 * bud.level)} %) [${unit}]`, fmt(bud.expanded_uncertainty * scale, 4)],
      ].map(([l, v]) => h("div", { class: "kpi" }, [h("div", { class: "label", text: l }), h("div", { class: "value", text: v })])));
      $("budget").replaceChildren(sum, t);
    };
    $("budget-tabs").replaceChildren(...names.map((q, i) => h("button", {
      type: "button", role: "tab", "aria-selected": i === 0 ? "true" : "false", text: q,
      onclick: (ev) => {
        for (const el of $("budget-tabs").children) el.setAttribute("aria-selected", "false");
        ev.target.setAttribute("aria-selected", "true");
        render(q);
      },
    })));
    render(names[0]);
  }

  async function history() {
    const probe = $("history-probe").value.trim();
    if (!probe) { status($("history-status"), "give the probe ID", "error"); return; }
    status($("history-status"), "reading the store…");
    try {
      const r = await api("GET", `/api/probe/history?probe=${encodeURIComponent(probe)}`);
      status($("history-status"), `${r.n_calibrations} calibrations of ${r.probe} (${r.n_baseline} in the baseline)`, "ok");
      messages($("history-warnings"), r.warnings);
      const qs = Object.keys(r.quantities);
      const cols = window.innerWidth < 720 ? 1 : 2;
      const rows = Math.ceil(qs.length / cols);
      const traces = [], layout = { height: 210 * rows + 60, showlegend: false,
        grid: { rows, columns: cols, pattern: "independent", xgap: 0.12, ygap: 0.4 }, annotations: [] };
      const when = r.measured_at.map((t, i) => t || `#${i + 1}`);
      qs.forEach((q, i) => {
        const d = r.quantities[q];
        const s = i ? i + 1 : "";
        const ax = { xaxis: `x${s}`, yaxis: `y${s}` };
        traces.push(Object.assign({ x: when, y: d.values, mode: "lines+markers", name: q }, ax));
        for (const [key, dash] of [["center", "solid"], ["ucl", "dash"], ["lcl", "dash"]]) {
          if (d[key] !== null && d[key] !== undefined) {
            traces.push(Object.assign({ x: [when[0], when[when.length - 1]], y: [d[key], d[key]], mode: "lines",
              line: { color: key === "center" ? "#1e7a3c" : "#b3261e", dash, width: 1 }, name: key, hoverinfo: "skip" }, ax));
          }
        }
        layout[`yaxis${s}`] = { title: { text: `${q} [${d.unit}]`, standoff: 2 } };
        layout.annotations.push({ text: d.drift_per_day === null ? q : `${q}: drift ${fmt(d.drift_per_day, 3)} ${d.unit}/day`,
          xref: `x${s} domain`, yref: `y${s} domain`, x: 0.5, y: 1.15, showarrow: false, font: { size: 11 } });
      });
      plot($("history-plot"), traces, layout);
    } catch (e) {
      status($("history-status"), e.message, "error");
      $("history-plot").replaceChildren();
    }
  }

  document.addEventListener("DOMContentLoaded", () => {
    $("load-example").addEventListener("click", loadExample);
    $("artifact-type").addEventListener("change", pickInputs);
    $("upload").addEventListener("change", upload);
    $("calibrate").addEventListener("click", calibrate);
    $("history").addEventListener("click", history);
  });
})();
