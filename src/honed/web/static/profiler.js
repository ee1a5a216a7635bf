// The prediction profiler: fitted polynomials, confidence bands, desirabilities and D evaluated
// in the browser from the study JSON (/api/doe/study, /api/doe/spec), so that a slider move
// needs no round trip.  Drawn as plain SVG (a path per trace, updated in place) to stay well
// inside the 50 ms budget per update.
"use strict";

const HonedProfile = (() => {
  const SVGNS = "http://www.w3.org/2000/svg";
  const N_GRID = 41;

  // ---- the model ------------------------------------------------------------------------

  function coded(f, x) { return (2 * x - (f.high + f.low)) / (f.high - f.low); }

  function compile(study) {
    const factors = study.factors;
    return study.responses.map((r) => {
      const m = r.model;
      const mono = m.monomials;
      const maxDeg = mono.reduce((a, e) => Math.max(a, ...e), 0);
      return {
        name: r.name, unit: r.unit || "", source: r.source, coded: m.coding === "coded",
        mono, coef: m.coef, cov: m.covariance, t: m.t_quantile, maxDeg, factors,
      };
    });
  }

  // Mean and confidence half-width of one response at natural factor values x.
  function predict(resp, x, g) {
    const k = x.length;
    const pw = [];
    for (let j = 0; j < k; j++) {
      const u = resp.coded ? coded(resp.factors[j], x[j]) : x[j];
      const row = [1];
      for (let e = 1; e <= resp.maxDeg; e++) row.push(row[e - 1] * u);
      pw.push(row);
    }
    const n = resp.mono.length;
    let mean = 0;
    for (let i = 0; i < n; i++) {
      const e = resp.mono[i];
      let p = 1;
      for (let j = 0; j < k; j++) if (e[j]) p *= pw[j][e[j]];
      g[i] = p;
      mean += p * resp.coef[i];
    }
    let half = null;
    if (resp.cov && resp.t) {
      let v = 0;
      for (let i = 0; i < n; i++) {
        const ci = resp.cov[i];
        let s = 0;
        for (let l = 0; l < n; l++) s += ci[l] * g[l];
        v += g[i] * s;
      }
      half = resp.t * Math.sqrt(Math.max(v, 0));
    }
    return { mean, half };
  }

  function clip01(u) { return u < 0 ? 0 : u > 1 ? 1 : u; }

  // Piecewise-linear d through sorted (y, d) points, the end values carried (R's dArb).
  function piecewise(points, y) {
    const pts = points.slice().sort((a, b) => a[0] - b[0]);
    if (y <= pts[0][0]) return pts[0][1];
    for (let i = 1; i < pts.length; i++) {
      if (y <= pts[i][0]) {
        const [x0, d0] = pts[i - 1], [x1, d1] = pts[i];
        return d0 + ((d1 - d0) * (y - x0)) / (x1 - x0);
      }
    }
    return pts[pts.length - 1][1];
  }

  // Derringer-Suich desirability (Eqs. 9-12 of Subhas et al.), the box (dBox) and the
  // piecewise-linear (dArb) goals, as honed.doe.desirability.
  function desirability(goal, y) {
    if (!goal || !goal.goal || goal.goal === "none") return null;
    if (goal.goal === "piecewise") return piecewise(goal.points, y);
    const lo = goal.low, hi = goal.high, s = goal.shape ?? 1, t = goal.shape_high ?? 1;
    if (goal.goal === "box") return y >= lo && y <= hi ? 1 : 0;
    if (goal.goal === "maximize") return Math.pow(clip01((y - lo) / (hi - lo)), s);
    if (goal.goal === "minimize") return Math.pow(clip01((hi - y) / (hi - lo)), s);
    const tg = goal.target;
    if (y <= tg) return Math.pow(clip01((y - lo) / (tg - lo)), s);
    return Math.pow(clip01((hi - y) / (hi - tg)), t);
  }

  // Weighted geometric mean, Eq. (13): 0 wherever any d is 0.
  function overall(ds, ws) {
    let sum = 0, wsum = 0;
    for (let i = 0; i < ds.length; i++) {
      if (!(ds[i] > 0)) return 0;
      sum += ws[i] * Math.log(ds[i]);
      wsum += ws[i];
    }
    return wsum > 0 ? Math.exp(sum / wsum) : null;
  }

  function goalValid(g) {
    if (!g || g.goal === "none") return true;
    const ok = (v) => typeof v === "number" && Number.isFinite(v);
    if (g.goal === "piecewise") {
      const pts = g.points || [];
      if (pts.length < 2 || !(g.weight > 0)) return false;
      if (!pts.every((p) => p.length === 2 && ok(p[0]) && ok(p[1]) && p[1] >= 0 && p[1] <= 1)) return false;
      const xs = pts.map((p) => p[0]).sort((a, b) => a - b);
      return xs.every((x, i) => i === 0 || x > xs[i - 1]);
    }
    if (!ok(g.low) || !ok(g.high) || !(g.low < g.high)) return false;
    if (!(g.shape > 0) || !(g.shape_high > 0) || !(g.weight > 0)) return false;
    if (g.goal === "target" && !(ok(g.target) && g.low < g.target && g.target < g.high)) return false;
    return true;
  }

  // Everything at one point: responses, intervals, d's, D.
  function evaluate(models, goals, x) {
    const out = { responses: {}, d: {}, D: null };
    const ds = [], ws = [];
    let valid = true;
    for (const m of models) {
      const g = new Array(m.mono.length);
      const p = predict(m, x, g);
      out.responses[m.name] = p;
      const goal = goals[m.name];
      if (goal && goal.goal !== "none") {
        if (!goalValid(goal)) { valid = false; continue; }
        const d = desirability(goal, p.mean);
        out.d[m.name] = d;
        ds.push(d); ws.push(goal.weight ?? 1);
      }
    }
    out.D = valid && ds.length ? overall(ds, ws) : null;
    return out;
  }

  // ---- drawing ----------------------------------------------------------------------------

  function svg(tag, attrs) {
    const el = document.createElementNS(SVGNS, tag);
    for (const [k, v] of Object.entries(attrs || {})) el.setAttribute(k, v);
    return el;
  }

  class Profiler {
    constructor(container, study, opts) {
      this.container = container;
      this.study = study;
      this.opts = opts || {};
      this.models = compile(study);
      this.factors = study.factors;
      this.goals = {};
      for (const r of study.responses) {
        this.goals[r.name] = r.goal ? Object.assign({}, r.goal) : { goal: "none" };
      }
      this.x = this.factors.map((f) => snap(f, (f.low + f.high) / 2));
      this.timings = [];
      this.build();
      this.update();
    }

    hasGoals() { return Object.values(this.goals).some((g) => g && g.goal !== "none"); }

    build() {
      const h = honed.h;
      const k = this.factors.length;
      const grid = h("div", { class: "profiler" });
      grid.style.gridTemplateColumns = `minmax(6.5rem, 9rem) repeat(${k}, minmax(110px, 1fr))`;
      this.rows = [];
      const rowsSpec = this.models.map((m) => ({ kind: "response", model: m }));
      rowsSpec.push({ kind: "overall" });
      for (const spec of rowsSpec) {
        const isD = spec.kind === "overall";
        const name = isD ? "D" : spec.model.name;
        const unit = isD ? "" : spec.model.unit;
        const pred = h("span", { class: "pred", dataset: { pred: name }, text: "—" });
        const ci = h("span", { class: "ci", dataset: { ci: name } });
        const dval = h("span", { class: "dval", dataset: { d: name } });
        const head = h("div", { class: "rowhead" + (isD ? " overall" : "") }, [
          h("span", { class: "name", text: isD ? "Desirability D" : name + (unit ? ` [${unit}]` : "") }),
          pred, ci, dval,
        ]);
        grid.append(head);
        const panels = [];
        for (let j = 0; j < k; j++) {
          const cell = h("div", { class: "cell" });
          const s = svg("svg", { viewBox: "0 0 200 100", preserveAspectRatio: "none", role: "img",
            "aria-label": `${name} against ${this.factors[j].name}` });
          const frame = svg("rect", { class: "frame", x: 0.5, y: 0.5, width: 199, height: 99,
            "vector-effect": "non-scaling-stroke" });
          const band = svg("path", { class: "band" });
          const trace = svg("path", { class: "trace" + (isD ? " d" : ""), "vector-effect": "non-scaling-stroke" });
          const cursor = svg("line", { class: "cursor", y1: 0, y2: 100, "vector-effect": "non-scaling-stroke" });
          const level = svg("line", { class: "level", x1: 0, x2: 200, "vector-effect": "non-scaling-stroke" });
          s.append(frame, band, trace, level, cursor);
          cell.append(s);
          grid.append(cell);
          panels.push({ band, trace, cursor, level });
        }
        const axis = h("span", { class: "ci", dataset: { range: name } });
        head.append(axis);
        this.rows.push({ name, isD, model: spec.model, pred, ci, dval, panels, axis });
      }
      // factor controls
      grid.append(h("div", { class: "rowhead" }, [h("span", { class: "name", text: "Factors" }),
        h("span", { class: "ci", text: "natural units" })]));
      this.inputs = [];
      this.factors.forEach((f, j) => {
        const step = f.step || niceStep(f);
        const range = h("input", { type: "range", min: f.low, max: f.high, step,
          value: this.x[j], "aria-label": `${f.name} slider`, dataset: { slider: f.name } });
        const box = h("input", { type: "number", min: f.low, max: f.high, step: "any",
          value: this.x[j], "aria-label": `${f.name} value`, dataset: { value: f.name } });
        range.addEventListener("input", () => {
          const t0 = performance.now();
          this.x[j] = Number(range.value);
          box.value = String(this.x[j]);
          this.update();
          this.timings.push(performance.now() - t0);
        });
        box.addEventListener("change", () => {
          const v = Number(box.value);
          if (!Number.isFinite(v) || v < f.low || v > f.high) { box.classList.add("invalid"); return; }
          box.classList.remove("invalid");
          this.x[j] = v;
          range.value = String(v);
          this.update();
        });
        const label = h("span", { class: "fname", text: f.name + (f.unit ? ` [${f.unit}]` : "") });
        const ends = h("span", { class: "ci", text: `${honed.fmt(f.low, 4)} … ${honed.fmt(f.high, 4)}` });
        grid.append(h("div", { class: "factor" }, [label, range, box, ends]));
        this.inputs.push({ range, box });
      });
      this.container.replaceChildren(grid);
    }

    setPoint(values) {
      this.factors.forEach((f, j) => {
        if (values[f.name] === undefined) return;
        this.x[j] = Math.min(f.high, Math.max(f.low, Number(values[f.name])));
        this.inputs[j].range.value = String(this.x[j]);
        this.inputs[j].box.value = String(this.x[j]);
      });
      this.update();
    }

    point() {
      const out = {};
      this.factors.forEach((f, j) => { out[f.name] = this.x[j]; });
      return out;
    }

    setGoal(name, goal) { this.goals[name] = goal; this.update(); }

    evaluate(x) { return evaluate(this.models, this.goals, x || this.x); }

    update() {
      const k = this.factors.length;
      const here = this.evaluate(this.x);
      // traces against each factor, the others held at the current point
      const curves = []; // curves[j] = {xs, res: [evaluate]}
      for (let j = 0; j < k; j++) {
        const f = this.factors[j];
        const xs = [];
        const res = [];
        const x = this.x.slice();
        for (let i = 0; i < N_GRID; i++) {
          x[j] = f.low + ((f.high - f.low) * i) / (N_GRID - 1);
          xs.push(x[j]);
          res.push(this.evaluate(x));
        }
        curves.push({ xs, res });
      }
      for (const row of this.rows) {
        let lo = Infinity, hi = -Infinity;
        const series = [];
        for (let j = 0; j < k; j++) {
          const ys = [], los = [], his = [];
          for (const r of curves[j].res) {
            let y, a = null, b = null;
            if (row.isD) y = r.D;
            else {
              const p = r.responses[row.name];
              y = p.mean;
              if (p.half !== null) { a = y - p.half; b = y + p.half; }
            }
            ys.push(y); los.push(a); his.push(b);
            for (const v of [y, a, b]) if (v !== null && Number.isFinite(v)) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
          }
          series.push({ ys, los, his });
        }
        if (row.isD) { lo = 0; hi = 1; }
        if (!(hi > lo)) { const c = Number.isFinite(lo) ? lo : 0; lo = c - 1; hi = c + 1; }
        const pad = (hi - lo) * 0.06;
        lo -= pad; hi += pad;
        const Y = (v) => (100 * (hi - v)) / (hi - lo);
        for (let j = 0; j < k; j++) {
          const f = this.factors[j];
          const X = (v) => (200 * (v - f.low)) / (f.high - f.low);
          const s = series[j];
          const xs = curves[j].xs;
          let dTrace = "";
          let top = "", bottom = "";
          for (let i = 0; i < xs.length; i++) {
            if (s.ys[i] !== null) dTrace += (dTrace ? "L" : "M") + X(xs[i]).toFixed(2) + "," + Y(s.ys[i]).toFixed(2);
            if (s.his[i] !== null) {
              top += (top ? "L" : "M") + X(xs[i]).toFixed(2) + "," + Y(s.his[i]).toFixed(2);
            }
          }
          for (let i = xs.length - 1; i >= 0; i--) {
            if (s.los[i] !== null) bottom += "L" + X(xs[i]).toFixed(2) + "," + Y(s.los[i]).toFixed(2);
          }
          const p = row.panels[j];
          p.trace.setAttribute("d", dTrace);
          p.band.setAttribute("d", top ? top + bottom + "Z" : "");
          const cx = X(this.x[j]).toFixed(2);
          p.cursor.setAttribute("x1", cx);
          p.cursor.setAttribute("x2", cx);
          const yNow = row.isD ? here.D : here.responses[row.name].mean;
          const cy = yNow === null ? -10 : Y(yNow).toFixed(2);
          p.level.setAttribute("y1", cy);
          p.level.setAttribute("y2", cy);
        }
        row.axis.textContent = `axis ${honed.fmt(lo + pad, 3)} … ${honed.fmt(hi - pad, 3)}`;
        if (row.isD) {
          row.pred.textContent = here.D === null ? "—" : honed.fmt(here.D, 4);
          row.ci.textContent = this.hasGoals() ? "weighted geometric mean" : "set a goal below";
          row.dval.textContent = "";
        } else {
          const pr = here.responses[row.name];
          row.pred.textContent = honed.fmt(pr.mean, 5);
          row.ci.textContent = pr.half === null
            ? (row.model.source === "equation" ? "equation (no interval)" : "no interval")
            : `${Math.round(100 * (this.study.level || 0.95))}% CI ${honed.fmt(pr.mean - pr.half, 4)} … ${honed.fmt(pr.mean + pr.half, 4)}`;
          const d = here.d[row.name];
          row.dval.textContent = d === undefined ? "no goal" : `d = ${honed.fmt(d, 4)}`;
        }
      }
      if (this.opts.onChange) this.opts.onChange(here, this);
      return here;
    }
  }

  function niceStep(f) {
    const raw = (f.high - f.low) / 200;
    const p = Math.pow(10, Math.floor(Math.log10(raw)));
    return [1, 2, 5, 10].map((m) => m * p).find((s) => s >= raw);
  }

  function snap(f, v) {
    const s = f.step ? f.low + Math.round((v - f.low) / f.step) * f.step : v;
    return Number(s.toPrecision(12));
  }

  return { Profiler, evaluate, compile, desirability, overall, goalValid };
})();
