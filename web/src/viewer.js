// The 3D view: one three.js scene with the current surface, orbit controls, a headlight.
//
// Coordinates: the surface is drawn in its file's coordinates. Its vertices are stored
// relative to the bounding-box centre (float32 on the GPU loses digits far from the origin)
// and `this.surface` (a Group) is placed at that centre; anything drawn on the surface
// later (fields, curves, the quad mesh) goes into that group in the same local frame.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

const BACKGROUND = 0x1f2329;
const SURFACE_COLOR = 0xcfb89a;
const WIRE_COLOR = 0x1b1e22;
/** A hold longer than this no longer keeps frames back, milliseconds (see Viewer.hold). */
const MAX_HOLD_MS = 100;

export class Viewer {
  /** @param {HTMLElement} container  the viewer fills it and follows its size */
  constructor(container) {
    this.container = container;
    this.renderer = new THREE.WebGLRenderer({ antialias: true });
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio, 2));
    this.renderer.domElement.classList.add('viewport-canvas');
    container.append(this.renderer.domElement);

    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(BACKGROUND);

    this.camera = new THREE.PerspectiveCamera(40, 1, 0.01, 1000);
    this.camera.position.set(0, 0, 5);
    this.scene.add(this.camera);

    // Soft sky/ground fill plus a light that moves with the camera, so every side the user
    // turns towards is lit and the shading shows the shape.
    this.scene.add(new THREE.HemisphereLight(0xe8ecff, 0x2a2522, 0.55));
    const headlight = new THREE.DirectionalLight(0xffffff, 2.8);
    headlight.position.set(-1, 1.2, 0.8);
    this.camera.add(headlight);
    this.camera.add(headlight.target); // target at the camera's origin: light points along the view

    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.enableDamping = true;
    this.controls.dampingFactor = 0.12;
    this.controls.addEventListener('change', () => this.requestRender());

    this.surface = new THREE.Group();
    this.scene.add(this.surface);
    this.material = new THREE.MeshStandardMaterial({
      color: SURFACE_COLOR,
      roughness: 0.62,
      metalness: 0.0,
      side: THREE.DoubleSide, // open meshes show their inside
      // Push the filled triangles back a little so the wireframe draws on top of them cleanly.
      polygonOffset: true,
      polygonOffsetFactor: 1,
      polygonOffsetUnits: 1,
    });
    this.wireMaterial = new THREE.LineBasicMaterial({ color: WIRE_COLOR, transparent: true, opacity: 0.35 });
    this.mesh = null;
    this.wireframe = null;
    this.showWireframe = false;

    this.needsRender = true;
    /** requests in flight whose result the next frame should show (see hold) */
    this.holds = 0;
    /** when the holds began (the first of the ones running) */
    this.heldSince = 0;
    /** @type {(() => void)[]} present() calls waiting for the next frame that is drawn */
    this.drawnWaiters = [];
    this.resizeObserver = new ResizeObserver(() => this.resize());
    this.resizeObserver.observe(container);
    this.resize();
    // Draws on demand, in animation frames only: a frame when something changed or the camera
    // moves, unless a hold asks to wait for what is on its way.
    this.renderer.setAnimationLoop((now) => {
      if (this.controls.update()) this.needsRender = true;
      if (this.holds > 0 && now - this.heldSince < MAX_HOLD_MS) return;
      if (this.needsRender) this.render();
      for (const resolve of this.drawnWaiters.splice(0)) resolve();
    });
  }

  requestRender() {
    this.needsRender = true;
  }

  /**
   * Shows or hides `object`; asks for a frame only when that changes something.
   * @param {THREE.Object3D | null} object @param {boolean} on
   */
  setShown(object, on) {
    if (!object || object.visible === on) return;
    object.visible = on;
    this.requestRender();
  }

  render() {
    this.needsRender = false;
    this.renderer.render(this.scene, this.camera);
    this.container.dataset.triangles = String(this.renderer.info.render.triangles);
  }

  /**
   * No frame is drawn while `pending` runs (unless that takes more than MAX_HOLD_MS); the first
   * frame after it shows what it brought. For a request whose reply changes the view within
   * milliseconds (a slider move's level): with WebGL in software a frame of a large mesh holds
   * the main thread for hundreds of milliseconds (the compositor reads the canvas back and
   * waits for the GPU process to finish drawing it), and a frame of the old state that began
   * while the request was in flight held its reply up by that long. So while moves follow one
   * another faster than frames (a quick drag over many levels), the 3D view shows the level
   * the slider stops at (the counts and the diagram follow every move).
   * @param {Promise<unknown>} pending
   */
  hold(pending) {
    if (this.holds === 0) this.heldSince = performance.now();
    this.holds += 1;
    const release = () => {
      this.holds -= 1;
    };
    pending.then(release, release);
  }

  resize() {
    const width = Math.max(1, this.container.clientWidth);
    const height = Math.max(1, this.container.clientHeight);
    this.renderer.setSize(width, height, false);
    this.camera.aspect = width / height;
    this.camera.updateProjectionMatrix();
    this.requestRender();
  }

  /**
   * Replaces the shown surface and frames the camera on it. Resolves once a frame with the
   * new surface has been drawn.
   * @param {{positions: Float64Array, indices: Uint32Array}} mesh  #V*3 positions, #F*3 triangle indices
   */
  async showMesh({ positions, indices }) {
    this.clearMesh();

    const box = boundingBox(positions);
    const center = box.isEmpty() ? new THREE.Vector3() : box.getCenter(new THREE.Vector3());
    const local = new Float32Array(positions.length);
    for (let i = 0; i < positions.length; i += 3) {
      local[i] = positions[i] - center.x;
      local[i + 1] = positions[i + 1] - center.y;
      local[i + 2] = positions[i + 2] - center.z;
    }
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute('position', new THREE.BufferAttribute(local, 3));
    geometry.setAttribute('normal', new THREE.BufferAttribute(vertexNormals(local, indices), 3));
    geometry.setIndex(new THREE.BufferAttribute(indices, 1));
    geometry.computeBoundingSphere();

    this.surface.position.copy(center);
    this.mesh = new THREE.Mesh(geometry, this.material);
    this.surface.add(this.mesh);
    this.updateWireframe();
    if (!box.isEmpty()) this.frame(box);

    await this.present();
  }

  /**
   * Draws what changed (nothing if nothing did) in the next animation frame that is not held;
   * resolves in that frame, so the drawing is on screen once the browser has presented it.
   */
  async present() {
    await new Promise((resolve) => this.drawnWaiters.push(resolve));
  }

  /**
   * Draws what changed and waits until the frame that shows it has been committed: the GPU has
   * then taken in new buffers and drawn them (with WebGL in software the commit reads the canvas
   * back and waits for that; a task posted from the frame's animation callback runs after the
   * commit). main.js waits for this before a long worker request, so that the first frames of a
   * new mesh are not drawn while the worker computes: on a small machine (2 cores, WebGL in
   * software) they then held the main thread for seconds, at the start of every eigensolve.
   */
  async settle() {
    await this.present();
    await new Promise((resolve) => setTimeout(resolve, 0));
  }

  clearMesh() {
    if (this.wireframe) {
      this.surface.remove(this.wireframe);
      this.wireframe.geometry.dispose();
      this.wireframe = null;
    }
    if (this.mesh) {
      this.surface.remove(this.mesh);
      this.mesh.geometry.dispose();
      this.mesh = null;
      this.requestRender();
    }
    delete this.container.dataset.triangles;
  }

  /** @param {boolean} on */
  setWireframe(on) {
    this.showWireframe = on;
    this.updateWireframe();
  }

  updateWireframe() {
    const want = this.showWireframe && this.mesh !== null;
    if (want && !this.wireframe) {
      this.wireframe = new THREE.LineSegments(new THREE.WireframeGeometry(this.mesh.geometry), this.wireMaterial);
      this.surface.add(this.wireframe);
      this.requestRender();
    } else if (!want && this.wireframe) {
      this.surface.remove(this.wireframe);
      this.wireframe.geometry.dispose();
      this.wireframe = null;
      this.requestRender();
    }
  }

  /**
   * Looks at the box from the front, a little above and to the right, so that it fills
   * most of the view whatever the window's aspect ratio.
   * @param {THREE.Box3} box  in world coordinates
   */
  frame(box) {
    const sphere = box.getBoundingSphere(new THREE.Sphere());
    const radius = Math.max(sphere.radius, 1e-9);
    const halfFov = THREE.MathUtils.degToRad(this.camera.fov) / 2;
    const halfFovX = Math.atan(Math.tan(halfFov) * this.camera.aspect);
    // The bounding sphere is loose around most shapes: let it overlap the view's edge a bit.
    const distance = (radius / Math.sin(Math.min(halfFov, halfFovX))) * 0.85;
    const direction = new THREE.Vector3(0.6, 0.35, 1).normalize();

    this.camera.position.copy(sphere.center).addScaledVector(direction, distance);
    this.camera.near = distance / 100;
    this.camera.far = distance * 100;
    this.camera.updateProjectionMatrix();
    this.controls.target.copy(sphere.center);
    this.controls.minDistance = radius * 0.05;
    this.controls.maxDistance = distance * 20;
    this.controls.update();
    this.requestRender();
  }
}

