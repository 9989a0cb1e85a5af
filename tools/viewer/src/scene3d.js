// The three.js view: bodies, end-effector paths, ground grid, orbit camera. World frame is z-up.
import {
  AmbientLight,
  AxesHelper,
  Box3,
  BoxGeometry,
  BufferGeometry,
  Color,
  CylinderGeometry,
  DirectionalLight,
  DoubleSide,
  Float32BufferAttribute,
  FrontSide,
  GridHelper,
  Group,
  HemisphereLight,
  Matrix4,
  Mesh,
  MeshStandardMaterial,
  Object3D,
  PerspectiveCamera,
  Quaternion,
  Scene,
  SphereGeometry,
  Sphere,
  Vector3,
  WebGLRenderer,
} from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
import { Line2 } from 'three/examples/jsm/lines/Line2.js';
import { LineGeometry } from 'three/examples/jsm/lines/LineGeometry.js';
import { LineMaterial } from 'three/examples/jsm/lines/LineMaterial.js';
import { findInterval } from './data.js';

/** Colours per body group (leader warm, follower cool; grippers darker shades of their arm). */
export const kGroupStyle = {
  leader: { color: 0xe8743b, opacity: 1 },
  follower: { color: 0x2f7fc1, opacity: 1 },
  gripper_leader: { color: 0x9c3d12, opacity: 1 },
  gripper_follower: { color: 0x174a78, opacity: 1 },
  object: { color: 0x3bb273, opacity: 1 },
  scene: { color: 0x8a8f98, opacity: 0.35 },
};

/** Colour of an arm's end-effector path: the colour of the role the arm has (leader/follower). */
function pathColor(arm, leaderArm) {
  if (leaderArm === 'left' || leaderArm === 'right') {
    return arm === leaderArm ? 0xff9f5a : 0x5fb0ff;
  }
  return arm === 'left' ? 0xff9f5a : arm === 'right' ? 0x5fb0ff : 0xd0d0d0;
}

/** Framing (frameAll): the direction from the target to the camera, the fraction of the view's width
 * and height the swept points may fill, and how many frames are sampled for them. */
const kViewDirection = new Vector3(1.5, -0.9, 0.9);
const kFill = 0.8;
const kFrameSamples = 64;

Object3D.DEFAULT_UP.set(0, 0, 1);

function setPose(obj, p) {
  obj.position.set(p[0], p[1], p[2]);
  obj.quaternion.set(p[4], p[5], p[6], p[3]);
}

function shapeGeometry(s) {
  switch (s.type) {
    case 'box':
      return new BoxGeometry(s.size[0], s.size[1], s.size[2]);
    case 'sphere':
      return new SphereGeometry(s.radius, 32, 16);
    case 'cylinder': {
      // three's cylinder axis is y; URDF's is z.
      const g = new CylinderGeometry(s.radius, s.radius, s.length, 32);
      g.rotateX(Math.PI / 2);
      return g;
    }
    case 'mesh': {
      const g = new BufferGeometry();
      g.setAttribute('position', new Float32BufferAttribute(s.vertices, 3));
      g.setIndex(s.faces);
      g.computeVertexNormals();
      return g;
    }
    default:
      return null;
  }
}

