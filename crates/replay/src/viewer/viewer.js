// Saffron replay viewer: draws a recording (the JSON in #replay-data) with three.js.
// z up, SI units. Bodies are posed per frame from the recording's packed poses, interpolated
// between frames; the camera orbits the CoM.
(function () {
  'use strict';
  const T = THREE;
  const data = JSON.parse(document.getElementById('replay-data').textContent);
  const times = data.times;
  const frames = times.length;
  const nb = data.bodies.length;
  const tEnd = times[frames - 1];

  // Packed poses: little-endian int16, [x, y, z] in position_unit then the quaternion in 1/32767.
  const poses = (function () {
    const text = atob(data.poses);
    const view = new DataView(new ArrayBuffer(text.length));
    for (let i = 0; i < text.length; i++) view.setUint8(i, text.charCodeAt(i));
    const out = new Float32Array(text.length / 2);
    for (let k = 0; k < out.length; k++) {
      out[k] = view.getInt16(2 * k, true) * (k % 7 < 3 ? data.position_unit : 1 / 32767);
    }
    return out;
  })();

  // Renderer, scene, lights.
  const container = document.getElementById('view');
  const renderer = new T.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
  container.appendChild(renderer.domElement);
  const scene = new T.Scene();
  scene.background = new T.Color(0xdfe6ee);
  const camera = new T.PerspectiveCamera(40, 1, 0.01, 500);
  camera.up.set(0, 0, 1);
  const hemisphere = new T.HemisphereLight(0xffffff, 0x5a6470, 1.4);
  hemisphere.position.set(0, 0, 1);
  scene.add(hemisphere);
  const sun = new T.DirectionalLight(0xffffff, 1.6);
  sun.position.set(3, -4, 6);
  scene.add(sun);

  // The robot: saffron, each shape shaded by its URDF material's lightness.
  const SAFFRON = new T.Color(0xe8930c);
  function material(rgba) {
    const lightness = rgba ? 0.2126 * rgba[0] + 0.7152 * rgba[1] + 0.0722 * rgba[2] : 0.8;
    const colour = SAFFRON.clone().multiplyScalar(0.55 + 0.45 * lightness);
    return new T.MeshStandardMaterial({ color: colour, roughness: 0.6, metalness: 0.05, side: T.DoubleSide });
  }
  function geometry(g) {
    let out;
    switch (g.kind) {
      case 'box': return new T.BoxGeometry(g.size[0], g.size[1], g.size[2]);
      case 'sphere': return new T.SphereGeometry(g.radius, 24, 16);
      case 'cylinder':
        out = new T.CylinderGeometry(g.radius, g.radius, g.length, 24);
        out.rotateX(Math.PI / 2);
        return out;
      case 'capsule':
        out = new T.CapsuleGeometry(g.radius, g.length, 6, 16);
        out.rotateX(Math.PI / 2);
        return out;
      case 'mesh':
        out = new T.BufferGeometry();
        out.setAttribute('position', new T.Float32BufferAttribute(g.vertices, 3));
        out.setIndex(g.triangles);
        out = out.toNonIndexed();
        out.computeVertexNormals();
        return out;
      default: return null;
    }
  }
  function placed(shape, mat) {
    const g = geometry(shape.geometry);
    if (!g) return null;
    const mesh = new T.Mesh(g, mat);
    const p = shape.pose;
    mesh.position.set(p[0], p[1], p[2]);
    mesh.quaternion.set(p[3], p[4], p[5], p[6]);
    return mesh;
  }
  const bodies = data.bodies.map(function (body) {
    const group = new T.Group();
    group.name = body.name;
    body.shapes.forEach(function (shape) {
      const mesh = placed(shape, material(shape.rgba));
      if (mesh) group.add(mesh);
    });
    scene.add(group);
    return group;
  });
  const grey = new T.MeshStandardMaterial({ color: 0x7d8590, roughness: 0.5 });
  (data.scenery || []).forEach(function (shape) {
    const mesh = placed(shape, grey);
    if (mesh) scene.add(mesh);
  });

  // The ground at height 0 and, when it breaks away, the lower ground at −drop.
  const centre = data.com[0];
  const breaksAt = data.ground.breaks_at;
  const drop = data.ground.drop;
  function plate(size, z, colour, opacity) {
    const group = new T.Group();
    const mat = new T.MeshStandardMaterial({ color: colour, roughness: 0.9, transparent: opacity < 1, opacity: opacity });
    const slab = new T.Mesh(new T.BoxGeometry(size, size, 0.04), mat);
    slab.position.set(0, 0, -0.02);
    group.add(slab);
    const grid = new T.GridHelper(size, Math.round(size / 0.25), 0x4a5666, 0x6b7888);
    grid.rotation.x = Math.PI / 2;
    grid.position.z = 0.001;
    grid.material.transparent = true;
    grid.material.opacity = 0.5 * opacity;
    group.add(grid);
    group.position.set(centre[0], centre[1], z);
    scene.add(group);
    return { group: group, slab: mat, grid: grid.material, opacity: opacity };
  }
  const breaks = breaksAt !== null && breaksAt !== undefined;
  const lower = breaks ? plate(10, -drop, 0x8593a3, 1) : null;
  const upper = breaks && drop === 0 ? null : plate(4, 0, 0xb7c3cf, breaks ? 0.92 : 1);
  function groundHeight(t) { return breaks && t >= breaksAt ? -drop : 0; }
  function showGround(t) {
    if (!upper || !breaks) return;
    // After the break the upper ground fades to a faint outline within 0.25 s.
    const fade = Math.min(1, Math.max(0, (t - breaksAt) / 0.25));
    const opacity = upper.opacity * (1 - 0.85 * fade);
    upper.slab.opacity = opacity;
    upper.grid.opacity = 0.5 * opacity;
    upper.group.visible = opacity > 0.02;
  }

  // CoM, its ground projection, contact force arrows.
  const BLUE = 0x1f5bd8;
  const com = new T.Mesh(new T.SphereGeometry(0.03, 20, 14),
    new T.MeshBasicMaterial({ color: BLUE, depthTest: false }));
  com.renderOrder = 10;
  scene.add(com);
  const projection = new T.Mesh(new T.RingGeometry(0.025, 0.045, 32),
    new T.MeshBasicMaterial({ color: BLUE, side: T.DoubleSide }));
  scene.add(projection);
  const plumb = new T.Line(new T.BufferGeometry().setFromPoints([new T.Vector3(), new T.Vector3()]),
    new T.LineBasicMaterial({ color: BLUE, transparent: true, opacity: 0.6 }));
  scene.add(plumb);
  const maxContacts = data.contacts.reduce(function (m, c) { return Math.max(m, c.length); }, 0);
  // Force arrows: a shaft and a head along z, scaled and turned per frame; drawn over the robot
  // (they start at the soles, inside the feet).
  const arrowMaterial = new T.MeshBasicMaterial({ color: 0x1e9e4a, depthTest: false });
  const shaftGeometry = new T.CylinderGeometry(0.012, 0.012, 1, 12).rotateX(Math.PI / 2).translate(0, 0, 0.5);
  const headGeometry = new T.CylinderGeometry(0, 0.03, 0.08, 16).rotateX(Math.PI / 2).translate(0, 0, 0.04);
  const Z = new T.Vector3(0, 0, 1);
  const arrows = [];
  for (let k = 0; k < maxContacts; k++) {
    const arrow = new T.Group();
    const shaft = new T.Mesh(shaftGeometry, arrowMaterial);
    const head = new T.Mesh(headGeometry, arrowMaterial);
    shaft.renderOrder = head.renderOrder = 11;
    arrow.add(shaft, head);
    arrow.visible = false;
    scene.add(arrow);
    arrows.push({ group: arrow, shaft: shaft, head: head });
  }
  const FORCE_SCALE = 0.5 / data.weight; // the robot's weight draws 0.5 m long

  // Camera: orbits the CoM (drag to turn, wheel to zoom).
  const extent = (function () {
    let size = 0.5;
    for (let b = 0; b < nb; b++) {
      const z = poses[b * 7 + 2];
      size = Math.max(size, Math.abs(z - centre[2]) * 2);
    }
    return size;
  })();
  const orbit = { azimuth: -0.9, elevation: 0.25, distance: Math.max(1.8, 2.1 * extent) };
  const target = new T.Vector3();
  function placeCamera() {
    const c = Math.cos(orbit.elevation);
    camera.position.set(
      target.x + orbit.distance * c * Math.cos(orbit.azimuth),
      target.y + orbit.distance * c * Math.sin(orbit.azimuth),
      target.z + orbit.distance * Math.sin(orbit.elevation));
    camera.lookAt(target);
  }
  let drag = null;
  renderer.domElement.addEventListener('pointerdown', function (e) {
    drag = { x: e.clientX, y: e.clientY };
    renderer.domElement.setPointerCapture(e.pointerId);
  });
  renderer.domElement.addEventListener('pointermove', function (e) {
    if (!drag) return;
    orbit.azimuth -= (e.clientX - drag.x) * 0.006;
    orbit.elevation = Math.min(1.5, Math.max(-0.3, orbit.elevation + (e.clientY - drag.y) * 0.006));
    drag = { x: e.clientX, y: e.clientY };
    dirty = true;
  });
  renderer.domElement.addEventListener('pointerup', function () { drag = null; });
  renderer.domElement.addEventListener('wheel', function (e) {
    e.preventDefault();
    orbit.distance = Math.min(50, Math.max(0.3, orbit.distance * Math.exp(e.deltaY * 0.001)));
    dirty = true;
  }, { passive: false });

  // Time: the frame at or before t and the fraction to the next one.
  function locate(t) {
    let lo = 0, hi = frames - 1;
    if (t <= times[0]) return { i: 0, alpha: 0 };
    if (t >= times[hi]) return { i: hi, alpha: 0 };
    while (hi - lo > 1) {
      const mid = (lo + hi) >> 1;
      if (times[mid] <= t) lo = mid; else hi = mid;
    }
    return { i: lo, alpha: (t - times[lo]) / (times[lo + 1] - times[lo]) };
  }
  const qa = new T.Quaternion(), qb = new T.Quaternion();
  function pose(t) {
    const at = locate(t);
    const j = Math.min(at.i + 1, frames - 1);
    const a = at.alpha;
    for (let b = 0; b < nb; b++) {
      const p = (at.i * nb + b) * 7, q = (j * nb + b) * 7;
      bodies[b].position.set(
        poses[p] + a * (poses[q] - poses[p]),
        poses[p + 1] + a * (poses[q + 1] - poses[p + 1]),
        poses[p + 2] + a * (poses[q + 2] - poses[p + 2]));
      qa.set(poses[p + 3], poses[p + 4], poses[p + 5], poses[p + 6]).normalize();
      qb.set(poses[q + 3], poses[q + 4], poses[q + 5], poses[q + 6]).normalize();
      bodies[b].quaternion.slerpQuaternions(qa, qb, a);
    }
    const c0 = data.com[at.i], c1 = data.com[j];
    com.position.set(c0[0] + a * (c1[0] - c0[0]), c0[1] + a * (c1[1] - c0[1]), c0[2] + a * (c1[2] - c0[2]));
    const floor = groundHeight(t) + 0.003;
    projection.position.set(com.position.x, com.position.y, floor);
    const line = plumb.geometry.attributes.position;
    line.setXYZ(0, com.position.x, com.position.y, com.position.z);
    line.setXYZ(1, com.position.x, com.position.y, floor);
    line.needsUpdate = true;
    const contacts = data.contacts[a < 0.5 ? at.i : j];
    arrows.forEach(function (arrow, k) {
      const c = contacts[k];
      const force = c ? new T.Vector3(c[3], c[4], c[5]) : new T.Vector3();
      const length = Math.min(2, force.length() * FORCE_SCALE);
      arrow.group.visible = length > 0.005;
      if (!arrow.group.visible) return;
      const head = Math.min(0.08, 0.4 * length);
      arrow.group.position.set(c[0], c[1], c[2]);
      arrow.group.quaternion.setFromUnitVectors(Z, force.normalize());
      arrow.shaft.scale.set(1, 1, length - head);
      arrow.head.position.set(0, 0, length - head);
      arrow.head.scale.set(1, 1, head / 0.08);
    });
    showGround(t);
    target.copy(com.position);
    return at.i;
  }

  // The plot: each series on its own scale, the break and the landing marked, a time cursor.
  const plotCanvas = document.getElementById('plot');
  const plotContext = plotCanvas.getContext('2d');
  const COLOURS = ['#1f5bd8', '#8e3bb5'];
  const box = { left: 50, right: plotCanvas.width - 44, top: 22, bottom: plotCanvas.height - 20 };
  function tx(t) { return box.left + (box.right - box.left) * (t - times[0]) / Math.max(1e-9, tEnd - times[0]); }
  const background = document.createElement('canvas');
  background.width = plotCanvas.width;
  background.height = plotCanvas.height;
  (function drawBackground() {
    const g = background.getContext('2d');
    g.font = '11px system-ui, sans-serif';
    g.strokeStyle = '#9aa5b1';
    g.strokeRect(box.left, box.top, box.right - box.left, box.bottom - box.top);
    g.fillStyle = '#1d2733';
    g.fillText(times[0].toFixed(1) + ' s', box.left, plotCanvas.height - 6);
    g.fillText(tEnd.toFixed(1) + ' s', box.right - 26, plotCanvas.height - 6);
    function mark(t, label) {
      if (t === null || t === undefined) return;
      g.strokeStyle = '#6b7888';
      g.setLineDash([3, 3]);
      g.beginPath(); g.moveTo(tx(t), box.top); g.lineTo(tx(t), box.bottom); g.stroke();
      g.setLineDash([]);
      g.fillStyle = '#6b7888';
      g.fillText(label, tx(t) + 2, box.top + 10);
    }
    mark(breaksAt, 'break');
    if (data.landing !== null && data.landing !== undefined && breaksAt !== null && breaksAt !== undefined &&
        tx(data.landing) - tx(breaksAt) < 36) {
      mark(data.landing, '');
    } else {
      mark(data.landing, 'landing');
    }
    data.plots.slice(0, 2).forEach(function (series, s) {
      const top = series.values.reduce(function (m, v) { return Math.max(m, Math.abs(v)); }, 0) || 1;
      const low = series.values.reduce(function (m, v) { return Math.min(m, v); }, 0) < 0 ? -top : 0;
      function ty(v) { return box.bottom - (box.bottom - box.top) * (v - low) / (top - low); }
      g.strokeStyle = COLOURS[s];
      g.lineWidth = 1.5;
      g.beginPath();
      series.values.forEach(function (v, i) { if (i === 0) g.moveTo(tx(times[i]), ty(v)); else g.lineTo(tx(times[i]), ty(v)); });
      g.stroke();
      g.fillStyle = COLOURS[s];
      const x = s === 0 ? 2 : box.right + 3;
      g.fillText(Number(top.toPrecision(2)) + ' ' + series.unit, x, box.top + 8);
      g.fillText(Number(low.toPrecision(2)) + ' ' + series.unit, x, box.bottom);
    });
  })();
  function drawPlot(t, i) {
    plotContext.clearRect(0, 0, plotCanvas.width, plotCanvas.height);
    plotContext.drawImage(background, 0, 0);
    plotContext.strokeStyle = '#1d2733';
    plotContext.lineWidth = 1;
    plotContext.beginPath(); plotContext.moveTo(tx(t), box.top); plotContext.lineTo(tx(t), box.bottom); plotContext.stroke();
    plotContext.font = '11px system-ui, sans-serif';
    let x = 4;
    data.plots.slice(0, 2).forEach(function (series, s) {
      const text = series.name + ' ' + series.values[i].toFixed(1) + ' ' + series.unit;
      plotContext.fillStyle = COLOURS[s];
      plotContext.fillText(text, x, 14);
      x += plotContext.measureText(text).width + 12;
    });
  }

  // Legend.
  document.getElementById('legend').innerHTML =
    '<div><i style="background:#e8930c"></i>robot</div>' +
    '<div><i style="background:#1f5bd8"></i>CoM and its ground projection</div>' +
    '<div><i style="background:#1e9e4a"></i>ground forces (weight = 0.5 m)</div>' +
    (data.error ? '<div>run stopped: ' + data.error.replace(/[<&]/g, ' ') + '</div>' : '');

  // Playback.
  const playButton = document.getElementById('play');
  const slider = document.getElementById('time-slider');
  const display = document.getElementById('time-display');
  const speedSelect = document.getElementById('speed');
  slider.max = String(frames - 1);
  let time = times[0];
  let playing = false;
  let speed = 1;
  let dirty = true;
  let last = null;
  function setPlaying(on) {
    playing = on && frames > 1;
    if (playing && time >= tEnd) time = times[0];
    playButton.textContent = playing ? '❚❚ pause' : '▶ play';
    last = null;
    dirty = true;
  }
  function seekFrame(i) {
    time = times[Math.max(0, Math.min(frames - 1, i))];
    dirty = true;
  }
  playButton.addEventListener('click', function () { setPlaying(!playing); });
  document.getElementById('step-back').addEventListener('click', function () { setPlaying(false); seekFrame(locate(time).i - (locate(time).alpha > 0 ? 0 : 1)); });
  document.getElementById('step-forward').addEventListener('click', function () { setPlaying(false); seekFrame(locate(time).i + 1); });
  slider.addEventListener('input', function () { setPlaying(false); seekFrame(Number(slider.value)); });
  speedSelect.addEventListener('change', function () { speed = Number(speedSelect.value); });
  window.addEventListener('keydown', function (e) {
    if (e.target === speedSelect) return;
    if (e.key === ' ') { e.preventDefault(); setPlaying(!playing); }
    if (e.key === 'ArrowRight') { setPlaying(false); seekFrame(locate(time).i + 1); }
    if (e.key === 'ArrowLeft') { setPlaying(false); seekFrame(locate(time).i - 1); }
  });
  function resize() {
    const w = container.clientWidth, h = container.clientHeight;
    renderer.setSize(w, h, false);
    renderer.domElement.style.width = w + 'px';
    renderer.domElement.style.height = h + 'px';
    camera.aspect = w / Math.max(1, h);
    camera.updateProjectionMatrix();
    dirty = true;
  }
  window.addEventListener('resize', resize);
  resize();
  function render() {
    const i = pose(time);
    placeCamera();
    renderer.render(scene, camera);
    if (document.activeElement !== slider || playing) slider.value = String(i);
    display.textContent = 't = ' + time.toFixed(3) + ' s';
    drawPlot(time, i);
  }
  function tick(now) {
    if (playing) {
      if (last !== null) time = Math.min(tEnd, time + (now - last) / 1000 * speed);
      last = now;
      if (time >= tEnd) setPlaying(false);
      dirty = true;
    }
    if (dirty) { dirty = false; render(); }
    window.requestAnimationFrame(tick);
  }
  render();
  window.requestAnimationFrame(tick);
  // For scripts driving the page (tests): frame count, times, events, and a synchronous seek.
  window.saffronReplay = {
    frames: frames,
    times: times,
    breaksAt: breaksAt,
    landing: data.landing,
    seek: function (t) { setPlaying(false); time = Math.max(times[0], Math.min(tEnd, t)); render(); return locate(time).i; },
    time: function () { return time; },
  };
  document.body.dataset.ready = 'true';
})();