/** @param {Float64Array} positions #V*3 @returns {THREE.Box3} */
function boundingBox(positions) {
  let minX = Infinity, minY = Infinity, minZ = Infinity, maxX = -Infinity, maxY = -Infinity, maxZ = -Infinity;
  for (let i = 0; i < positions.length; i += 3) {
    const x = positions[i], y = positions[i + 1], z = positions[i + 2];
    if (x < minX) minX = x;
    if (x > maxX) maxX = x;
    if (y < minY) minY = y;
    if (y > maxY) maxY = y;
    if (z < minZ) minZ = z;
    if (z > maxZ) maxZ = z;
  }
  return new THREE.Box3(new THREE.Vector3(minX, minY, minZ), new THREE.Vector3(maxX, maxY, maxZ));
}

/**
 * Area-weighted vertex normals, as BufferGeometry.computeVertexNormals makes them (the same
 * sums, in the same order and float32 rounding), in a plain loop: ~10x faster on a 100k-face mesh.
 * @param {Float32Array} p #V*3 positions @param {Uint32Array} index #F*3 @returns {Float32Array}
 */
export function vertexNormals(p, index) {
  const n = new Float32Array(p.length);
  for (let i = 0; i < index.length; i += 3) {
    const a = 3 * index[i], b = 3 * index[i + 1], c = 3 * index[i + 2];
    // (C - B) x (A - B)
    const cbx = p[c] - p[b], cby = p[c + 1] - p[b + 1], cbz = p[c + 2] - p[b + 2];
    const abx = p[a] - p[b], aby = p[a + 1] - p[b + 1], abz = p[a + 2] - p[b + 2];
    const x = cby * abz - cbz * aby, y = cbz * abx - cbx * abz, z = cbx * aby - cby * abx;
    n[a] += x; n[a + 1] += y; n[a + 2] += z;
    n[b] += x; n[b + 1] += y; n[b + 2] += z;
    n[c] += x; n[c + 1] += y; n[c + 2] += z;
  }
  for (let i = 0; i < n.length; i += 3) {
    const x = n[i], y = n[i + 1], z = n[i + 2];
    const length = Math.sqrt(x * x + y * y + z * z) || 1;
    n[i] = x / length; n[i + 1] = y / length; n[i + 2] = z / length;
  }
  return n;
}
