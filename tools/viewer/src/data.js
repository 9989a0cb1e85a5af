// Normalisation of the viewer data object (format: docs/viewer.md).
// Everything except `bodies` is optional; malformed parts are dropped with a warning instead of
// breaking the page, so a partial export still shows what it has.

/** Body groups the viewer knows; anything else is drawn like `scene`. */
export const kGroups = ['leader', 'follower', 'gripper_leader', 'gripper_follower', 'object', 'scene'];

const kIdentityPose = [0, 0, 0, 1, 0, 0, 0];

function isFiniteNumber(v) {
  return typeof v === 'number' && Number.isFinite(v);
}

function isPose(p) {
  return Array.isArray(p) && p.length === 7 && p.every(isFiniteNumber);
}

function isNumberArray(a) {
  return Array.isArray(a) && a.every(isFiniteNumber);
}

/** A pose [x, y, z, qw, qx, qy, qz] with a unit quaternion; identity when `p` is not a pose. */
function normalisePose(p) {
  if (!isPose(p)) return null;
  const n = Math.hypot(p[3], p[4], p[5], p[6]);
  if (!(n > 0)) return null;
  return [p[0], p[1], p[2], p[3] / n, p[4] / n, p[5] / n, p[6] / n];
}

function normaliseShape(s, where, warnings) {
  if (!s || typeof s !== 'object') {
    warnings.push(`${where}: not an object`);
    return null;
  }
  const pose = s.pose === undefined ? kIdentityPose.slice() : normalisePose(s.pose);
  if (!pose) {
    warnings.push(`${where}: bad pose`);
    return null;
  }
  switch (s.type) {
    case 'box':
      if (isNumberArray(s.size) && s.size.length === 3) return { type: 'box', size: s.size, pose };
      break;
    case 'sphere':
      if (isFiniteNumber(s.radius) && s.radius > 0) return { type: 'sphere', radius: s.radius, pose };
      break;
    case 'cylinder':
      if (isFiniteNumber(s.radius) && isFiniteNumber(s.length) && s.radius > 0) {
        return { type: 'cylinder', radius: s.radius, length: s.length, pose };
      }
      break;
    case 'mesh': {
      const v = s.vertices;
      const f = s.faces;
      if (isNumberArray(v) && v.length % 3 === 0 && Array.isArray(f) && f.length % 3 === 0) {
        const nv = v.length / 3;
        if (f.every((i) => Number.isInteger(i) && i >= 0 && i < nv)) {
          return { type: 'mesh', vertices: v, faces: f, pose };
        }
      }
      break;
    }
    default:
      warnings.push(`${where}: unknown shape type ${JSON.stringify(s.type)}`);
      return null;
  }
  warnings.push(`${where}: bad ${s.type} parameters`);
  return null;
}

/** Index of the frame interval containing t: largest i with time[i] <= t (clamped). */
export function findInterval(time, t) {
  const n = time.length;
  if (n === 0 || t <= time[0]) return 0;
  if (t >= time[n - 1]) return n - 1;
  let lo = 0;
  let hi = n - 1;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (time[mid] <= t) lo = mid;
    else hi = mid;
  }
  return lo;
}

function strictlyIncreasing(a) {
  for (let i = 1; i < a.length; ++i) if (!(a[i] > a[i - 1])) return false;
  return true;
}

function normaliseFrames(raw, bodies, warnings) {
  const nb = bodies.length;
  const out = { time: [], poses: [] };
  if (!raw || typeof raw !== 'object') return out;
  const time = raw.time;
  const poses = raw.poses;
  if (!isNumberArray(time) || !Array.isArray(poses)) {
    warnings.push('frames: time/poses missing or malformed');
    return out;
  }
  const n = Math.min(time.length, poses.length);
  if (time.length !== poses.length) warnings.push('frames: time and poses differ in length; truncated');
  if (!strictlyIncreasing(time.slice(0, n))) {
    warnings.push('frames: time is not strictly increasing; frames ignored');
    return out;
  }
  for (let f = 0; f < n; ++f) {
    const row = Array.isArray(poses[f]) ? poses[f] : [];
    const frame = new Array(nb);
    for (let b = 0; b < nb; ++b) {
      // Missing / null / malformed entry: the body's static pose, else its pose in the previous frame.
      const p = normalisePose(row[b]);
      frame[b] = p || bodies[b].static_pose || (f > 0 ? out.poses[f - 1][b] : kIdentityPose);
    }
    out.time.push(time[f]);
    out.poses.push(frame);
  }
  return out;
}

function normaliseSeriesMatrix(m, nSamples, nJoints, what, warnings) {
  if (m === undefined || m === null) return null;
  if (!Array.isArray(m) || m.length !== nSamples || !m.every((r) => Array.isArray(r) && r.length === nJoints)) {
    warnings.push(`plots.${what}: expected ${nSamples} rows of ${nJoints} values; ignored`);
    return null;
  }
  // Non-finite values become gaps (NaN) so a single bad sample does not kill the plot.
  return m.map((r) => r.map((v) => (isFiniteNumber(v) ? v : NaN)));
}

