// The 3D view: a skeleton of capsule bones and joint spheres over a ground grid, lit, with soft
// ground contacts (a disc under each point that darkens as the point nears the ground) so that
// height reads, orbit controls, and a camera that follows the root. A second figure can be drawn
// beside the first or over it as a ghost.
import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';

const UP = new THREE.Vector3(0, 1, 0);

// Whether WebGL is rendered in software (SwiftShader, llvmpipe: a headless browser, a VM, a
// remote desktop), asked of a throwaway context. Browsers that hide the renderer's name count
// as hardware.
function softwareRendered() {
  const gl = document.createElement('canvas').getContext('webgl2', { failIfMajorPerformanceCaveat: true });
  if (!gl) return true;
  const info = gl.getExtension('WEBGL_debug_renderer_info');
  const name = String(gl.getParameter(info ? info.UNMASKED_RENDERER_WEBGL : gl.RENDERER));
  const lose = gl.getExtension('WEBGL_lose_context');
  if (lose) lose.loseContext();
  return /swiftshader|llvmpipe|softpipe|software/i.test(name);
}

// The renderer's options: its canvas has the container's size before its context exists (every
// resize of a drawing buffer allocates it again), and it is antialiased unless WebGL is
// rendered in software, where the sample buffers cost more than the rest of the startup and
// four times the fill of every frame.
function rendererOptions(container) {
  // In CSS pixels: the renderer takes them as its size, then scales by the pixel ratio.
  const canvas = document.createElement('canvas');
  canvas.width = Math.max(1, container.clientWidth);
  canvas.height = Math.max(1, container.clientHeight);
  return { canvas, antialias: !softwareRendered(), powerPreference: 'high-performance' };
}

class Figure {
  // parents: each point's parent point (-1 for a root); scale: source units to metres.
  constructor(scene, parents, { color, opacity = 1, scale }) {
    this.parents = parents;
    this.scale = scale;
    this.offset = new THREE.Vector3();
    // Where the root stands over the ground in the first pose: each figure starts at the
    // origin (plus its offset), so that two clips from different places can be compared.
    this.origin = null;
    const bones = parents.map((p, i) => [p, i]).filter(([p]) => p >= 0);
    this.bones = bones;
    const transparent = opacity < 1;
    // Lambert (diffuse) shading: matte bones need no more, and its shader compiles in a third
    // less time than the physically based one on software WebGL.
    const material = new THREE.MeshLambertMaterial({
      color, transparent, opacity, depthWrite: !transparent,
    });
    const jointMaterial = new THREE.MeshLambertMaterial({
      color: new THREE.Color(color).offsetHSL(0, 0, -0.15), transparent, opacity,
      depthWrite: !transparent,
    });
    // A unit capsule along +y from 0 to 1, scaled per bone.
    const capsule = new THREE.CylinderGeometry(1, 1, 1, 10, 1, false).translate(0, 0.5, 0);
    this.boneMesh = new THREE.InstancedMesh(capsule, material, Math.max(1, bones.length));
    this.jointMesh = new THREE.InstancedMesh(new THREE.SphereGeometry(1, 12, 8), jointMaterial, parents.length);
    const contact = new THREE.MeshBasicMaterial({
      color: 0x000000, transparent: true, opacity: transparent ? 0.12 : 0.28, depthWrite: false,
    });
    this.contactMesh = new THREE.InstancedMesh(new THREE.CircleGeometry(1, 20).rotateX(-Math.PI / 2), contact, parents.length);
    this.contactMesh.renderOrder = 1;
    for (const mesh of [this.boneMesh, this.jointMesh, this.contactMesh]) {
      mesh.frustumCulled = false;
      mesh.instanceMatrix.setUsage(THREE.DynamicDrawUsage);
      scene.add(mesh);
    }
    this.points = parents.map(() => new THREE.Vector3());
    this.tmp = { m: new THREE.Matrix4(), q: new THREE.Quaternion(), s: new THREE.Vector3(), d: new THREE.Vector3(), p: new THREE.Vector3() };
    this.visible = true;
  }

  setVisible(visible) {
    this.visible = visible;
    this.boneMesh.visible = this.jointMesh.visible = this.contactMesh.visible = visible;
  }

  // positions: points x 3 in source units.
  setPose(positions, radius) {
    const { m, q, s, d } = this.tmp;
    const k = this.scale;
    if (!this.origin) this.origin = new THREE.Vector3(positions[0] * k, 0, positions[2] * k);
    for (let i = 0; i < this.points.length; ++i) {
      this.points[i].set(positions[3 * i] * k, positions[3 * i + 1] * k, positions[3 * i + 2] * k)
        .sub(this.origin).add(this.offset);
    }
    this.bones.forEach(([p, c], b) => {
      const a = this.points[p];
      d.subVectors(this.points[c], a);
      const length = d.length();
      if (length > 1e-9) q.setFromUnitVectors(UP, d.multiplyScalar(1 / length));
      else q.identity();
      s.set(radius * 0.55, Math.max(length, 1e-6), radius * 0.55);
      m.compose(a, q, s);
      this.boneMesh.setMatrixAt(b, m);
    });
    q.identity();
    for (let i = 0; i < this.points.length; ++i) {
      const r = this.parents[i] < 0 ? radius * 1.6 : radius;
      s.set(r, r, r);
      m.compose(this.points[i], q, s);
      this.jointMesh.setMatrixAt(i, m);
      // The contact disc: wide and dark near the ground, gone a metre up.
      const h = Math.max(0, this.points[i].y);
      const fade = Math.max(0, 1 - h / 0.6);
      const c = (0.05 + 0.07 * (1 - fade)) * fade;
      s.set(c, 1, c);
      m.compose(this.tmp.p.set(this.points[i].x, 0.001, this.points[i].z), q, s);
      this.contactMesh.setMatrixAt(i, m);
    }
    this.boneMesh.instanceMatrix.needsUpdate = true;
    this.jointMesh.instanceMatrix.needsUpdate = true;
    this.contactMesh.instanceMatrix.needsUpdate = true;
  }

