// A 3-D skeleton player on one <canvas>: bones are cylinders from each joint to its parent,
// joints are small spheres, over a ground grid, with orbit controls. Poses come from
// GET /api/.../poses (frame-major joint positions in file units); they are turned to y-up once
// on load so the scene, the grid and the camera never need to know the file's up axis.
// The player renders on demand (a frame change or a camera move), not in a loop, so two idle
// players cost nothing.

import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';

// Radii as fractions of the skeleton's size in its first frame (not of the whole motion's box,
// or a long walk would get thick bones and a squat thin ones).
const kBoneRadius = 0.022;
const kJointRadius = 0.03;
const kUnitY = new THREE.Vector3(0, 1, 0);

// Returns a copy of positions with the file's up axis mapped to +y (right-handed rotations).
// A marker gap arrives as null (JSON has no NaN) and stays NaN: it is hidden, not put at 0.
function toYUp(positions, up) {
  const out = new Float32Array(positions.length);
  const value = (v) => (v === null ? NaN : v);
  for (let i = 0; i < positions.length; i += 3) {
    const x = value(positions[i]), y = value(positions[i + 1]), z = value(positions[i + 2]);
    if (up === 'z') {
      out[i] = x; out[i + 1] = z; out[i + 2] = -y;
    } else if (up === 'x') {
      out[i] = -y; out[i + 1] = x; out[i + 2] = z;
    } else {
      out[i] = x; out[i + 1] = y; out[i + 2] = z;
    }
  }
  return out;
}

