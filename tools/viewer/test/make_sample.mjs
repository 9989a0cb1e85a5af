#!/usr/bin/env node
// Generates test/sample_data.json: two yaw-pitch-pitch 3-link arms carrying a box between their
// grippers along a smooth path (analytic IK per arm), two sphere obstacles and a table, 100 frames.
// Deterministic; rerun after changing the format:  node test/make_sample.mjs
import { writeFileSync } from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const kDuration = 4.0;
const kFrames = 100;
const kPlotSamples = 200;
const kH0 = 0.3; // base height (shoulder above base)
const kL2 = 0.35;
const kL3 = 0.3;
const kGrip = 0.11; // object centre to gripper, along the object's y axis
const arms = {
  left: { base: [0, 0.3, 0], side: 1 },
  right: { base: [0, -0.3, 0], side: -1 },
};

const r6 = (v) => Math.round(v * 1e6) / 1e6;
const quatZ = (a) => [Math.cos(a / 2), 0, 0, Math.sin(a / 2)];
const quatY = (a) => [Math.cos(a / 2), 0, Math.sin(a / 2), 0];
function quatMul(a, b) {
  return [
    a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
    a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
    a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
    a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
  ];
}
const pose = (p, q) => [...p, ...q].map(r6);

/** Quintic time scaling s(t) in [0, 1] with zero end velocity and acceleration. */
const smooth = (u) => u * u * u * (10 - 15 * u + 6 * u * u);

/** Object pose at time t: position and yaw. */
function objectAt(t) {
  const s = smooth(Math.min(Math.max(t / kDuration, 0), 1));
  const a = [0.45, 0.0, 0.25];
  const b = [0.36, 0.06, 0.55];
  const p = a.map((v, i) => v + s * (b[i] - v));
  p[0] -= 0.08 * Math.sin(Math.PI * s); // swing inwards, between the obstacles
  p[2] += 0.06 * Math.sin(Math.PI * s);
  return { p, yaw: 0.3 * s };
}

/** Gripper target of an arm at time t (world). */
function targetAt(arm, t) {
  const { p, yaw } = objectAt(t);
  const side = arms[arm].side;
  return [p[0] - side * kGrip * Math.sin(yaw), p[1] + side * kGrip * Math.cos(yaw), p[2]];
}

/** Analytic elbow-up IK of the yaw-pitch-pitch arm for a wrist position P. */
function ik(arm, P) {
  const b = arms[arm].base;
  const S = [b[0], b[1], b[2] + kH0];
  const q1 = Math.atan2(P[1] - S[1], P[0] - S[0]);
  const r = Math.hypot(P[0] - S[0], P[1] - S[1]);
  const z = P[2] - S[2];
  const D = (r * r + z * z - kL2 * kL2 - kL3 * kL3) / (2 * kL2 * kL3);
  if (Math.abs(D) > 1) throw new Error(`unreachable target for ${arm}`);
  const beta = -Math.acos(D); // elbow up
  const elev = Math.atan2(z, r) - Math.atan2(kL3 * Math.sin(beta), kL2 + kL3 * Math.cos(beta));
  return [q1, -elev, -beta];
}

/** World poses of the arm's bodies for joint values q. */
function fk(arm, q) {
  const b = arms[arm].base;
  const S = [b[0], b[1], b[2] + kH0];
  const R1 = quatZ(q[0]);
  const R2 = quatMul(R1, quatY(q[1]));
  const R3 = quatMul(R2, quatY(q[2]));
  const dir = (a) => [Math.cos(q[0]) * Math.cos(a), Math.sin(q[0]) * Math.cos(a), -Math.sin(a)];
  const d2 = dir(q[1]);
  const d3 = dir(q[1] + q[2]);
  const E = S.map((v, i) => v + kL2 * d2[i]);
  const W = E.map((v, i) => v + kL3 * d3[i]);
  return {
    poses: [pose(b, [1, 0, 0, 0]), pose(S, R1), pose(S, R2), pose(E, R3), pose(W, R3)],
    wrist: W,
  };
}

function armBodies(arm, role) {
  const gripperMesh = {
    // a small wedge pointing along the tool x axis
    type: 'mesh',
    vertices: [0, -0.03, -0.03, 0, 0.03, -0.03, 0, 0.03, 0.03, 0, -0.03, 0.03, 0.05, 0, 0],
    faces: [0, 2, 1, 0, 3, 2, 0, 1, 4, 1, 2, 4, 2, 3, 4, 3, 0, 4],
    pose: [-0.05, 0, 0, 1, 0, 0, 0],
  };
  return [
    { name: `${arm}/base_link`, group: role, shapes: [{ type: 'cylinder', radius: 0.07, length: kH0, pose: [0, 0, kH0 / 2, 1, 0, 0, 0] }] },
    { name: `${arm}/link_1`, group: role, shapes: [{ type: 'sphere', radius: 0.06, pose: [0, 0, 0, 1, 0, 0, 0] }] },
    { name: `${arm}/link_2`, group: role, shapes: [{ type: 'box', size: [kL2, 0.06, 0.06], pose: [kL2 / 2, 0, 0, 1, 0, 0, 0] }] },
    {
      name: `${arm}/link_3`,
      group: role,
      shapes: [
        { type: 'cylinder', radius: 0.035, length: 0.08, pose: [0, 0, 0, Math.SQRT1_2, Math.SQRT1_2, 0, 0].map(r6) },
        { type: 'box', size: [kL3, 0.05, 0.05], pose: [kL3 / 2, 0, 0, 1, 0, 0, 0] },
      ],
    },
    {
      name: `${arm}/gripper`,
      group: `gripper_${role}`,
      shapes: [
        gripperMesh,
        { type: 'box', size: [0.04, 0.012, 0.06], pose: [0.0, 0.03, 0, 1, 0, 0, 0] },
        { type: 'box', size: [0.04, 0.012, 0.06], pose: [0.0, -0.03, 0, 1, 0, 0, 0] },
      ],
    },
  ];
}