  root() {
    return this.points[0];
  }
}

export class SkeletonView {
  // container: in the document and laid out, so that the canvas is made at its size once.
  constructor(container) {
    this.container = container;
    this.renderer = new THREE.WebGLRenderer(rendererOptions(container));
    this.renderer.setPixelRatio(Math.min(2, window.devicePixelRatio || 1));
    this.renderer.setClearColor(0xeef1f4);
    container.append(this.renderer.domElement);
    this.scene = new THREE.Scene();
    this.scene.fog = new THREE.Fog(0xeef1f4, 14, 40);
    this.camera = new THREE.PerspectiveCamera(40, 1, 0.05, 200);
    this.camera.position.set(2.3, 1.6, 3.1);
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.target.set(0, 0.9, 0);
    this.controls.enableDamping = false;
    this.controls.addEventListener('change', () => this.requestRender());
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x8a8f99, 1.6));
    const sun = new THREE.DirectionalLight(0xffffff, 1.6);
    sun.position.set(3, 6, 4);
    this.scene.add(sun);
    const grid = new THREE.GridHelper(40, 80, 0x9aa3ad, 0xc9cfd6);
    grid.material.transparent = true;
    grid.material.opacity = 0.9;
    this.grid = grid;
    this.scene.add(grid);
    const ground = new THREE.Mesh(new THREE.PlaneGeometry(400, 400).rotateX(-Math.PI / 2),
      new THREE.MeshBasicMaterial({ color: 0xe4e8ec }));
    ground.position.y = -0.002;
    this.scene.add(ground);
    this.figures = [];
    this.follow = true;
    this.followed = new THREE.Vector3();
    this.needsRender = true;
    this.resize = this.resize.bind(this);
    new ResizeObserver(this.resize).observe(container);
    this.resize();
  }

  // Resolves once the GPU has done every draw asked for so far (a WebGL2 fence, polled each
  // animation frame): when they are on screen, not only issued.
  whenDrawn() {
    const gl = this.renderer.getContext();
    const fence = gl.fenceSync(gl.SYNC_GPU_COMMANDS_COMPLETE, 0);
    gl.flush();
    return new Promise((resolve) => {
      const poll = () => {
        if (gl.getSyncParameter(fence, gl.SYNC_STATUS) === gl.SIGNALED) {
          gl.deleteSync(fence);
          resolve();
        } else {
          requestAnimationFrame(poll);
        }
      };
      poll();
    });
  }

  // Adds a figure; returns its index. scale: source units to metres.
  addFigure(parents, options) {
    this.figures.push(new Figure(this.scene, parents, options));
    return this.figures.length - 1;
  }

  setPose(index, positions) {
    const figure = this.figures[index];
    figure.setPose(positions, 0.022);
    this.requestRender();
  }

  // The first pose's root, over the ground, is where the figure starts (see Figure.origin).
  setOrigin(index, positions) {
    const f = this.figures[index];
    f.origin = new THREE.Vector3(positions[0] * f.scale, 0, positions[2] * f.scale);
  }

  setOffset(index, x) {
    this.figures[index].offset.set(x, 0, 0);
  }

  // The camera's target follows the first figure's root over the ground, keeping the orbit.
  followRoot() {
    if (!this.follow || this.figures.length === 0) return;
    const root = this.figures[0].root();
    const figures = this.figures.filter((f) => f.visible);
    const centre = new THREE.Vector3();
    for (const f of figures) centre.add(f.root());
    centre.multiplyScalar(1 / Math.max(1, figures.length));
    const target = new THREE.Vector3(centre.x, Math.max(0.5, root.y), centre.z);
    const delta = target.sub(this.controls.target);
    this.controls.target.add(delta);
    this.camera.position.add(delta);
    this.controls.update();
  }

  resize() {
    const width = Math.max(1, this.container.clientWidth);
    const height = Math.max(1, this.container.clientHeight);
    this.renderer.setSize(width, height, false);
    this.renderer.domElement.style.width = `${width}px`;
    this.renderer.domElement.style.height = `${height}px`;
    this.camera.aspect = width / height;
    this.camera.updateProjectionMatrix();
    this.requestRender();
  }

  requestRender() {
    this.needsRender = true;
  }

  // Draws if anything changed since the last draw.
  render() {
    if (!this.needsRender) return false;
    this.needsRender = false;
    this.followRoot();
    this.renderer.render(this.scene, this.camera);
    return true;
  }
}

// Source units to metres, from the skeleton's height in its first pose (a person ~1.7 m).
export function metresPerUnit(positions, points) {
  let lo = Infinity;
  let hi = -Infinity;
  for (let i = 0; i < points; ++i) {
    lo = Math.min(lo, positions[3 * i + 1]);
    hi = Math.max(hi, positions[3 * i + 1]);
  }
  const height = hi - lo;
  return height > 1e-6 ? 1.7 / height : 1;
}