function normaliseLimit(a, nJoints) {
  if (!Array.isArray(a) || a.length !== nJoints) return null;
  return a.map((v) => (isFiniteNumber(v) ? v : null));
}

function normalisePlots(raw, warnings) {
  if (!raw || typeof raw !== 'object' || !isNumberArray(raw.time) || raw.time.length === 0) return null;
  const time = raw.time;
  if (!strictlyIncreasing(time)) {
    warnings.push('plots: time is not strictly increasing; plots ignored');
    return null;
  }
  const ns = time.length;
  let names = Array.isArray(raw.joint_names) ? raw.joint_names.map(String) : null;
  const firstRow = [raw.positions, raw.velocities, raw.accelerations].find((m) => Array.isArray(m) && Array.isArray(m[0]));
  const nj = names ? names.length : firstRow ? firstRow[0].length : 0;
  if (!names) names = Array.from({ length: nj }, (_, i) => `joint ${i + 1}`);
  const lim = raw.limits && typeof raw.limits === 'object' ? raw.limits : {};
  const residual = (a, what) => {
    if (a === undefined || a === null) return null;
    if (!Array.isArray(a) || a.length !== ns) {
      warnings.push(`plots.${what}: expected ${ns} values; ignored`);
      return null;
    }
    return a.map((v) => (isFiniteNumber(v) ? v : NaN));
  };
  return {
    time,
    joint_names: names,
    positions: normaliseSeriesMatrix(raw.positions, ns, nj, 'positions', warnings),
    velocities: normaliseSeriesMatrix(raw.velocities, ns, nj, 'velocities', warnings),
    accelerations: normaliseSeriesMatrix(raw.accelerations, ns, nj, 'accelerations', warnings),
    limits: {
      position_lower: normaliseLimit(lim.position_lower, nj),
      position_upper: normaliseLimit(lim.position_upper, nj),
      velocity: normaliseLimit(lim.velocity, nj),
      acceleration: normaliseLimit(lim.acceleration, nj),
    },
    residual_position: residual(raw.residual_position, 'residual_position'),
    residual_rotation: residual(raw.residual_rotation, 'residual_rotation'),
  };
}

function normalisePaths(raw, warnings) {
  const out = {};
  if (!raw || typeof raw !== 'object') return out;
  for (const [arm, pts] of Object.entries(raw)) {
    if (Array.isArray(pts) && pts.every((p) => isNumberArray(p) && p.length === 3)) {
      if (pts.length >= 2) out[arm] = pts;
    } else {
      warnings.push(`ee_paths.${arm}: expected a list of [x, y, z]; ignored`);
    }
  }
  return out;
}

/**
 * Validates and completes a raw data object. Returns {summary, bodies, frames, ee_paths, plots,
 * warnings, t0, t1}; never throws for malformed optional parts.
 */
export function normaliseData(raw) {
  const warnings = [];
  const data = raw && typeof raw === 'object' ? raw : {};
  const bodies = [];
  (Array.isArray(data.bodies) ? data.bodies : []).forEach((b, i) => {
    if (!b || typeof b !== 'object') {
      warnings.push(`bodies[${i}]: not an object`);
      bodies.push({ name: `body_${i}`, group: 'scene', shapes: [], static_pose: null, index: bodies.length });
      return;
    }
    const name = typeof b.name === 'string' ? b.name : `body_${i}`;
    const group = kGroups.includes(b.group) ? b.group : 'scene';
    const shapes = (Array.isArray(b.shapes) ? b.shapes : [])
      .map((s, j) => normaliseShape(s, `${name}.shapes[${j}]`, warnings))
      .filter((s) => s !== null);
    const staticPose = b.static_pose === undefined ? null : normalisePose(b.static_pose);
    if (b.static_pose !== undefined && !staticPose) warnings.push(`${name}: bad static_pose`);
    bodies.push({ name, group, shapes, static_pose: staticPose, index: bodies.length });
  });
  // Per-frame pose rows are indexed by position in the raw `bodies` list, so a malformed body keeps
  // its slot (as an empty scene body) above instead of being dropped.
  const frames = normaliseFrames(data.frames, bodies, warnings);
  const plots = normalisePlots(data.plots, warnings);
  const summary = data.summary && typeof data.summary === 'object' ? data.summary : {};
  const ee_paths = normalisePaths(data.ee_paths, warnings);
  let t0 = 0;
  let t1 = 0;
  const spans = [frames.time, plots ? plots.time : []].filter((a) => a.length > 0);
  if (spans.length > 0) {
    t0 = Math.min(...spans.map((a) => a[0]));
    t1 = Math.max(...spans.map((a) => a[a.length - 1]));
  }
  return { summary, bodies, frames, ee_paths, plots, warnings, t0, t1 };
}
