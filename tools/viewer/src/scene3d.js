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
    this.controls.addEventListener('change', () => this.requestRender());

    this.tmpA = new Quaternion();
    this.tmpB = new Quaternion();
    this.needsRender = true;
    this.setTime(data.t0);
    this.frameAll();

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

  /** Points the camera at everything (bodies over all frames and the paths). */
  frameAll() {
    const box = new Box3();
    const { frames } = this.data;
    const nf = frames.time.length;
    const samples = nf === 0 ? [null] : [0, Math.floor(nf / 2), nf - 1];
    const saveT = this.currentT;
    for (const f of samples) {
      if (f !== null) this.setTime(frames.time[f]);
      this.bodyObjects.forEach((o) => box.expandByObject(o));
    }
    if (saveT !== undefined) this.setTime(saveT);
    this.paths.children.forEach((l) => {
      l.geometry.computeBoundingBox();
      box.union(l.geometry.boundingBox);
    });
    if (box.isEmpty()) box.set(new Vector3(-1, -1, 0), new Vector3(1, 1, 1));
    const sphere = box.getBoundingSphere(new Sphere());
    const r = Math.max(sphere.radius, 0.1);
    const c = sphere.center;
    const d = r / Math.sin((this.camera.fov * Math.PI) / 360);
    const dir = new Vector3(1.5, -0.9, 0.9).normalize();
    this.camera.position.copy(c).addScaledVector(dir, d * 1.05);
    this.camera.near = Math.max(d / 100, 0.001);
    this.camera.far = d * 20;
    this.camera.updateProjectionMatrix();
    this.controls.target.copy(c);
    this.controls.update();
    // Ground grid big enough for the scene, centred below it.
    const size = Math.max(2, Math.ceil(4 * r));
    this.grid.scale.setScalar(size / 4);
    this.grid.position.set(Math.round(c.x), Math.round(c.y), Math.min(0, box.min.z));
    this.requestRender();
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
