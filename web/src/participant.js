// The participant display: the robot in its scene, full screen — a course of gates
// over terrain for the drones, the arm with its peg and holes — with a third-person
// introduction, then the first-person view, an arrow showing each manoeuvre's
// direction during the imitation, and WebXR for a headset.
import * as THREE from 'three';
import { VRButton } from 'three/examples/jsm/webxr/VRButton.js';
import './style.css';
import { connect, stats } from './socket.js';
import * as models from './models.js';

const INTRO_S = 5;

const renderer = new THREE.WebGLRenderer({ antialias: false, powerPreference: 'high-performance' });
// Adaptive resolution: the pixel ratio drops (to MIN_RATIO at most) while the page
// renders under 50 fps, and comes back when there is headroom. A smooth frame rate
// matters more to a participant steering (or wearing a headset) than sharpness; under
// software WebGL every pixel costs, and a third of the resolution is what reaches
// about 55 fps on a loaded two-core machine.
const MAX_RATIO = Math.min(window.devicePixelRatio, 2);
const MIN_RATIO = 0.35;
let pixelRatio = Math.min(MAX_RATIO, 1);
renderer.setPixelRatio(pixelRatio);
renderer.setSize(window.innerWidth, window.innerHeight);
renderer.xr.enabled = true;
document.body.appendChild(renderer.domElement);
document.body.appendChild(VRButton.createButton(renderer));

const scene = new THREE.Scene();
scene.background = new THREE.Color(0x9ec9f0);
// Fog for the drones' course (depth over hundreds of metres); the arm's bench, a few
// metres across, has none (fog costs every pixel and would change nothing there).
const fog = new THREE.Fog(0x9ec9f0, 60, 500);
const L = models.LIGHT;
scene.add(new THREE.HemisphereLight(L.sky, L.ground, L.hemisphere));
const sun = new THREE.DirectionalLight(0xffffff, L.sun);

// bomi's frame is z-up; three's is y-up: everything lives in `world`.
const world = new THREE.Group();
world.rotation.x = -Math.PI / 2;
scene.add(world);
world.updateMatrixWorld();
// The sun shines from LIGHT's direction (bomi frame, turned into three's).
sun.position.copy(L.sunDirection).applyQuaternion(world.quaternion).multiplyScalar(100);
scene.add(sun);

// The camera sits in a rig that follows the robot (in XR the headset moves the camera
// inside the rig).
const rig = new THREE.Group();
const camera = new THREE.PerspectiveCamera(70, window.innerWidth / window.innerHeight, 0.02, 2000);
rig.add(camera);
scene.add(rig);

let content = null;
let robot = null;
let arm = null;
let targets = [];
let sceneKey = '';
let session = null;
let state = null;
let activity = 'idle';
let activitySince = performance.now();
const arrow = new THREE.ArrowHelper(new THREE.Vector3(1, 0, 0), new THREE.Vector3(), 1.5, 0xffd400, 0.45, 0.3);
arrow.visible = false;
world.add(arrow);

function build(s) {
  const key = `${s.robot}|${s.scene.course.name}`;
  if (key === sceneKey) return;
  sceneKey = key;
  if (content) world.remove(content);
  content = new THREE.Group();
  world.add(content);
  robot = null;
  arm = null;
  colouredFor = NaN;
  const course = s.scene.course;
  if (s.scene.task === 'gates') {
    const xs = course.gate.map((g) => g.center[0]).concat(course.start.position[0]);
    const ys = course.gate.map((g) => g.center[1]).concat(course.start.position[1]);
    const centre = [(Math.min(...xs) + Math.max(...xs)) / 2, (Math.min(...ys) + Math.max(...ys)) / 2];
    const span = Math.max(Math.max(...xs) - Math.min(...xs), Math.max(...ys) - Math.min(...ys));
    const ground = Math.min(0, ...course.gate.map((g) => g.center[2] - g.radius)) - 6;
    const land = models.terrain(centre, Math.max(400, span * 3));
    land.position.z = ground;
    content.add(land);
    const g = models.gates(course, ground);
    content.add(g.group);
    targets = g.rings;
    robot = s.scene.robot === 'fixed-wing' ? models.fixedWing() : models.quadrotor();
    content.add(robot);
    scene.background.set(0x9ec9f0);
    scene.fog = fog;
  } else {
    const h = models.holes(course);
    content.add(h.group);
    targets = h.marks;
    arm = new models.Arm();
    content.add(arm.group);
    scene.background.set(0xdde3ea);
    scene.fog = null;
  }
}

const hudMain = document.getElementById('hud-main');
const hudSub = document.getElementById('hud-sub');

connect('participant', {
  session: (msg) => {
    session = msg.session;
    if (msg.activity !== activity) {
      activity = msg.activity;
      activitySince = performance.now();
    }
    if (session) build(session);
  },
  state: (msg) => {
    state = msg;
  },
});

// Scratch objects: nothing is allocated per frame.
const v = new THREE.Vector3();
const look = new THREE.Vector3();
const bq = new THREE.Quaternion();
const q = new THREE.Quaternion();
const dir = new THREE.Vector3();
const ahead = new THREE.Vector3();
const identity = new THREE.Quaternion();
const worldQ = new THREE.Quaternion().setFromEuler(world.rotation);
// Camera axes in the body frame: looks along +x, up +z.
const fpvFix = new THREE.Quaternion().setFromRotationMatrix(
  new THREE.Matrix4().makeBasis(new THREE.Vector3(0, -1, 0), new THREE.Vector3(0, 0, 1), new THREE.Vector3(-1, 0, 0)),
);
// The target the gates or holes were last coloured for (they change colour only then).
let colouredFor;

