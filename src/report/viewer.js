// reachgrasp's trial viewer (`reachgrasp view`, and the report's "Motion" sections): draws
// what the harness computed (src/runner/view.rs) with three.js. The page has no kinematics of
// its own: every arm part's pose of every frame comes from the harness's forward kinematics.
// Each <div class="rgv" data-trials="ID"> becomes a viewer of the trials in the JSON script
// element ID; `div.rgvReady` is set once its first picture is drawn.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

const esc = (s) => String(s).replace(/[&<>"]/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;' }[c]));

function pointsObject(flat, color, size) {
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.Float32BufferAttribute(flat, 3));
  return new THREE.Points(g, new THREE.PointsMaterial({ color, size, sizeAttenuation: true }));
}

function linesObject(flat, color, strip, opacity = 1) {
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.Float32BufferAttribute(flat, 3));
  const m = new THREE.LineBasicMaterial({ color, transparent: opacity < 1, opacity });
  return strip ? new THREE.Line(g, m) : new THREE.LineSegments(g, m);
}

function setPose(obj, p, o) {
  obj.position.set(p[o], p[o + 1], p[o + 2]);
  obj.quaternion.set(p[o + 3], p[o + 4], p[o + 5], p[o + 6]);
}

function bodyGeometry(b) {
  if (b.shape === 'box') return new THREE.BoxGeometry(b.size[0], b.size[1], b.size[2]);
  return new THREE.CapsuleGeometry(b.size[0], b.size[1], 4, 14);
}

