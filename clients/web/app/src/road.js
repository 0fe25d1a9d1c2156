// road.js: the road the bridge serves at /road.json (clients/web/web_road.h), built into
// meshes: lanes coloured by their OpenDRIVE type with the light baked into the vertex colours
// (an unlit material: no per-pixel lighting on the software renderer), verges 2 cm below the
// road, markings 2 cm above the surface, solid or dashed (3 m on, 9 m off), all cut into 200 m tiles so that the camera's
// frustum culls what is behind or beside it (one draw call a tile). roadAt(x, y) answers from
// the built geometry (a ray from above), for the tests.
import * as THREE from 'three';

const TILE = 200; // m (a draw call each: culling against the cost of a call)
// lane colours (sRGB, as a colour picker gives them; made linear for the renderer)
const LANE_HEX = {
  driving: 0x5a5a5c, shoulder: 0x8a8478, border: 0x8c8c8c, sidewalk: 0xa8a49c, biking: 0x7a4c4c,
  parking: 0x6a6a72, median: 0x4d7340, restricted: 0x946456, curb: 0xb4b4b4, stop: 0x7a6450,
  none: 0x4a6e3a, other: 0x707070, verge: 0x3f7a2e,
};
const lin = (hex) => { const c = new THREE.Color(hex); return [c.r, c.g, c.b]; };
const LANE_RGB = Object.fromEntries(Object.entries(LANE_HEX).map(([k, v]) => [k, lin(v)]));
const MARK_RGB = lin(0xf2f2f2);
const MARK_W = 0.12, MARK_LIFT = 0.02, DASH_ON = 3, DASH_PERIOD = 12, VERGE_DROP = 0.02;
const LIGHT = new THREE.Vector3(-0.35, 0.45, 0.82).normalize();
export const TYPES = Object.keys(LANE_RGB).concat(['mark']);

// a tile's growing arrays
function tileOf(tiles, x, y) {
  const k = `${Math.floor(x / TILE)},${Math.floor(y / TILE)}`;
  let t = tiles.get(k);
  if (!t) tiles.set(k, (t = { pos: [], col: [], type: [] }));
  return t;
}
function shade(rgb, n) {
  const l = 0.62 + 0.38 * Math.max(0, n.dot(LIGHT));
  return [rgb[0] * l, rgb[1] * l, rgb[2] * l];
}
const va = new THREE.Vector3(), vb = new THREE.Vector3(), vn = new THREE.Vector3();
// unit normal at row r, edge e of a strip (central differences along the row and the edges)
function normalAt(P, rows, E, r, e, eLo, eHi) {
  const r0 = Math.max(0, r - 1), r1 = Math.min(rows - 1, r + 1);
  const i = (rr, ee) => 3 * (rr * E + ee);
  const a0 = i(r0, e), a1 = i(r1, e), b0 = i(r, eLo), b1 = i(r, eHi);
  va.set(P[a1] - P[a0], P[a1 + 1] - P[a0 + 1], P[a1 + 2] - P[a0 + 2]);
  vb.set(P[b1] - P[b0], P[b1 + 1] - P[b0 + 1], P[b1 + 2] - P[b0 + 2]);
  vn.crossVectors(va, vb);
  if (vn.z < 0) vn.negate();
  return vn.lengthSq() > 0 ? vn.normalize() : vn.set(0, 0, 1);
}
function pushTri(t, p, c, type) { // p: 9 numbers, c: 3 colours
  for (let k = 0; k < 9; k++) t.pos.push(p[k]);
  for (const cc of c) t.col.push(cc[0], cc[1], cc[2]);
  t.type.push(type);
}

function addStrip(tiles, st) {
  const E = st.edges, rows = st.rows, P = st.xyz;
  const at = (r, e) => 3 * (r * E + e);
  for (let e = 0; e + 1 < E; e++) {
    const name = st.types[e] in LANE_RGB ? st.types[e] : 'other';
    const rgb = LANE_RGB[name], ti = TYPES.indexOf(name);
    // verges VERGE_DROP below the road: where roads meet (junctions) one road's verge lies over
    // another's lanes, and the lanes must win the depth test
    const dz = name === 'verge' ? -VERGE_DROP : 0;
    const cols = [];
    for (let r = 0; r < rows; r++) // per row: the colour at edge e and e + 1 (this gap's)
      cols.push(shade(rgb, normalAt(P, rows, E, r, e, e, e + 1)), shade(rgb, normalAt(P, rows, E, r, e + 1, e, e + 1)));
    for (let r = 0; r + 1 < rows; r++) {
      const a = at(r, e), b = at(r, e + 1), c = at(r + 1, e), d = at(r + 1, e + 1);
      const t = tileOf(tiles, (P[a] + P[d]) / 2, (P[a + 1] + P[d + 1]) / 2);
      const ca = cols[2 * r], cb = cols[2 * r + 1], cc = cols[2 * r + 2], cd = cols[2 * r + 3];
      // counter-clockwise seen from above (edges go right to left, rows forward): front faces
      pushTri(t, [P[a], P[a + 1], P[a + 2] + dz, P[d], P[d + 1], P[d + 2] + dz, P[b], P[b + 1], P[b + 2] + dz], [ca, cd, cb], ti);
      pushTri(t, [P[a], P[a + 1], P[a + 2] + dz, P[c], P[c + 1], P[c + 2] + dz, P[d], P[d + 1], P[d + 2] + dz], [ca, cc, cd], ti);
    }
  }
}