const bodies = [
  ...armBodies('left', 'leader'),
  ...armBodies('right', 'follower'),
  { name: 'object', group: 'object', shapes: [{ type: 'box', size: [0.12, 2 * kGrip - 0.02, 0.12], pose: [0, 0, 0, 1, 0, 0, 0] }] },
  { name: 'table', group: 'scene', static_pose: [0.4, 0, -0.01, 1, 0, 0, 0], shapes: [{ type: 'box', size: [0.9, 1.2, 0.02], pose: [0, 0, 0, 1, 0, 0, 0] }] },
  { name: 'obstacle_1', group: 'scene', static_pose: [0.62, 0.3, 0.45, 1, 0, 0, 0], shapes: [{ type: 'sphere', radius: 0.08, pose: [0, 0, 0, 1, 0, 0, 0] }] },
  // per-frame form (no static_pose): its pose is repeated in every frame
  { name: 'obstacle_2', group: 'scene', shapes: [{ type: 'sphere', radius: 0.07, pose: [0, 0, 0, 1, 0, 0, 0] }] },
];
const kObstacle2 = [0.62, -0.3, 0.32, 1, 0, 0, 0];

const jointsAt = (t) => [...ik('left', targetAt('left', t)), ...ik('right', targetAt('right', t))];

const frameTime = [];
const framePoses = [];
const eePaths = { left: [], right: [] };
for (let f = 0; f < kFrames; ++f) {
  const t = (kDuration * f) / (kFrames - 1);
  const q = jointsAt(t);
  const L = fk('left', q.slice(0, 3));
  const R = fk('right', q.slice(3, 6));
  const o = objectAt(t);
  const row = [...L.poses, ...R.poses, pose(o.p, quatZ(o.yaw)), null, null, kObstacle2];
  frameTime.push(r6(t));
  framePoses.push(row);
  eePaths.left.push(L.wrist.map(r6));
  eePaths.right.push(R.wrist.map(r6));
}

const plotTime = [];
const positions = [];
const velocities = [];
const accelerations = [];
const resPos = [];
const resRot = [];
const h = 1e-4;
let pathLength = 0;
let prev = null;
for (let k = 0; k < kPlotSamples; ++k) {
  const t = (kDuration * k) / (kPlotSamples - 1);
  const q = jointsAt(t);
  const qp = jointsAt(t + h);
  const qm = jointsAt(t - h);
  plotTime.push(r6(t));
  positions.push(q.map(r6));
  velocities.push(q.map((_, j) => r6((qp[j] - qm[j]) / (2 * h))));
  accelerations.push(q.map((_, j) => r6((qp[j] - 2 * q[j] + qm[j]) / (h * h))));
  resPos.push(k === 0 ? 0 : Number((1e-13 * (1.2 + Math.sin(7 * t))).toPrecision(3)));
  resRot.push(k === 0 ? 0 : Number((3e-13 * (1.1 + Math.cos(5 * t))).toPrecision(3)));
  if (prev) pathLength += Math.hypot(...q.map((v, j) => v - prev[j]));
  prev = q;
}

const data = {
  summary: {
    setup: 'sample_two_3link',
    scene: 'sample_two_spheres',
    constraint: 'T_sample',
    status: 'verified',
    leader: 'left',
    planning_time_s: 0.012,
    pipeline_time_s: 0.05,
    duration_s: kDuration,
    max_residual_position_m: Math.max(...resPos),
    max_residual_rotation_rad: Math.max(...resRot),
    path_length: r6(pathLength),
  },
  bodies,
  frames: { time: frameTime, poses: framePoses },
  ee_paths: eePaths,
  plots: {
    time: plotTime,
    joint_names: ['left/joint_1', 'left/joint_2', 'left/joint_3', 'right/joint_1', 'right/joint_2', 'right/joint_3'],
    positions,
    velocities,
    accelerations,
    limits: {
      position_lower: [-2.9, -2.0, -2.6, null, -2.0, -2.6],
      position_upper: [2.9, 2.0, 2.6, null, 2.0, 2.6],
      velocity: [0.8, 0.8, 1.0, 0.8, 0.8, 1.0],
      acceleration: [1.0, 1.0, 1.2, 1.0, 1.0, 1.2],
    },
    residual_position: resPos,
    residual_rotation: resRot,
  },
};

const out = process.argv[2] || path.join(here, 'sample_data.json');
writeFileSync(out, `${JSON.stringify(data)}\n`);
console.log(`wrote ${out}`);
