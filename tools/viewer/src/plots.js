// Time-series plots drawn on <canvas>: series, dashed limit lines, a time cursor, linear or log y axis.
// The series layer is drawn once into an off-screen canvas (on resize / visibility change); moving the
// cursor only blits it and draws one line, so scrubbing stays cheap for long trajectories.

const kMargin = { left: 62, right: 12, top: 22, bottom: 26 };

/** "Nice" tick values covering [lo, hi] with about `count` ticks. */
export function niceTicks(lo, hi, count) {
  if (!(hi > lo)) return [lo];
  const raw = (hi - lo) / Math.max(count, 1);
  const mag = Math.pow(10, Math.floor(Math.log10(raw)));
  const norm = raw / mag;
  const step = (norm < 1.5 ? 1 : norm < 3 ? 2 : norm < 7 ? 5 : 10) * mag;
  const out = [];
  for (let v = Math.ceil(lo / step) * step; v <= hi + step * 1e-9; v += step) out.push(Math.abs(v) < step * 1e-9 ? 0 : v);
  return out;
}

function formatTick(v, step) {
  if (v === 0) return '0';
  const a = Math.abs(v);
  if (a >= 1e4 || a < 1e-3) return v.toExponential(0);
  const decimals = Math.max(0, Math.min(6, -Math.floor(Math.log10(step) + 1e-9)));
  return v.toFixed(decimals);
}

function superscript(n) {
  const map = { '-': '\u207b', 0: '\u2070', 1: '\u00b9', 2: '\u00b2', 3: '\u00b3', 4: '\u2074', 5: '\u2075', 6: '\u2076', 7: '\u2077', 8: '\u2078', 9: '\u2079' };
  return String(n).split('').map((c) => map[c] ?? c).join('');
}

export class Plot {
  /**
   * @param {HTMLElement} container element the plot fills (its height is set by CSS)
   * @param {object} opts {title, unit, time: number[], log: boolean, onSeek(t)}
   */
  constructor(container, opts) {
    this.container = container;
    this.title = opts.title;
    this.unit = opts.unit || '';
    this.time = opts.time;
    this.log = !!opts.log;
    this.onSeek = opts.onSeek || (() => {});
    this.series = []; // {name, color, values: number[], visible, limits: number[] (horizontal lines), dash, limitDash}
    this.includeLimits = true;
    this.cursorT = this.time.length ? this.time[0] : 0;
    this.canvas = document.createElement('canvas');
    this.canvas.className = 'plot-canvas';
    container.appendChild(this.canvas);
    this.base = document.createElement('canvas');
    this.dirty = true;

    let dragging = false;
    const seek = (ev) => {
      const r = this.canvas.getBoundingClientRect();
      const x = ev.clientX - r.left;
      this.onSeek(this.xToTime(x));
    };
    this.canvas.addEventListener('pointerdown', (ev) => {
      dragging = true;
      this.canvas.setPointerCapture(ev.pointerId);
      seek(ev);
    });
    this.canvas.addEventListener('pointermove', (ev) => {
      if (dragging) seek(ev);
    });
    const stop = () => {
      dragging = false;
    };
    this.canvas.addEventListener('pointerup', stop);
    this.canvas.addEventListener('pointercancel', stop);

    this.resizeObserver = new ResizeObserver(() => {
      this.dirty = true;
      this.draw();
    });
    this.resizeObserver.observe(container);
  }

  /**
   * Adds a data series (one value per plot sample; NaN = gap) with optional limit values, drawn as
   * horizontal lines. style: {dash, limitDash} (canvas line dash patterns; default solid, limits dashed).
   */
  addSeries(name, color, values, limits = [], style = {}) {
    this.series.push({
      name,
      color,
      values,
      visible: true,
      limits: limits.filter((v) => Number.isFinite(v)),
      dash: style.dash || [],
      limitDash: style.limitDash || [6, 4],
    });
    this.dirty = true;
  }

  /** {name, color, dash, limitDash, visible} of each series, in order. */
  seriesStyles() {
    return this.series.map((s) => ({ name: s.name, color: s.color, dash: s.dash.slice(), limitDash: s.limitDash.slice(), visible: s.visible }));
  }