export class SkeletonPlayer {
  // color: the bones' colour (CSS hex), so query and match are told apart at a glance.
  constructor(canvas, { color = '#3b6fb6' } = {}) {
    this.canvas = canvas;
    this.color = new THREE.Color(color);
    this.motion = null;
    this.frame = 0;
    this.renderer = new THREE.WebGLRenderer({
      canvas,
      antialias: true,
      // Kept so the test (and a user's "save image") can read the pixels after a render.
      preserveDrawingBuffer: true,
    });
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
    this.renderer.setClearColor(0xf4f5f7, 1);
    this.scene = new THREE.Scene();
    this.camera = new THREE.PerspectiveCamera(40, 1, 0.01, 1000);
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x8a8f99, 2.2));
    const sun = new THREE.DirectionalLight(0xffffff, 1.4);
    sun.position.set(1, 2, 1.5);
    this.scene.add(sun);
    this.controls = new OrbitControls(this.camera, canvas);
    this.controls.addEventListener('change', () => this.render());
    this.group = new THREE.Group();
    this.scene.add(this.group);
    this.matrix = new THREE.Matrix4();
    this.quaternion = new THREE.Quaternion();
    this.scale = new THREE.Vector3();
    this.a = new THREE.Vector3();
    this.b = new THREE.Vector3();
    this.mid = new THREE.Vector3();
    this.dir = new THREE.Vector3();
    this.resize();
    new ResizeObserver(() => this.resize()).observe(canvas);
  }

  resize() {
    const width = Math.max(1, this.canvas.clientWidth);
    const height = Math.max(1, this.canvas.clientHeight);
    this.renderer.setSize(width, height, false);
    this.camera.aspect = width / height;
    this.camera.updateProjectionMatrix();
    this.render();
  }

  clear() {
    for (const child of [...this.group.children]) {
      this.group.remove(child);
      child.geometry?.dispose();
      child.material?.dispose();
    }
    this.motion = null;
    this.bones = null;
    this.joints = null;
    this.render();
  }

  // poses: {joints: [{name, parent}], frames, fps, up, positions}.
  setMotion(poses) {
    this.clear();
    const jointCount = poses.joints.length;
    const frames = poses.frames;
    if (!jointCount || !frames || poses.positions.length < frames * jointCount * 3) {
      throw new Error(`poses of ${poses.name}: ${poses.positions.length} numbers for ` +
        `${frames} frames of ${jointCount} joints`);
    }
    const positions = toYUp(poses.positions, poses.up || 'y');
    const parents = poses.joints.map((joint) => joint.parent);
    const box = new THREE.Box3();
    const point = new THREE.Vector3();
    for (let i = 0; i < frames * jointCount * 3; i += 3) {
      point.set(positions[i], positions[i + 1], positions[i + 2]);
      if (Number.isFinite(point.x + point.y + point.z)) box.expandByPoint(point);
    }
    const size = box.getSize(new THREE.Vector3());
    const pose = new THREE.Box3();
    for (let i = 0; i < jointCount * 3; i += 3) {
      point.set(positions[i], positions[i + 1], positions[i + 2]);
      if (Number.isFinite(point.x + point.y + point.z)) pose.expandByPoint(point);
    }
    const poseSize = pose.isEmpty() ? size : pose.getSize(new THREE.Vector3());
    const scale = Math.max(poseSize.x, poseSize.y, poseSize.z, 1e-6);
    this.motion = { name: poses.name, frames, jointCount, positions, parents, box, scale };

    const material = new THREE.MeshStandardMaterial({ color: this.color, roughness: 0.55 });
    const boneGeometry = new THREE.CylinderGeometry(1, 1, 1, 10);
    const boneCount = parents.filter((p) => p >= 0).length;
    this.bones = new THREE.InstancedMesh(boneGeometry, material, Math.max(boneCount, 1));
    this.bones.count = boneCount;
    this.boneJoints = parents.map((p, j) => (p >= 0 ? j : -1)).filter((j) => j >= 0);
    const jointMaterial = new THREE.MeshStandardMaterial({ color: 0x3d434d, roughness: 0.4 });
    this.joints = new THREE.InstancedMesh(new THREE.SphereGeometry(1, 14, 10), jointMaterial,
      jointCount);
    // Instances move every frame; bounds computed once would cull a skeleton that walked away.
    this.bones.frustumCulled = false;
    this.joints.frustumCulled = false;
    this.group.add(this.bones, this.joints);

    // The ground grid at the lowest point, a little wider than the ground the motion covers.
    const extent = Math.max(size.x, size.z, size.y) * 1.6;
    const grid = new THREE.GridHelper(extent, 16, 0x9aa1ad, 0xd0d4db);
    const center = box.getCenter(new THREE.Vector3());
    grid.position.set(center.x, box.min.y, center.z);
    this.group.add(grid);

    this.frameCamera();
    this.setFrame(0);
  }

  // Frames the whole motion's bounding box (all frames), seen from the front-right and above.
  frameCamera() {
    const { box } = this.motion;
    const center = box.getCenter(new THREE.Vector3());
    const radius = Math.max(box.getBoundingSphere(new THREE.Sphere()).radius, 1e-3);
    const fov = THREE.MathUtils.degToRad(this.camera.fov);
    const fit = Math.min(fov, 2 * Math.atan(Math.tan(fov / 2) * this.camera.aspect));
    // The bounding sphere is loose around a box; 0.85 of its fitting distance still shows it all.
    const distance = (radius / Math.sin(fit / 2)) * 0.85;
    const direction = new THREE.Vector3(0.55, 0.35, 1).normalize();
    this.camera.position.copy(center).addScaledVector(direction, distance);
    this.camera.near = distance / 100;
    this.camera.far = distance * 100;
    this.camera.updateProjectionMatrix();
    this.controls.target.copy(center);
    this.controls.update();
  }

  // Shows frame f (clamped to the motion).
  setFrame(f) {
    if (!this.motion) return;
    const { frames, jointCount, positions, parents, scale } = this.motion;
    const frame = Math.max(0, Math.min(frames - 1, Math.round(f)));
    this.frame = frame;
    const base = frame * jointCount * 3;
    const jointRadius = scale * kJointRadius;
    const boneRadius = scale * kBoneRadius;
    for (let j = 0; j < jointCount; j++) {
      const i = base + j * 3;
      this.a.set(positions[i], positions[i + 1], positions[i + 2]);
      const known = Number.isFinite(this.a.x + this.a.y + this.a.z);
      if (!known) this.a.set(0, 0, 0);
      this.scale.setScalar(known ? jointRadius : 0);
      this.matrix.compose(this.a, this.quaternion.identity(), this.scale);
      this.joints.setMatrixAt(j, this.matrix);
    }
    this.boneJoints.forEach((j, k) => {
      const i = base + j * 3;
      const p = base + parents[j] * 3;
      this.a.set(positions[i], positions[i + 1], positions[i + 2]);
      this.b.set(positions[p], positions[p + 1], positions[p + 2]);
      this.dir.subVectors(this.a, this.b);
      let length = this.dir.length();
      this.mid.addVectors(this.a, this.b).multiplyScalar(0.5);
      if (!Number.isFinite(length)) {
        length = 0; // a gap at either end: no bone this frame
        this.mid.set(0, 0, 0);
        this.quaternion.identity();
      } else if (length > 1e-9) {
        this.quaternion.setFromUnitVectors(kUnitY, this.dir.divideScalar(length));
      } else {
        this.quaternion.identity();
      }
      this.scale.set(boneRadius, length, boneRadius);
      this.matrix.compose(this.mid, this.quaternion, this.scale);
      this.bones.setMatrixAt(k, this.matrix);
    });
    this.joints.instanceMatrix.needsUpdate = true;
    this.bones.instanceMatrix.needsUpdate = true;
    this.render();
  }

  render() {
    this.renderer.render(this.scene, this.camera);
  }

  // How many joints the player draws now (0 without a motion): the test's check that a
  // skeleton is really on screen.
  jointCount() {
    return this.motion && this.joints ? this.joints.count : 0;
  }
}
