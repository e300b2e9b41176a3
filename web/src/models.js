// The robots, the course and the ground as three.js objects, built in bomi's frame
// (x forward, y left, z up, metres). The caller puts them in a group that turns z-up
// into three's y-up.
import * as THREE from 'three';

// Lambert shading for the small shapes. The large surfaces (terrain, floor) fill most
// of the screen, and under software WebGL every lit pixel costs: their lighting is baked
// into vertex colours once (the same model three.js's Lambert uses) and drawn unlit.
const mat = (color, extra = {}) => new THREE.MeshLambertMaterial({ color, ...extra });

/** The scene's lights (bomi frame: the sun's direction points towards it, z up). */
export const LIGHT = {
  sky: 0xdfefff,
  ground: 0x4a5a3a,
  hemisphere: 1.4,
  sun: 1.6,
  sunDirection: new THREE.Vector3(50, -30, 100).normalize(),
};

const skyLinear = new THREE.Color(LIGHT.sky);
const groundLinear = new THREE.Color(LIGHT.ground);
const hemi = new THREE.Color();

/**
 * `colour` (linear) lit by LIGHT on a surface of unit normal `n` (bomi frame), in
 * place: what MeshLambertMaterial computes per pixel (sun irradiance max(0, n·l) plus
 * the hemisphere's mix of ground and sky, times albedo / π).
 */
function bake(colour, n) {
  const sun = LIGHT.sun * Math.max(0, n.dot(LIGHT.sunDirection));
  hemi.copy(groundLinear).lerp(skyLinear, 0.5 * n.z + 0.5).multiplyScalar(LIGHT.hemisphere);
  colour.r *= (sun + hemi.r) / Math.PI;
  colour.g *= (sun + hemi.g) / Math.PI;
  colour.b *= (sun + hemi.b) / Math.PI;
  return colour;
}

/** Rotates `obj` so that its local `from` axis points along `to` (bomi vectors). */
function align(obj, from, to) {
  const t = new THREE.Vector3(...to).normalize();
  obj.quaternion.setFromUnitVectors(new THREE.Vector3(...from).normalize(), t);
}

export function quadrotor() {
  const g = new THREE.Group();
  const body = new THREE.Mesh(new THREE.BoxGeometry(0.28, 0.28, 0.08), mat(0x30343c));
  g.add(body);
  for (const [x, y] of [[1, 1], [1, -1], [-1, 1], [-1, -1]]) {
    const arm = new THREE.Mesh(new THREE.BoxGeometry(0.34, 0.03, 0.02), mat(0x50555f));
    arm.position.set(0.12 * x, 0.12 * y, 0);
    arm.rotation.z = Math.atan2(y, x);
    g.add(arm);
    const rotor = new THREE.Mesh(new THREE.CylinderGeometry(0.11, 0.11, 0.01, 20), mat(x > 0 ? 0xe0572a : 0x8a93a6, { transparent: true, opacity: 0.8 }));
    rotor.rotation.x = Math.PI / 2;
    rotor.position.set(0.24 * x, 0.24 * y, 0.05);
    g.add(rotor);
  }
  return g;
}

export function fixedWing() {
  const g = new THREE.Group();
  const fuselage = new THREE.Mesh(new THREE.CylinderGeometry(0.07, 0.05, 1.2, 12), mat(0xe8e8ec));
  fuselage.rotation.z = Math.PI / 2;
  g.add(fuselage);
  const nose = new THREE.Mesh(new THREE.ConeGeometry(0.07, 0.2, 12), mat(0xe0572a));
  nose.rotation.z = -Math.PI / 2;
  nose.position.x = 0.7;
  g.add(nose);
  const wing = new THREE.Mesh(new THREE.BoxGeometry(0.25, 1.7, 0.025), mat(0x2d6cdf));
  wing.position.x = 0.1;
  g.add(wing);
  const tail = new THREE.Mesh(new THREE.BoxGeometry(0.15, 0.6, 0.02), mat(0x2d6cdf));
  tail.position.x = -0.52;
  g.add(tail);
  const fin = new THREE.Mesh(new THREE.BoxGeometry(0.16, 0.02, 0.22), mat(0xe0572a));
  fin.position.set(-0.53, 0, 0.11);
  g.add(fin);
  return g;
}

