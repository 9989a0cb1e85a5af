// Entry point: reads window.DUET_VIEWER_DATA (substituted into the template at run time, see
// docs/viewer.md), builds the 3-D view, the playback controls, the plots and the summary, and exposes
// the test hook window.duetViewer.
import { normaliseData, findInterval } from './data.js';
import { Plot } from './plots.js';
import { SceneView, kGroupStyle } from './scene3d.js';

const $ = (id) => document.getElementById(id);

function hex(c) {
  return `#${c.toString(16).padStart(6, '0')}`;
}

function escapeHtml(s) {
  return String(s).replace(/[&<>"']/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;', "'": '&#39;' })[c]);
}

/**
 * Joint series colours (Okabe & Ito's colour-blind-safe palette): one per joint index within its arm,
 * so joint k has the same colour on both arms; past 8 joints an arm's colours repeat.
 */
const kJointPalette = ['#0072b2', '#e69f00', '#009e73', '#d55e00', '#cc79a7', '#56b4e9', '#000000', '#f0e442'];
/** Line style per arm: left solid, right dashed, any further arm dash-dotted. Limits are dotted. */
const kArmLines = [
  { line: 'solid', dash: [] },
  { line: 'dashed', dash: [7, 4] },
  { line: 'dash-dotted', dash: [10, 3, 2, 3] },
];
const kLimitDash = [1.5, 3];

/**
 * Series styles of the joints `names` (`<arm>/<joint>`): the arms in order of appearance, each with its
 * role (when the leader is one of two arms), line style and joints; per joint its colour, dash, index in
 * its arm and name without the arm.
 */
function jointStyles(names, leaderArm) {
  const armOf = names.map((n) => (n.includes('/') ? n.slice(0, n.indexOf('/')) : ''));
  const armNames = [...new Set(armOf)];
  const used = new Set(armNames.filter((a) => a === 'left' || a === 'right').map((a) => (a === 'left' ? 0 : 1)));
  let next = 0;
  const arms = armNames.map((name) => {
    let k = name === 'left' ? 0 : name === 'right' ? 1 : -1;
    if (k < 0) {
      while (used.has(next)) ++next;
      k = next++;
    }
    const role = armNames.length === 2 && (leaderArm === armNames[0] || leaderArm === armNames[1]) ? (name === leaderArm ? 'leader' : 'follower') : null;
    return { name, role, ...kArmLines[k % kArmLines.length], joints: [] };
  });
  const joints = names.map((n, j) => {
    const arm = arms[armNames.indexOf(armOf[j])];
    const index = arm.joints.push(j) - 1;
    return { color: kJointPalette[index % kJointPalette.length], dash: arm.dash, index, short: arm.name ? n.slice(arm.name.length + 1) : n };
  });
  return { arms, joints };
}

/** A short line sample in a joint's colour and dash (the legend's swatch). */
function lineSwatch(color, dash) {
  const d = dash.length ? ` stroke-dasharray="${dash.join(' ')}"` : '';
  return `<svg class="swatch-line" width="26" height="8" viewBox="0 0 26 8" aria-hidden="true"><line x1="0" y1="4" x2="26" y2="4" stroke="${color}" stroke-width="2"${d}/></svg>`;
}

/**
 * The start time the page's address asks for, `#t=<seconds>` (or `?t=<seconds>` when the fragment has
 * no t); null when there is none. A value that is not a number is ignored with a console warning.
 */
function addressTime(fragmentOnly = false) {
  let raw = new URLSearchParams(location.hash.replace(/^#/, '')).get('t');
  let where = '#t';
  if (raw === null && !fragmentOnly) {
    raw = new URLSearchParams(location.search).get('t');
    where = '?t';
  }
  if (raw === null) return null;
  const t = raw.trim() === '' ? NaN : Number(raw);
  if (!Number.isFinite(t)) {
    console.warn(`duet viewer: ${where}=${JSON.stringify(raw)} is not a time in seconds; ignored`);
    return null;
  }
  return { t, where };
}

const kSummaryFields = [
  ['status', 'status', (v) => v],
  ['setup', 'setup', (v) => v],
  ['scene', 'scene', (v) => v],
  ['constraint', 'constraint', (v) => v],
  ['leader', 'leader arm', (v) => v],
  ['duration_s', 'duration', (v) => `${Number(v).toFixed(3)} s`],
  ['path_length', 'path length', (v) => Number(v).toFixed(3)],
  ['planning_time_s', 'planning time', (v) => `${(1e3 * Number(v)).toFixed(2)} ms`],
  ['pipeline_time_s', 'pipeline time', (v) => `${(1e3 * Number(v)).toFixed(2)} ms`],
  ['max_residual_position_m', 'max residual (pos.)', (v) => `${Number(v).toExponential(2)} m`],
  ['max_residual_rotation_rad', 'max residual (rot.)', (v) => `${Number(v).toExponential(2)} rad`],
];

function renderSummary(data) {
  const s = data.summary;
  const rows = [];
  const known = new Set();
  for (const [key, label, fmt] of kSummaryFields) {
    known.add(key);
    if (s[key] === undefined || s[key] === null) continue;
    let v = escapeHtml(fmt(s[key]));
    if (key === 'status') {
      const cls = s[key] === 'verified' || s[key] === 'success' || s[key] === 'ok' ? 'ok' : /fail|error|invalid|collision/i.test(s[key]) ? 'bad' : 'warn';
      v = `<span class="badge ${cls}">${v}</span>`;
    }
    rows.push(`<tr><td class="k">${escapeHtml(label)}</td><td class="v">${v}</td></tr>`);
  }
  for (const [key, v] of Object.entries(s)) {
    if (known.has(key) || v === null || typeof v === 'object') continue;
    const shown = typeof v === 'number' && !Number.isInteger(v) ? v.toPrecision(4) : v;
    rows.push(`<tr><td class="k">${escapeHtml(key)}</td><td class="v">${escapeHtml(shown)}</td></tr>`);
  }
  const nj = data.plots ? data.plots.joint_names.length : 0;
  rows.push(`<tr><td class="k">bodies / frames</td><td class="v">${data.bodies.length} / ${data.frames.time.length}</td></tr>`);
  if (nj) rows.push(`<tr><td class="k">joints / plot samples</td><td class="v">${nj} / ${data.plots.time.length}</td></tr>`);
  let html = `<h2>Summary</h2><table>${rows.join('')}</table>`;
  if (data.warnings.length) {
    html += `<details><summary>${data.warnings.length} data warning(s)</summary><ul>${data.warnings
      .map((w) => `<li>${escapeHtml(w)}</li>`)
      .join('')}</ul></details>`;
  }
  $('summary').innerHTML = html;
  const head = [s.setup, s.scene, s.constraint].filter((x) => x !== undefined && x !== null).map(escapeHtml);
  $('headline').textContent = '';
  $('headline').innerHTML = head.join(' · ');
}

function renderLegend3d(data) {
  const present = new Set(data.bodies.map((b) => b.group));
  const labels = {
    leader: `leader arm${data.summary.leader ? ` (${data.summary.leader})` : ''}`,
    follower: 'follower arm',
    gripper_leader: 'leader gripper',
    gripper_follower: 'follower gripper',
    object: 'held object',
    scene: 'obstacles',
  };
  const items = Object.keys(labels)
    .filter((g) => present.has(g))
    .map((g) => `<div class="item"><span class="swatch" style="background:${hex(kGroupStyle[g].color)};opacity:${Math.max(kGroupStyle[g].opacity, 0.5)}"></span>${labels[g]}</div>`);
  $('legend3d').innerHTML = items.join('');
  $('legend3d').hidden = items.length === 0;
}

function start(raw) {
  const data = normaliseData(raw);
  for (const w of data.warnings) console.warn(`duet viewer: ${w}`);
  renderSummary(data);
  renderLegend3d(data);

  const state = { t: data.t0, playing: false, speed: 1, loop: true, lastStamp: null };
  const hasTime = data.t1 > data.t0;

  // 3-D view (degrades to a message without WebGL; plots and summary still work).
  let scene = null;
  try {
    scene = new SceneView($('view3d'), data);
  } catch (e) {
    $('view-message').hidden = false;
    $('view-message').textContent = `3-D view unavailable (WebGL): ${e && e.message ? e.message : e}`;
  }

  // Plots.
  const plots = {};
  const plotsEl = $('plots');
  const seek = (t) => setTime(t);
  const addPlot = (key, title, unit, log) => {
    const div = document.createElement('div');
    div.className = 'plot';
    div.id = `plot-${key}`;
    plotsEl.appendChild(div);
    plots[key] = new Plot(div, { title, unit, time: data.plots ? data.plots.time : [], log, onSeek: seek });
    return plots[key];
  };
  const P = data.plots;
  const jointPlots = [];
  if (P) {
    const styles = jointStyles(P.joint_names, data.summary.leader);
    const L = P.limits;
    const specs = [
      ['positions', 'joint positions', 'rad | m', P.positions, (j) => [L.position_lower?.[j], L.position_upper?.[j]]],
      ['velocities', 'joint velocities', 'rad/s | m/s', P.velocities, (j) => (L.velocity?.[j] != null ? [L.velocity[j], -L.velocity[j]] : [])],
      ['accelerations', 'joint accelerations', 'rad/s² | m/s²', P.accelerations, (j) => (L.acceleration?.[j] != null ? [L.acceleration[j], -L.acceleration[j]] : [])],
    ];
    for (const [key, title, unit, m, lim] of specs) {
      if (!m) continue;
      const plot = addPlot(key, title, unit, false);
      P.joint_names.forEach((name, j) => {
        const st = styles.joints[j];
        plot.addSeries(name, st.color, m.map((row) => row[j]), lim(j).filter((v) => v != null), { dash: st.dash, limitDash: kLimitDash });
      });
      jointPlots.push(plot);
    }
    if (P.residual_position || P.residual_rotation) {
      const plot = addPlot('residual', 'constraint residual', 'log', true);
      if (P.residual_position) plot.addSeries('position [m]', '#c0392b', P.residual_position);
      if (P.residual_rotation) plot.addSeries('rotation [rad]', '#6c3483', P.residual_rotation);
      plot.container.title = 'red: position residual [m]; purple: rotation residual [rad]';
    }
    // Shared joint legend: a row per arm (its line style), a column per joint index (its colour); a
    // click on a joint toggles it in all joint plots.
    const legend = $('joint-legend');
    if (jointPlots.length) {
      const grid = document.createElement('div');
      grid.className = 'joint-grid';
      styles.arms.forEach((arm, row) => {
        const head = document.createElement('span');
        head.className = 'arm';
        head.dataset.arm = arm.name;
        head.style.gridRow = String(row + 1);
        head.style.gridColumn = '1';
        const label = arm.name ? `${arm.name} arm${arm.role ? ` (${arm.role})` : ''}` : 'joints';
        head.innerHTML = `${lineSwatch('#555b63', arm.dash)}${escapeHtml(label)}`;
        grid.appendChild(head);
        for (const j of arm.joints) {
          const st = styles.joints[j];
          const item = document.createElement('span');
          item.className = 'item';
          item.dataset.joint = P.joint_names[j];
          item.title = P.joint_names[j];
          item.style.gridRow = String(row + 1);
          item.style.gridColumn = String(st.index + 2);
          item.innerHTML = `${lineSwatch(st.color, st.dash)}${escapeHtml(st.short)}`;
          item.addEventListener('click', () => {
            const off = item.classList.toggle('off');
            jointPlots.forEach((p) => p.setVisible(j, !off));
          });
          grid.appendChild(item);
        }
      });
      legend.appendChild(grid);
    }
    const notes = document.createElement('div');
    notes.className = 'notes';
    if (jointPlots.length) {
      const lines = styles.arms.length > 1 ? `; line: the arm (${styles.arms.map((a) => `${a.line} ${a.name || 'joints'}`).join(', ')})` : '';
      const same = styles.arms.length > 1 ? `, the same on ${styles.arms.length === 2 ? 'both arms' : 'every arm'}` : '';
      notes.insertAdjacentHTML('beforeend', `<span class="hint">colour: the joint's index in its arm${same}${escapeHtml(lines)}; dotted: limits</span>`);
    }
    if (plots.residual) {
      notes.insertAdjacentHTML('beforeend', `<span class="hint">residual: ${lineSwatch('#c0392b', [])} position [m] ${lineSwatch('#6c3483', [])} rotation [rad]</span>`);
    }
    notes.insertAdjacentHTML('beforeend', `<span class="hint">${jointPlots.length ? 'click a joint to hide it; ' : ''}click a plot to seek</span>`);
    legend.appendChild(notes);
  } else {
    plotsEl.innerHTML = '<p style="color:#8a8f98">no plot data</p>';
  }

  // Controls.
  const scrubber = $('scrubber');
  scrubber.min = String(data.t0);
  scrubber.max = String(hasTime ? data.t1 : data.t0 + 1);
  scrubber.disabled = !hasTime;
  $('play').disabled = !hasTime;
  const readout = $('time-readout');
  const frameDt = data.frames.time.length > 1 ? (data.t1 - data.t0) / (data.frames.time.length - 1) : 1 / 30;

  function setTime(t, fromScrubber = false) {
    const tt = Math.min(Math.max(Number(t) || 0, data.t0), data.t1);
    state.t = tt;
    if (scene) scene.setTime(tt);
    for (const p of Object.values(plots)) p.setCursor(tt);
    if (!fromScrubber) scrubber.value = String(tt);
    readout.textContent = `${tt.toFixed(3)} / ${data.t1.toFixed(3)} s`;
  }

  function updatePlayButton() {
    $('play').innerHTML = state.playing ? '&#10074;&#10074; Pause' : '&#9654; Play';
  }

  function play() {
    if (!hasTime) return;
    if (state.t >= data.t1 && !state.loop) setTime(data.t0);
    state.playing = true;
    state.lastStamp = null;
    updatePlayButton();
  }

  function pause() {
    state.playing = false;
    updatePlayButton();
  }

  $('play').addEventListener('click', () => (state.playing ? pause() : play()));
  scrubber.addEventListener('input', () => setTime(scrubber.value, true));
  $('speed').addEventListener('change', (e) => (state.speed = Number(e.target.value) || 1));
  $('loop').addEventListener('change', (e) => (state.loop = e.target.checked));
  $('show-paths').addEventListener('change', (e) => scene && scene.setPathsVisible(e.target.checked));
  $('show-scene').addEventListener('change', (e) => scene && scene.setSceneVisible(e.target.checked));
  $('frame').addEventListener('click', () => scene && scene.frameAll());
  $('frame').hidden = !scene;
  $('fit-limits').addEventListener('change', (e) => Object.values(plots).forEach((p) => p.setIncludeLimits(e.target.checked)));
  if (!data.bodies.some((b) => b.group === 'scene')) $('show-scene').parentElement.hidden = true;
  if (!Object.keys(data.ee_paths).length) $('show-paths').parentElement.hidden = true;
  if (!jointPlots.length) $('fit-limits').parentElement.hidden = true;
  document.addEventListener('keydown', (e) => {
    if (e.target instanceof HTMLInputElement && e.target.type !== 'range' && e.target.type !== 'checkbox') return;
    if (e.target instanceof HTMLSelectElement) return;
    if (e.key === ' ') {
      e.preventDefault();
      state.playing ? pause() : play();
    } else if (e.key === 'ArrowRight' || e.key === 'ArrowLeft') {
      if (e.target === scrubber) return; // the range input handles its own arrows
      e.preventDefault();
      pause();
      setTime(state.t + (e.key === 'ArrowRight' ? frameDt : -frameDt));
    } else if (e.key === 'Home') {
      setTime(data.t0);
    } else if (e.key === 'End') {
      setTime(data.t1);
    } else if ((e.key === 'f' || e.key === 'F') && !e.ctrlKey && !e.metaKey && !e.altKey && scene) {
      scene.frameAll();
    }
  });

  function tick(stamp) {
    if (state.playing) {
      if (state.lastStamp !== null) {
        const dt = Math.min((stamp - state.lastStamp) / 1000, 0.25);
        let t = state.t + dt * state.speed;
        if (t >= data.t1) {
          if (state.loop) t = data.t0 + ((t - data.t0) % (data.t1 - data.t0));
          else {
            t = data.t1;
            pause();
          }
        }
        setTime(t);
      }
      state.lastStamp = stamp;
    }
    if (scene) scene.renderIfNeeded();
    requestAnimationFrame(tick);
  }

  // Start at the time the address asks for (#t= or ?t=), clamped to the time span; seek when the
  // fragment changes.
  const seekToAddress = (asked) => {
    if (asked === null || !hasTime) return;
    const tt = Math.min(Math.max(asked.t, data.t0), data.t1);
    if (tt !== asked.t) console.warn(`duet viewer: ${asked.where}=${asked.t} is outside [${data.t0}, ${data.t1}] s; showing ${tt} s`);
    pause();
    setTime(tt);
  };
  setTime(data.t0);
  seekToAddress(addressTime());
  window.addEventListener('hashchange', () => seekToAddress(addressTime(true)));
  updatePlayButton();
  requestAnimationFrame(tick);

  const plotAlias = { position: 'positions', velocity: 'velocities', acceleration: 'accelerations', residuals: 'residual' };
  // Bodies' positions without WebGL: interpolate the frame data directly.
  const dataBodyPosition = (name) => {
    const b = data.bodies.findIndex((x) => x.name === name);
    if (b < 0) return null;
    const F = data.frames;
    if (!F.time.length) return (data.bodies[b].static_pose || [0, 0, 0]).slice(0, 3);
    const i = findInterval(F.time, state.t);
    const j = Math.min(i + 1, F.time.length - 1);
    const a = F.time[j] > F.time[i] ? Math.min(Math.max((state.t - F.time[i]) / (F.time[j] - F.time[i]), 0), 1) : 0;
    return [0, 1, 2].map((k) => F.poses[i][b][k] + a * (F.poses[j][b][k] - F.poses[i][b][k]));
  };

  /** Test hook (see docs/viewer.md). */
  window.duetViewer = {
    ready: true,
    webgl: scene !== null,
    time: () => state.t,
    duration: () => [data.t0, data.t1],
    setTime: (t) => setTime(t),
    play,
    pause,
    playing: () => state.playing,
    seriesCount: (name) => {
      const p = plots[plotAlias[name] || name];
      return p ? p.seriesCount() : 0;
    },
    plotNames: () => Object.keys(plots),
    bodyNames: () => data.bodies.map((b) => b.name),
    bodyPosition: (name) => (scene ? scene.bodyPosition(name) : dataBodyPosition(name)),
    camera: () => (scene ? scene.cameraState() : null),
    frame: () => scene && scene.frameAll(),
    seriesStyles: (name) => {
      const p = plots[plotAlias[name] || name];
      return p ? p.seriesStyles() : [];
    },
    warnings: () => data.warnings.slice(),
  };
}

function main() {
  const raw = window.DUET_VIEWER_DATA;
  if (raw) {
    start(raw);
    return;
  }
  // The bare template (no data substituted): let the user open a data file.
  document.querySelectorAll('#upper, #controls, #plots-section').forEach((el) => (el.hidden = true));
  $('load').hidden = false;
  $('load-file').addEventListener('change', async (e) => {
    const file = e.target.files && e.target.files[0];
    if (!file) return;
    try {
      const parsed = JSON.parse(await file.text());
      $('load').hidden = true;
      document.querySelectorAll('#upper, #controls, #plots-section').forEach((el) => (el.hidden = false));
      start(parsed);
    } catch (err) {
      $('load').insertAdjacentHTML('beforeend', `<p style="color:#c0392b">${escapeHtml(err.message)}</p>`);
    }
  });
}

main();
