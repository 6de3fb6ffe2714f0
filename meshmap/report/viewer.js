// meshmap report page: the labelled mesh in three.js, one mesh per room sharing the vertex buffers.
// The page's JSON (#meshmap-config) says how the packed mesh (#meshmap-mesh, see meshmap/report/encode.py)
// is laid out and lists the rooms: index 0 = no room, then the legend's rows.
"use strict";
(async function () {
  const config = JSON.parse(document.getElementById("meshmap-config").textContent);
  const view = document.getElementById("view");
  const message = document.getElementById("message");
  const tip = document.getElementById("tip");

  async function inflate(base64) {
    const bytes = Uint8Array.from(atob(base64.trim()), (c) => c.charCodeAt(0));
    const stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream("deflate"));
    return new Response(stream).arrayBuffer();
  }

  function unpack(buffer, m) {
    const v = m.vertices, f = m.faces;
    const q = new Uint16Array(buffer, 0, 3 * v);
    const index = new (m.index_bytes === 1 ? Uint8Array : Uint16Array)(buffer, 6 * v, v);
    const start = 6 * v + m.index_bytes * v;
    const faces = new (m.face_bytes === 2 ? Uint16Array : Uint32Array)(buffer, start + ((4 - (start % 4)) % 4), 3 * f);
    return { q, index, faces };
  }

  const renderer = (() => {
    try {
      return new THREE.WebGLRenderer({ antialias: true });
    } catch (error) {
      return null;
    }
  })();
  if (!renderer) {
    message.textContent = "This browser has no WebGL: the 3D view cannot be shown (the legend and pictures are below).";
    return;
  }
  // room colours as they are in the PLY and the pictures: no colour-space conversion
  THREE.ColorManagement.enabled = false;
  renderer.outputColorSpace = THREE.LinearSRGBColorSpace;
  renderer.localClippingEnabled = true;
  renderer.setPixelRatio(window.devicePixelRatio);

  const m = config.mesh;
  const { q, index, faces } = unpack(await inflate(document.getElementById("meshmap-mesh").textContent), m);
  const centre = m.lo.map((lo, k) => lo + m.step[k] * 32767.5);
  const positions = new Float32Array(3 * m.vertices);
  for (let i = 0; i < 3 * m.vertices; i++) positions[i] = m.lo[i % 3] + m.step[i % 3] * q[i] - centre[i % 3];
  const colours = new Float32Array(3 * m.vertices);
  const palette = config.rooms.map((r) => r.colour.map((c) => c / 255));
  for (let i = 0; i < m.vertices; i++) colours.set(palette[index[i]] || palette[0], 3 * i);

  const whole = new THREE.BufferGeometry();
  whole.setAttribute("position", new THREE.BufferAttribute(positions, 3));
  whole.setIndex(new THREE.BufferAttribute(faces, 1));
  whole.computeVertexNormals();
  const colour = new THREE.BufferAttribute(colours, 3);

  // each face goes to the room most of its vertices are in (the first vertex's when all three differ)
  const faceRoom = new Uint16Array(m.faces);
  const counts = new Uint32Array(config.rooms.length);
  for (let t = 0; t < m.faces; t++) {
    const a = index[faces[3 * t]], b = index[faces[3 * t + 1]], c = index[faces[3 * t + 2]];
    faceRoom[t] = b === c ? b : a;
    counts[faceRoom[t]]++;
  }
  const roomFaces = Array.from(counts, (n) => new Uint32Array(3 * n));
  const fill = new Uint32Array(config.rooms.length);
  for (let t = 0; t < m.faces; t++) {
    const r = faceRoom[t];
    roomFaces[r].set(faces.subarray(3 * t, 3 * t + 3), fill[r]);
    fill[r] += 3;
  }

  // height above the floor, from mesh_to_map's third row (or along up from the lowest vertex)
  const up = new THREE.Vector3(...(config.up || [0, 0, 1])).normalize();
  const row = config.mesh_to_map ? config.mesh_to_map[2] : null;
  const heightAxis = row ? new THREE.Vector3(row[0], row[1], row[2]) : up.clone();
  const centreV = new THREE.Vector3(...centre);
  let heightOffset = row ? row[3] + heightAxis.dot(centreV) : 0;
  if (!row) {
    let low = Infinity;
    for (let i = 0; i < m.vertices; i++) low = Math.min(low, heightAxis.x * positions[3 * i] + heightAxis.y * positions[3 * i + 1] + heightAxis.z * positions[3 * i + 2]);
    heightOffset = -low;
  }
  const height = (p) => heightAxis.dot(p) + heightOffset;
  const cut = new THREE.Plane(heightAxis.clone().negate(), 0);
  const setCut = (h) => { cut.constant = h - heightOffset; };

  const shaded = new THREE.MeshLambertMaterial({ vertexColors: true, side: THREE.DoubleSide, clippingPlanes: [cut] });
  const flat = new THREE.MeshBasicMaterial({ vertexColors: true, side: THREE.DoubleSide, clippingPlanes: [cut] });
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xf4f4f4);
  const group = new THREE.Group();
  const meshes = roomFaces.map((ids, r) => {
    const g = new THREE.BufferGeometry();
    g.setAttribute("position", whole.getAttribute("position"));
    g.setAttribute("normal", whole.getAttribute("normal"));
    g.setAttribute("color", colour);
    g.setIndex(new THREE.BufferAttribute(ids, 1));
    const mesh = new THREE.Mesh(g, shaded);
    mesh.userData.room = r;
    group.add(mesh);
    return mesh;
  });
  scene.add(group);

  whole.computeBoundingSphere();
  const radius = whole.boundingSphere.radius || 1;
  const camera = new THREE.PerspectiveCamera(40, 1, radius / 100, radius * 20);
  camera.up.copy(up);
  const side = new THREE.Vector3(1, 0, 0);
  if (Math.abs(side.dot(up)) > 0.9) side.set(0, 1, 0);
  side.addScaledVector(up, -side.dot(up)).normalize();
  camera.position.copy(up).multiplyScalar(2.6 * radius).addScaledVector(side, 1.3 * radius);  // all in view
  const sky = new THREE.HemisphereLight(0xffffff, 0x888888, 1.6);
  sky.position.copy(up);
  scene.add(sky);
  const headlight = new THREE.DirectionalLight(0xffffff, 1.2);
  camera.add(headlight);
  scene.add(camera);

  view.insertBefore(renderer.domElement, view.firstChild);
  message.remove();
  const controls = new THREE.OrbitControls(camera, renderer.domElement);
  controls.target.set(0, 0, 0);
  controls.screenSpacePanning = true;

  function render() { renderer.render(scene, camera); }
  function resize() {
    const w = view.clientWidth, h = view.clientHeight;
    renderer.setSize(w, h, false);
    camera.aspect = w / Math.max(h, 1);
    camera.updateProjectionMatrix();
    render();
  }
  controls.addEventListener("change", render);
  window.addEventListener("resize", resize);

  const cutInput = document.getElementById("cut"), cutValue = document.getElementById("cut-value");
  const top = config.ceiling ? Math.ceil((config.ceiling + 0.5) * 20) / 20 : 4;
  cutInput.max = top;
  cutInput.value = config.ceiling ? Math.max(config.ceiling - 0.25, 0) : top;  // the ceiling off: look inside
  function onCut() { setCut(Number(cutInput.value)); cutValue.textContent = Number(cutInput.value).toFixed(2); render(); }
  cutInput.addEventListener("input", onCut);
  document.getElementById("shading").addEventListener("change", (event) => {
    meshes.forEach((mesh) => { mesh.material = event.target.checked ? shaded : flat; });
    render();
  });

  document.querySelectorAll("#legend tr.room").forEach((tr) => {
    tr.addEventListener("click", () => {
      const mesh = meshes[Number(tr.dataset.index)];
      mesh.visible = !mesh.visible;
      tr.classList.toggle("hidden", !mesh.visible);
      render();
    });
  });

  // hovering: the first visible, not cut-away surface under the pointer names its room
  const raycaster = new THREE.Raycaster(), pointer = new THREE.Vector2();
  let pending = null;
  renderer.domElement.addEventListener("pointermove", (event) => {
    pending = event;
    requestAnimationFrame(() => {
      if (!pending) return;
      const e = pending, box = renderer.domElement.getBoundingClientRect();
      pending = null;
      pointer.set(((e.clientX - box.left) / box.width) * 2 - 1, -((e.clientY - box.top) / box.height) * 2 + 1);
      raycaster.setFromCamera(pointer, camera);
      const limit = Number(cutInput.value);
      const hit = raycaster.intersectObjects(meshes.filter((mesh) => mesh.visible), false)
        .find((h) => height(h.point) <= limit);
      if (!hit) { tip.style.display = "none"; return; }
      tip.textContent = config.rooms[hit.object.userData.room].name;
      tip.style.left = `${e.clientX - box.left + 12}px`;
      tip.style.top = `${e.clientY - box.top + 12}px`;
      tip.style.display = "block";
    });
  });
  renderer.domElement.addEventListener("pointerleave", () => { tip.style.display = "none"; });

  onCut();
  resize();
  view.dataset.ready = "true";  // for tests and scripts: the first frame is drawn
})();