  /** Number of data series (limit lines not counted). */
  seriesCount() {
    return this.series.length;
  }

  setVisible(index, visible) {
    if (this.series[index]) this.series[index].visible = visible;
    this.dirty = true;
    this.draw();
  }

  setIncludeLimits(v) {
    this.includeLimits = v;
    this.dirty = true;
    this.draw();
  }

  setCursor(t) {
    this.cursorT = t;
    this.draw();
  }

  plotRect() {
    const w = this.container.clientWidth;
    const h = this.container.clientHeight;
    return { x: kMargin.left, y: kMargin.top, w: Math.max(w - kMargin.left - kMargin.right, 10), h: Math.max(h - kMargin.top - kMargin.bottom, 10) };
  }

  timeRange() {
    const t = this.time;
    if (t.length === 0) return [0, 1];
    return t[t.length - 1] > t[0] ? [t[0], t[t.length - 1]] : [t[0], t[0] + 1];
  }

  xToTime(x) {
    const r = this.plotRect();
    const [t0, t1] = this.timeRange();
    const a = Math.min(Math.max((x - r.x) / r.w, 0), 1);
    return t0 + a * (t1 - t0);
  }

  timeToX(t) {
    const r = this.plotRect();
    const [t0, t1] = this.timeRange();
    return r.x + ((t - t0) / (t1 - t0)) * r.w;
  }

  /** y range [lo, hi] in plot units (log10 units for a log plot). */
  valueRange() {
    let lo = Infinity;
    let hi = -Infinity;
    const visible = this.series.filter((s) => s.visible);
    for (const s of visible) {
      for (const v of s.values) {
        if (this.log) {
          if (v > 0) {
            const l = Math.log10(v);
            if (l < lo) lo = l;
            if (l > hi) hi = l;
          }
        } else if (Number.isFinite(v)) {
          if (v < lo) lo = v;
          if (v > hi) hi = v;
        }
      }
      if (this.includeLimits && !this.log) {
        for (const v of s.limits) {
          if (v < lo) lo = v;
          if (v > hi) hi = v;
        }
      }
    }
    if (!(hi >= lo)) return this.log ? [-16, 0] : [-1, 1];
    if (this.log) {
      lo = Math.floor(lo);
      hi = Math.ceil(hi);
      if (hi - lo < 1) hi = lo + 1;
      return [lo, hi];
    }
    if (hi - lo < 1e-12) {
      const pad = Math.max(Math.abs(hi) * 0.1, 1e-3);
      return [lo - pad, hi + pad];
    }
    const pad = (hi - lo) * 0.05;
    return [lo - pad, hi + pad];
  }

