// The animated 3D view (three.js): each segment's simple shape and axes placed at its
// pose, joint centres and body sensors on their segments, measured sensors with the error
// vectors between them; orientation sensors as axis triads. Left red, right green (as in
// Vicon's reports). World z is up. The camera follows the subject and has preset
// anatomical views; hovering a ball names it. Renders only when something changed (a new
// frame, the camera, an option), not in a loop.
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
  Raycaster,
  Scene,
  SphereGeometry,
  Vector2,
  Vector3,
  WebGLRenderer,
} from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

const COLORS = {
  background: 0xf3f5f8,
  left: 0xd9534f,
  right: 0x37a24b,
  other: 0x8a94a6,
  joint: 0xf2c94c,
  body: 0x1c7ed6,
  measured: 0xf08c00,
  calibrated: 0x7048e8,
  error: 0x111111,
  raw: 0x868e96,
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
  // A long trial's motion holds every frame_step-th frame (docs/report.md, "Size and
  // speed"): the 3D view shows the nearest of those.
  const step = motion.frame_step ?? 1;
  const at3 = (f) => Math.min(Math.ceil(nf / step) - 1, Math.round(f / step));
  const state = { renders: 0, available: false, errorScale: 10 };

  const legend = document.createElement('div');
  legend.className = 'legend';
  const hint = document.createElement('div');
  hint.className = 'hint';
  hint.textContent = 'drag: orbit · right-drag: pan · wheel: zoom · hover a ball for its name';
  const tip = document.createElement('div');
  tip.className = 'tip';
  tip.hidden = true;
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
  container.appendChild(tip);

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

  const camera = new PerspectiveCamera(35, 1, 0.01, 200);
  camera.up.set(0, 0, 1);
  const controls = new OrbitControls(camera, renderer.domElement);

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
  // Joint centres and body sensors ride on their segments (offsets from the model).
  const onSegment = (seg, p, material, radius) => {
    const m = new Mesh(sphere, material);
    m.scale.setScalar(radius);
    m.position.set(p[0], p[1], p[2]);
    segGroups[seg].add(m);
    return m;
  };
  const joints = model.joints.map((j) => onSegment(j.parent, j.centre_on_parent_m, jointMat, 0.02));
  const bodies = model.sensors.map((s) => onSegment(s.segment, s.position_on_segment_m, bodyMat, 0.009));
  const bodyWorld = model.sensors.map(() => new Vector3());
  const calibrated = calibrationMarks(data, segGroups, onSegment);
  model.joints.forEach((j, k) => (joints[k].userData.label = `joint ${j.name}`));
  model.sensors.forEach((s, k) => (bodies[k].userData.label = `${s.name} (on the model)`));
  const measured = model.sensors.map((s, i) => (motion.measured_sensors[i] ? ball(measMat, 0.009) : null));
  const positionSensors = model.sensors.map((s, i) => i).filter((i) => motion.measured_sensors[i]);
  // With --lowpass: the raw markers too (small, grey), the measured ones being filtered.
  const rawSeries = motion.raw_measured_sensors ?? [];
  const raw = model.sensors.map((s, i) => (rawSeries[i] ? ball(new MeshLambertMaterial({ color: COLORS.raw }), 0.006) : null));
  const errorLines = dynamicLines(positionSensors.length, COLORS.error);
  scene.add(errorLines.object);

  // Orientation sensors: a triad for the body sensor (full colour) and for the measured
  // orientation (pale), both at the body sensor, so the angle between them shows.
  const oriented = model.sensors.map((s, i) => i).filter((i) => model.sensors[i].orientation_on_segment);
  const bodyTriads = oriented.map((i) => {
    const t = axesTriad(TRIAD_LENGTH, 1.0);
    const [w, x, y, z] = model.sensors[i].orientation_on_segment;
    t.position.copy(bodies[i].position);
    t.quaternion.set(x, y, z, w);
    segGroups[model.sensors[i].segment].add(t);
    return t;
  });
  const measTriads = oriented.map((i) => (motion.measured_sensor_quats[i] ? addTo(scene, axesTriad(TRIAD_LENGTH * 1.3, 0.35)) : null));

  const dot = (c) => `<span class="dot" style="background:#${new Color(c).getHexString()}"></span>`;
  legend.innerHTML =
    `${dot(COLORS.left)}left ${dot(COLORS.right)}right ${dot(COLORS.other)}other segments (axes: red 1, green 2, blue 3)<br>` +
    `<span class="dot" style="background:#${new Color(COLORS.joint).getHexString()}"></span>joint centre` +
    `<span class="dot" style="background:#${new Color(COLORS.body).getHexString()}"></span>body sensor` +
    (positionSensors.length
      ? `<span class="dot" style="background:#${new Color(COLORS.measured).getHexString()}"></span>measured${data.lowpass_hz ? ` (low-pass ${data.lowpass_hz} Hz) ${dot(COLORS.raw)}raw` : ''} <span class="scale-note"></span>`
      : '') +
    (oriented.length ? '<br>triads: body sensor (strong) / measured (pale) orientation' : '') +
    (calibrated.length ? `<br>${dot(COLORS.calibrated)}calibrated joint centre and axis (calibration.json)` : '');

  const options = document.createElement('div');
  options.className = 'options';
  options.innerHTML =
    'view <button type="button" data-view="sagittal">sagittal</button><button type="button" data-view="frontal">frontal</button>' +
    '<button type="button" data-view="transverse">transverse</button><button type="button" data-view="oblique">3D</button>' +
    ' <label><input type="checkbox" class="follow" checked> follow</label>' +
    (positionSensors.length
      ? ' <label>error vectors <select class="error-scale"><option value="1">×1</option><option value="10" selected>×10</option><option value="100">×100</option></select></label>'
      : '');
  container.appendChild(options);
  const scaleSelect = options.querySelector('select.error-scale');
  if (scaleSelect) {
    scaleSelect.addEventListener('change', (e) => {
      state.errorScale = Number(e.target.value);
      update(timeline.frame);
    });
  }
  for (const b of options.querySelectorAll('button[data-view]')) b.addEventListener('click', () => setView(b.dataset.view));
  const follow = options.querySelector('input.follow');
  const scaleNote = legend.querySelector('.scale-note');

  const q = new Quaternion();
  const tmp = new Vector3();
  const placeSegments = segmentPlacer(data, segGroups);
  function update(frame) {
    const f = at3(frame);
    placeSegments(f);
    scene.updateMatrixWorld();
    for (let s = 0; s < bodies.length; s++) bodies[s].getWorldPosition(bodyWorld[s]);
    followSubject(frame);
    // Measured markers sit at body + scale × (measured − body): the error vector, magnified.
    positionSensors.forEach((s, n) => {
      const m = motion.measured_sensors[s];
      const bp = bodyWorld[s];
      const present = m[f * 3] !== null;
      measured[s].visible = present;
      if (present) {
        tmp.set(m[f * 3], m[f * 3 + 1], m[f * 3 + 2]).sub(bp).multiplyScalar(state.errorScale).add(bp);
        measured[s].position.copy(tmp);
        errorLines.set(n, bp, tmp);
      } else {
        errorLines.set(n, bp, bp);
      }
      const r = rawSeries[s];
      if (raw[s]) {
        raw[s].visible = r[f * 3] !== null;
        if (raw[s].visible) raw[s].position.copy(tmp.set(r[f * 3], r[f * 3 + 1], r[f * 3 + 2]).sub(bp).multiplyScalar(state.errorScale).add(bp));
      }
    });
    errorLines.commit();
    oriented.forEach((s, n) => {
      const pos = bodyWorld[s];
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

  // The subject: its root segment's origin now, and its size from its sensors and joints
  // in the first frame (a walk's bounds would make the subject tiny).
  const root = Math.max(0, model.segments.findIndex((sg) => sg.parent_joint < 0));
  const rootAt = (frame, out) => {
    const p = motion.segment_poses[root], f = at3(frame);
    return out.set(p[f * 7], p[f * 7 + 1], p[f * 7 + 2]);
  };
  const subjectSize = (() => {
    placeSegments(0);
    scene.updateMatrixWorld();
    const lo3 = new Vector3(Infinity, Infinity, Infinity), hi3 = new Vector3(-Infinity, -Infinity, -Infinity), w = new Vector3();
    for (const m of [...joints, ...bodies]) {
      m.getWorldPosition(w);
      lo3.min(w);
      hi3.max(w);
    }
    return Number.isFinite(lo3.x) ? Math.max(0.4, lo3.distanceTo(hi3)) : size;
  })();
  // The subject's forward (its root's 2-axis, as the model's feet point) and up (world z).
  const up = new Vector3(0, 0, 1);
  function forwardAt(frame) {
    const p = motion.segment_poses[root], f = at3(frame);
    const fw = new Vector3(0, 1, 0).applyQuaternion(q.set(p[f * 7 + 4], p[f * 7 + 5], p[f * 7 + 6], p[f * 7 + 3]));
    fw.z = 0;
    return fw.lengthSq() > 1e-6 ? fw.normalize() : new Vector3(0, 1, 0);
  }
  const lastRoot = new Vector3();
  rootAt(0, lastRoot);
  const rootNow = new Vector3();
  function followSubject(f) {
    rootAt(f, rootNow);
    if (follow.checked) {
      const d = rootNow.clone().sub(lastRoot);
      camera.position.add(d);
      controls.target.add(d);
      controls.update();
    }
    lastRoot.copy(rootNow);
  }
  function setView(name) {
    const f = timeline.frame;
    const fw = forwardAt(f);
    const side = new Vector3().crossVectors(fw, up).normalize();  // the subject's right
    const dist = subjectSize * 2.6;
    const target = rootAt(f, new Vector3());
    const dir = {
      sagittal: side,
      frontal: fw,
      transverse: up.clone().addScaledVector(fw, -0.02).normalize(),
      oblique: side.clone().multiplyScalar(0.5).addScaledVector(fw, 0.85).addScaledVector(up, 0.3).normalize(),
    }[name];
    controls.target.copy(target);
    camera.position.copy(target).addScaledVector(dir, dist);
    controls.update();
    lastRoot.copy(target);
    state.view = name;
    requestRender();
  }

  // Hover: the name of the ball under the pointer.
  const ray = new Raycaster();
  const pointer = new Vector2();
  const pickable = [...joints, ...bodies, ...measured.filter(Boolean), ...raw.filter(Boolean), ...calibrated];
  measured.forEach((m, k) => m && (m.userData.label = `${model.sensors[k].name} (measured${data.lowpass_hz ? ', filtered' : ''})`));
  raw.forEach((m, k) => m && (m.userData.label = `${model.sensors[k].name} (raw)`));
  let hoverQueued = false, hoverEvent = null;
  renderer.domElement.addEventListener('pointermove', (e) => {
    hoverEvent = e;
    if (hoverQueued) return;
    hoverQueued = true;
    requestAnimationFrame(() => {
      hoverQueued = false;
      const r = renderer.domElement.getBoundingClientRect();
      pointer.set(((hoverEvent.clientX - r.left) / r.width) * 2 - 1, -((hoverEvent.clientY - r.top) / r.height) * 2 + 1);
      ray.setFromCamera(pointer, camera);
      const hit = ray.intersectObjects(pickable, false).find((h) => h.object.visible);
      tip.hidden = !hit;
      if (hit) {
        tip.textContent = hit.object.userData.label;
        tip.style.left = `${hoverEvent.clientX - r.left + 12}px`;
        tip.style.top = `${hoverEvent.clientY - r.top + 8}px`;
      }
      state.hovered = hit ? hit.object.userData.label : null;
    });
  });
  renderer.domElement.addEventListener('pointerleave', () => (tip.hidden = true));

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
  setView('oblique');
  update(Math.min(timeline.frame, nf - 1));
  renderNow();

  // For tests and the curious: the last segment's world position as drawn now.
  // `rootNdc`: where the subject's root is on the canvas (-1..1 both ways).
  function probe() {
    const g = segGroups[segGroups.length - 1];
    g.updateMatrixWorld();
    camera.updateMatrixWorld();
    const ndc = rootAt(timeline.frame, new Vector3()).project(camera);
    return {
      frame: timeline.frame,
      renders: state.renders,
      position: g.getWorldPosition(new Vector3()).toArray(),
      rootNdc: [ndc.x, ndc.y],
      subjectSize,
      view: state.view,
      hovered: state.hovered ?? null,
      calibratedJoints: calibrated.length,
      cameraDirection: camera.position.clone().sub(controls.target).normalize().toArray(),
      forward: forwardAt(timeline.frame).toArray(),
    };
  }
  // For tests: the canvas position (CSS px) of sensor k's body ball now.
  function screenOfSensor(k) {
    const v = bodyWorld[k].clone().project(camera);
    const r = renderer.domElement.getBoundingClientRect();
    return [r.left + ((v.x + 1) / 2) * r.width, r.top + ((1 - v.y) / 2) * r.height];
  }
  return { state, probe, screenOfSensor, canvas: renderer.domElement, renderNow };
}

// Places every segment group at frame f: x y z qw qx qy qz per frame, or for a segment on
// its parent joint (motion.segment_on_parent_joint) qw qx qy qz, its origin where its
// joint centre meets the parent's: parent pose · centre_on_parent − R · centre_on_child.
function segmentPlacer(data, groups) {
  const { segments, joints } = data.model;
  const poses = data.motion.segment_poses;
  const onJoint = data.motion.segment_on_parent_joint ?? segments.map(() => false);
  const depth = (s) => (onJoint[s] ? 1 + depth(joints[segments[s].parent_joint].parent) : 0);
  const order = segments.map((_, s) => s).sort((a, b) => depth(a) - depth(b));
  const v = new Vector3();
  return (f) => {
    for (const s of order) {
      const p = poses[s], g = groups[s];
      if (!onJoint[s]) {
        g.position.set(p[f * 7], p[f * 7 + 1], p[f * 7 + 2]);
        g.quaternion.set(p[f * 7 + 4], p[f * 7 + 5], p[f * 7 + 6], p[f * 7 + 3]);
        continue;
      }
      const j = joints[segments[s].parent_joint], parent = groups[j.parent];
      g.quaternion.set(p[f * 4 + 1], p[f * 4 + 2], p[f * 4 + 3], p[f * 4]);
      g.position.copy(parent.position).add(v.set(...j.centre_on_parent_m).applyQuaternion(parent.quaternion));
      g.position.sub(v.set(...j.centre_on_child_m).applyQuaternion(g.quaternion));
    }
  };
}

// The calibration's joint centres (a ring-like ball) and functional axes (a line through
// the axis point), on their parent segments, from calibration.json's joints.
function calibrationMarks(data, segGroups, onSegment) {
  const joints = data.calibration && Array.isArray(data.calibration.joints) ? data.calibration.joints : [];
  const segIndex = (v) => (typeof v === 'number' ? v : data.model.segments.findIndex((s) => s.name === v));
  const material = new MeshLambertMaterial({ color: COLORS.calibrated, transparent: true, opacity: 0.7 });
  const marks = [];
  for (const j of joints) {
    const parent = segIndex(j.parent);
    const c = j.centre_parent_m;
    if (parent < 0 || parent >= segGroups.length || !Array.isArray(c) || c.length !== 3 || !c.every(Number.isFinite)) continue;
    const ball = onSegment(parent, c, material, 0.028);
    ball.userData.label = `calibrated centre of ${j.name}`;
    marks.push(ball);
    const axis = j.axis;
    if (axis && Array.isArray(axis.point_parent_m) && Array.isArray(axis.direction_parent)) {
      const p = new Vector3(...axis.point_parent_m), d = new Vector3(...axis.direction_parent).normalize().multiplyScalar(0.12);
      const geo = new BufferGeometry();
      geo.setAttribute('position', new BufferAttribute(new Float32Array([...p.clone().sub(d).toArray(), ...p.clone().add(d).toArray()]), 3));
      segGroups[parent].add(new LineSegments(geo, new LineBasicMaterial({ color: COLORS.calibrated })));
    }
  }
  return marks;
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