export class SceneView {
  /**
   * @param {HTMLElement} container element the canvas fills
   * @param {object} data normalised data (see data.js)
   */
  constructor(container, data) {
    this.data = data;
    this.container = container;
    this.renderer = new WebGLRenderer({ antialias: true });
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
    container.appendChild(this.renderer.domElement);

    this.scene = new Scene();
    this.scene.background = new Color(0xf4f5f7);
    this.camera = new PerspectiveCamera(45, 1, 0.01, 200);
    this.camera.up.set(0, 0, 1);

    this.scene.add(new HemisphereLight(0xffffff, 0x8d8d8d, 1.6));
    this.scene.add(new AmbientLight(0xffffff, 0.35));
    const sun = new DirectionalLight(0xffffff, 1.6);
    sun.position.set(3, -2, 5);
    this.scene.add(sun);
    const fill = new DirectionalLight(0xffffff, 0.5);
    fill.position.set(-3, 3, 2);
    this.scene.add(fill);

    const grid = new GridHelper(4, 40, 0xb0b4bb, 0xd6d9de);
    grid.rotation.x = Math.PI / 2; // xy plane
    this.scene.add(grid);
    this.grid = grid;
    this.scene.add(new AxesHelper(0.25));

    this.materials = {};
    for (const [g, st] of Object.entries(kGroupStyle)) {
      this.materials[g] = new MeshStandardMaterial({
        color: st.color,
        roughness: 0.55,
        metalness: 0.1,
        transparent: st.opacity < 1,
        opacity: st.opacity,
        depthWrite: st.opacity >= 1,
        side: st.opacity < 1 ? DoubleSide : FrontSide,
      });
    }

    this.bodyObjects = data.bodies.map((b) => {
      const obj = new Group();
      obj.name = b.name;
      obj.userData.group = b.group;
      for (const s of b.shapes) {
        const geom = shapeGeometry(s);
        if (!geom) continue;
        const mat = s.type === 'mesh' ? this.meshMaterial(b.group) : this.materials[b.group];
        const m = new Mesh(geom, mat);
        setPose(m, s.pose);
        if (b.group === 'scene') m.renderOrder = 1; // transparent after opaque
        obj.add(m);
      }
      this.scene.add(obj);
      return obj;
    });
    this.bodyIndex = new Map(data.bodies.map((b, i) => [b.name, i]));

    this.paths = new Group();
    this.lineMaterials = [];
    const leaderArm = data.summary.leader;
    for (const [arm, pts] of Object.entries(data.ee_paths)) {
      const g = new LineGeometry();
      g.setPositions(pts.flat());
      const mat = new LineMaterial({ color: pathColor(arm, leaderArm), linewidth: 3, worldUnits: false });
      this.lineMaterials.push(mat);
      const line = new Line2(g, mat);
      line.computeLineDistances();
      line.name = `ee_path/${arm}`;
      this.paths.add(line);
    }
    this.scene.add(this.paths);

    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.enableDamping = false;
    // A change between the controls' start and end is the user's (rotate, pan, zoom); from then on a
    // resize keeps the camera, until frameAll() (the frame button, key F) frames the motion again.
    this.userMoved = false;
    let interacting = false;
    this.controls.addEventListener('start', () => (interacting = true));
    this.controls.addEventListener('end', () => (interacting = false));
    this.controls.addEventListener('change', () => {
      if (interacting) this.userMoved = true;
      this.requestRender();
    });

    this.tmpA = new Quaternion();
    this.tmpB = new Quaternion();
    this.needsRender = true;
    this.setTime(data.t0);

    // resize() frames the motion (the camera has not been moved yet).
    this.resizeObserver = new ResizeObserver(() => this.resize());
    this.resizeObserver.observe(container);
    this.resize();
  }

  meshMaterial(group) {
    const key = `${group}/mesh`;
    if (!this.materials[key]) {
      this.materials[key] = this.materials[group].clone();
      this.materials[key].flatShading = true;
    }
    return this.materials[key];
  }

  /** Places every body at its (interpolated) world pose at time t. */
  setTime(t) {
    this.currentT = t;
    const { frames, bodies } = this.data;
    const n = frames.time.length;
    if (n === 0) {
      bodies.forEach((b, i) => setPose(this.bodyObjects[i], b.static_pose || [0, 0, 0, 1, 0, 0, 0]));
      this.requestRender();
      return;
    }
    const i = findInterval(frames.time, t);
    const j = Math.min(i + 1, n - 1);
    const span = frames.time[j] - frames.time[i];
    const a = span > 0 ? Math.min(Math.max((t - frames.time[i]) / span, 0), 1) : 0;
    const Pi = frames.poses[i];
    const Pj = frames.poses[j];
    for (let b = 0; b < bodies.length; ++b) {
      const p = Pi[b];
      const q = Pj[b];
      const obj = this.bodyObjects[b];
      obj.position.set(p[0] + a * (q[0] - p[0]), p[1] + a * (q[1] - p[1]), p[2] + a * (q[2] - p[2]));
      this.tmpA.set(p[4], p[5], p[6], p[3]);
      this.tmpB.set(q[4], q[5], q[6], q[3]);
      obj.quaternion.slerpQuaternions(this.tmpA, this.tmpB, a);
    }
    this.requestRender();
  }

  /** World position [x, y, z] of the named body's frame, or null. */
  bodyPosition(name) {
    const i = this.bodyIndex.get(name);
    if (i === undefined) return null;
    const p = this.bodyObjects[i].position;
    return [p.x, p.y, p.z];
  }

  setPathsVisible(v) {
    this.paths.visible = v;
    this.requestRender();
  }

  setSceneVisible(v) {
    this.bodyObjects.forEach((o) => {
      if (o.userData.group === 'scene') o.visible = v;
    });
    this.requestRender();
  }

  /**
   * Points on everything the motion sweeps: the corners of each moving body's shape bounds (arms,
   * grippers, held object) at up to kFrameSamples frames spread over the whole trajectory, and the
   * end-effector paths. Scene obstacles are left out: a table or a wall would otherwise set the scale.
   * Without moving bodies, the points of all bodies.
   */
  sweptPoints() {
    const { frames, bodies } = this.data;
    const nf = frames.time.length;
    const count = Math.min(nf, kFrameSamples);
    const samples = nf === 0 ? [null] : [...new Set(Array.from({ length: count }, (_, k) => Math.round((k * (nf - 1)) / Math.max(count - 1, 1))))];
    const moving = bodies.some((b) => b.group !== 'scene');
    const objects = this.bodyObjects.filter((o) => !moving || o.userData.group !== 'scene');
    const saveT = this.currentT;
    const points = [];
    const corner = new Vector3();
    for (const f of samples) {
      if (f !== null) this.setTime(frames.time[f]);
      for (const o of objects) {
        o.updateMatrixWorld(true);
        o.traverse((m) => {
          if (!m.isMesh) return;
          if (!m.geometry.boundingBox) m.geometry.computeBoundingBox();
          const { min, max } = m.geometry.boundingBox;
          for (let c = 0; c < 8; ++c) {
            corner.set(c & 1 ? max.x : min.x, c & 2 ? max.y : min.y, c & 4 ? max.z : min.z);
            points.push(corner.clone().applyMatrix4(m.matrixWorld));
          }
        });
      }
    }
    if (saveT !== undefined) this.setTime(saveT);
    for (const pts of Object.values(this.data.ee_paths)) for (const p of pts) points.push(new Vector3(p[0], p[1], p[2]));
    return points;
  }