// One trial's scene graph: layers (legend entries) and the arms of each motion.
function buildTrial(t) {
  const layers = [];
  const root = new THREE.Group();
  const layer = (name, color, obj, on = true) => {
    obj.visible = on;
    root.add(obj);
    layers.push({ name, color, obj });
  };
  const span = Math.max(t.bounds[3] - t.bounds[0], t.bounds[4] - t.bounds[1], t.bounds[5] - t.bounds[2], 1);
  const dot = t.planar ? 3 : span / 220;
  if (t.scene.map) {
    const img = new Image();
    const tex = new THREE.Texture(img);
    tex.magFilter = THREE.NearestFilter;
    tex.colorSpace = THREE.SRGBColorSpace;
    t._textureReady = new Promise((ok) => { img.onload = () => { tex.needsUpdate = true; ok(); }; img.onerror = ok; });
    img.src = 'data:image/png;base64,' + t.scene.map.png;
    const { width: w, height: h } = t.scene.map;
    const plane = new THREE.Mesh(new THREE.PlaneGeometry(w, h), new THREE.MeshBasicMaterial({ map: tex }));
    plane.position.set(w / 2, h / 2, -2);
    const map = new THREE.Group();
    map.add(plane, linesObject([0, 0, -1, w, 0, -1, w, h, -1, 0, h, -1, 0, 0, -1], 0x888888, true));
    layer('map', '#000000', map);
  }
  if (t.scene.points.length) layer('scene cloud', '#8c8c8c', pointsObject(t.scene.points, 0x8c8c8c, dot));
  if (t.scene.target_points.length) layer('target object (cloud)', '#b8860b', pointsObject(t.scene.target_points, 0xb8860b, dot * 1.2));
  if (t.scene.solids.length) {
    const g = new THREE.Group();
    const mat = new THREE.MeshStandardMaterial({ color: 0xc8a878, transparent: true, opacity: 0.45, depthWrite: false });
    for (const s of t.scene.solids) {
      const geo = s.shape === 'box' ? new THREE.BoxGeometry(...s.size) : s.shape === 'cylinder' ? new THREE.CylinderGeometry(s.size[0], s.size[0], s.size[1], 32) : new THREE.SphereGeometry(s.size[0], 24, 16);
      const m = new THREE.Mesh(geo, mat);
      setPose(m, s.pose, 0);
      g.add(m);
    }
    layer('table and obstacles (solids)', '#c8a878', g);
  }
  for (const tr of t.trees) layer(tr.name, tr.color, linesObject(tr.segments, tr.color, false, 0.55));
  for (const tr of t.traces) layer(tr.name, tr.color, linesObject(tr.points, tr.color, true));
  if (t.boxes.length) {
    const g = new THREE.Group();
    for (const bx of t.boxes) {
      const e = new THREE.LineSegments(new THREE.EdgesGeometry(new THREE.BoxGeometry(...bx.size)), new THREE.LineBasicMaterial({ color: bx.color }));
      setPose(e, bx.pose, 0);
      g.add(e);
    }
    layer(`grasp regions (${t.boxes.length} boxes)`, t.boxes[0].color, g);
  }
  for (const mk of t.markers) {
    const g = new THREE.Group();
    const n = mk.points.length / 3;
    const r = Math.max(mk.size, span / 140) / 2;
    // A contact lies inside what touched: drawn over everything.
    const onTop = mk.name.startsWith('contact');
    const inst = new THREE.InstancedMesh(new THREE.SphereGeometry(r, 12, 8), new THREE.MeshStandardMaterial({ color: mk.color, depthTest: !onTop, transparent: onTop }), n);
    if (onTop) inst.renderOrder = 10;
    const m4 = new THREE.Matrix4();
    for (let i = 0; i < n; i++) inst.setMatrixAt(i, m4.makeTranslation(mk.points[3 * i], mk.points[3 * i + 1], mk.points[3 * i + 2]));
    g.add(inst);
    if (mk.dirs.length === mk.points.length) {
      const seg = [];
      const l = Math.max(mk.size, span / 140) * 3;
      for (let i = 0; i < n; i++) {
        const [x, y, z] = mk.points.slice(3 * i, 3 * i + 3);
        const [dx, dy, dz] = mk.dirs.slice(3 * i, 3 * i + 3);
        seg.push(x, y, z, x - dx * l, y - dy * l, z - dz * l);
      }
      g.add(linesObject(seg, mk.color, false));
    }
    layer(mk.name, mk.color, g);
  }
  // The arms of every motion; only the chosen motion's are shown.
  const motions = t.motions.map((m) => {
    const arms = m.arms.map((a) => {
      const g = new THREE.Group();
      const mat = a.ghost
        ? new THREE.MeshStandardMaterial({ color: 0x4a90d9, transparent: true, opacity: 0.3, depthWrite: false })
        : new THREE.MeshStandardMaterial({ color: 0xe87722, metalness: 0.1, roughness: 0.6 });
      const grip = new THREE.MeshStandardMaterial({ color: a.ghost ? 0x4a90d9 : 0x333333, transparent: a.ghost, opacity: a.ghost ? 0.3 : 1 });
      // One group per link frame, posed each frame; every part sits in its frame.
      const links = Array.from({ length: t.links }, () => new THREE.Group());
      for (const b of t.bodies) {
        const mesh = new THREE.Mesh(bodyGeometry(b), b.shape === 'box' ? grip : mat);
        setPose(mesh, b.local, 0);
        links[b.frame].add(mesh);
      }
      links.forEach((l) => g.add(l));
      g.visible = false;
      root.add(g);
      return { a, g, links };
    });
    return { m, arms };
  });
  return { t, root, layers, motions };
}

function frameAt(times, s) {
  let lo = 0, hi = times.length - 1;
  while (lo < hi) {
    const mid = (lo + hi + 1) >> 1;
    if (times[mid] <= s) lo = mid; else hi = mid - 1;
  }
  return lo;
}