// a marking polyline as quads MARK_W wide along its points; a dashed one cut exactly at its
// dashes (DASH_ON of every DASH_PERIOD metres of length), so that a straight dash is one quad
function addMark(tiles, m) {
  const P = m.xyz, ti = TYPES.indexOf('mark'), c = [MARK_RGB, MARK_RGB, MARK_RGB];
  const quad = (x0, y0, z0, x1, y1, z1) => {
    const len = Math.hypot(x1 - x0, y1 - y0);
    if (len < 1e-6) return;
    const nx = (-(y1 - y0) / len) * (MARK_W / 2), ny = ((x1 - x0) / len) * (MARK_W / 2);
    const za = z0 + MARK_LIFT, zb = z1 + MARK_LIFT;
    const t = tileOf(tiles, (x0 + x1) / 2, (y0 + y1) / 2);
    pushTri(t, [x0 - nx, y0 - ny, za, x1 - nx, y1 - ny, zb, x1 + nx, y1 + ny, zb], c, ti);
    pushTri(t, [x0 - nx, y0 - ny, za, x1 + nx, y1 + ny, zb, x0 + nx, y0 + ny, za], c, ti);
  };
  let dist = 0;
  for (let i = 0; i + 5 < P.length; i += 3) {
    const x0 = P[i], y0 = P[i + 1], z0 = P[i + 2], x1 = P[i + 3], y1 = P[i + 4], z1 = P[i + 5];
    const len = Math.hypot(x1 - x0, y1 - y0);
    if (m.kind !== 'dashed') { quad(x0, y0, z0, x1, y1, z1); dist += len; continue; }
    // the parts of [dist, dist + len] inside a dash [k P, k P + ON]
    for (let k = Math.floor(dist / DASH_PERIOD); k * DASH_PERIOD < dist + len; k++) {
      const a = Math.max(dist, k * DASH_PERIOD), b = Math.min(dist + len, k * DASH_PERIOD + DASH_ON);
      if (b <= a || len < 1e-9) continue;
      const u = (a - dist) / len, v = (b - dist) / len;
      quad(x0 + (x1 - x0) * u, y0 + (y1 - y0) * u, z0 + (z1 - z0) * u, x0 + (x1 - x0) * v, y0 + (y1 - y0) * v, z0 + (z1 - z0) * v);
    }
    dist += len;
  }
}

// The road's group (tiles, grass) for scene; info: counts for the page's state.
export function buildRoad(m, material, grassMaterial) {
  const tiles = new Map();
  for (const st of m.strips || []) addStrip(tiles, st);
  for (const mk of m.marks || []) addMark(tiles, mk);
  const group = new THREE.Group();
  const box = new THREE.Box3();
  let tris = 0;
  for (const t of tiles.values()) {
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.Float32BufferAttribute(t.pos, 3));
    g.setAttribute('color', new THREE.Float32BufferAttribute(t.col, 3));
    g.computeBoundingSphere();
    g.computeBoundingBox();
    box.union(g.boundingBox);
    const mesh = new THREE.Mesh(g, material);
    mesh.userData.type = Uint8Array.from(t.type);
    mesh.renderOrder = 0; // before the grass: the depth test rejects the grass under the road
    group.add(mesh);
    tris += t.type.length;
  }
  // the grass: one plane under everything, 3 km beyond the road's extent
  const gz = typeof m.ground_z === 'number' ? m.ground_z : box.isEmpty() ? 0 : box.min.z - 0.5;
  const cx = box.isEmpty() ? 0 : (box.min.x + box.max.x) / 2, cy = box.isEmpty() ? 0 : (box.min.y + box.max.y) / 2;
  const sx = (box.isEmpty() ? 0 : box.max.x - box.min.x) + 6000, sy = (box.isEmpty() ? 0 : box.max.y - box.min.y) + 6000;
  // (in 16 x 16 cells and pushed back in depth: one huge pair of triangles, clipped at the near
  // plane by the software rasteriser, came out in front of the road at some camera positions)
  const grass = new THREE.Mesh(new THREE.PlaneGeometry(sx, sy, 16, 16), grassMaterial);
  grassMaterial.polygonOffset = true;
  grassMaterial.polygonOffsetFactor = 2;
  grassMaterial.polygonOffsetUnits = 8;
  grass.position.set(cx, cy, gz);
  grass.renderOrder = 5;
  group.add(grass);
  return { group, tiles: group.children.filter((c) => c !== grass), tris, groundZ: gz };
}

// the road surface under (x, y) as drawn: {z, type} of the first triangle a ray from above hits
// (markings are 2 cm above their lane), or null off the drawn road
const ray = new THREE.Raycaster();
export function roadAt(tiles, x, y) {
  ray.set(new THREE.Vector3(x, y, 10000), new THREE.Vector3(0, 0, -1));
  const hits = ray.intersectObjects(tiles, false);
  if (!hits.length) return null;
  const h = hits[0];
  return { z: h.point.z, type: TYPES[h.object.userData.type[h.faceIndex]] };
}
