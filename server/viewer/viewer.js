// covplan's plan viewer: the job's plan.glb (core/plan/plan_scene.h names its nodes) in
// three.js, a storey filter, the stop list from plan.json, and the robots driving the plan,
// polled from /api/v1/.../sessions every 2 s. The token comes from the URL's fragment
// (#token=...) and goes out only as an Authorization header.
//
// For tests and scripts the page says how far it got on <body>: data-state (loading, ready,
// error), data-stop-count (stop markers in the scene), data-storey-count, data-robot-count;
// #status holds the error.
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

const body = document.body;
const statusBox = document.getElementById('status');
// The token leaves the address bar (and the history) at once; the tab keeps it for reloads.
const fromUrl = new URLSearchParams(location.hash.slice(1)).get('token');
if (fromUrl) {
  sessionStorage.setItem('covplan-token', fromUrl);
  history.replaceState(null, '', location.pathname + location.search);
}
const token = fromUrl || sessionStorage.getItem('covplan-token');
const headers = token ? { Authorization: 'Bearer ' + token } : {};
const jobPath = location.pathname.replace(/^\/viewer/, '');
const api = '/api/v1' + jobPath;

function fail(message) {
  body.dataset.state = 'error';
  statusBox.className = 'error';
  statusBox.textContent = message;
}

async function fetchOk(url, as) {
  const res = await fetch(url, { headers, cache: 'no-store' });
  if (!res.ok) {
    let message = res.status + ' ' + res.statusText;
    try { message = (await res.json()).error || message; } catch (e) { /* not JSON */ }
    if (res.status === 401) message += ' (open the page with #token=<project token> at the end)';
    throw new Error(message);
  }
  return as === 'json' ? res.json() : res.arrayBuffer();
}

// --- the scene -------------------------------------------------------------------------------
const view = document.getElementById('view');
const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio);
renderer.localClippingEnabled = true;
view.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0xffffff);
scene.add(new THREE.HemisphereLight(0xffffff, 0x8d8d8d, 2.2));
const sun = new THREE.DirectionalLight(0xffffff, 1.6);
sun.position.set(0.4, 1, 0.6);
scene.add(sun);
const camera = new THREE.PerspectiveCamera(45, 1, 0.05, 5000);
const controls = new OrbitControls(camera, renderer.domElement);
function resize() {
  const w = view.clientWidth, h = view.clientHeight;
  renderer.setSize(w, h);
  camera.aspect = w / Math.max(h, 1);
  camera.updateProjectionMatrix();
}
window.addEventListener('resize', resize);
resize();
function animate() {
  controls.update();
  renderer.render(scene, camera);
  requestAnimationFrame(animate);
}

// Clipping planes of the storey filter (world y is the plan's z), shared by every material.
const clipBelow = new THREE.Plane(new THREE.Vector3(0, 1, 0), 1e6);
const clipAbove = new THREE.Plane(new THREE.Vector3(0, -1, 0), 1e6);
const clipping = [clipBelow, clipAbove];

// A number as a sprite that always faces the camera.
function label(text, small) {
  const canvas = document.createElement('canvas');
  canvas.width = 128; canvas.height = 64;
  const g = canvas.getContext('2d');
  g.fillStyle = 'rgba(255,255,255,0.9)';
  g.beginPath(); g.roundRect(14, 6, 100, 52, 14); g.fill();
  g.strokeStyle = '#f08200'; g.lineWidth = 5; g.stroke();
  g.fillStyle = '#141414'; g.font = 'bold 40px DejaVu Sans, sans-serif';
  g.textAlign = 'center'; g.textBaseline = 'middle';
  g.fillText(text, 64, 34);
  const sprite = new THREE.Sprite(new THREE.SpriteMaterial({
    map: new THREE.CanvasTexture(canvas), depthTest: false, clippingPlanes: clipping }));
  sprite.material.sizeAttenuation = false;  // the same size on screen at any distance
  sprite.scale.set(small ? 0.024 : 0.036, small ? 0.012 : 0.018, 1);
  sprite.renderOrder = 10;
  return sprite;
}

const state = { root: null, stops: [], storeys: [], offsetZ: 0, robots: new Map(), plan: null };

