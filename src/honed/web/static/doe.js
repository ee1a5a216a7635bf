// DOE workbench: data -> fits (ANOVA, lack of fit, diagnostics) -> profiler, goals, optimum,
// contours, downloads.
"use strict";

(() => {
  const { h, $, api, fmt, status, messages, table, plot } = honed;
  const state = {
    workspace: null, files: [], units: {}, preview: null, study: null, profiler: null,
    source: null, // {kind: "table"|"spec", file}
  };
  window.honedDoe = state; // for tests and benchmarks: the page's state, read-only use

  const TABLE_EXT = /\.(csv|txt|xlsx|xls|ods)$/i;
  const SPEC_EXT = /\.toml$/i;

  function setFiles(files) {
    state.files = files.map((f) => f.name);
    const tables = state.files.filter((n) => TABLE_EXT.test(n));
    const specs = state.files.filter((n) => SPEC_EXT.test(n));
    $("table-file").replaceChildren(...tables.map((n) => h("option", { value: n, text: n })));
    $("spec-file").replaceChildren(...specs.map((n) => h("option", { value: n, text: n })));
    $("use-table").disabled = !tables.length;
    $("use-spec").disabled = !specs.length;
    $("source-row").hidden = false;
  }

  async function loadExample() {
    status($("data-status"), "creating the example workspace…");
    try {
      const ws = await honed.newWorkspace("doe-paper");
      state.workspace = ws.workspace;
      state.units = ws.units || {};
      setFiles(ws.files);
      status($("data-status"), `example loaded: ${state.files.join(", ")}`, "ok");
      await useSpec("subhas2000_group2.toml");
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
      const tables = state.files.filter((n) => TABLE_EXT.test(n));
      const specs = state.files.filter((n) => SPEC_EXT.test(n));
      if (specs.length && !tables.length) await useSpec(specs[0]);
      else if (tables.length) await useTable(tables[0]);
    } catch (e) { status($("data-status"), e.message, "error"); }
    event.target.value = "";
  }

  // ---- run table: columns, roles, model ---------------------------------------------------

  async function useTable(file) {
    file = file || $("table-file").value;
    try {
      const preview = await api("POST", "/api/doe/preview", { workspace: state.workspace, file });
      state.preview = preview;
      state.source = { kind: "table", file };
      renderColumns(preview);
      $("model-card").classList.remove("hidden");
      status($("data-status"), `${file}: ${preview.n_rows} runs, ${preview.columns.length} columns`, "ok");
    } catch (e) { status($("data-status"), e.message, "error"); }
  }

  // A designed factor takes few distinct settings (two levels and a centre, or five for a
  // central composite); a measured response takes about as many values as there are runs.
  function guessRole(col, i, cols) {
    if (!col.numeric) return "ignore";
    if (/^(run|trial|order|std|id|no)$/i.test(col.name)) return "ignore";
    return col.levels <= 5 ? "factor" : "response";
  }

  function renderColumns(preview) {
    const t = $("columns-table");
    const head = h("tr", {}, ["column", "role", "low", "high", "unit", "data range"].map((l, i) =>
      h("th", { class: i < 2 ? "text" : "", text: l })));
    const rows = preview.columns.map((c, i) => {
      const role = h("select", { dataset: { role: c.name }, "aria-label": `${c.name} role` },
        ["factor", "response", "ignore"].map((r) => h("option", { value: r, text: r })));
      role.value = guessRole(c, i, preview.columns);
      if (!c.numeric) role.disabled = true;
      const low = h("input", { type: "number", step: "any", value: c.min ?? "", dataset: { low: c.name } });
      const high = h("input", { type: "number", step: "any", value: c.max ?? "", dataset: { high: c.name } });
      const unit = h("input", { type: "text", value: state.units[c.name] || "", size: 8, dataset: { unit: c.name } });
      const rng = c.numeric ? `${fmt(c.min, 4)} … ${fmt(c.max, 4)} (${c.levels} levels)` : `text, ${c.levels} levels`;
      return h("tr", {}, [h("td", { class: "text", text: c.name }), h("td", { class: "text" }, role),
        h("td", {}, low), h("td", {}, high), h("td", {}, unit), h("td", { text: rng })]);
    });
    t.replaceChildren(h("thead", {}, head), h("tbody", {}, rows));
  }

  async function fitTable() {
    const factors = {}, responses = [], units = {};
    for (const c of state.preview.columns) {
      const role = document.querySelector(`[data-role="${CSS.escape(c.name)}"]`).value;
      const unit = document.querySelector(`[data-unit="${CSS.escape(c.name)}"]`).value.trim();
      if (unit) units[c.name] = unit;
      if (role === "factor") {
        const lo = Number(document.querySelector(`[data-low="${CSS.escape(c.name)}"]`).value);
        const hi = Number(document.querySelector(`[data-high="${CSS.escape(c.name)}"]`).value);
        factors[c.name] = [lo, hi];
      } else if (role === "response") responses.push(c.name);
    }
    const reduce = $("reduce").value;
    status($("fit-status"), `fitting ${responses.length} response(s)…`);
    try {
      const study = await api("POST", "/api/doe/study", {
        workspace: state.workspace, file: state.source.file, factors, responses,
        model: $("model").value, reduce: reduce ? Number(reduce) : null, units,
      });
      status($("fit-status"), `${responses.length} response(s) fitted`, "ok");
      showStudy(study);
    } catch (e) { status($("fit-status"), e.message, "error"); }
  }

  async function useSpec(file) {
    file = file || $("spec-file").value;
    status($("data-status"), `reading ${file}…`);
    try {
      const study = await api("POST", "/api/doe/spec", { workspace: state.workspace, file, units: state.units });
      state.source = { kind: "spec", file };
      $("model-card").classList.add("hidden");
      status($("data-status"), `${file}: ${study.factors.length} factors, ${study.responses.length} responses`, "ok");
      showStudy(study);
    } catch (e) { status($("data-status"), e.message, "error"); }
  }

  // ---- fits --------------------------------------------------------------------------------

  function showStudy(study) {
    state.study = study;
    const fitted = study.responses.filter((r) => r.fit);
    $("fits-card").classList.toggle("hidden", !fitted.length);
    if (fitted.length) {
      $("fit-tabs").replaceChildren(...fitted.map((r, i) => h("button", {
        type: "button", role: "tab", "aria-selected": i === 0 ? "true" : "false", text: r.name,
        onclick: (ev) => {
          for (const b of $("fit-tabs").children) b.setAttribute("aria-selected", "false");
          ev.target.setAttribute("aria-selected", "true");
          showFit(r);
        },
      })));
      showFit(fitted[0]);
    }
    showRegion(study.region);
    buildProfiler(study);
  }

  function num(v, d) { return fmt(v, d || 4); }
  function pval(p) { return p === null || p === undefined ? "—" : p < 1e-4 ? "< 0.0001" : p.toFixed(4); }

  function showFit(r) {
    const fit = r.fit;
    const unit = r.unit ? ` [${r.unit}]` : "";
    const kp = (label, value, sub) => h("div", { class: "kpi" }, [h("div", { class: "label", text: label }),
      h("div", { class: "value", text: value }), sub ? h("div", { class: "sub", text: sub }) : null]);
    const lof = fit.anova.lack_of_fit || {};
    const kpis = h("div", { class: "kpis" }, [
      kp("R²", num(fit.r_squared, 4)), kp("adjusted R²", num(fit.adj_r_squared, 4)),
      kp("predicted R²", num(fit.pred_r_squared, 4)), kp("runs", String(fit.n_runs)),
      kp("lack of fit p", pval(lof.p), lof.df ? `F = ${num(lof.F, 4)} on ${lof.df}, ${fit.df.pure_error} df` : "no pure error"),
      kp("significance tested against", fit.error_term === "pure_error" ? "pure error" : "residual"),
    ]);
    const terms = table([
      { label: "term", text: true, value: (t) => t.term },
      { label: "coef (coded)" + unit, value: (t) => num(t.coef_coded, 5) },
      { label: "coef (natural)", value: (t) => num(t.coef_natural, 5) },
      { label: "std. error", value: (t) => num(t.stderr, 3) },
      { label: "F", value: (t) => num(t.F, 4) },
      { label: "p", value: (t) => pval(t.p) },
    ], fit.terms);
    const anovaRows = ["model", "residual", "lack_of_fit", "pure_error", "total"]
      .filter((k) => fit.anova[k] && fit.anova[k].df > 0)
      .map((k) => Object.assign({ source: k.replace(/_/g, " ") }, fit.anova[k]));
    const anova = table([
      { label: "source", text: true, value: (a) => a.source },
      { label: "df", value: (a) => String(a.df) },
      { label: "sum of squares", value: (a) => num(a.ss, 5) },
      { label: "mean square", value: (a) => num(a.ms, 5) },
      { label: "F", value: (a) => num(a.F, 4) },
      { label: "p", value: (a) => pval(a.p) },
    ], anovaRows);
    const diag = h("div", { class: "plot", id: "diag-plot" });
    const warn = h("ul", { class: "messages" });
    messages(warn, fit.warnings);
    $("fit-detail").replaceChildren(
      h("p", { class: "mono", text: fit.equation }), kpis, warn,
      h("div", { class: "grid2" }, [
        h("div", {}, [h("h3", { text: "Coefficients" }), h("div", { class: "scroll-x" }, terms)]),
        h("div", {}, [h("h3", { text: "Analysis of variance" }), h("div", { class: "scroll-x" }, anova),
          h("p", { class: "hint", text: fit.bookkeeping })]),
      ]),
      h("h3", { text: "Residual diagnostics" }), diag);
    drawDiagnostics(diag, r);
  }

  function drawDiagnostics(el, r) {
    const d = r.diagnostics;
    if (!d) { el.textContent = "No residual diagnostics: the model is saturated (no residual degrees of freedom)."; return; }
    const unit = r.unit ? ` [${r.unit}]` : "";
    const order = d.normal_order.map((i) => d.studentized_internal[i]);
    const traces = [
      { x: d.fitted, y: d.residuals, mode: "markers", name: "residual vs fitted", xaxis: "x", yaxis: "y" },
      { x: order, y: d.normal_quantiles, mode: "markers", name: "normal probability", xaxis: "x2", yaxis: "y2" },
      { x: d.run_order, y: d.residuals, mode: "lines+markers", name: "residual vs run order", xaxis: "x3", yaxis: "y3" },
      { x: d.run_order, y: d.cooks_distance, type: "bar", name: "Cook's distance", xaxis: "x4", yaxis: "y4" },
    ];
    plot(el, traces, {
      height: 520, showlegend: false,
      grid: { rows: 2, columns: 2, pattern: "independent", xgap: 0.12, ygap: 0.22 },
      xaxis: { title: { text: "fitted" + unit } }, yaxis: { title: { text: "residual" + unit }, zeroline: true },
      xaxis2: { title: { text: "studentized residual" } }, yaxis2: { title: { text: "normal quantile" } },
      xaxis3: { title: { text: "run" } }, yaxis3: { title: { text: "residual" + unit } },
      xaxis4: { title: { text: "run" } }, yaxis4: { title: { text: "Cook's D" } },
    });
  }

  // ---- profiler and goals ------------------------------------------------------------------

  function buildProfiler(study) {
    $("profiler-card").classList.remove("hidden");
    $("contour-card").classList.remove("hidden");
    $("download-card").classList.remove("hidden");
    state.profiler = new HonedProfile.Profiler($("profiler"), study, { onChange: () => {} });
    window.honedProfiler = state.profiler;
    renderGoals();
    const opts = study.factors.map((f) => f.name);
    $("cx").replaceChildren(...opts.map((n) => h("option", { value: n, text: n })));
    $("cy").replaceChildren(...opts.map((n) => h("option", { value: n, text: n })));
    if (opts.length > 1) $("cy").value = opts[1];
    const shown = [h("option", { value: "", text: "desirability D" })].concat(
      study.responses.map((r) => h("option", { value: r.name, text: r.name + (r.unit ? ` [${r.unit}]` : "") })));
    $("cz").replaceChildren(...shown);
    if (!state.profiler.hasGoals()) $("cz").value = study.responses[0].name;
    $("alternatives").replaceChildren();
    $("optimum-details").replaceChildren();
    status($("opt-status"), state.profiler.hasGoals() ? "" : "give at least one response a goal to optimize");
    drawContour();
  }

  function renderGoals() {
    const p = state.profiler;
    const head = h("tr", {}, ["response", "goal", "low", "target", "high", "shape", "shape (upper)", "importance", "points y:d"]
      .map((l, i) => h("th", { class: i < 2 || i === 8 ? "text" : "", text: l })));
    const rows = state.study.responses.map((r) => {
      const g = p.goals[r.name];
      const unit = r.unit ? ` [${r.unit}]` : "";
      const sel = h("select", { dataset: { goal: r.name }, "aria-label": `${r.name} goal` },
        ["none", "maximize", "minimize", "target", "box", "piecewise"].map((v) => h("option", { value: v, text: v })));
      sel.value = g.goal || "none";
      const box = (key, fallback) => h("input", { type: "number", step: "any", value: g[key] ?? fallback ?? "",
        dataset: { field: key, response: r.name }, "aria-label": `${r.name} ${key}` });
      const cells = {
        low: box("low"), target: box("target"), high: box("high"),
        shape: box("shape", 1), shape_high: box("shape_high", 1), weight: box("weight", 1),
      };
      const points = h("input", { type: "text", size: 18, value: pointsText(g.points),
        placeholder: "0.2:1 0.5:0.6 0.8:0", dataset: { field: "points", response: r.name },
        "aria-label": `${r.name} points` });
      const tr = h("tr", {}, [h("td", { class: "text", text: r.name + unit }), h("td", { class: "text" }, sel),
        ...["low", "target", "high", "shape", "shape_high", "weight"].map((k) => h("td", {}, cells[k])),
        h("td", { class: "text" }, points)]);
      const enable = (kind) => {
        cells.target.disabled = kind !== "target";
        cells.shape_high.disabled = kind !== "target";
        for (const k of ["low", "high"]) cells[k].disabled = kind === "none" || kind === "piecewise";
        cells.shape.disabled = ["none", "box", "piecewise"].includes(kind);
        cells.weight.disabled = kind === "none";
        points.disabled = kind !== "piecewise";
      };
      const sync = () => {
        const goal = { goal: sel.value };
        for (const [k, el] of Object.entries(cells)) goal[k] = el.value === "" ? null : Number(el.value);
        goal.shape = goal.shape ?? 1; goal.shape_high = goal.shape_high ?? 1; goal.weight = goal.weight ?? 1;
        if (goal.goal === "piecewise") {
          goal.points = parsePoints(points.value);
          goal.low = goal.high = null;
          if (!goal.points.length) {
            // sensible default: full d at the current prediction, falling to 0 at ±20 %
            const y = p.evaluate().responses[r.name].mean;
            goal.points = [[y * 0.8, 0], [y, 1], [y * 1.2, 0]].map(([a, b]) => [Number(fmt(a, 3).replace("−", "-")), b]);
            if (goal.points[0][0] > goal.points[2][0]) goal.points.reverse();
            points.value = pointsText(goal.points);
          }
        }
        if (!["none", "piecewise"].includes(goal.goal) && goal.low === null && goal.high === null) {
          // sensible default: the response's range over the profiler's current traces
          const y = p.evaluate().responses[r.name].mean;
          goal.low = Number(fmt(y * 0.8, 3).replace("−", "-")); goal.high = Number(fmt(y * 1.2, 3).replace("−", "-"));
          if (goal.low > goal.high) [goal.low, goal.high] = [goal.high, goal.low];
          cells.low.value = goal.low; cells.high.value = goal.high;
        }
        const valid = HonedProfile.goalValid(goal);
        for (const el of [...Object.values(cells), points]) el.classList.toggle("invalid", !valid && goal.goal !== "none");
        enable(goal.goal);
        p.setGoal(r.name, goal);
        const need = goal.goal === "piecewise"
          ? "at least two points y:d with distinct y and d between 0 and 1"
          : "low < high (and low < target < high)";
        status($("opt-status"), valid ? "" : `${r.name}: the goal needs ${need}`, valid ? "" : "error");
        drawContour();
      };
      sel.addEventListener("change", sync);
      for (const el of [...Object.values(cells), points]) el.addEventListener("change", sync);
      enable(g.goal || "none");
      return tr;
    });
    $("goals-table").replaceChildren(h("thead", {}, head), h("tbody", {}, rows));
  }

  function pointsText(points) {
    return (points || []).map(([y, d]) => `${y}:${d}`).join(" ");
  }

  // "0.2:1 0.5:0.6, 0.8:0" -> [[0.2, 1], [0.5, 0.6], [0.8, 0]] (an unreadable pair: NaN, refused).
  function parsePoints(text) {
    return text.trim().split(/[\s,;]+/).filter(Boolean).map((pair) => {
      const [y, d] = pair.split(":");
      return [Number(y), d === undefined ? NaN : Number(d)];
    });
  }

  // The region as the spec writes it (null: the factor ranges only).
  function region() {
    const sphere = $("region-sphere").value.trim();
    const constraints = $("region-constraints").value.split("\n").map((c) => c.trim()).filter(Boolean);
    const box = $("region-box").checked;
    if (!sphere && !constraints.length && box) return null;
    return { sphere: sphere ? Number(sphere) : null, constraints, box };
  }

  function showRegion(r) {
    $("region-sphere").value = r && r.sphere !== null && r.sphere !== undefined ? r.sphere : "";
    $("region-constraints").value = r ? (r.constraints || []).join("\n") : "";
    $("region-box").checked = r ? r.box !== false : true;
  }

  // A linear (or any arithmetic) side of a constraint, evaluated for the contour: numbers,
  // names (factors in natural units, responses), + - * / ** ^ and parentheses.  The server
  // reads the same text with honed's whitelist parser; this only draws it.
  function compileSide(text) {
    const tokens = text.match(/\d+\.?\d*(?:[eE][+-]?\d+)?|\.\d+(?:[eE][+-]?\d+)?|[A-Za-z_]\w*|\*\*|[-+*/^()]|\S/g) || [];
    let i = 0;
    const peek = () => tokens[i];
    const take = () => tokens[i++];
    function primary() {
      const t = take();
      if (t === undefined) throw new Error("incomplete");
      if (t === "(") { const e = sum(); if (take() !== ")") throw new Error("missing )"); return e; }
      if (t === "-") { const e = power(); return (v) => -e(v); }
      if (t === "+") return power();
      if (/^[\d.]/.test(t)) { const c = Number(t); return () => c; }
      if (/^[A-Za-z_]/.test(t)) return (v) => { if (!(t in v)) throw new Error(`unknown ${t}`); return v[t]; };
      throw new Error(`unexpected ${t}`);
    }
    function power() {
      const base = primary();
      if (peek() === "**" || peek() === "^") { take(); const e = power(); return (v) => Math.pow(base(v), e(v)); }
      return base;
    }
    function product() {
      let e = power();
      while (peek() === "*" || peek() === "/") {
        const op = take(), a = e, b = power();
        e = op === "*" ? (v) => a(v) * b(v) : (v) => a(v) / b(v);
      }
      return e;
    }
    function sum() {
      let e = product();
      while (peek() === "+" || peek() === "-") {
        const op = take(), a = e, b = product();
        e = op === "+" ? (v) => a(v) + b(v) : (v) => a(v) - b(v);
      }
      return e;
    }
    const e = sum();
    if (i !== tokens.length) throw new Error("trailing text");
    return e;
  }

  // g(values) <= 0 inside: "lhs <= rhs" -> lhs - rhs, "lhs >= rhs" -> rhs - lhs; null if unreadable.
  function compileConstraint(text) {
    const m = text.match(/^(.*?)(<=|>=|=<|=>|<|>)(.*)$/);
    if (!m) return null;
    try {
      const lhs = compileSide(m[1]), rhs = compileSide(m[3]);
      return m[2].includes("<") ? (v) => lhs(v) - rhs(v) : (v) => rhs(v) - lhs(v);
    } catch (e) { return null; }
  }

  function settings() {
    const p = state.profiler;
    return {
      workspace: state.workspace,
      title: state.source ? `workbench: ${state.source.file}` : "workbench",
      factors: state.study.factors.map((f) => ({ name: f.name, low: f.low, high: f.high, step: f.step, unit: f.unit || "" })),
      responses: state.study.responses.map((r) => {
        const g = p.goals[r.name];
        return {
          name: r.name, source: r.source, unit: r.unit || "",
          equation: r.source === "equation" ? r.text : null,
          data: r.source === "fit" ? (r.data || state.study.data) : null,
          terms: r.source === "fit" ? r.terms : [],
          goal: g && g.goal !== "none" ? g : null,
        };
      }),
      region: region(),
      options: { objective: $("objective").value, strict: $("strict").checked || null },
    };
  }

  async function optimize() {
    const btn = $("optimize");
    btn.disabled = true;
    status($("opt-status"), "optimizing (global search, then local refinement)…");
    try {
      const t0 = performance.now();
      const opt = await api("POST", "/api/doe/optimize", settings());
      state.optimum = opt;
      state.profiler.setPoint(opt.factors);
      const secs = ((performance.now() - t0) / 1000).toFixed(1);
      status($("opt-status"), `optimum D = ${fmt(opt.overall, 4)} (${opt.method}, ${secs} s); the sliders moved there`, "ok");
      $("optimum-d")?.remove();
      $("opt-status").append(h("span", { id: "optimum-d", class: "hidden", text: String(opt.overall) }));
      const rows = [Object.assign({ label: "optimum" }, opt)].concat(
        opt.alternatives.map((a, i) => Object.assign({ label: `alternative ${i + 1}` }, a)));
      const cols = [{ label: "", text: true, value: (r) => r.label }, { label: "D", value: (r) => fmt(r.overall, 4) }]
        .concat(state.study.factors.map((f) => ({ label: f.name + (f.unit ? ` [${f.unit}]` : ""), value: (r) => fmt(r.factors[f.name], 5) })));
      const tbl = table(cols, rows, { onclick: (r) => state.profiler.setPoint(r.factors) });
      $("alternatives").replaceChildren(h("h3", { text: "Optimum and distinct alternatives (click a row to move the sliders)" }),
        h("div", { class: "scroll-x" }, tbl));
      const responses = Object.keys(opt.responses);
      const unitOf = (opt.units && opt.units.responses) || {};
      const pct = `${Math.round((opt.level || 0.95) * 100)}%`;
      const iv = opt.intervals || {};
      const span = (pair) => (pair ? `${fmt(pair[0], 5)} … ${fmt(pair[1], 5)}` : "—");
      const predicted = table([
        { label: "response", text: true, value: (n) => n + (unitOf[n] ? ` [${unitOf[n]}]` : "") },
        { label: "predicted", value: (n) => fmt(opt.responses[n], 5) },
        { label: `${pct} CI (mean)`, value: (n) => span(iv[n] && iv[n].ci) },
        { label: `${pct} PI (one part)`, value: (n) => span(iv[n] && iv[n].pi) },
        { label: "d", value: (n) => (n in opt.desirability ? fmt(opt.desirability[n], 4) : "—") },
      ], responses);
      $("optimum-details").replaceChildren(h("h3", { text: "Predicted responses at the optimum" }),
        h("div", { class: "scroll-x", id: "optimum-intervals" }, predicted));
      const facts = [];
      const reg = opt.region || {};
      if (reg.sphere !== null && reg.sphere !== undefined) facts.push(`sphere of radius ${fmt(reg.sphere, 4)} (coded units)`);
      for (const c of reg.constraints || []) facts.push(`${c} (natural units)`);
      if (reg.box === false) facts.push("factor ranges not enforced");
      if (opt.objective === "pessimistic") facts.push(`objective: D of the ${pct} prediction bounds`);
      for (const [n, a] of Object.entries(opt.adequacy || {})) {
        facts.push(`model of ${n}: lack-of-fit p ${pval(a.lack_of_fit_p)}, predicted R² ${num(a.pred_r_squared, 4)}` +
          (a.adequate ? "" : " (not adequate)"));
      }
      if (facts.length) $("optimum-details").append(h("ul", { class: "facts", id: "optimum-region" }, facts.map((t) => h("li", { text: t }))));
      const warn = h("ul", { class: "messages" });
      messages(warn, opt.warnings);
      $("alternatives").append(warn);
      drawContour();
    } catch (e) { status($("opt-status"), e.message, "error"); }
    btn.disabled = false;
  }

  // ---- contours ----------------------------------------------------------------------------

  function drawContour() {
    const p = state.profiler;
    const el = $("contour-plot");
    if (!p || state.study.factors.length < 2) { el.textContent = "Contours need two factors."; return; }
    const names = state.study.factors.map((f) => f.name);
    const ix = names.indexOf($("cx").value), iy = names.indexOf($("cy").value);
    if (ix < 0 || iy < 0 || ix === iy) { el.textContent = "Choose two different factors."; return; }
    const fx = state.study.factors[ix], fy = state.study.factors[iy];
    const n = 61;
    const xs = Array.from({ length: n }, (_, i) => fx.low + ((fx.high - fx.low) * i) / (n - 1));
    const ys = Array.from({ length: n }, (_, i) => fy.low + ((fy.high - fy.low) * i) / (n - 1));
    const base = p.x.slice();
    const D = [], resp = {};
    const withGoal = $("cz").value ? [] : state.study.responses.filter((r) => (p.goals[r.name] || {}).goal !== "none");
    for (const r of withGoal) resp[r.name] = [];
    for (let j = 0; j < n; j++) {
      const rowD = [];
      const rows = {};
      for (const r of withGoal) rows[r.name] = [];
      for (let i = 0; i < n; i++) {
        const x = base.slice();
        x[ix] = xs[i]; x[iy] = ys[j];
        const e = p.evaluate(x);
        rowD.push(e.D);
        for (const r of withGoal) rows[r.name].push(e.responses[r.name].mean);
      }
      D.push(rowD);
      for (const r of withGoal) resp[r.name].push(rows[r.name]);
    }
    const which = $("cz").value;
    const reg = region();
    const outside = regionMask(reg, base, ix, iy, xs, ys, resp, withGoal);
    if (outside) for (let j = 0; j < n; j++) for (let i = 0; i < n; i++) if (outside.mask[j][i]) D[j][i] = 0;
    let traces;
    if (which) {
      const Z = [];
      for (let j = 0; j < n; j++) {
        const row = [];
        for (let i = 0; i < n; i++) {
          const x = base.slice();
          x[ix] = xs[i]; x[iy] = ys[j];
          row.push(p.evaluate(x).responses[which].mean);
        }
        Z.push(row);
      }
      const r = state.study.responses.find((q) => q.name === which);
      traces = [{
        type: "contour", x: xs, y: ys, z: Z, name: which, colorscale: "Viridis",
        contours: { showlabels: true }, colorbar: { title: { text: which + (r.unit ? ` [${r.unit}]` : "") } },
        hovertemplate: `${fx.name} %{x:.4g}<br>${fy.name} %{y:.4g}<br>${which} %{z:.5g}<extra></extra>`,
      }];
    } else {
      traces = [{
        type: "contour", x: xs, y: ys, z: D, name: "D", zmin: 0, zmax: 1,
        colorscale: [[0, "#ffffff"], [0.0001, "#e3f1e6"], [1, "#1e7a3c"]],
        contours: { start: 0.1, end: 0.9, size: 0.1, showlabels: true }, colorbar: { title: { text: "D" } },
        hovertemplate: `${fx.name} %{x:.4g}<br>${fy.name} %{y:.4g}<br>D %{z:.4f}<extra></extra>`,
      }];
      const palette = ["#1f5fa8", "#b3261e", "#8a5a00", "#6b3fa0", "#00796b", "#444"];
      withGoal.forEach((r, i) => {
        const g = p.goals[r.name];
        const levels = [g.low, g.high, g.target].filter((v) => v !== null && v !== undefined);
        for (const lv of levels) {
          traces.push({
            type: "contour", x: xs, y: ys, z: resp[r.name], showscale: false, name: `${r.name} = ${fmt(lv, 4)}`,
            contours: { coloring: "lines", start: lv, end: lv, size: 1, showlabels: true },
            colorscale: [[0, palette[i % palette.length]], [1, palette[i % palette.length]]],
            line: { width: 1.5 }, hoverinfo: "skip", showlegend: false,
          });
        }
      });
    }
    if (outside) traces.push(...outside.lines);
    traces.push({ x: [base[ix]], y: [base[iy]], mode: "markers", name: "profiler setting",
      marker: { color: "#b3261e", size: 10, symbol: "x" } });
    const ux = fx.unit ? ` [${fx.unit}]` : "", uy = fy.unit ? ` [${fy.unit}]` : "";
    plot(el, traces, { height: 460, xaxis: { title: { text: fx.name + ux } }, yaxis: { title: { text: fy.name + uy } } });
  }

  // The region on the contour grid: mask[j][i] true outside it; dashed lines at its boundary
  // (the sphere's section through the profiler setting, each constraint's zero line).
  function regionMask(reg, base, ix, iy, xs, ys, resp, withGoal) {
    if (!reg) return null;
    const factors = state.study.factors;
    const coded = (k, v) => (2 * v - (factors[k].high + factors[k].low)) / (factors[k].high - factors[k].low);
    const n = xs.length;
    const mask = ys.map(() => xs.map(() => false));
    const lines = [];
    const fields = [];
    if (reg.sphere) {
      let rest = 0;
      factors.forEach((f, k) => { if (k !== ix && k !== iy) rest += coded(k, base[k]) ** 2; });
      fields.push({ name: `sphere ρ = ${fmt(reg.sphere, 4)}`, color: "#222",
        g: (x, y) => coded(ix, x) ** 2 + coded(iy, y) ** 2 + rest - reg.sphere ** 2 });
    }
    for (const text of reg.constraints || []) {
      const g = compileConstraint(text);
      if (!g) { status($("region-status"), `constraint ${text}: not readable here (the optimizer still checks it)`, "error"); continue; }
      fields.push({ name: text, color: "#8a1c7c", g: (x, y, j, i) => {
        const values = {};
        factors.forEach((f, k) => { values[f.name] = k === ix ? x : k === iy ? y : base[k]; });
        for (const r of withGoal) values[r.name] = resp[r.name][j][i];
        try { return g(values); } catch (e) { return NaN; }
      } });
    }
    for (const field of fields) {
      const Z = ys.map((y, j) => xs.map((x, i) => field.g(x, y, j, i)));
      if (Z.every((row) => row.every((v) => Number.isNaN(v)))) continue;
      Z.forEach((row, j) => row.forEach((v, i) => { if (v > 0) mask[j][i] = true; }));
      lines.push({ type: "contour", x: xs, y: ys, z: Z, showscale: false, name: field.name,
        contours: { coloring: "lines", start: 0, end: 0, size: 1, showlabels: false },
        colorscale: [[0, field.color], [1, field.color]], line: { width: 1.6, dash: "dash" },
        hoverinfo: "skip", showlegend: false });
    }
    return { mask, lines };
  }

  // ---- downloads ---------------------------------------------------------------------------

  async function dlSpec() {
    try { await honed.downloadPost("/api/doe/spec.toml", settings(), "workbench-spec.toml"); status($("dl-status"), "spec downloaded", "ok"); }
    catch (e) { status($("dl-status"), e.message, "error"); }
  }
  function dlSettings() {
    const s = settings();
    delete s.workspace;
    s.point = state.profiler.point();
    s.prediction = state.profiler.evaluate();
    honed.download("workbench-settings.json", JSON.stringify(s, null, 2), "application/json");
  }
  async function dlReport() {
    status($("dl-status"), "writing the report (runs the optimizer)…");
    try { await honed.downloadPost("/api/doe/report", settings(), "workbench-report.html"); status($("dl-status"), "report downloaded", "ok"); }
    catch (e) { status($("dl-status"), e.message, "error"); }
  }

  document.addEventListener("DOMContentLoaded", () => {
    $("load-example").addEventListener("click", loadExample);
    $("upload").addEventListener("change", upload);
    $("use-table").addEventListener("click", () => useTable());
    $("use-spec").addEventListener("click", () => useSpec());
    $("fit").addEventListener("click", fitTable);
    $("optimize").addEventListener("click", optimize);
    $("draw-contour").addEventListener("click", drawContour);
    for (const id of ["cx", "cy", "cz"]) $(id).addEventListener("change", drawContour);
    for (const id of ["region-sphere", "region-constraints", "region-box"]) {
      $(id).addEventListener("change", () => { status($("region-status"), ""); if (state.profiler) drawContour(); });
    }
    $("dl-spec").addEventListener("click", dlSpec);
    $("dl-settings").addEventListener("click", dlSettings);
    $("dl-report").addEventListener("click", dlReport);
  });
})();
