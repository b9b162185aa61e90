// The endoscan viewer: one WebSocket (/ws) brings the camera (AR) view, the mosaic, the fused
// cloud, the surface and the scan status; a click on the camera view sends a scan request.
// Binary messages: 1 byte channel, a float64 stamp (ms), the payload (JPEG or float32 x y z grey).
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

const CAMERA = 1, MOSAIC = 2, FUSION = 3, SURFACE = 4;
const state = { frames: { camera: 0, mosaic: 0 }, points: { fusion: 0, surface: 0 }, status: null, notices: [],
                paintDelayMs: [], connected: false };
window.viewerState = state;  // for the browser tests

const cameraCanvas = document.getElementById('camera');
const mosaicCanvas = document.getElementById('mosaic');

function drawJpeg(canvas, bytes, onDrawn, onFailed) {
  const blob = new Blob([bytes], { type: 'image/jpeg' });
  createImageBitmap(blob).then((bitmap) => {
    if (canvas.width !== bitmap.width || canvas.height !== bitmap.height) {
      canvas.width = bitmap.width;
      canvas.height = bitmap.height;
    }
    canvas.getContext('2d').drawImage(bitmap, 0, 0);
    bitmap.close();
    onDrawn();
  }).catch(() => onFailed && onFailed());
}

// The 3-D scene: the surface in its colours, the fused mosaics in grey on top.
const container = document.getElementById('scene');
let renderer = null;  // without WebGL the 2-D views still work
try {
  renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setSize(container.clientWidth, container.clientHeight);
  container.appendChild(renderer.domElement);
} catch (e) {
  container.textContent = `no WebGL in this browser: ${e.message}`;
}
state.webgl = renderer !== null;
const scene = new THREE.Scene();
const view = new THREE.PerspectiveCamera(50, container.clientWidth / container.clientHeight, 0.0001, 10);
view.up.set(0, -1, 0);  // the camera frame: y down
view.position.set(0, 0, 0);
const controls = new OrbitControls(view, renderer ? renderer.domElement : container);
const clouds = {};

function setCloud(name, floats, size) {
  const n = floats.length / 4;
  const positions = new Float32Array(n * 3);
  const colours = new Float32Array(n * 3);
  for (let i = 0; i < n; i++) {
    positions.set(floats.subarray(4 * i, 4 * i + 3), 3 * i);
    const g = floats[4 * i + 3] / 255;
    colours.set(name === 'fusion' ? [g, g, g] : [0.55 * g + 0.2, 0.35 * g + 0.1, 0.35 * g + 0.1], 3 * i);
  }
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.BufferAttribute(positions, 3));
  geometry.setAttribute('color', new THREE.BufferAttribute(colours, 3));
  geometry.computeBoundingSphere();
  if (clouds[name]) { scene.remove(clouds[name]); clouds[name].geometry.dispose(); }
  clouds[name] = new THREE.Points(geometry, new THREE.PointsMaterial({ size, vertexColors: true }));
  scene.add(clouds[name]);
  state.points[name] = n;
  if (name === 'surface' && geometry.boundingSphere) {
    const c = geometry.boundingSphere.center;
    controls.target.copy(c);
    view.position.set(c.x, c.y, c.z - 3 * geometry.boundingSphere.radius);
    controls.update();
  }
}

function animate() {
  requestAnimationFrame(animate);
  controls.update();
  if (renderer) renderer.render(scene, view);
}
animate();

function onBinary(buffer) {
  const bytes = new Uint8Array(buffer);
  const stamp = new DataView(buffer).getFloat64(1, true);
  const payload = bytes.subarray(9);
  if (bytes[0] === CAMERA) {
    drawJpeg(cameraCanvas, payload, () => {
      ack('camera');
      state.frames.camera++;
      state.paintDelayMs.push(Date.now() - stamp);
      if (state.paintDelayMs.length > 2000) state.paintDelayMs.shift();
    }, () => ack('camera'));
  } else if (bytes[0] === MOSAIC) {
    drawJpeg(mosaicCanvas, payload, () => { ack('mosaic'); state.frames.mosaic++; }, () => ack('mosaic'));
  } else if (bytes[0] === FUSION || bytes[0] === SURFACE) {
    const floats = new Float32Array(buffer.slice(9));
    setCloud(bytes[0] === FUSION ? 'fusion' : 'surface', floats, bytes[0] === FUSION ? 0.00002 : 0.0002);
  }
}

function onText(text) {
  const message = JSON.parse(text);
  if (message.type === 'status') {
    state.status = message;
    const pct = (100 * message.coverage).toFixed(1);
    document.getElementById('status').textContent =
      `${message.state} ${message.region_id} wp ${message.waypoint_index}/${message.waypoint_count} coverage ${pct}% ` +
      `${message.in_contact ? 'contact' : ''} ${message.message}`;
  } else if (message.type === 'notice') {
    state.notices.push(message.message);
    document.getElementById('notice').textContent = message.message;
  }
}

let socket = null;
// One image of each kind in flight: the server sends the next (the newest) after this.
function ack(channel) {
  if (socket && socket.readyState === WebSocket.OPEN) socket.send(`ack:${channel}`);
}
function connect() {
  socket = new WebSocket(`ws://${location.host}/ws`);
  socket.binaryType = 'arraybuffer';
  socket.onopen = () => { state.connected = true; document.getElementById('connection').textContent = 'live'; };
  socket.onclose = () => {
    state.connected = false;
    document.getElementById('connection').textContent = 'disconnected, retrying';
    setTimeout(connect, 1000);
  };
  socket.onmessage = (event) => (typeof event.data === 'string' ? onText(event.data) : onBinary(event.data));
}
connect();

// A click picks the target pixel of the left image (the canvas holds the image at its size).
cameraCanvas.addEventListener('click', (event) => {
  const rect = cameraCanvas.getBoundingClientRect();
  const u = (event.clientX - rect.left) * (cameraCanvas.width / rect.width);
  const v = (event.clientY - rect.top) * (cameraCanvas.height / rect.height);
  const pick = { type: 'pick', u, v, pattern: document.getElementById('pattern').value,
                 width_mm: parseFloat(document.getElementById('width').value) };
  if (socket && socket.readyState === WebSocket.OPEN) socket.send(JSON.stringify(pick));
});