function applyStorey(value) {
  const all = value === 'all';
  const s = all ? -1 : Number(value);
  for (const st of state.storeys) st.object.visible = all || st.index === s;
  for (const stop of state.stops) {
    const show = all || stop.storey === s;
    stop.object.visible = show;
    stop.label.visible = show;
  }
  if (all) {
    clipBelow.constant = 1e6; clipAbove.constant = 1e6;
  } else {
    // From just below this storey's floor to just below the next one's.
    const here = state.storeys.find((x) => x.index === s);
    const next = state.storeys.filter((x) => x.height > here.height)
      .sort((a, b) => a.height - b.height)[0];
    const cut = Number(document.getElementById('cut').value) || 2;
    const top = Math.min(next ? next.height - 0.05 : 1e6, here.height + cut);
    clipBelow.constant = -(here.height + state.offsetZ - 0.3);
    clipAbove.constant = top + state.offsetZ;
  }
}

function setSolid(solid) {
  for (const st of state.storeys) {
    st.object.traverse((o) => {
      if (!o.isMesh) return;
      o.material.transparent = !solid;
      o.material.opacity = solid ? 1 : 0.4;
      o.material.color.setHex(solid ? 0xc8c8cd : 0x8c8c96);
      o.material.depthWrite = solid;
      o.material.needsUpdate = true;
    });
  }
}

function selectStop(k) {
  document.querySelectorAll('tr.stop').forEach((tr) => {
    tr.classList.toggle('selected', Number(tr.dataset.stop) === k);
  });
  for (const stop of state.stops) stop.object.scale.setScalar(stop.order === k ? 1.8 : 1);
  const stop = state.stops.find((x) => x.order === k);
  if (stop) {
    const p = new THREE.Vector3();
    stop.object.getWorldPosition(p);
    controls.target.copy(p);
  }
}

function fillSide(plan) {
  const m = plan.metrics || {};
  const pct = (x) => (100 * (x || 0)).toFixed(1) + ' %';
  document.getElementById('title').textContent = 'Plan ' + jobPath.split('/').pop();
  document.getElementById('summary').textContent =
    (m.viewpoint_count || 0) + ' stops, route ' + (m.path_length_m || 0).toFixed(1) + ' m; ' +
    pct(m.observable_coverage_ratio) + ' of the observable surface covered (' +
    pct(m.coverage_ratio) + ' of all of it); frame ' + (plan.frame_id || 'model') +
    ', metres, z up';
  const tbody = document.querySelector('#stops tbody');
  (plan.viewpoints || []).forEach((v, i) => {
    const tr = document.createElement('tr');
    tr.className = 'stop';
    tr.dataset.stop = String(i + 1);
    for (const cell of [i + 1, v.storey || 0, v.reward || 0, v.visible_target_count || 0,
      (v.route_distance_m || 0).toFixed(1)]) {
      const td = document.createElement('td');
      td.textContent = String(cell);
      tr.appendChild(td);
    }
    tr.addEventListener('click', () => selectStop(i + 1));
    tbody.appendChild(tr);
  });
}