const Y_AXIS = new THREE.Vector3(0, 1, 0);

/** The arm: links between the joint origins the server sends, and the peg at the tip. */
export class Arm {
  constructor() {
    this.group = new THREE.Group();
    this.links = [];
    this.joints = [];
    const base = new THREE.Mesh(new THREE.CylinderGeometry(0.16, 0.2, 0.1, 24), mat(0x50555f));
    base.rotation.x = Math.PI / 2;
    base.position.z = 0.05;
    this.group.add(base);
    this.peg = new THREE.Mesh(new THREE.CylinderGeometry(0.008, 0.008, 1, 12), mat(0xc99a14));
    this.group.add(this.peg);
    this.a = new THREE.Vector3(); // scratch: no allocation per frame
    this.b = new THREE.Vector3();
  }

  /** Places the links along `points` (joint origins, then the tip). */
  update(points) {
    const n = points.length - 1;
    while (this.links.length < n) {
      const link = new THREE.Mesh(new THREE.CylinderGeometry(0.045, 0.045, 1, 16), mat(0xf0a020));
      const joint = new THREE.Mesh(new THREE.SphereGeometry(0.06, 16, 12), mat(0x30343c));
      this.links.push(link);
      this.joints.push(joint);
      this.group.add(link, joint);
    }
    const a = this.a;
    const b = this.b;
    for (let i = 0; i < n; i++) {
      a.fromArray(points[i]);
      b.fromArray(points[i + 1]);
      const last = i === n - 1;
      const mesh = last ? this.peg : this.links[i];
      this.links[i].visible = !last;
      const len = a.distanceTo(b);
      mesh.visible = len > 1e-6;
      mesh.position.copy(a).add(b).multiplyScalar(0.5);
      mesh.scale.set(1, Math.max(len, 1e-6), 1);
      if (len > 1e-6) mesh.quaternion.setFromUnitVectors(Y_AXIS, b.sub(a).normalize());
      this.joints[i].position.copy(a);
      this.joints[i].visible = len > 1e-6 || i === 0;
    }
  }
}

/**
 * Rolling terrain around the course, below its lowest gate: 32 × 32 quads (its hills
 * are tens of metres wide), lit once.
 */
export function terrain(centre, size) {
  const seg = 32;
  const geo = new THREE.PlaneGeometry(size, size, seg, seg);
  const pos = geo.attributes.position;
  const heights = [];
  for (let i = 0; i < pos.count; i++) {
    const x = pos.getX(i) + centre[0];
    const y = pos.getY(i) + centre[1];
    const h = 3 * Math.sin(x / 37) * Math.cos(y / 29) + 1.5 * Math.sin((x + y) / 13);
    const edge = Math.min(1, Math.hypot(pos.getX(i), pos.getY(i)) / (size / 2));
    pos.setZ(i, h + 25 * edge * edge);
    heights.push([h, edge]);
  }
  geo.computeVertexNormals();
  const normals = geo.attributes.normal;
  const colours = new Float32Array(3 * pos.count);
  const low = new THREE.Color(0x4f7d3a);
  const high = new THREE.Color(0x9c8a5a);
  const c = new THREE.Color();
  const n = new THREE.Vector3();
  heights.forEach(([h, edge], i) => {
    c.copy(low).lerp(high, Math.min(1, Math.max(0, (h + 4) / 9 + edge * 0.6)));
    bake(c, n.fromBufferAttribute(normals, i)).toArray(colours, 3 * i);
  });
  geo.setAttribute('color', new THREE.BufferAttribute(colours, 3));
  geo.deleteAttribute('normal');
  const mesh = new THREE.Mesh(geo, new THREE.MeshBasicMaterial({ vertexColors: true }));
  mesh.position.set(centre[0], centre[1], 0);
  return mesh;
}