  drawBase() {
    const dpr = window.devicePixelRatio || 1;
    const cw = this.container.clientWidth;
    const ch = this.container.clientHeight;
    for (const c of [this.base, this.canvas]) {
      c.width = Math.max(1, Math.round(cw * dpr));
      c.height = Math.max(1, Math.round(ch * dpr));
    }
    this.canvas.style.width = `${cw}px`;
    this.canvas.style.height = `${ch}px`;
    const g = this.base.getContext('2d');
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    g.clearRect(0, 0, cw, ch);
    g.fillStyle = '#ffffff';
    g.fillRect(0, 0, cw, ch);
    const r = this.plotRect();
    const [t0, t1] = this.timeRange();
    const [y0, y1] = this.valueRange();
    const X = (t) => r.x + ((t - t0) / (t1 - t0)) * r.w;
    const Y = (v) => r.y + r.h - ((v - y0) / (y1 - y0)) * r.h;

    // Grid and axes.
    g.font = '11px system-ui, sans-serif';
    g.lineWidth = 1;
    g.strokeStyle = '#e3e6ea';
    g.fillStyle = '#555b63';
    g.textAlign = 'right';
    g.textBaseline = 'middle';
    if (this.log) {
      const stride = Math.max(1, Math.ceil((y1 - y0) / 6));
      for (let e = Math.ceil(y0); e <= y1; e += stride) {
        const y = Math.round(Y(e)) + 0.5;
        g.beginPath();
        g.moveTo(r.x, y);
        g.lineTo(r.x + r.w, y);
        g.stroke();
        g.fillText(`10${superscript(e)}`, r.x - 6, y);
      }
    } else {
      const ticks = niceTicks(y0, y1, 5);
      const step = ticks.length > 1 ? ticks[1] - ticks[0] : 1;
      for (const v of ticks) {
        const y = Math.round(Y(v)) + 0.5;
        g.beginPath();
        g.moveTo(r.x, y);
        g.lineTo(r.x + r.w, y);
        g.stroke();
        g.fillText(formatTick(v, step), r.x - 6, y);
      }
    }
    g.textAlign = 'center';
    g.textBaseline = 'top';
    const tt = niceTicks(t0, t1, Math.max(2, Math.floor(r.w / 80)));
    const tstep = tt.length > 1 ? tt[1] - tt[0] : 1;
    for (const t of tt) {
      const x = Math.round(X(t)) + 0.5;
      g.beginPath();
      g.moveTo(x, r.y);
      g.lineTo(x, r.y + r.h);
      g.stroke();
      g.fillText(formatTick(t, tstep), x, r.y + r.h + 5);
    }
    g.strokeStyle = '#9aa0a8';
    g.strokeRect(r.x + 0.5, r.y + 0.5, r.w, r.h);
    g.fillStyle = '#22262b';
    g.textAlign = 'left';
    g.textBaseline = 'alphabetic';
    g.font = '600 12px system-ui, sans-serif';
    g.fillText(this.title + (this.unit ? ` [${this.unit}]` : ''), r.x, r.y - 7);
    g.font = '11px system-ui, sans-serif';
    g.textAlign = 'right';
    g.fillStyle = '#555b63';
    g.fillText('t [s]', r.x + r.w, r.y - 7);

    // Series and limits, clipped to the plot area.
    g.save();
    g.beginPath();
    g.rect(r.x, r.y, r.w, r.h);
    g.clip();
    g.lineJoin = 'round';
    const time = this.time;
    for (const s of this.series) {
      if (!s.visible) continue;
      if (s.limits.length > 0 && !this.log) {
        g.save();
        g.setLineDash(s.limitDash);
        g.strokeStyle = s.color;
        g.globalAlpha = 0.8;
        g.lineWidth = 1;
        for (const v of s.limits) {
          const y = Y(v);
          g.beginPath();
          g.moveTo(r.x, y);
          g.lineTo(r.x + r.w, y);
          g.stroke();
        }
        g.restore();
      }
      g.strokeStyle = s.color;
      g.lineWidth = 1.6;
      g.setLineDash(s.dash);
      g.beginPath();
      let pen = false;
      const n = Math.min(time.length, s.values.length);
      for (let i = 0; i < n; ++i) {
        let v = s.values[i];
        if (this.log) v = v > 0 ? Math.log10(v) : v === 0 ? y0 : NaN;
        if (!Number.isFinite(v)) {
          pen = false;
          continue;
        }
        const x = X(time[i]);
        const y = Y(v);
        if (pen) g.lineTo(x, y);
        else g.moveTo(x, y);
        pen = true;
      }
      g.stroke();
    }
    g.restore();
    if (this.series.length === 0) {
      g.fillStyle = '#8a8f98';
      g.textAlign = 'center';
      g.textBaseline = 'middle';
      g.fillText('no data', r.x + r.w / 2, r.y + r.h / 2);
    }
    this.dirty = false;
  }

  draw() {
    if (this.container.clientWidth === 0 || this.container.clientHeight === 0) return;
    if (this.dirty) this.drawBase();
    const dpr = window.devicePixelRatio || 1;
    const g = this.canvas.getContext('2d');
    g.setTransform(1, 0, 0, 1, 0, 0);
    g.clearRect(0, 0, this.canvas.width, this.canvas.height);
    g.drawImage(this.base, 0, 0);
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    const r = this.plotRect();
    const x = Math.round(this.timeToX(this.cursorT)) + 0.5;
    if (x >= r.x - 1 && x <= r.x + r.w + 1) {
      g.strokeStyle = '#d62839';
      g.lineWidth = 1.5;
      g.beginPath();
      g.moveTo(x, r.y);
      g.lineTo(x, r.y + r.h);
      g.stroke();
    }
  }
}