function setUpScene(gltf) {
  const root = gltf.scene;
  scene.add(root);
  state.root = root;
  const frame = root.getObjectByName('plan_frame');
  state.offsetZ = frame ? frame.position.z : 0;
  root.traverse((o) => {
    if (o.material) {
      o.material.clippingPlanes = clipping;
      if (o.isPoints) {
        // What is left to do stands out; covered surface stays in the background.
        o.material.size = /not_covered/.test(o.name) ? 4 : 2;
        o.material.sizeAttenuation = false;
      }
    }
    const stop = /^stop_(\d+)$/.exec(o.name);
    if (stop) {
      state.stops.push({ order: Number(stop[1]), storey: o.userData.storey || 0, object: o });
    }
    if (/^building_storey_\d+$/.test(o.name)) {
      state.storeys.push({ index: o.userData.storey || 0, name: o.userData.name || o.name,
        height: o.userData.height_m || 0, object: o });
    }
  });
  state.stops.sort((a, b) => a.order - b.order);
  scene.updateMatrixWorld(true);
  for (const stop of state.stops) {
    const sensor = stop.object.getObjectByName('stop_' + stop.order + '_sensor');
    const p = new THREE.Vector3();
    (sensor || stop.object).getWorldPosition(p);
    stop.label = label(String(stop.order), state.stops.length > 50);
    stop.label.position.copy(p).add(new THREE.Vector3(0, 0.35, 0));
    scene.add(stop.label);
  }
  const select = document.getElementById('storey');
  for (const st of [...state.storeys].sort((a, b) => a.index - b.index)) {
    const o = document.createElement('option');
    o.value = String(st.index);
    o.textContent = st.name + ' (' + st.height.toFixed(2) + ' m)';
    select.appendChild(o);
  }
  select.addEventListener('change', () => applyStorey(select.value));
  document.getElementById('cut').addEventListener('change', () => applyStorey(select.value));
  document.getElementById('solid').addEventListener('change', (e) => setSolid(e.target.checked));
  document.querySelectorAll('input.layer').forEach((box) => {
    box.addEventListener('change', () => {
      const o = root.getObjectByName(box.dataset.layer.replace(/ /g, '_'));
      if (o) o.visible = box.checked;
    });
  });
  setSolid(false);
  // Hidden until asked for: points no candidate stop sees (often the outside of the building).
  const unseen = root.getObjectByName('targets_not_observable');
  if (unseen) unseen.visible = false;
  // The storey the route starts on, cut above the robot's head, so the rooms are in view.
  const first = (state.plan.viewpoints || [])[0];
  if (first && state.storeys.length > 0) {
    select.value = String(first.storey || 0);
    applyStorey(select.value);
  }
  // The whole building in view, from above at an angle.
  const bounds = new THREE.Box3().setFromObject(root);
  const centre = bounds.getCenter(new THREE.Vector3());
  const size = bounds.getSize(new THREE.Vector3()).length() || 10;
  // At the distance where the bounding sphere fits the 45-degree field of view.
  const along = new THREE.Vector3(0.45, 0.75, 0.55).normalize();
  camera.position.copy(centre).addScaledVector(along, 0.5 * size / Math.tan(Math.PI / 8));
  camera.near = size / 1000;
  camera.far = size * 20;
  camera.updateProjectionMatrix();
  controls.target.copy(centre);
}

async function pollRobots() {
  try {
    const live = await fetchOk(api + '/sessions', 'json');
    const seen = new Set();
    const lines = [];
    for (const s of live.sessions || []) {
      seen.add(s.id);
      let marker = state.robots.get(s.id);
      if (!marker) {
        marker = new THREE.Mesh(new THREE.SphereGeometry(0.22, 20, 12),
          new THREE.MeshStandardMaterial({ color: 0x7c1fd0, clippingPlanes: clipping }));
        scene.add(marker);
        state.robots.set(s.id, marker);
      }
      marker.visible = !!s.position;
      if (s.position) {
        marker.position.copy(state.root.localToWorld(new THREE.Vector3(...s.position)));
        marker.position.y += 0.22;
      }
      lines.push((s.robot || s.id) + ': ' + s.waypoints_done + ' of ' + s.waypoints_total +
        ' stops' + (s.done ? ', done' : ', next stop ' + (s.next_waypoint + 1) + ', ' +
        s.distance_left_m.toFixed(1) + ' m to drive') + '; recorded ' +
        (100 * s.coverage_recorded).toFixed(0) + ' % of the planned coverage');
    }
    for (const [id, marker] of state.robots) {
      if (!seen.has(id)) { scene.remove(marker); state.robots.delete(id); }
    }
    const box = document.getElementById('robots');
    box.textContent = lines.length ? '' : 'none driving this plan';
    for (const line of lines) {
      const div = document.createElement('div');
      div.textContent = line;
      box.appendChild(div);
    }
    renderer.render(scene, camera);  // the markers are in the frame the page says it shows
    body.dataset.robotCount = String(lines.length);
  } catch (e) {
    document.getElementById('robots').textContent = 'live progress unavailable: ' + e.message;
  }
  setTimeout(pollRobots, 2000);
}

async function main() {
  try {
    const [plan, glb] = await Promise.all([fetchOk(api + '/plan.json', 'json'),
      fetchOk(api + '/plan.glb', 'buffer')]);
    state.plan = plan;
    fillSide(plan);
    const gltf = await new GLTFLoader().parseAsync(glb, '');
    setUpScene(gltf);
    body.dataset.stopCount = String(state.stops.length);
    body.dataset.storeyCount = String(state.storeys.length);
    statusBox.textContent = state.stops.length + ' stops; drag to turn, scroll to zoom';
    renderer.render(scene, camera);
    body.dataset.state = 'ready';
    animate();
    pollRobots();
  } catch (e) {
    fail('cannot show this plan: ' + e.message);
  }
}
main();