function makeViewer(div, trials) {
  div.innerHTML = `<div class="rgv-bar">
    <label>Trial <select class="rgv-trial">${trials.map((t, i) => `<option value="${i}">${esc(t.label ? t.label + ': ' : '')}${esc(t.title)}</option>`).join('')}</select></label>
    <label>Motion <select class="rgv-motion"></select></label>
    <span class="rgv-ctl"><button class="rgv-play" type="button">▶ play</button>
    <input class="rgv-time" type="range" min="0" max="1000" value="0" aria-label="time"><output class="rgv-clock">0.00 s</output></span></div>
    <div class="rgv-main"><div class="rgv-canvas"></div><div class="rgv-side"><p class="rgv-help">Drag to ${trials[0].planar ? 'pan' : 'orbit'}, wheel or pinch to zoom${trials[0].planar ? '' : ', right-drag to pan'}.</p><div class="rgv-legend"></div><table class="rgv-facts"></table><p class="rgv-warn"></p></div></div>`;
  const $ = (c) => div.querySelector(c);
  const holder = $('.rgv-canvas');
  const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
  holder.appendChild(renderer.domElement);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xffffff);
  scene.add(new THREE.AmbientLight(0xffffff, 1.4));
  const sun = new THREE.DirectionalLight(0xffffff, 2.2);
  sun.position.set(1, -1.5, 2.5);
  scene.add(sun);
  let camera, controls, cur = null, motion = 0, time = 0, playing = false, last = 0;
  const built = trials.map(() => null);

  const size = () => {
    const w = Math.max(holder.clientWidth, 200);
    const h = Math.round(Math.min(Math.max(w * 0.62, 300), 620));
    renderer.setSize(w, h);
    if (camera) {
      if (camera.isOrthographicCamera) {
        const half = camera.userData.half;
        const aspect = w / h;
        camera.left = -half * aspect; camera.right = half * aspect; camera.top = half; camera.bottom = -half;
      } else camera.aspect = w / h;
      camera.updateProjectionMatrix();
    }
  };
  const draw = () => renderer.render(scene, camera);

  const pose = () => {
    const { m, arms } = cur.motions[motion] || {};
    if (!m) return draw();
    const duration = m.times[m.times.length - 1] || 0;
    const f = frameAt(m.times, time);
    const nl = cur.t.links;
    for (const { a, links } of arms) links.forEach((l, k) => setPose(l, a.poses, (f * nl + k) * 7));
    $('.rgv-clock').textContent = `${time.toFixed(2)} / ${duration.toFixed(2)} s`;
    $('.rgv-time').value = duration > 0 ? Math.round((1000 * time) / duration) : 0;
    draw();
  };

  const chooseMotion = (i) => {
    cur.motions.forEach((mo, k) => mo.arms.forEach(({ g }) => (g.visible = k === i)));
    motion = i;
    time = 0;
    pose();
  };

  const show = (i) => {
    if (cur) scene.remove(cur.root);
    cur = built[i] || (built[i] = buildTrial(trials[i]));
    const t = cur.t;
    scene.add(cur.root);
    const b = t.bounds;
    const c = new THREE.Vector3((b[0] + b[3]) / 2, (b[1] + b[4]) / 2, (b[2] + b[5]) / 2);
    const span = Math.max(b[3] - b[0], b[4] - b[1], b[5] - b[2], 1);
    if (controls) controls.dispose();
    if (t.planar) {
      camera = new THREE.OrthographicCamera(-1, 1, 1, -1, -10, 10);
      camera.userData.half = span * 0.55;
      camera.position.set(c.x, c.y, 5);
      camera.up.set(0, 1, 0);
    } else {
      camera = new THREE.PerspectiveCamera(45, 1.6, span / 500, span * 20);
      camera.up.set(0, 0, 1);
      camera.position.set(c.x + span * 1.05, c.y - span * 1.5, c.z + span * 0.9);
    }
    controls = new OrbitControls(camera, renderer.domElement);
    controls.target.copy(c);
    if (t.planar) {
      controls.enableRotate = false;
      controls.screenSpacePanning = true;
      controls.mouseButtons.LEFT = THREE.MOUSE.PAN;
      controls.touches.ONE = THREE.TOUCH.PAN;
    }
    controls.addEventListener('change', draw);
    controls.update();
    size();
    $('.rgv-motion').innerHTML = t.motions.map((m, k) => `<option value="${k}">${esc(m.name)}</option>`).join('');
    $('.rgv-motion').value = String(t.first_motion || 0);
    $('.rgv-legend').innerHTML = cur.layers.map((l, k) => `<label><input type="checkbox" data-k="${k}" ${l.obj.visible ? 'checked' : ''}><span class="rgv-sw" style="background:${l.color}"></span>${esc(l.name)}</label>`).join('')
      + `<label><span class="rgv-sw" style="background:#e87722"></span>arm (${t.motions[0]?.arms.some((a) => a.ghost) ? 'executed; see-through blue: commanded' : 'planned'})</label>`;
    $('.rgv-facts').innerHTML = `<tr><th colspan="2">${esc(t.title)}</th></tr><tr><td>key</td><td><code>${esc(t.key)}</code></td></tr>` + t.facts.map(([k, v]) => `<tr><td>${esc(k)}</td><td>${esc(v)}</td></tr>`).join('');
    $('.rgv-warn').textContent = t.rerun_differs.length ? `The re-run differs from the stored row (a planner stopped by the clock, such as an anytime planner's budget, plans differently each run; otherwise the results came from another version): ${t.rerun_differs.join('; ')}` : '';
    chooseMotion(t.first_motion || 0);
    return t._textureReady || Promise.resolve();
  };

  const tick = (now) => {
    if (!playing) return;
    const m = cur.motions[motion]?.m;
    const duration = m ? m.times[m.times.length - 1] : 0;
    time = Math.min(duration, time + (now - last) / 1000);
    last = now;
    pose();
    if (time >= duration) {
      playing = false;
      $('.rgv-play').textContent = '▶ play';
    } else requestAnimationFrame(tick);
  };

  $('.rgv-trial').addEventListener('change', (e) => {
    playing = false;
    const i = +e.target.value;
    show(i).then(() => { draw(); div.rgvShown = i; });
  });
  $('.rgv-motion').addEventListener('change', (e) => chooseMotion(+e.target.value));
  $('.rgv-time').addEventListener('input', (e) => {
    const m = cur.motions[motion]?.m;
    if (!m) return;
    time = (m.times[m.times.length - 1] * +e.target.value) / 1000;
    pose();
  });
  $('.rgv-play').addEventListener('click', () => {
    const m = cur.motions[motion]?.m;
    if (!m) return;
    playing = !playing;
    $('.rgv-play').textContent = playing ? '❚❚ pause' : '▶ play';
    if (playing) {
      if (time >= m.times[m.times.length - 1]) time = 0;
      last = performance.now();
      requestAnimationFrame(tick);
    }
  });
  $('.rgv-legend').addEventListener('change', (e) => {
    const k = e.target.dataset.k;
    if (k !== undefined) { cur.layers[+k].obj.visible = e.target.checked; draw(); }
  });
  new ResizeObserver(() => { if (camera) { size(); draw(); } }).observe(holder);
  show(0).then(() => { draw(); div.rgvShown = 0; div.rgvReady = true; });
}

// The trials travel gzipped in base64 (src/report/viewer.rs).
async function trialsOf(id) {
  const bin = atob(document.getElementById(id).textContent.trim());
  const bytes = Uint8Array.from(bin, (c) => c.charCodeAt(0));
  const text = await new Response(new Blob([bytes]).stream().pipeThrough(new DecompressionStream('gzip'))).text();
  // Each distinct scene travels once; a trial names its own by index.
  const { scenes, trials } = JSON.parse(text);
  for (const t of trials) t.scene = scenes[t.scene];
  return trials;
}

for (const div of document.querySelectorAll('div.rgv')) {
  trialsOf(div.dataset.trials)
    .then((trials) => makeViewer(div, trials))
    .catch((e) => {
      div.textContent = `The viewer could not start: ${e.message}`;
      console.error(e);
    });
}
