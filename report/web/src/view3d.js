// The animated 3D view (three.js): each segment's simple shape placed at its pose,
// joint centres, body sensors (on the model) and measured sensors with the error
// vectors between them; orientation sensors as axis triads. World z is up. Renders only
// when something changed (a new frame, the camera, an option), not in a loop.
import {
  AmbientLight,
  BufferAttribute,
  BufferGeometry,
  Color,
  CylinderGeometry,
  DirectionalLight,
  GridHelper,
  Group,
  HemisphereLight,
  LineBasicMaterial,
  LineSegments,
  Mesh,
  MeshLambertMaterial,
  PerspectiveCamera,
  Quaternion,
  Scene,
  SphereGeometry,
  Vector3,
  WebGLRenderer,
} from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

const COLORS = {
  background: 0xf3f5f8,
  left: 0x4c7bd9,
  right: 0xd9534f,
  other: 0x8a94a6,
  joint: 0xf2c94c,
  body: 0x2f9e44,
  measured: 0xf08c00,
  error: 0x111111,
};
const TRIAD_LENGTH = 0.07;

// Left and right by the usual name prefixes (LThigh, l_femur, left_foot).
function segmentColor(name) {
  if (/^(L[A-Z_]|l_|left)/.test(name)) return COLORS.left;
  if (/^(R[A-Z_]|r_|right)/.test(name)) return COLORS.right;
  return COLORS.other;
}

function addTo(scene, object) {
  scene.add(object);
  return object;
}

// Whether this browser gives WebGL at all (three.js would throw without it).
function webglAvailable() {
  try {
    const c = document.createElement('canvas');
    return !!(c.getContext('webgl2') || c.getContext('webgl'));
  } catch {
    return false;
  }
}

