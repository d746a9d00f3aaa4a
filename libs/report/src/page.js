// dteach report page (docs/report.md): reads the JSON data block, draws one set of
// time-aligned uPlot panels per log and the summary tables. Embedded by dteach; no network.
(function () {
  'use strict';
  const D = JSON.parse(document.getElementById('dteach-data').textContent);
  const app = document.getElementById('app');
  // The hash: '#draw-all' draws every log at once, '#figure' too (docs/figures), and
  // 'zoom=ID,T0,T1' (joined by '&') zooms log ID onto [T0, T1] s once the page has drawn (tests).
  const hash = location.hash.slice(1).split('&');
  const drawAll = hash.indexOf('draw-all') >= 0 || hash.indexOf('figure') >= 0;
  const zoomArg = (hash.filter(function (h) { return h.indexOf('zoom=') === 0; })[0] || '')
    .slice(5).split(',').map(Number);
  // Full resolution is shown when a log's view spans at most this [s]; wider views show the
  // min/max envelope, which holds every sample's extremes.
  const FULL_SPAN = 30;
  const COLORS = ['#1f77b4', '#ff7f0e', '#2ca02c', '#d62728', '#9467bd', '#8c564b', '#e377c2',
                  '#7f7f7f', '#bcbd22', '#17becf'];
  const OUTCOME = {tp: '#1a9641', fp: '#d7191c', recognized: '#2b6cb0', rejected: '#e08a00'};
  const STATE = {closed: '#bbbbbb', locked: '#9ecae1', force_free: '#a1d99b', compliant: '#fdd0a2',
                 tracking: '#c6dbef', back_to_start: '#dadaeb', via_point: '#fcbba1',
                 emergency_stop: '#fb6a4a', done: '#d9d9d9'};
  const LABEL = {double_tap: '#31a354', single_tap: '#fd8d3c', pseudo_double_tap: '#e6550d',
                 push: '#756bb1', collision: '#de2d26', teaching: '#74c476', release: '#9e9ac8',
                 noise: '#bdbdbd'};
  // Published on <body> as data-dteach-drawn once every panel of the logs drawn at open (the
  // first; all with '#draw-all') has drawn: ms is that moment, since navigation start.
  const drawn = {logs: [], pending: 0, errors: window.dteachErrors};
  const charts = {};  // log id -> its uPlot instances
  const pr = (window.devicePixelRatio || 1);

  function el(tag, attrs, text) {
    const e = document.createElement(tag);
    for (const k in (attrs || {})) e.setAttribute(k, attrs[k]);
    if (text !== undefined) e.textContent = text;
    return e;
  }
  function fmt(v, d) {
    if (v === null || v === undefined) return 'n/a';
    if (typeof v !== 'number') return String(v);
    if (!isFinite(v)) return v > 0 ? 'inf' : 'n/a';
    return Number.isInteger(v) ? String(v) : v.toFixed(d === undefined ? 3 : d);
  }
  function publish() {
    if (drawn.ms === undefined) return;
    document.body.setAttribute('data-dteach-drawn', JSON.stringify(drawn));
  }

  // ------------------------------------------------------------------ data of one log
  function signals(L) {
    const n = L.sig.dt.length, tick = Math.pow(10, -L.sig.t_decimals);
    const t = new Float64Array(n);
    let acc = 0;
    for (let i = 0; i < n; i++) { acc += L.sig.dt[i]; t[i] = L.sig.t0 + acc * tick; }
    // Values are delta-coded integers of 10^-d (null: no value at that row).
    const y = L.sig.y.map(function (col, k) {
      const scale = Math.pow(10, -L.sig.y_decimals[k]), out = new Array(col.length);
      let q = 0;
      for (let i = 0; i < col.length; i++) {
        if (col[i] === null) { out[i] = null; continue; }
        q += col[i]; out[i] = q * scale;
      }
      return out;
    });
    return {t: t, y: y};
  }
  // A full-resolution window (docs/report.md, "Encoding"): base64 of zlib-deflated columns (the
  // time ticks, then each series) of zigzag + 1 LEB128 varints of differences (0: no value).
  // Inflated by the browser's DecompressionStream, only when a view needs it.
  function unpackWindow(L, W) {
    if (W.data) return W.data;
    const bin = atob(W.z), bytes = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
    const stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream('deflate'));
    W.data = new Response(stream).arrayBuffer().then(function (buf) {
      const b = new Uint8Array(buf), n = W.n;
      let pos = 0;
      function column(scale, nulls) {
        const out = nulls ? new Array(n) : new Float64Array(n);
        let q = 0;
        for (let i = 0; i < n; i++) {
          let v = 0, mul = 1, byte;
          do { byte = b[pos++]; v += (byte & 0x7f) * mul; mul *= 128; } while (byte & 0x80);
          if (v === 0) { out[i] = null; continue; }
          const z = v - 1;
          q += z % 2 ? -(z + 1) / 2 : z / 2;
          out[i] = q * scale;
        }
        return out;
      }
      const t = column(Math.pow(10, -L.sig.t_decimals), false);
      for (let i = 0; i < n; i++) t[i] += L.sig.t0;
      const y = L.sig.y_decimals.map(function (d) { return column(Math.pow(10, -d), true); });
      if (pos !== b.length) throw new Error('log ' + L.id + ': a window holds ' + b.length + ' bytes, read ' + pos);
      return {t: t, y: y, t0: t[0], t1: t[n - 1]};
    });
    return W.data;
  }
  // The envelope with the rows of the windows `ws` (unpacked, sorted) in place of its own.
  function withWindows(S, ws) {
    if (!ws.length) return S;
    const t = [], y = S.y.map(function () { return []; });
    let w = 0;
    function pushWindow(W) {
      for (let i = 0; i < W.t.length; i++) {
        t.push(W.t[i]);
        for (let k = 0; k < y.length; k++) y[k].push(W.y[k][i]);
      }
    }
    for (let i = 0; i < S.t.length; i++) {
      const x = S.t[i];
      while (w < ws.length && ws[w].t1 < x) pushWindow(ws[w++]);
      if (w < ws.length && ws[w].t0 <= x) continue;
      t.push(x);
      for (let k = 0; k < y.length; k++) y[k].push(S.y[k][i]);
    }
    while (w < ws.length) pushWindow(ws[w++]);
    return {t: t, y: y};
  }
  function stateRuns(L) {
    const runs = [];
    for (let i = 0; i < L.states.length; i++) {
      const end = i + 1 < L.states.length ? L.states[i + 1][0] : L.t_last;
      runs.push({t0: L.states[i][0], t1: end, name: L.states[i][1]});
    }
    return runs;
  }

  // ------------------------------------------------------------------ drawing helpers
  function xpx(u, t) { return u.valToPos(t, 'x', true); }
  function shadeStates(L) {
    const runs = stateRuns(L);
    return function (u) {
      const c = u.ctx, b = u.bbox;
      c.save();
      for (const r of runs) {
        const x0 = Math.max(b.left, xpx(u, r.t0)), x1 = Math.min(b.left + b.width, xpx(u, r.t1));
        if (x1 <= x0) continue;
        c.fillStyle = STATE[r.name] || '#eeeeee';
        c.globalAlpha = r.name === 'force_free' ? 0.28 : 0.12;
        c.fillRect(x0, b.top, x1 - x0, b.height);
      }
      c.restore();
    };
  }
  function hline(u, scale, v, color, dash) {
    const c = u.ctx, b = u.bbox, y = u.valToPos(v, scale, true);
    if (y < b.top || y > b.top + b.height) return;
    c.save();
    c.strokeStyle = color; c.lineWidth = 1.5 * pr; c.setLineDash(dash || [6 * pr, 4 * pr]);
    c.beginPath(); c.moveTo(b.left, y); c.lineTo(b.left + b.width, y); c.stroke();
    c.restore();
  }
  function text(u, s, x, y, color, align) {
    const c = u.ctx;
    c.save();
    c.font = (11 * pr) + 'px sans-serif';
    c.textAlign = align || 'center';
    c.lineWidth = 3 * pr; c.strokeStyle = 'rgba(255,255,255,0.85)'; c.strokeText(s, x, y);
    c.fillStyle = color; c.fillText(s, x, y);
    c.restore();
  }
  function inX(u, x) { return x >= u.bbox.left - 1 && x <= u.bbox.left + u.bbox.width + 1; }

  function candidateMarks(L, stat) {
    const ev = L.events, p = L.params;
    return function (u) {
      const c = u.ctx, b = u.bbox;
      let count = 0;
      ev.forEach(function (e, i) {
        const x = xpx(u, e.t_p1);
        if (!inX(u, x)) return;
        count++;
        const col = OUTCOME[e.outcome], s = e.sign1;
        // The (t1, t2) window after p1 in which a second peak >= c2 must come, and c2: of the set
        // that decided the candidate (per-state sets: the force-free one for those begun there).
        const q = e.set === 'force_free' && L.params_force_free ? L.params_force_free : p;
        const wx0 = Math.max(b.left, xpx(u, e.t_p1 + q.t1)),
              wx1 = Math.min(b.left + b.width, xpx(u, e.t_p1 + q.t2));
        const y0 = u.valToPos(0, 'y', true), yc2 = u.valToPos(s * e.c2, 'y', true);
        c.save();
        if (wx1 > wx0) {
          c.fillStyle = col; c.globalAlpha = 0.12;
          c.fillRect(wx0, Math.min(y0, yc2), wx1 - wx0, Math.abs(yc2 - y0));
          c.globalAlpha = 1; c.strokeStyle = col; c.lineWidth = 1.5 * pr; c.setLineDash([3 * pr, 3 * pr]);
          c.beginPath(); c.moveTo(wx0, yc2); c.lineTo(wx1, yc2); c.stroke();
        }
        c.setLineDash([]);
        const y = u.valToPos(s * e.p1, 'y', true);
        c.beginPath(); c.arc(x, y, 5 * pr, 0, 2 * Math.PI);
        c.lineWidth = 2 * pr; c.strokeStyle = col;
        if (e.outcome === 'rejected') { c.fillStyle = '#ffffff'; c.fill(); c.stroke(); }
        else { c.fillStyle = col; c.fill(); }
        if (e.p2 !== null) {
          const x2 = xpx(u, e.t_p2), y2 = u.valToPos(e.sign2 * e.p2, 'y', true);
          c.beginPath(); c.moveTo(x2, y2 - 6 * pr); c.lineTo(x2 + 5 * pr, y2); c.lineTo(x2, y2 + 6 * pr);
          c.lineTo(x2 - 5 * pr, y2); c.closePath(); c.fillStyle = col; c.fill();
        }
        c.restore();
        const tag = e.outcome === 'rejected' ? e.reason : e.outcome === 'recognized' ? 'J' + e.joint
          : e.outcome.toUpperCase() + ' J' + e.joint;
        const ty = s > 0 ? y - 10 * pr - (i % 2) * 13 * pr : y + 18 * pr + (i % 2) * 13 * pr;
        text(u, tag, x, Math.max(b.top + 11 * pr, Math.min(b.top + b.height - 3 * pr, ty)), col);
      });
      for (const f of L.fn) {
        const x0 = xpx(u, f[0]), x1 = xpx(u, f[1]);
        if (!inX(u, x0)) continue;
        c.save(); c.fillStyle = OUTCOME.fp; c.globalAlpha = 0.15;
        c.fillRect(x0, b.top, Math.max(2 * pr, x1 - x0), b.height); c.restore();
        text(u, 'FN: ' + f[3], x0, b.top + 24 * pr, OUTCOME.fp, 'left');
      }
      if (stat.markers === undefined) stat.markers = count;
    };
  }

  function lanes(L) {
    const runs = stateRuns(L), fnAt = {};
    for (const f of L.fn) fnAt[f[0]] = f[3];
    return function (u) {
      const c = u.ctx, b = u.bbox, h = b.height / 2;
      function lane(row, t0, t1, color, label, outline) {
        const x0 = Math.max(b.left, xpx(u, t0)), x1 = Math.min(b.left + b.width, xpx(u, t1));
        if (x1 < x0) return;
        const y = b.top + row * h;
        c.save(); c.fillStyle = color; c.fillRect(x0, y + 2 * pr, Math.max(pr, x1 - x0), h - 4 * pr);
        if (outline) { c.strokeStyle = OUTCOME.fp; c.lineWidth = 2 * pr; c.strokeRect(x0, y + 2 * pr, Math.max(pr, x1 - x0), h - 4 * pr); }
        c.restore();
        if (x1 - x0 > 40 * pr) text(u, label, (x0 + x1) / 2, y + h / 2 + 4 * pr, '#222222');
      }
      for (const r of runs) lane(0, r.t0, r.t1, STATE[r.name] || '#eeeeee', r.name);
      for (const l of L.labels) {
        const miss = l[0] === 'double_tap' && fnAt[l[1]] !== undefined;
        lane(1, l[1], l[2], LABEL[l[0]] || '#cccccc', l[0] + (l[3] ? ' J' + l[3] : ''), miss);
      }
      text(u, 'state', b.left + 4 * pr, b.top + h / 2 + 4 * pr, '#555555', 'left');
      text(u, 'labels', b.left + 4 * pr, b.top + 1.5 * h + 4 * pr, '#555555', 'left');
    };
  }

  // ------------------------------------------------------------------ one log's panels
  function drawLog(L, box) {
    if (charts[L.id]) return;
    const stat = {id: L.id, charts: 0, series: 0};
    const S = signals(L), t = S.t, width = Math.max(600, box.clientWidth - 10);
    const key = 'log' + L.id, list = [];
    charts[L.id] = list;
    let syncing = false, panelsDrawn = 0;
    function syncScale(u, k) {
      if (k !== 'x' || syncing) return;
      syncing = true;
      const min = u.scales.x.min, max = u.scales.x.max;
      for (const o of list) if (o !== u && o.dteachMain) o.setScale('x', {min: min, max: max});
      syncing = false;
      showFull(min, max);
    }
    // Counts each panel's first draw; the log is drawn when all six have.
    function firstDraw(u) {
      if (u.dteachDrawn) return;
      u.dteachDrawn = true;
      if (++panelsDrawn === 6) logDrawn(L, stat);
    }
    // The windows shown at full resolution: those in view when the view spans <= FULL_SPAN.
    let shown = [], want = [];
    const signalPanels = [];  // [uPlot, series indices into S.y]
    function showFull(min, max) {
      const next = max - min <= FULL_SPAN ? L.sig.windows.filter(function (W) {
        return W.t1 >= min && W.t0 <= max;
      }) : [];
      want = next;
      Promise.all(next.map(function (W) { return unpackWindow(L, W); })).then(function (ws) {
        if (want !== next) return;  // the view moved on meanwhile
        if (next.length === shown.length && next.every(function (W, i) { return W === shown[i]; })) {
          zoomed(L, next, null);
          return;
        }
        shown = next;
        const M = withWindows(S, ws);
        for (const sp of signalPanels) {
          sp[0].setData([M.t].concat(sp[1].map(function (k) { return M.y[k]; })), false);
        }
        zoomed(L, next, M.t);
      }).catch(function (e) { window.onerror('log ' + L.id + ': ' + e, '', 0, 0); });
    }
    // Every panel has the same axis widths on both sides, so that their time axes line up.
    function make(title, height, series, data, draw, extra, left, right) {
      const blank = function (u, sp) { return sp.map(function () { return ''; }); };
      // Every y axis has a label (empty or not): uPlot reserves label space only for those.
      const axes = [{size: 36}, left === null ? {scale: 'y', size: 64, label: '', ticks: {show: false}, values: blank}
                                              : {scale: 'y', size: 64, label: left || ''},
        right ? {scale: right[0], side: 1, size: 64, label: right[1], grid: {show: false}}
              : {scale: 'y', side: 1, size: 64, label: '', grid: {show: false}, ticks: {show: false},
                 values: blank}];
      const opts = Object.assign({
        title: title, width: width, height: height,
        scales: {x: {time: false}},
        cursor: {sync: {key: key}, drag: {x: true, y: false}},
        series: [{label: 't [s]', value: function (u, v) { return v === null ? '' : v.toFixed(3); }}].concat(series),
        axes: axes,
        hooks: {drawClear: [shadeStates(L)], draw: draw.concat([firstDraw]), setScale: [syncScale]},
      }, extra || {});
      if (extra && extra.hooks) opts.hooks.draw = extra.hooks.draw.concat([firstDraw]);
      const div = el('div', {class: 'panel'});
      box.appendChild(div);
      const u = new uPlot(opts, data, div);
      u.dteachMain = true;
      list.push(u);
      stat.charts++;
      stat.series += series.length;
      return u;
    }
    const p = L.params;
    const dqPanel = make('‖dq‖ (Fig. 6) and its integral over s = ' + p.s + ' s', 170, [
      {label: '‖dq‖ [rad/s]', stroke: COLORS[0], scale: 'y'},
      {label: '∫‖dq‖ [deg]', stroke: COLORS[1], scale: 'i'},
    ], [t, S.y[0], S.y[1]], [function (u) { hline(u, 'i', p.e_v, COLORS[1]); }], null,
    'rad/s', ['i', 'deg (dashed: e_v = ' + p.e_v + ')']);
    const fPanel = make('‖tau_ext‖ (Fig. 7) and its integral over s', 170, [
      {label: '‖tau_ext‖ [Nm]', stroke: COLORS[0], scale: 'y'},
      {label: '∫‖tau_ext‖ [Nm s]', stroke: COLORS[1], scale: 'i'},
    ], [t, S.y[2], S.y[3]], [function (u) { hline(u, 'i', p.e_f, COLORS[1]); }], null,
    'Nm', ['i', 'Nm s (dashed: e_f = ' + p.e_f + ')']);
    const tauSeries = [], tauData = [t];
    for (let j = 0; j < L.dof; j++) {
      tauSeries.push({label: 'tau_ext' + (j + 1) + ' [Nm]', stroke: COLORS[j % COLORS.length], scale: 'y', width: 1.2});
      tauData.push(S.y[4 + j]);
    }
    const tau = make('tau_ext per joint (Fig. 8) with ±c1; candidates: p1 (circle), p2 (diamond), c2 over (t1, t2)', 300,
      tauSeries, tauData, [function (u) {
        for (let j = 0; j < L.dof; j++) {
          if (!u.series[j + 1].show) continue;
          hline(u, 'y', p.c1[j], COLORS[j % COLORS.length], [2 * pr, 4 * pr]);
          hline(u, 'y', -p.c1[j], COLORS[j % COLORS.length], [2 * pr, 4 * pr]);
        }
      }, candidateMarks(L, stat)], null, 'Nm (dotted: ±c1)');
    signalPanels.push([dqPanel, [0, 1]], [fPanel, [2, 3]],
                      [tau, tauSeries.map(function (x, j) { return 4 + j; })]);
    // Fig. 9: 0, or the receptor joint k for 0.3 s from each recognition.
    const at = [L.t_first], av = [0];
    for (const e of L.events) {
      if (e.outcome === 'rejected') continue;
      at.push(e.t_decided, e.t_decided + 0.3); av.push(e.joint, 0);
    }
    at.push(L.t_last); av.push(0);
    make('activation: receptor joint k of each recognized double tap (Fig. 9)', 150,
      [{label: 'k', stroke: OUTCOME.recognized, scale: 'y', paths: uPlot.paths.stepped({align: 1}), fill: 'rgba(43,108,176,0.15)'}],
      [at, av], [], {scales: {x: {time: false}, y: {range: [0, L.dof + 0.5]}}, legend: {show: false}}, 'k');
    make('behaviour state and labels', 120, [{label: 'lanes', show: false, scale: 'y'}],
      [[L.t_first, L.t_last], [0, 1]], [lanes(L)],
      {scales: {x: {time: false}, y: {range: [0, 1]}}, legend: {show: false},
       hooks: {draw: [lanes(L)], setScale: [syncScale]}}, null);
    // The range selector: drag on it to zoom every panel; double-click a panel to zoom out.
    const ov = new uPlot({
      width: width, height: 80, title: 'range selector (drag here; double-click a panel to reset)',
      scales: {x: {time: false}}, legend: {show: false},
      cursor: {drag: {x: true, y: false, setScale: false}},
      series: [{}, {stroke: '#555555', scale: 'y'}],
      axes: [{size: 36}, {scale: 'y', size: 64, label: '', values: function (u, sp) { return sp.map(function () { return ''; }); }},
             {scale: 'y', side: 1, size: 64, label: '', values: function (u, sp) { return sp.map(function () { return ''; }); }}],
      hooks: {draw: [firstDraw], setSelect: [function (u) {
        if (u.select.width < 2) return;
        const min = u.posToVal(u.select.left, 'x'), max = u.posToVal(u.select.left + u.select.width, 'x');
        list[0].setScale('x', {min: min, max: max});
      }]},
    }, [t, S.y[2]], box.appendChild(el('div', {class: 'panel overview'})));
    list.push(ov);
    stat.charts++;
    stat.series += 1;
    // Tooltips of the candidates on the tau panel.
    const tip = box.appendChild(el('div', {class: 'tip'}));
    tau.over.addEventListener('mousemove', function (ev) {
      let best = null, bd = 10;
      for (const e of L.events) {
        const dx = Math.abs(tau.valToPos(e.t_p1, 'x') - ev.offsetX);
        const dy = Math.abs(tau.valToPos(e.sign1 * e.p1, 'y') - ev.offsetY);
        if (dx < bd && dy < 30) { bd = dx; best = e; }
      }
      if (!best) { tip.style.display = 'none'; return; }
      tip.textContent = (best.outcome === 'rejected' ? 'rejected (' + best.reason + ')'
        : best.outcome === 'tp' ? 'recognized, TP' : best.outcome === 'fp' ? 'recognized, FP'
        : 'recognized') + ': ' + best.text;
      tip.style.display = 'block';
      tip.style.left = (tau.root.offsetLeft + ev.offsetX + 60) + 'px';
      tip.style.top = (tau.root.offsetTop + ev.offsetY + 40) + 'px';
    });
    tau.over.addEventListener('mouseleave', function () { tip.style.display = 'none'; });
  }
  // Every panel of log L has drawn once (uPlot draws on a microtask after its constructor).
  function logDrawn(L, stat) {
    drawn.logs.push(stat);
    drawn.pending--;
    if (drawn.ms === undefined && drawn.logs.length >= openLogs) {
      drawn.ms = Math.round(performance.now());
      if (zoomArg.length === 3 && charts[zoomArg[0]]) {
        for (const u of charts[zoomArg[0]]) if (u.dteachMain) { u.setScale('x', {min: zoomArg[1], max: zoomArg[2]}); break; }
      }
    }
    publish();
  }
  // A view of log L is drawn with the windows `ws` at full resolution (t: its rows, or null when
  // unchanged): for tests, what the 'zoom=' view holds.
  function zoomed(L, ws, t) {
    if (zoomArg.length !== 3 || zoomArg[0] !== L.id) return;
    const z = drawn.zoom = drawn.zoom || {log: L.id, t0: zoomArg[1], t1: zoomArg[2]};
    z.windows = ws.length;
    if (t) {
      let rows = 0;
      for (let i = 0; i < t.length; i++) if (t[i] >= z.t0 && t[i] <= z.t1) rows++;
      z.rows = rows;
    }
    z.ms = Math.round(performance.now());
    publish();
  }

  function jump(id, t) {
    const L = D.logs[id], box = document.getElementById('panels-' + id);
    box.closest('details').open = true;
    drawLog(L, box);
    for (const u of charts[id]) if (u.dteachMain) { u.setScale('x', {min: t - 2, max: t + 2}); break; }
    box.scrollIntoView();
  }
  function link(id, t, label) {
    const a = el('a', {href: '#log-' + id}, label);
    a.addEventListener('click', function (ev) { ev.preventDefault(); jump(id, t); });
    return a;
  }

  // ------------------------------------------------------------------ summary tables
  function table(head, rows, sortable) {
    const tb = el('table', {class: sortable ? 'sortable' : ''});
    const tr = tb.appendChild(el('thead')).appendChild(el('tr'));
    const body = tb.appendChild(el('tbody'));
    head.forEach(function (h, col) {
      const th = tr.appendChild(el('th', {}, h));
      if (!sortable) return;
      th.addEventListener('click', function () {
        const rs = Array.from(body.rows), dir = th.dataset.dir === 'up' ? -1 : 1;
        th.dataset.dir = dir > 0 ? 'up' : 'down';
        rs.sort(function (a, b) {
          const x = a.cells[col].textContent, y = b.cells[col].textContent;
          const nx = parseFloat(x), ny = parseFloat(y);
          return dir * (isNaN(nx) || isNaN(ny) ? x.localeCompare(y) : nx - ny);
        });
        for (const r of rs) body.appendChild(r);
      });
    });
    for (const r of rows) {
      const row = body.appendChild(el('tr'));
      for (const v of r) {
        const td = row.appendChild(el('td'));
        if (v instanceof Node) td.appendChild(v); else td.textContent = fmt(v);
        if (typeof v === 'string' && isNaN(parseFloat(v))) td.className = 'txt';
      }
    }
    return tb;
  }
  function tallyRow(name, x) {
    return [name, x.tp, x.fp, x.fn, x.precision, x.recall, x.f1, x.fp_per_hour, x.duration_s];
  }
  const TALLY = ['', 'TP', 'FP', 'FN', 'P', 'R', 'F1', 'FP/h', 'duration [s]'];

  // '#figure' (docs/figures): the sessions' tables, then the panels, then the score tables.
  const figure = location.hash === '#figure';
  const sessionsBox = el('div'), logsBox = el('div'), summaryBox = el('div');
  function summary() {
    const sec = summaryBox.appendChild(el('section', {id: 'summary'}));
    sec.appendChild(el('h2', {}, 'Summary'));
    const S = D.score;
    sec.appendChild(el('p', {}, D.logs.length + ' log(s); total: TP ' + S.total.tp + ', FP ' + S.total.fp +
      ', FN ' + S.total.fn + ', precision ' + fmt(S.total.precision) + ', recall ' + fmt(S.total.recall) +
      ', F1 ' + fmt(S.total.f1) + ', ' + fmt(S.total.fp_per_hour, 2) + ' FP/h (detections matched to ' +
      'double_tap labels as dteach score does; click a column to sort)'));
    sec.appendChild(el('h3', {}, 'Per log'));
    const rows = S.logs.map(function (g, i) {
      return [link(i, D.logs[i].t_first, g.log), g.samples, g.candidates].concat(tallyRow('', g.total).slice(1));
    });
    sec.appendChild(table(['log', 'samples', 'candidates'].concat(TALLY.slice(1)), rows, true));
    const grid = sec.appendChild(el('div', {class: 'grid'}));
    const kinds = Object.entries(S.total.fp_by_kind), reasons = Object.entries(S.total.fn_by_reason);
    const g1 = grid.appendChild(el('div'));
    g1.appendChild(el('h3', {}, 'FP by kind'));
    g1.appendChild(table(['kind', 'FP'], kinds, true));
    const g2 = grid.appendChild(el('div'));
    g2.appendChild(el('h3', {}, 'FN by reason'));
    g2.appendChild(table(['reason', 'FN'], reasons, true));
    const g3 = grid.appendChild(el('div'));
    g3.appendChild(el('h3', {}, 'By behaviour state'));
    g3.appendChild(table(['state'].concat(TALLY.slice(1)),
      Object.entries(S.by_state || {}).map(function (kv) { return tallyRow(kv[0], kv[1]); }), true));
    sec.appendChild(el('h3', {}, 'Every FP and FN'));
    const errs = [];
    D.logs.forEach(function (L) {
      for (const e of L.events) if (e.outcome === 'fp') errs.push([link(L.id, e.t_decided, L.log), e.t_decided, 'FP', 'J' + e.joint, e.text]);
      for (const f of L.fn) errs.push([link(L.id, f[0], L.log), f[0], 'FN', f[2] ? 'J' + f[2] : '', f[3]]);
    });
    sec.appendChild(errs.length ? table(['log', 't [s]', 'error', 'joint', 'cause'], errs, true)
      : el('p', {}, 'none'));
    for (const src of D.sources) {
      if (!src.timeline) continue;
      const s = sessionsBox.appendChild(el('section', {class: 'session'}));
      s.appendChild(el('h2', {}, 'Session ' + src.path + ' (' + src.kind + ')'));
      const h = src.timeline.header, col = function (n) { return h.indexOf(n); };
      s.appendChild(el('h3', {}, 'Timeline (Table 3)'));
      const id = src.logs.length ? src.logs[0] : -1;
      s.appendChild(table(['t [s]', 'event', 'behaviour', 'from', 'to'], src.timeline.rows.map(function (r) {
        const tt = parseFloat(r[col('t')]);
        return [id >= 0 ? link(id, tt, r[col('t')]) : r[col('t')], r[col('event')], r[col('behavior')], r[col('from')], r[col('to')]];
      }), false));
      if (src.stats) {
        s.appendChild(el('h3', {}, 'Statistics'));
        const st = src.stats, scal = [];
        for (const k in st) if (typeof st[k] !== 'object' || st[k] === null) scal.push([k, st[k]]);
        if (scal.length) s.appendChild(table(['figure', 'value'], scal, false));
        for (const k in st) {
          const v = st[k];
          if (!Array.isArray(v) || !v.length || typeof v[0] !== 'object') continue;
          const keys = Object.keys(v[0]).filter(function (x) { return typeof v[0][x] !== 'object' || v[0][x] === null; });
          s.appendChild(el('h4', {}, k));
          s.appendChild(table(keys, v.map(function (o) { return keys.map(function (x) { return o[x]; }); }), true));
        }
      }
    }
  }

  // ------------------------------------------------------------------ page
  app.appendChild(el('h1', {}, 'dteach report'));
  app.appendChild(el('p', {class: 'meta'}, D.generator + '; plots by uPlot ' + D.uplot +
    ' (embedded, MIT licence). Candidates: filled = recognized (green TP, red FP, blue unscored), ' +
    'hollow orange = rejected, labelled by reason; hover one for its numbers.'));
  summary();
  for (const b of figure ? [sessionsBox, logsBox, summaryBox] : [summaryBox, sessionsBox, logsBox]) app.appendChild(b);
  const observer = 'IntersectionObserver' in window && !drawAll ? new IntersectionObserver(function (es) {
    for (const e of es) if (e.isIntersecting) {
      observer.unobserve(e.target);
      drawLog(D.logs[+e.target.dataset.id], e.target);
    }
  }, {rootMargin: '400px'}) : null;
  const openLogs = observer ? Math.min(1, D.logs.length) : D.logs.length;
  for (const L of D.logs) {
    const sec = logsBox.appendChild(el('section', {id: 'log-' + L.id, class: 'log'}));
    const det = sec.appendChild(el('details', {open: ''}));
    det.appendChild(el('summary', {}, L.log + ' (' + L.file + ')'));
    det.appendChild(el('p', {class: 'meta'}, L.source + '; ' + L.dof + ' joints, ' + L.samples + ' samples, t ' +
      fmt(L.t_first) + ' .. ' + fmt(L.t_last) + ' s, ' + L.events.length + ' candidates; recognizer c1 = [' +
      L.params.c1.join(', ') + '] Nm, a = ' + L.params.a + ', (t1, t2) = (' + L.params.t1 + ', ' + L.params.t2 +
      ') s'));
    const box = det.appendChild(el('div', {class: 'panels', id: 'panels-' + L.id, 'data-id': String(L.id)}));
    drawn.pending++;
    // The first log at once (the page shows something without scrolling), the others when they
    // come near the viewport: a dataset of many logs opens as fast as one.
    if (observer && L.id > 0) observer.observe(box); else drawLog(L, box);
  }
  if (!D.logs.length) { drawn.ms = Math.round(performance.now()); publish(); }
})();