function toThree(p, out) {
  return out.set(p[0], p[1], p[2]).applyQuaternion(worldQ);
}

function colourTargets(trial) {
  const target = trial ? trial.target : undefined;
  if (target === colouredFor) return;
  colouredFor = target;
  targets.forEach((t, i) => {
    const current = target === i;
    const done = target !== undefined && target !== null && i < target;
    t.material.emissive.setHex(current ? 0x22aa22 : done ? 0x000000 : 0x331800);
    t.material.color.setHex(done ? 0x777777 : current ? 0x44dd44 : 0xff8c1a);
  });
}

function place() {
  if (!state || !session) return;
  const p = state.pose.p;
  bq.fromArray(state.pose.q);
  if (robot) {
    robot.position.fromArray(p);
    robot.quaternion.copy(bq);
  }
  if (arm && state.links.length) arm.update(state.links);
  const trial = state.trial;
  colourTargets(trial);

  const elapsed = (performance.now() - activitySince) / 1000;
  const firstPerson = activity !== 'idle' && activity !== 'fitting' && elapsed > INTRO_S;
  const yaw = Math.atan2(2 * (bq.w * bq.z + bq.x * bq.y), 1 - 2 * (bq.y * bq.y + bq.z * bq.z));
  if (arm) {
    // The arm: watched from the operator's side; first person above the tool, looking
    // down along it at the peg and the holes.
    if (firstPerson) {
      rig.position.copy(toThree([p[0] - 0.12, p[1] - 0.08, p[2] + 0.55], v));
      toThree(p, look);
    } else {
      rig.position.copy(toThree([-1.6, -1.9, 1.6], v));
      toThree([0.6, 0, 0.4], look);
    }
    rig.quaternion.identity();
    camera.position.set(0, 0, 0);
    if (!renderer.xr.isPresenting) camera.lookAt(look);
  } else if (firstPerson) {
    // On board: the camera is the robot's.
    rig.position.copy(toThree([p[0], p[1], p[2] + 0.1], v));
    q.copy(worldQ).multiply(bq).multiply(fpvFix);
    rig.quaternion.copy(q);
    if (!renderer.xr.isPresenting) camera.quaternion.identity();
  } else {
    // Third person: behind and above, along the heading.
    const back = 7;
    rig.position.copy(toThree([p[0] - back * Math.cos(yaw), p[1] - back * Math.sin(yaw), p[2] + 2.5], v));
    rig.quaternion.identity();
    if (!renderer.xr.isPresenting) camera.lookAt(toThree(p, look));
  }
  if (robot) robot.visible = !firstPerson;

  // The manoeuvre's arrow, in front of the robot (or at the arm's tip).
  const im = state.imitation;
  if (im && im.dof !== null) {
    const name = session.dofs[im.dof];
    const m = models.manoeuvre(name, im.sign);
    dir.fromArray(m.dir).normalize().applyQuaternion(arm ? identity : bq);
    ahead.fromArray(p);
    if (!arm) ahead.add(v.set(firstPerson ? 4 : 0, 0, firstPerson ? -0.3 : 1.2).applyQuaternion(bq));
    arrow.position.copy(ahead);
    arrow.setDirection(dir);
    arrow.setLength(arm ? 0.3 : 1.6, arm ? 0.1 : 0.45, arm ? 0.07 : 0.3);
    arrow.visible = true;
    hudMain.textContent = `${name} ${im.sign > 0 ? '+' : '−'} · ${m.words}`;
    hudSub.textContent = `repetition ${im.rep + 1} · ${im.t.toFixed(0)} / ${im.duration.toFixed(0)} s`;
  } else {
    arrow.visible = false;
    if (im) {
      hudMain.textContent = 'rest';
      hudSub.textContent = `repetition ${im.rep + 1} · ${im.t.toFixed(0)} / ${im.duration.toFixed(0)} s`;
    } else if (trial) {
      hudMain.textContent = trial.calibrating ? 'stay at rest…' : `${session.scene.task === 'gates' ? 'gate' : 'hole'} ${trial.target === null ? 'done' : `${trial.target + 1} / ${trial.targets}`}`;
      hudSub.textContent = `${trial.t.toFixed(1)} s · ${trial.hits} / ${trial.targets}`;
    } else {
      hudMain.textContent = session ? `${session.robot}` : 'bomi studio';
      hudSub.textContent = activity === 'fitting' ? 'fitting your interface…' : 'waiting for the operator';
    }
  }
}

// Frames per second, over one-second windows (read by the end-to-end test).
let frames = 0;
let fpsStart = performance.now();
stats.fps = 0;
stats.frames = 0;

renderer.setAnimationLoop(() => {
  place();
  renderer.render(scene, camera);
  frames += 1;
  stats.frames += 1;
  const now = performance.now();
  if (now - fpsStart >= 1000) {
    stats.fps = (frames * 1000) / (now - fpsStart);
    const next = stats.fps < 50 ? Math.max(MIN_RATIO, pixelRatio * 0.8) : stats.fps > 58 ? Math.min(MAX_RATIO, pixelRatio * 1.1) : pixelRatio;
    if (Math.abs(next - pixelRatio) > 0.01 && !renderer.xr.isPresenting) {
      pixelRatio = next;
      renderer.setPixelRatio(pixelRatio);
    }
    stats.pixelRatio = pixelRatio;
    stats.drawCalls = renderer.info.render.calls;
    stats.triangles = renderer.info.render.triangles;
    frames = 0;
    fpsStart = now;
  }
});

window.addEventListener('resize', () => {
  camera.aspect = window.innerWidth / window.innerHeight;
  camera.updateProjectionMatrix();
  renderer.setSize(window.innerWidth, window.innerHeight);
});