export function createView(container, data, timeline) {
  const motion = data.motion;
  const model = data.model;
  const nf = data.time_s.length;
  const state = { renders: 0, available: false, errorScale: 10 };

  const legend = document.createElement('div');
  legend.className = 'legend';
  const hint = document.createElement('div');
  hint.className = 'hint';
  hint.textContent = 'drag: orbit · right-drag: pan · wheel: zoom';
  if (!webglAvailable()) {
    const msg = document.createElement('div');
    msg.className = 'unavailable';
    msg.textContent = 'The 3D view needs WebGL, which this browser has turned off. The plots below do not.';
    container.appendChild(msg);
    return { state, probe: () => null, canvas: null };
  }
  state.available = true;

  const renderer = new WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
  renderer.setClearColor(COLORS.background);
  container.appendChild(renderer.domElement);
  container.appendChild(legend);
  container.appendChild(hint);

  const scene = new Scene();
  scene.add(new HemisphereLight(0xffffff, 0x667080, 1.6));
  scene.add(new AmbientLight(0xffffff, 0.4));
  const sun = new DirectionalLight(0xffffff, 1.4);
  sun.position.set(2, -3, 4);
  scene.add(sun);

  // Bounds over the whole trial frame the camera and the floor grid.
  const b = motion.bounds_m;
  const lo = new Vector3(b[0], b[1], b[2]);
  const hi = new Vector3(b[3], b[4], b[5]);
  const centre = lo.clone().add(hi).multiplyScalar(0.5);
  const size = Math.max(hi.x - lo.x, hi.y - lo.y, hi.z - lo.z, 0.5);
  const floorZ = Math.min(0, lo.z);
  const grid = new GridHelper(Math.ceil(size * 2), Math.ceil(size * 2) * 4, 0xb8bfcc, 0xd7dce4);
  grid.rotation.x = Math.PI / 2;  // GridHelper lies in x-z; the world's floor is x-y
  grid.position.set(Math.round(centre.x), Math.round(centre.y), floorZ);
  scene.add(grid);
  scene.add(axesTriad(0.15, 1.0));

  const camera = new PerspectiveCamera(35, 1, 0.01, 100);
  camera.up.set(0, 0, 1);
  // From the front-right and a little above, near enough that the body fills the view.
  camera.position.set(centre.x + size * 0.85, centre.y - size * 1.45, centre.z + size * 0.35);
  const controls = new OrbitControls(camera, renderer.domElement);
  controls.target.copy(centre);
  controls.update();

  // Segments: one group per segment, moved to the segment's pose each frame.
  const segGroups = model.segments.map((seg) => {
    const g = new Group();
    const material = new MeshLambertMaterial({ color: segmentColor(seg.name) });
    for (const bone of seg.bones) {
      const a = new Vector3(bone[0], bone[1], bone[2]);
      const c = new Vector3(bone[3], bone[4], bone[5]);
      const len = a.distanceTo(c);
      const radius = Math.min(0.045, Math.max(0.014, 0.09 * len));
      const cyl = new Mesh(new CylinderGeometry(radius, radius * 0.8, len, 18), material);
      cyl.position.copy(a).add(c).multiplyScalar(0.5);
      cyl.quaternion.setFromUnitVectors(new Vector3(0, 1, 0), c.clone().sub(a).normalize());
      g.add(cyl);
    }
    g.add(axesTriad(0.05, 0.6));
    scene.add(g);
    return g;
  });

  const sphere = new SphereGeometry(1, 16, 12);
  const jointMat = new MeshLambertMaterial({ color: COLORS.joint });
  const bodyMat = new MeshLambertMaterial({ color: COLORS.body });
  const measMat = new MeshLambertMaterial({ color: COLORS.measured });
  const ball = (material, radius) => {
    const m = addTo(scene, new Mesh(sphere, material));
    m.scale.setScalar(radius);
    return m;
  };
  const joints = model.joints.map(() => ball(jointMat, 0.02));
  const bodies = model.sensors.map(() => ball(bodyMat, 0.009));
  const measured = model.sensors.map((s, i) => (motion.measured_sensors[i] ? ball(measMat, 0.009) : null));
  const positionSensors = model.sensors.map((s, i) => i).filter((i) => motion.measured_sensors[i]);
  const errorLines = dynamicLines(positionSensors.length, COLORS.error);
  scene.add(errorLines.object);

  // Orientation sensors: a triad for the body sensor (full colour) and for the measured
  // orientation (pale), both at the body sensor, so the angle between them shows.
  const oriented = model.sensors.map((s, i) => i).filter((i) => motion.body_sensor_quats[i]);
  const bodyTriads = oriented.map(() => addTo(scene, axesTriad(TRIAD_LENGTH, 1.0)));
  const measTriads = oriented.map((i) => (motion.measured_sensor_quats[i] ? addTo(scene, axesTriad(TRIAD_LENGTH * 1.3, 0.35)) : null));

  legend.innerHTML =
    `<span class="dot" style="background:#${new Color(COLORS.joint).getHexString()}"></span>joint centre` +
    `<span class="dot" style="background:#${new Color(COLORS.body).getHexString()}"></span>body sensor` +
    (positionSensors.length
      ? `<span class="dot" style="background:#${new Color(COLORS.measured).getHexString()}"></span>measured <span class="scale-note"></span>`
      : '') +
    (oriented.length ? '<br>triads: body sensor (strong) / measured (pale) orientation' : '');

  const options = document.createElement('div');
  options.className = 'options';
  if (positionSensors.length) {
    options.innerHTML =
      '<label>error vectors <select class="error-scale"><option value="1">×1</option><option value="10" selected>×10</option><option value="100">×100</option></select></label>';
    container.appendChild(options);
    options.querySelector('select').addEventListener('change', (e) => {
      state.errorScale = Number(e.target.value);
      update(timeline.frame);
    });
  }
  const scaleNote = legend.querySelector('.scale-note');

  const q = new Quaternion();
  const tmp = new Vector3();
  function update(f) {
    const poses = motion.segment_poses;
    for (let s = 0; s < segGroups.length; s++) {
      const p = poses[s];
      const k = f * 7;
      segGroups[s].position.set(p[k], p[k + 1], p[k + 2]);
      segGroups[s].quaternion.set(p[k + 4], p[k + 5], p[k + 6], p[k + 3]);
    }
    for (let j = 0; j < joints.length; j++) {
      const c = motion.joint_centres[j];
      joints[j].position.set(c[f * 3], c[f * 3 + 1], c[f * 3 + 2]);
    }
    for (let s = 0; s < bodies.length; s++) {
      const c = motion.body_sensors[s];
      bodies[s].position.set(c[f * 3], c[f * 3 + 1], c[f * 3 + 2]);
    }
    // Measured markers sit at body + scale × (measured − body): the error vector, magnified.
    positionSensors.forEach((s, n) => {
      const m = motion.measured_sensors[s];
      const bp = bodies[s].position;
      const present = m[f * 3] !== null;
      measured[s].visible = present;
      if (present) {
        tmp.set(m[f * 3], m[f * 3 + 1], m[f * 3 + 2]).sub(bp).multiplyScalar(state.errorScale).add(bp);
        measured[s].position.copy(tmp);
        errorLines.set(n, bp, tmp);
      } else {
        errorLines.set(n, bp, bp);
      }
    });
    errorLines.commit();
    oriented.forEach((s, n) => {
      const bq = motion.body_sensor_quats[s];
      const pos = bodies[s].position;
      bodyTriads[n].position.copy(pos);
      bodyTriads[n].quaternion.set(bq[f * 4 + 1], bq[f * 4 + 2], bq[f * 4 + 3], bq[f * 4]);
      const mq = motion.measured_sensor_quats[s];
      if (measTriads[n]) {
        const present = mq[f * 4] !== null;
        measTriads[n].visible = present;
        if (present) {
          measTriads[n].position.copy(pos);
          measTriads[n].quaternion.copy(q.set(mq[f * 4 + 1], mq[f * 4 + 2], mq[f * 4 + 3], mq[f * 4]));
        }
      }
    });
    if (scaleNote) scaleNote.textContent = state.errorScale === 1 ? '' : `(error ×${state.errorScale})`;
    requestRender();
  }

  let queued = false;
  function requestRender() {
    if (queued) return;
    queued = true;
    requestAnimationFrame(() => {
      queued = false;
      renderNow();
    });
  }
  function renderNow() {
    renderer.render(scene, camera);
    state.renders++;
  }
  function resize() {
    const w = Math.max(100, container.clientWidth);
    const h = Math.max(100, container.clientHeight);
    renderer.setSize(w, h, false);
    camera.aspect = w / h;
    camera.updateProjectionMatrix();
    requestRender();
  }
  new ResizeObserver(resize).observe(container);
  controls.addEventListener('change', requestRender);
  timeline.onChange(update);
  resize();
  update(Math.min(timeline.frame, nf - 1));
  renderNow();

  // For tests and the curious: the last segment's world position as drawn now.
  function probe() {
    const g = segGroups[segGroups.length - 1];
    g.updateMatrixWorld();
    return { frame: timeline.frame, renders: state.renders, position: g.getWorldPosition(new Vector3()).toArray() };
  }
  return { state, probe, canvas: renderer.domElement, renderNow };
}