  /**
   * Frames what the motion sweeps (sweptPoints): the camera looks along the fixed view direction and
   * stands as close as it can while every point projects inside kFill of the view's width and of its
   * height, centred; the tighter of the two is filled to kFill. Called on start, on resize while the
   * user has not moved the camera, and by frame().
   */
  frameAll() {
    if (!this.framePoints) this.framePoints = this.sweptPoints();
    let points = this.framePoints;
    if (points.length === 0) points = [new Vector3(-1, -1, 0), new Vector3(1, 1, 1)];
    const box = new Box3().setFromPoints(points);
    const c = box.getCenter(new Vector3());
    const back = kViewDirection.clone().normalize(); // from the target towards the camera
    const right = new Vector3().crossVectors(this.camera.up, back).normalize();
    const up = new Vector3().crossVectors(back, right);
    const ty = Math.tan((this.camera.fov * Math.PI) / 360);
    const ky = kFill * ty;
    const kx = kFill * ty * this.camera.aspect;
    // In camera axes a point (x, y, z) relative to c, seen from distance d with the target shifted by
    // (ox, oy), is inside the fraction iff |x - ox| <= kx (d - z) and |y - oy| <= ky (d - z). For each
    // axis the smallest feasible d is (max(x + k z) - min(x - k z)) / 2k, with the offset midway.
    const lim = { ax: -Infinity, bx: Infinity, ay: -Infinity, by: Infinity, z: -Infinity };
    const q = new Vector3();
    for (const p of points) {
      q.subVectors(p, c);
      const x = q.dot(right);
      const y = q.dot(up);
      const z = q.dot(back);
      lim.ax = Math.max(lim.ax, x + kx * z);
      lim.bx = Math.min(lim.bx, x - kx * z);
      lim.ay = Math.max(lim.ay, y + ky * z);
      lim.by = Math.min(lim.by, y - ky * z);
      lim.z = Math.max(lim.z, z);
    }
    const radius = Math.max(box.getBoundingSphere(new Sphere()).radius, 0.1);
    const d = Math.max((lim.ax - lim.bx) / (2 * kx), (lim.ay - lim.by) / (2 * ky), lim.z + 0.05 * radius);
    const target = c.clone().addScaledVector(right, (lim.ax + lim.bx) / 2).addScaledVector(up, (lim.ay + lim.by) / 2);
    this.camera.position.copy(target).addScaledVector(back, d);
    this.camera.near = Math.max(Math.min(d / 100, (d - lim.z) / 2), 0.001);
    this.camera.far = Math.max(d * 20, 10 * radius);
    this.camera.updateProjectionMatrix();
    this.controls.target.copy(target);
    this.controls.update();
    this.userMoved = false;
    // Ground grid big enough for the scene, centred below it.
    const size = Math.max(2, Math.ceil(4 * radius));
    this.grid.scale.setScalar(size / 4);
    this.grid.position.set(Math.round(c.x), Math.round(c.y), Math.min(0, box.min.z));
    this.requestRender();
  }

  /** The camera for the test hook: view-projection matrix (column-major), viewport size in CSS px. */
  cameraState() {
    this.camera.updateMatrixWorld();
    const m = new Matrix4().multiplyMatrices(this.camera.projectionMatrix, this.camera.matrixWorldInverse);
    const p = this.camera.position;
    const t = this.controls.target;
    return {
      viewProjection: m.elements.slice(),
      position: [p.x, p.y, p.z],
      target: [t.x, t.y, t.z],
      width: this.container.clientWidth,
      height: this.container.clientHeight,
      userMoved: this.userMoved,
    };
  }

  resize() {
    const w = Math.max(this.container.clientWidth, 1);
    const h = Math.max(this.container.clientHeight, 1);
    this.renderer.setSize(w, h, false);
    this.renderer.domElement.style.width = '100%';
    this.renderer.domElement.style.height = '100%';
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    for (const m of this.lineMaterials) m.resolution.set(w, h);
    if (!this.userMoved) this.frameAll();
    this.requestRender();
  }

  requestRender() {
    this.needsRender = true;
  }

  /** Renders if something changed since the last call. */
  renderIfNeeded() {
    if (!this.needsRender) return;
    this.needsRender = false;
    this.renderer.render(this.scene, this.camera);
  }
}
