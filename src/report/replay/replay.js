// Replay of one or more closed-loop runs of a crane from its named points (world frame, z up).
// Everything is drawn on canvases from the JSON in #replay-data; nothing is fetched.
(function () {
  "use strict";
  var D = JSON.parse(document.getElementById("replay-data").textContent);
  var runs = D.runs;
  var sp = D.setpoint;
  var single = runs.length === 1;
  var PALETTE = ["#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9"];
  var DASHES = [[], [9, 5], [2, 4], [], [9, 5], [2, 4]];
  var GREY = "#6e6e6e";
  var CRANE = "#2b2f36";
  var NP = D.points.length;
  var PAY = D.payload;

  function colour(i) { return single ? CRANE : PALETTE[i % PALETTE.length]; }
  function pathColour(i) { return single ? PALETTE[0] : PALETTE[i % PALETTE.length]; }
  function dash(i) { return single ? [] : DASHES[i % DASHES.length]; }

  var T0 = sp.t[0], T1 = sp.t[sp.t.length - 1];
  runs.forEach(function (r) {
    T0 = Math.min(T0, r.t[0]);
    T1 = Math.max(T1, r.t[r.t.length - 1]);
  });
  if (!(T1 > T0)) { T1 = T0 + 1; }

  // ---- sampling -------------------------------------------------------------------------
  // [k, f]: t lies between samples k and k + 1 at fraction f (clamped to the ends).
  function locate(ts, t) {
    var n = ts.length;
    if (t <= ts[0]) { return [0, 0]; }
    if (t >= ts[n - 1]) { return [n - 1, 0]; }
    var lo = 0, hi = n - 1;
    while (hi - lo > 1) {
      var mid = (lo + hi) >> 1;
      if (ts[mid] <= t) { lo = mid; } else { hi = mid; }
    }
    return [lo, (t - ts[lo]) / (ts[lo + 1] - ts[lo])];
  }
  function mix(a, b, f) { return a + (b - a) * f; }
  function rowAt(ts, rows, t) {
    var kf = locate(ts, t), k = kf[0], f = kf[1];
    var a = rows[k], b = rows[Math.min(k + 1, rows.length - 1)];
    return a.map(function (v, i) { return mix(v, b[i], f); });
  }
  function pointsAt(ts, pts, t) {
    var kf = locate(ts, t), k = kf[0], f = kf[1];
    var a = pts[k], b = pts[Math.min(k + 1, pts.length - 1)];
    return a.map(function (p, i) { return [mix(p[0], b[i][0], f), mix(p[1], b[i][1], f), mix(p[2], b[i][2], f)]; });
  }
  function ended(r, t) { return t > r.t[r.t.length - 1] + 1e-9; }

  // ---- bounds of the scene --------------------------------------------------------------
  // Runs that diverged do not set the scale (unless all did): the others stay readable.
  var ranged = runs.filter(function (r) { return !r.divergence; });
  if (ranged.length === 0) { ranged = runs; }
  var lo = [0, 0, 0], hi = [0, 0, 0];
  function grow(p) {
    for (var a = 0; a < 3; a++) { lo[a] = Math.min(lo[a], p[a]); hi[a] = Math.max(hi[a], p[a]); }
  }
  ranged.forEach(function (r) { r.points.forEach(function (f) { f.forEach(grow); }); });
  sp.points.forEach(function (f) { f.forEach(grow); });
  var centre = [0, 1, 2].map(function (a) { return 0.5 * (lo[a] + hi[a]); });
  var radius = Math.max(0.25, 0.5 * Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]));
  var floorZ = lo[2] - 0.06 * radius;

  function niceStep(span, n) {
    var raw = span / Math.max(1, n);
    var p = Math.pow(10, Math.floor(Math.log10(raw)));
    var m = raw / p;
    return (m < 1.5 ? 1 : m < 3.5 ? 2 : m < 7.5 ? 5 : 10) * p;
  }
  function fmt(v, step) {
    var d = Math.max(0, Math.min(6, -Math.floor(Math.log10(step) + 1e-9)));
    var s = v.toFixed(d);
    return /^-0(\.0*)?$/.test(s) ? s.slice(1) : s;
  }

  // ---- canvases -------------------------------------------------------------------------
  function setup(id) {
    var c = document.getElementById(id);
    var dpr = window.devicePixelRatio || 1;
    var w = Math.max(50, c.clientWidth), h = Math.max(50, c.clientHeight);
    c.width = Math.round(w * dpr);
    c.height = Math.round(h * dpr);
    var ctx = c.getContext("2d");
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    return { canvas: c, ctx: ctx, w: w, h: h };
  }

  function line(ctx, pts, style, width, dashes) {
    if (pts.length < 2) { return; }
    ctx.save();
    ctx.strokeStyle = style;
    ctx.lineWidth = width;
    ctx.setLineDash(dashes || []);
    ctx.beginPath();
    ctx.moveTo(pts[0][0], pts[0][1]);
    for (var i = 1; i < pts.length; i++) { ctx.lineTo(pts[i][0], pts[i][1]); }
    ctx.stroke();
    ctx.restore();
  }
  function dot(ctx, p, r, fill, stroke) {
    ctx.beginPath();
    ctx.arc(p[0], p[1], r, 0, 2 * Math.PI);
    ctx.fillStyle = fill;
    ctx.fill();
    if (stroke) { ctx.strokeStyle = stroke; ctx.lineWidth = 1; ctx.stroke(); }
  }
  function cross(ctx, p, r, style) {
    ctx.save();
    ctx.strokeStyle = style;
    ctx.lineWidth = 2;
    ctx.beginPath();
    ctx.moveTo(p[0] - r, p[1] - r); ctx.lineTo(p[0] + r, p[1] + r);
    ctx.moveTo(p[0] - r, p[1] + r); ctx.lineTo(p[0] + r, p[1] - r);
    ctx.stroke();
    ctx.restore();
  }
  function target(ctx, p, style) {
    ctx.save();
    ctx.strokeStyle = style;
    ctx.lineWidth = 1.5;
    ctx.beginPath(); ctx.arc(p[0], p[1], 8, 0, 2 * Math.PI); ctx.stroke();
    ctx.beginPath();
    ctx.moveTo(p[0] - 12, p[1]); ctx.lineTo(p[0] + 12, p[1]);
    ctx.moveTo(p[0], p[1] - 12); ctx.lineTo(p[0], p[1] + 12);
    ctx.stroke();
    ctx.restore();
  }
  function text(ctx, s, x, y, style, align, font) {
    ctx.fillStyle = style || "#1b1f24";
    ctx.font = font || "12px system-ui, sans-serif";
    ctx.textAlign = align || "left";
    ctx.textBaseline = "middle";
    ctx.fillText(s, x, y);
  }

  // ---- projections ----------------------------------------------------------------------
  var view = { az: -60 * Math.PI / 180, el: 22 * Math.PI / 180 };
  function project3(v) {
    var ca = Math.cos(view.az), sa = Math.sin(view.az), ce = Math.cos(view.el), se = Math.sin(view.el);
    var s = 0.92 * Math.min(v.w, v.h - 30) / (2 * radius);
    var cx = v.w / 2, cy = 16 + (v.h - 16) / 2;
    return function (p) {
      var x = p[0] - centre[0], y = p[1] - centre[1], z = p[2] - centre[2];
      var sx = -sa * x + ca * y;
      var sy = -se * ca * x - se * sa * y + ce * z;
      return [cx + s * sx, cy - s * sy];
    };
  }
  // A plane view of axes (a, b) with equal scales, framed with ticks.
  function plane(v, a, b) {
    var m = { l: 48, r: 12, t: 24, b: 34 };
    var pad = 0.08 * radius;
    var a0 = lo[a] - pad, a1 = hi[a] + pad, b0 = lo[b] - pad, b1 = hi[b] + pad;
    var W = v.w - m.l - m.r, H = v.h - m.t - m.b;
    var s = Math.min(W / (a1 - a0), H / (b1 - b0));
    var ca = 0.5 * (a0 + a1), cb = 0.5 * (b0 + b1);
    var cx = m.l + W / 2, cy = m.t + H / 2;
    var P = function (p) { return [cx + s * (p[a] - ca), cy - s * (p[b] - cb)]; };
    P.frame = { m: m, W: W, H: H, a: [ca - W / (2 * s), ca + W / (2 * s)], b: [cb - H / (2 * s), cb + H / (2 * s)], s: s };
    return P;
  }
  var AXIS = ["x", "y", "z"];
  function drawFrame(v, P, a, b) {
    var ctx = v.ctx, f = P.frame, m = f.m;
    ctx.save();
    ctx.strokeStyle = "#c9cdd3";
    ctx.lineWidth = 1;
    ctx.strokeRect(m.l, m.t, f.W, f.H);
    var sa = niceStep(f.a[1] - f.a[0], 5), sb = niceStep(f.b[1] - f.b[0], 4);
    ctx.strokeStyle = "#eceef1";
    for (var x = Math.ceil(f.a[0] / sa) * sa; x <= f.a[1]; x += sa) {
      var px = m.l + (x - f.a[0]) * f.s;
      ctx.beginPath(); ctx.moveTo(px, m.t); ctx.lineTo(px, m.t + f.H); ctx.stroke();
      text(ctx, fmt(x, sa), px, m.t + f.H + 10, "#5b6470", "center", "11px system-ui, sans-serif");
    }
    for (var y = Math.ceil(f.b[0] / sb) * sb; y <= f.b[1]; y += sb) {
      var py = m.t + f.H - (y - f.b[0]) * f.s;
      ctx.beginPath(); ctx.moveTo(m.l, py); ctx.lineTo(m.l + f.W, py); ctx.stroke();
      text(ctx, fmt(y, sb), m.l - 4, py, "#5b6470", "right", "11px system-ui, sans-serif");
    }
    text(ctx, AXIS[a] + " [m]", m.l + f.W / 2, v.h - 8, "#1b1f24", "center");
    ctx.translate(11, m.t + f.H / 2);
    ctx.rotate(-Math.PI / 2);
    text(ctx, AXIS[b] + " [m]", 0, 0, "#1b1f24", "center");
    ctx.restore();
    ctx.save();
    ctx.beginPath();
    ctx.rect(m.l, m.t, f.W, f.H);
    ctx.clip();
  }

  function drawGround(v, P) {
    var ctx = v.ctx;
    var ext = 1.15 * radius;
    var x0 = centre[0] - ext, x1 = centre[0] + ext, y0 = centre[1] - ext, y1 = centre[1] + ext;
    var st = niceStep(2 * ext, 6);
    ctx.save();
    ctx.strokeStyle = "#e3e6ea";
    ctx.lineWidth = 1;
    for (var x = Math.ceil(x0 / st) * st; x <= x1; x += st) {
      line(ctx, [P([x, y0, floorZ]), P([x, y1, floorZ])], "#e3e6ea", 1);
    }
    for (var y = Math.ceil(y0 / st) * st; y <= y1; y += st) {
      line(ctx, [P([x0, y, floorZ]), P([x1, y, floorZ])], "#e3e6ea", 1);
    }
    ctx.restore();
    // The frame's axes at the origin.
    var L = 0.3 * radius, o = P([0, 0, 0]);
    var axes = [[[L, 0, 0], "#c0392b", "x"], [[0, L, 0], "#27ae60", "y"], [[0, 0, L], "#2c6fbb", "z"]];
    axes.forEach(function (ax) {
      var e = P(ax[0]);
      line(ctx, [o, e], ax[1], 1.5);
      text(ctx, ax[2], e[0] + 4, e[1] - 4, ax[1]);
    });
  }

  // The crane of one frame: the structure from the origin to the first point, the segments
  // between consecutive points, and the points.
  function drawCrane(ctx, P, pts, style, width, dashes, labels, ghost) {
    var scr = pts.map(P);
    if (ghost) {
      line(ctx, [P([0, 0, 0]), scr[0]], "#b9bec5", 1.2, [5, 4]);
    } else {
      line(ctx, [P([0, 0, 0]), scr[0]], "#9aa1aa", 3.5, []);
    }
    line(ctx, scr, style, width, dashes);
    scr.forEach(function (p, i) {
      dot(ctx, p, i === PAY ? 6 : 3.5, i === PAY ? style : "#fff", style);
      if (labels) { text(ctx, D.points[i], p[0] + 9, p[1] - 9, "#3b424c"); }
    });
    return scr;
  }

  function drawScene(v, P, is3d) {
    var ctx = v.ctx;
    // Payload paths: the whole run faint, up to now strong.
    runs.forEach(function (r, i) {
      var all = r.points.map(function (f) { return P(f[PAY]); });
      ctx.globalAlpha = 0.3;
      line(ctx, all, pathColour(i), 1, []);
      ctx.globalAlpha = 1;
    });
    runs.forEach(function (r, i) {
      var k = locate(r.t, state.t)[0];
      var upto = [];
      for (var j = 0; j <= k; j++) { upto.push(P(r.points[j][PAY])); }
      line(ctx, upto, pathColour(i), 2.2, []);
    });
    // The setpoint: its payload's path (if it moves), the crane at the setpoint, the target.
    var sNow = pointsAt(sp.t, sp.points, state.t);
    line(ctx, sp.points.map(function (f) { return P(f[PAY]); }), GREY, 1, [2, 3]);
    drawCrane(ctx, P, sNow, "#9aa1aa", 1.2, [5, 4], false, true);
    target(ctx, P(sNow[PAY]), "#c0392b");
    if (is3d) {
      runs.forEach(function (r, i) {
        var p = pointsAt(r.t, r.points, state.t)[PAY];
        var g = P([p[0], p[1], floorZ]);
        line(ctx, [P(p), g], "#c3c8ce", 1, [2, 3]);
        ctx.save();
        ctx.fillStyle = "rgba(60,60,60,0.25)";
        ctx.beginPath(); ctx.ellipse(g[0], g[1], 6, 3, 0, 0, 2 * Math.PI); ctx.fill();
        ctx.restore();
      });
    }
    runs.forEach(function (r, i) {
      var now = pointsAt(r.t, r.points, state.t);
      var scr = drawCrane(ctx, P, now, colour(i), single ? 3 : 2.5, dash(i), is3d && single, false);
      if (r.divergence && ended(r, state.t)) {
        cross(ctx, scr[PAY], 9, "#c0392b");
        text(ctx, (single ? "" : r.label + " ") + r.divergence, scr[PAY][0] + 12, scr[PAY][1] + 14, "#c0392b");
      }
    });
  }

  // ---- time plots -----------------------------------------------------------------------
  var panels = [];
  D.coordinates.forEach(function (c) {
    panels.push({ title: c.name + " [" + c.unit + "]", doc: c.doc, state: c.state, kind: "x" });
  });
  D.inputs.forEach(function (u, j) {
    panels.push({ title: u.name + " [" + u.unit + "]", doc: u.doc, input: j, kind: "u" });
  });
  // The y-range of a panel: the runs that did not diverge, leaving out a run whose excursion
  // is more than five times the median one (an unlimited input would flatten the others); the
  // setpoint. What lies outside is clipped.
  panels.forEach(function (p) {
    var value = function (r, k) { return p.kind === "x" ? r.x[k][p.state] : r.u[k][p.input]; };
    var ext = ranged.map(function (r) {
      var a = Infinity, b = -Infinity;
      for (var k = 0; k < r.t.length; k++) { var v = value(r, k); if (isFinite(v)) { a = Math.min(a, v); b = Math.max(b, v); } }
      return [a, b];
    });
    var spans = ext.map(function (e) { return e[1] - e[0]; }).sort(function (a, b) { return a - b; });
    var median = spans[(spans.length - 1) >> 1];
    var y0 = Infinity, y1 = -Infinity;
    ext.forEach(function (e) {
      if (e[1] - e[0] <= 5 * median + 1e-12) { y0 = Math.min(y0, e[0]); y1 = Math.max(y1, e[1]); }
    });
    if (p.kind === "x") { sp.x_d.forEach(function (x) { y0 = Math.min(y0, x[p.state]); y1 = Math.max(y1, x[p.state]); }); }
    if (!(y1 > y0)) { var c = isFinite(y0) ? y0 : 0; y0 = c - 1e-3 - 0.1 * Math.abs(c); y1 = c + 1e-3 + 0.1 * Math.abs(c); }
    var pad = 0.08 * (y1 - y0);
    p.y = [y0 - pad, y1 + pad];
  });
  // The plots show the motion (up to t_fit) until the replay passes it, then the whole run.
  var TF = D.t_fit > T0 && D.t_fit < T1 ? D.t_fit : T1;
  var plotEnd = TF;
  var plotCache = null;
  function plotLayout(v) {
    // Each panel: a title line, then its frame.
    var m = { l: 64, r: 14, t: 4, b: 30 };
    var gap = 6, head = 17;
    var h = (v.h - m.t - m.b - gap * (panels.length - 1)) / panels.length - head;
    return { m: m, gap: gap, head: head, h: h, W: v.w - m.l - m.r };
  }
  function tx(L, t) { return L.m.l + (t - T0) / (plotEnd - T0) * L.W; }
  function drawPlots(v) {
    var ctx = v.ctx, L = plotLayout(v);
    var st = niceStep(plotEnd - T0, 8);
    panels.forEach(function (p, n) {
      var top = L.m.t + n * (L.h + L.head + L.gap) + L.head;
      var ty = function (y) { return top + L.h - (y - p.y[0]) / (p.y[1] - p.y[0]) * L.h; };
      p.top = top; p.ty = ty;
      ctx.save();
      ctx.strokeStyle = "#d4d8dd";
      ctx.strokeRect(L.m.l, top, L.W, L.h);
      ctx.strokeStyle = "#eef0f2";
      for (var t = Math.ceil(T0 / st) * st; t <= plotEnd + 1e-9; t += st) {
        var x = tx(L, t);
        ctx.beginPath(); ctx.moveTo(x, top); ctx.lineTo(x, top + L.h); ctx.stroke();
        if (n === panels.length - 1) { text(ctx, fmt(t, st), x, top + L.h + 10, "#5b6470", "center", "11px system-ui, sans-serif"); }
      }
      var sy = niceStep(p.y[1] - p.y[0], 3);
      for (var y = Math.ceil(p.y[0] / sy) * sy; y <= p.y[1]; y += sy) {
        var py = ty(y);
        ctx.beginPath(); ctx.moveTo(L.m.l, py); ctx.lineTo(L.m.l + L.W, py); ctx.stroke();
        text(ctx, fmt(y, sy), L.m.l - 4, py, "#5b6470", "right", "11px system-ui, sans-serif");
      }
      ctx.beginPath(); ctx.rect(L.m.l, top, L.W, L.h); ctx.clip();
      if (p.kind === "x") {
        var sps = [];
        for (var k = 0; k < sp.t.length && sp.t[k] <= plotEnd + 1e-9; k++) { sps.push([tx(L, sp.t[k]), ty(sp.x_d[k][p.state])]); }
        line(ctx, sps, GREY, 1.2, [5, 4]);
      }
      runs.forEach(function (r, i) {
        var pts = [];
        for (var k = 0; k < r.t.length && r.t[k] <= plotEnd + 1e-9; k++) {
          pts.push([tx(L, r.t[k]), ty(p.kind === "x" ? r.x[k][p.state] : r.u[k][p.input])]);
        }
        line(ctx, pts, single ? PALETTE[0] : PALETTE[i % PALETTE.length], 1.5, dash(i));
      });
      ctx.restore();
      text(ctx, p.title, L.m.l, top - 8, "#1b1f24", "left", "600 12px system-ui, sans-serif");
      ctx.font = "12px system-ui, sans-serif";
      var tw = ctx.measureText(p.title).width;
      text(ctx, p.doc || "", L.m.l + tw + 26, top - 8, "#5b6470", "left");
    });
    var span = plotEnd < T1 ? "t [s] (the motion; the whole run once the replay passes " + plotEnd.toFixed(1) + " s)" : "t [s]";
    text(ctx, span, L.m.l + L.W / 2, v.h - 8, "#1b1f24", "center");
  }
  function drawCursor(v) {
    var ctx = v.ctx, L = plotLayout(v);
    var x = tx(L, Math.min(state.t, plotEnd));
    panels.forEach(function (p) {
      line(ctx, [[x, p.top], [x, p.top + L.h]], "#c0392b", 1.2, []);
      var vals = [];
      runs.forEach(function (r, i) {
        if (ended(r, state.t)) { return; }
        var val = p.kind === "x" ? rowAt(r.t, r.x, state.t)[p.state] : rowAt(r.t, r.u, state.t)[p.input];
        var y = Math.max(p.top, Math.min(p.top + L.h, p.ty(val)));
        dot(ctx, [x, y], 3, single ? PALETTE[0] : PALETTE[i % PALETTE.length]);
        vals.push(val);
      });
      if (single && vals.length) {
        text(ctx, "= " + vals[0].toPrecision(4), L.m.l + L.W, p.top - 8, "#1b1f24", "right");
      }
    });
  }

  // ---- state, drawing, controls ---------------------------------------------------------
  var state = { t: T0, playing: false, speed: 1, last: null };
  var v3, vt, vs, vp;
  function layout() {
    v3 = setup("v3d"); vt = setup("vtop"); vs = setup("vside"); vp = setup("vplots");
    plotCache = null;
  }
  function render() {
    // 3-D view.
    v3.ctx.clearRect(0, 0, v3.w, v3.h);
    var P3 = project3(v3);
    drawGround(v3, P3);
    drawScene(v3, P3, true);
    text(v3.ctx, "t = " + state.t.toFixed(2) + " s", v3.w - 10, 14, "#1b1f24", "right", "600 13px system-ui, sans-serif");
    // Plane views.
    [[vt, 0, 1], [vs, 0, 2]].forEach(function (e) {
      var v = e[0];
      v.ctx.clearRect(0, 0, v.w, v.h);
      var P = plane(v, e[1], e[2]);
      drawFrame(v, P, e[1], e[2]);
      drawScene(v, P, false);
      v.ctx.restore();
    });
    // Time plots, drawn once per window and copied.
    var end = state.t <= TF + 1e-9 ? TF : T1;
    if (end !== plotEnd) { plotEnd = end; plotCache = null; }
    if (!plotCache) {
      vp.ctx.clearRect(0, 0, vp.w, vp.h);
      drawPlots(vp);
      plotCache = vp.ctx.getImageData(0, 0, vp.canvas.width, vp.canvas.height);
    } else {
      vp.ctx.putImageData(plotCache, 0, 0);
    }
    drawCursor(vp);
    document.getElementById("clock").textContent = "t = " + state.t.toFixed(2) + " s / " + T1.toFixed(2) + " s";
    document.getElementById("scrub").value = String(Math.round((state.t - T0) / (T1 - T0) * 10000));
    document.getElementById("play").textContent = state.playing ? "Pause" : "Play";
  }
  function frame(now) {
    if (!state.playing) { state.last = null; return; }
    if (state.last !== null) {
      state.t = Math.min(T1, state.t + (now - state.last) / 1000 * state.speed);
    }
    state.last = now;
    if (state.t >= T1) { state.playing = false; }
    render();
    if (state.playing) { window.requestAnimationFrame(frame); }
  }
  function play(on) {
    if (on && state.t >= T1) { state.t = T0; }
    state.playing = on;
    state.last = null;
    render();
    if (on) { window.requestAnimationFrame(frame); }
  }
  function seek(t) {
    state.t = Math.max(T0, Math.min(T1, t));
    render();
  }

  // Legend.
  function swatch(col, dashes, width) {
    var c = document.createElement("canvas");
    var dpr = window.devicePixelRatio || 1;
    c.width = Math.round(34 * dpr); c.height = Math.round(10 * dpr);
    c.style.width = "34px"; c.style.height = "10px";
    var ctx = c.getContext("2d");
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    line(ctx, [[1, 5], [33, 5]], col, width, dashes);
    return c;
  }
  function legendItem(col, dashes, width, label) {
    var d = document.createElement("span");
    d.className = "item";
    d.appendChild(swatch(col, dashes, width));
    d.appendChild(document.createTextNode(label));
    document.getElementById("legend").appendChild(d);
  }
  runs.forEach(function (r, i) {
    var note = r.divergence ? r.divergence : r.settle !== null ? "settled in " + r.settle.toFixed(2) + " s" : "never settled";
    if (single) {
      legendItem(CRANE, [], 3, "crane (" + note + ")");
      legendItem(PALETTE[0], [], 2, "payload path, true state");
    } else {
      legendItem(PALETTE[i % PALETTE.length], dash(i), 2.5, r.label + ": " + note);
    }
  });
  legendItem(GREY, [5, 4], 1.5, "setpoint (target: red circle)");

  // Controls.
  document.getElementById("play").addEventListener("click", function () { play(!state.playing); });
  document.getElementById("speed").addEventListener("change", function (e) { state.speed = parseFloat(e.target.value) || 1; });
  document.getElementById("scrub").addEventListener("input", function (e) {
    state.playing = false;
    seek(T0 + parseFloat(e.target.value) / 10000 * (T1 - T0));
  });
  document.addEventListener("keydown", function (e) {
    // Controls keep their own keys (a focused button already plays on the space bar).
    var tag = e.target && e.target.tagName;
    if (tag === "SELECT" || tag === "BUTTON" || tag === "INPUT") { return; }
    if (e.key === " ") { e.preventDefault(); play(!state.playing); }
    if (e.key === "ArrowRight") { seek(state.t + 0.1); }
    if (e.key === "ArrowLeft") { seek(state.t - 0.1); }
  });
  var drag = null;
  var c3 = document.getElementById("v3d");
  c3.addEventListener("pointerdown", function (e) { drag = [e.clientX, e.clientY]; c3.setPointerCapture(e.pointerId); });
  c3.addEventListener("pointermove", function (e) {
    if (!drag) { return; }
    view.az -= (e.clientX - drag[0]) * 0.01;
    view.el = Math.max(-1.5, Math.min(1.5, view.el + (e.clientY - drag[1]) * 0.01));
    drag = [e.clientX, e.clientY];
    if (!state.playing) { render(); }
  });
  c3.addEventListener("pointerup", function () { drag = null; });
  document.getElementById("vplots").addEventListener("click", function (e) {
    var L = plotLayout(vp), r = vp.canvas.getBoundingClientRect();
    seek(T0 + (e.clientX - r.left - L.m.l) / L.W * (plotEnd - T0));
  });
  window.addEventListener("resize", function () { layout(); render(); });

  // `#t=2.5` sets the replay time (paused); `az`, `el` (degrees) and `speed` may follow:
  // `#t=2.5&az=-30&el=40`.
  function fromHash() {
    var h = {};
    window.location.hash.replace(/^#/, "").split("&").forEach(function (kv) {
      var p = kv.split("=");
      if (p.length === 2 && isFinite(parseFloat(p[1]))) { h[p[0]] = parseFloat(p[1]); }
    });
    if ("az" in h) { view.az = h.az * Math.PI / 180; }
    if ("el" in h) { view.el = Math.max(-89, Math.min(89, h.el)) * Math.PI / 180; }
    if ("speed" in h) {
      state.speed = Math.max(0.25, Math.min(4, h.speed));
      document.getElementById("speed").value = String(state.speed);
    }
    return h;
  }
  window.addEventListener("hashchange", function () {
    var h = fromHash();
    state.playing = false;
    seek("t" in h ? h.t : state.t);
  });
  layout();
  var h = fromHash();
  if ("t" in h) {
    seek(h.t);
  } else {
    render();
    play(true);
  }
})();