// Three axis lines (red 1-axis, green 2-axis, blue 3-axis); `strength` < 1 pales them.
function axesTriad(length, strength) {
  const geo = new BufferGeometry();
  geo.setAttribute('position', new BufferAttribute(new Float32Array([0, 0, 0, length, 0, 0, 0, 0, 0, 0, length, 0, 0, 0, 0, 0, 0, length]), 3));
  const white = new Color(0xffffff);
  const cols = [0xe03131, 0xe03131, 0x2f9e44, 0x2f9e44, 0x1c7ed6, 0x1c7ed6].map((c) => new Color(c).lerp(white, 1 - strength));
  geo.setAttribute('color', new BufferAttribute(new Float32Array(cols.flatMap((c) => [c.r, c.g, c.b])), 3));
  return new LineSegments(geo, new LineBasicMaterial({ vertexColors: true }));
}

// n line segments whose end points change every frame.
function dynamicLines(n, color) {
  const positions = new Float32Array(Math.max(1, n) * 6);
  const geo = new BufferGeometry();
  const attr = new BufferAttribute(positions, 3);
  geo.setAttribute('position', attr);
  const object = new LineSegments(geo, new LineBasicMaterial({ color }));
  object.frustumCulled = false;  // the bounding sphere would be stale after every update
  return {
    object,
    set(i, a, b) {
      positions.set([a.x, a.y, a.z, b.x, b.y, b.z], i * 6);
    },
    commit() {
      attr.needsUpdate = true;
    },
  };
}