/** The gates: rings facing their normal, on posts down to the ground. */
export function gates(course, ground) {
  const g = new THREE.Group();
  const rings = [];
  for (const gate of course.gate) {
    const r = gate.radius;
    const ring = new THREE.Mesh(new THREE.TorusGeometry(r, Math.max(0.05, r * 0.07), 8, 32), mat(0xff8c1a, { emissive: 0x331800 }));
    ring.position.set(...gate.center);
    align(ring, [0, 0, 1], gate.normal);
    g.add(ring);
    rings.push(ring);
    const postLen = gate.center[2] - r - ground;
    if (postLen > 0) {
      const post = new THREE.Mesh(new THREE.CylinderGeometry(0.06, 0.06, postLen, 8), mat(0x777777));
      post.rotation.x = Math.PI / 2;
      post.position.set(gate.center[0], gate.center[1], ground + postLen / 2);
      g.add(post);
    }
  }
  return { group: g, rings };
}

/** The peg-in-hole board: a block per hole with the hole's mouth marked. */
export function holes(course) {
  const g = new THREE.Group();
  const marks = [];
  for (const hole of course.hole) {
    const axis = new THREE.Vector3(...hole.axis).normalize();
    const block = new THREE.Mesh(new THREE.BoxGeometry(0.12, 0.12, 0.12), mat(0x8a6a45));
    const mouth = new THREE.Vector3(...hole.position);
    block.position.copy(mouth).addScaledVector(axis, 0.06);
    align(block, [0, 0, 1], hole.axis);
    g.add(block);
    const mark = new THREE.Mesh(new THREE.TorusGeometry(0.02, 0.006, 8, 24), mat(0x1e8e3e, { emissive: 0x0a3010 }));
    mark.position.copy(mouth);
    align(mark, [0, 0, 1], hole.axis);
    g.add(mark);
    marks.push(mark);
  }
  const floorColour = bake(new THREE.Color(0xb8bcc6), new THREE.Vector3(0, 0, 1));
  const floor = new THREE.Mesh(new THREE.PlaneGeometry(6, 6), new THREE.MeshBasicMaterial({ color: floorColour }));
  g.add(floor);
  const grid = new THREE.GridHelper(6, 24, 0x888888, 0xa0a4ae);
  grid.rotation.x = Math.PI / 2;
  grid.position.z = 0.001;
  g.add(grid);
  return { group: g, marks };
}

/** Body-frame direction of a manoeuvre of DoF `name` with `sign`, and its words. */
export function manoeuvre(name, sign) {
  const s = sign >= 0 ? 1 : -1;
  const table = {
    forward: [[1, 0, 0], s > 0 ? 'forward' : 'backward'],
    lateral: [[0, 1, 0], s > 0 ? 'left' : 'right'],
    vertical: [[0, 0, 1], s > 0 ? 'up' : 'down'],
    yaw_rate: [[0, 1, 0], s > 0 ? 'turn left' : 'turn right'],
    roll: [[0, -1, 0.4], s > 0 ? 'bank right' : 'bank left'],
    pitch: [[0.3, 0, -1], s > 0 ? 'nose down' : 'nose up'],
    speed: [[1, 0, 0], s > 0 ? 'faster' : 'slower'],
    x: [[1, 0, 0], s > 0 ? 'forward' : 'back'],
    y: [[0, 1, 0], s > 0 ? 'left' : 'right'],
    z: [[0, 0, 1], s > 0 ? 'up' : 'down'],
    roll_rate: [[0, -1, 0], s > 0 ? 'roll' : 'roll back'],
    pitch_rate: [[0, 0, -1], s > 0 ? 'pitch' : 'pitch back'],
  };
  const [dir, words] = table[name] || [[1, 0, 0], name];
  return { dir: dir.map((v) => v * s), words };
}
