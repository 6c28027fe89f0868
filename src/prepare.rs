//! Stage 4, world faces: world positions, face normals (cross product, or
//! Newell's vector for polygons), centroids, triangulation (fan where valid,
//! else ear clipping), vertex normals with the crease angle, and the facts
//! `cull = "auto"` needs (SCENE.md "Normals" and "Exactness of every
//! shortcut").

use std::collections::BTreeSet;

use glam::{DMat3, DMat4, DVec3, Vec3};
use rustc_hash::FxHashMap as HashMap;

use crate::mesh::Mesh;
use crate::scene::{Material, ModelSpec};
use crate::transform;

/// Which face of the scene: models in order, then faces in file order. The
/// derived order is the draw order, which breaks depth ties.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct FaceId {
    /// Index of the `[[model]]`.
    pub model: u32,
    /// Index of the polygon in the file.
    pub face: u32,
}

/// One polygon in world space.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorldFace {
    /// `(P1 - P0) x (P2 - P0)`, or Newell's vector; length twice the area.
    pub normal: Vec3,
    /// `normal` normalised (zero for a degenerate face).
    pub unit_normal: Vec3,
    /// Mean of the polygon's vertices.
    pub centroid: Vec3,
    /// The same in f64, from the f64 world positions (flat shading lights
    /// `centroid64 - eye`, exact for a model far from the origin).
    pub centroid64: DVec3,
    /// Index into [`WorldModel::materials`].
    pub material: u32,
}

impl WorldFace {
    /// A face with a zero normal covers nothing and is never lit.
    pub fn is_degenerate(&self) -> bool {
        self.unit_normal == Vec3::ZERO
    }
}

/// One triangle of a polygon's triangulation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WorldTriangle {
    /// Index of its face in [`WorldModel::faces`].
    pub face: u32,
    /// Indices into [`WorldModel::corner_positions`] (and the corner
    /// normals), turning the polygon's way.
    pub corners: [u32; 3],
}

/// A model placed in the world, ready to be clipped and drawn.
#[derive(Debug, Clone)]
pub struct WorldModel {
    /// World position of every polygon corner.
    pub corner_positions: Vec<Vec3>,
    /// Unit world vertex normal of every corner (empty unless asked for).
    pub corner_normals: Vec<Vec3>,
    /// Every polygon, in file order.
    pub faces: Vec<WorldFace>,
    /// Every triangle, in face order, degenerate faces left out.
    pub triangles: Vec<WorldTriangle>,
    /// Materials of the faces.
    pub materials: Vec<Material>,
    /// Closed (every edge of the drawn triangles used once in each
    /// direction, by position) and oriented outward (every connected
    /// component of clearly positive signed volume).
    pub closed_outward: bool,
    /// The bounding box of every vertex position (`None` without any): a
    /// frame can reject the whole model, or prove it beyond the near
    /// plane, from its eight corners.
    pub bounds: Option<(DVec3, DVec3)>,
    /// Every world vertex position, by the file's vertex index.
    pub positions: Vec<Vec3>,
    /// The same in f64, as transformed: projection and snapping start from
    /// these (rounding them to f32 first would move a snapped vertex by a
    /// step now and then), and normals and triangulation are computed from
    /// them.
    pub positions64: Vec<DVec3>,
    /// The vertex index of every corner (into [`WorldModel::positions`]).
    pub corner_vertex: Vec<u32>,
    /// The vertex indices of every triangle's corners, in
    /// [`WorldModel::triangles`] order: `corner_vertex` of its `corners`,
    /// gathered once here so that a frame's setup reads one array, not two.
    pub triangle_vertices: Vec<[u32; 3]>,
    /// Per corner, its index into [`WorldModel::light_keys`] (empty unless
    /// vertex normals were made): corners with the same vertex, corner
    /// normal (by bits) and material share one, so gouraud lights each
    /// distinct key once a frame.
    pub corner_slot: Vec<u32>,
    /// The distinct (vertex, corner normal, material) of the corners, in
    /// the order of their first corner (empty unless vertex normals).
    pub light_keys: Vec<LightKey>,
}

/// What a gouraud vertex colour depends on besides the frame: the vertex
/// (its position), the corner normal and the face's material.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LightKey {
    /// Index into [`WorldModel::positions64`].
    pub vertex: u32,
    /// Index into [`WorldModel::materials`].
    pub material: u32,
    /// The unit corner normal.
    pub normal: Vec3,
}

impl LightKey {
    /// Whether `self` is the key (`vertex`, normal of bits `normal_bits`,
    /// `material`).
    #[inline]
    fn is(&self, vertex: u32, normal_bits: [u32; 3], material: u32) -> bool {
        self.vertex == vertex
            && self.material == material
            && self.normal.to_array().map(f32::to_bits) == normal_bits
    }
}

/// Places `mesh` in the world as `spec` says. Vertex normals are computed
/// only when `vertex_normals` is set (gouraud and phong need them).
pub fn prepare(spec: &ModelSpec, mesh: &Mesh, vertex_normals: bool) -> WorldModel {
    let world_from_model = transform::world_from_model(spec, mesh);
    prepare_with(&world_from_model, spec.crease_deg, mesh, vertex_normals)
}

/// [`prepare`] with an explicit matrix.
pub fn prepare_with(
    world_from_model: &DMat4,
    crease_deg: f32,
    mesh: &Mesh,
    vertex_normals: bool,
) -> WorldModel {
    // Step 1: world positions.
    let positions64: Vec<DVec3> = mesh
        .positions
        .iter()
        .map(|p| world_from_model.transform_point3(p.as_dvec3()))
        .collect();
    #[allow(clippy::cast_possible_truncation)]
    let positions: Vec<Vec3> = positions64.iter().map(|p| p.as_vec3()).collect();
    let corner_positions: Vec<Vec3> = mesh
        .corners
        .iter()
        .map(|c| positions[c.position as usize])
        .collect();

    // Step 2: faces and their triangulations.
    let mut faces = Vec::with_capacity(mesh.polygons.len());
    let mut normals64 = Vec::with_capacity(mesh.polygons.len());
    let mut triangles = Vec::with_capacity(mesh.corners.len());
    for (f, poly) in mesh.polygons.iter().enumerate() {
        let first = poly.first as usize;
        let pts: Vec<DVec3> = mesh.corners[first..first + poly.count as usize]
            .iter()
            .map(|c| positions64[c.position as usize])
            .collect();
        let normal = face_normal(&pts);
        normals64.push(normal);
        let centroid = pts.iter().sum::<DVec3>() / pts.len() as f64;
        #[allow(clippy::cast_possible_truncation)]
        let unit = normal.normalize_or_zero().as_vec3();
        let face = WorldFace {
            normal: normal.as_vec3(),
            unit_normal: if unit.is_finite() { unit } else { Vec3::ZERO },
            centroid: centroid.as_vec3(),
            centroid64: centroid,
            material: poly.material,
        };
        let face_index = u32::try_from(f).unwrap_or(u32::MAX);
        if !face.is_degenerate() {
            let model: Vec<Vec3> = mesh.corners[first..first + poly.count as usize]
                .iter()
                .map(|c| mesh.positions[c.position as usize])
                .collect();
            for t in triangulate_polygon(&pts, &model, normal) {
                triangles.push(WorldTriangle {
                    face: face_index,
                    corners: t.map(|k| poly.first + k),
                });
            }
        }
        faces.push(face);
    }

    // Step 3: vertex normals, if the shading needs them.
    let corner_normals = if vertex_normals {
        let normal_from_model = transform::normal_from_model(world_from_model);
        compute_corner_normals(mesh, &faces, &normals64, &normal_from_model, crease_deg)
    } else {
        Vec::new()
    };
    let (corner_slot, light_keys) = if vertex_normals {
        light_slots(mesh, &corner_normals)
    } else {
        (Vec::new(), Vec::new())
    };

    let corner_vertex: Vec<u32> = mesh.corners.iter().map(|c| c.position).collect();
    let closed_outward = is_closed_outward(&positions, &corner_vertex, &triangles);
    let bounds = positions64
        .iter()
        .fold(None, |acc: Option<(DVec3, DVec3)>, &p| {
            Some(acc.map_or((p, p), |(lo, hi)| (lo.min(p), hi.max(p))))
        });
    let triangle_vertices = triangles
        .iter()
        .map(|t| t.corners.map(|c| corner_vertex[c as usize]))
        .collect();
    WorldModel {
        bounds,
        corner_positions,
        corner_normals,
        faces,
        triangles,
        materials: mesh.materials.clone(),
        closed_outward,
        positions,
        positions64,
        corner_vertex,
        triangle_vertices,
        corner_slot,
        light_keys,
    }
}

/// The distinct (vertex, normal bits, material) keys of `mesh`'s corners,
/// in the order of their first corner, and each corner's index into them
/// (`corner_normals` one per corner).
///
/// Each vertex keeps a chain of its keys, searched in full, so a corner
/// costs a few comparisons and no hashing; a vertex with more than
/// `CHAIN` keys (the apex of a big faceted fan) puts the rest in one hash
/// map, so no vertex costs more than `CHAIN` comparisons a corner.
fn light_slots(mesh: &Mesh, corner_normals: &[Vec3]) -> (Vec<u32>, Vec<LightKey>) {
    const CHAIN: usize = 16;
    const END: u32 = u32::MAX;
    let mut slot_of = vec![0u32; mesh.corners.len()];
    let mut keys: Vec<LightKey> =
        Vec::with_capacity(mesh.positions.len() + mesh.positions.len() / 2);
    // Per vertex its latest key in the chain; per key the one before.
    let mut head = vec![END; mesh.positions.len()];
    let mut next: Vec<u32> = Vec::with_capacity(keys.capacity());
    let mut overflow: HashMap<(u32, [u32; 3], u32), u32> = HashMap::default();
    for poly in &mesh.polygons {
        let first = poly.first as usize;
        let range = first..first + poly.count as usize;
        for ((c, normal), slot) in mesh.corners[range.clone()]
            .iter()
            .zip(&corner_normals[range.clone()])
            .zip(&mut slot_of[range])
        {
            let (vertex, material) = (c.position, poly.material);
            let bits = normal.to_array().map(f32::to_bits);
            let mut s = head.get(vertex as usize).copied().unwrap_or(END);
            let mut walked = 0;
            while s != END && !keys[s as usize].is(vertex, bits, material) {
                s = next[s as usize];
                walked += 1;
            }
            if s == END {
                let fresh = u32::try_from(keys.len()).unwrap_or(END);
                if walked < CHAIN {
                    if let Some(h) = head.get_mut(vertex as usize) {
                        next.push(*h);
                        *h = fresh;
                    } else {
                        next.push(END);
                    }
                    s = fresh;
                } else {
                    s = *overflow.entry((vertex, bits, material)).or_insert(fresh);
                    if s == fresh {
                        next.push(END);
                    }
                }
                if s == fresh {
                    keys.push(LightKey {
                        vertex,
                        material,
                        normal: *normal,
                    });
                }
            }
            *slot = s;
        }
    }
    (slot_of, keys)
}

/// `N = (P1 - P0) x (P2 - P0)` for a triangle, Newell's vector for more
/// vertices (relative to P0, which changes nothing mathematically and keeps
/// precision far from the origin).
pub fn face_normal(pts: &[DVec3]) -> DVec3 {
    if pts.len() == 3 {
        return (pts[1] - pts[0]).cross(pts[2] - pts[0]);
    }
    let p0 = pts[0];
    let mut n = DVec3::ZERO;
    for i in 0..pts.len() {
        let a = pts[i] - p0;
        let b = pts[(i + 1) % pts.len()] - p0;
        n.x += (a.y - b.y) * (a.z + b.z);
        n.y += (a.z - b.z) * (a.x + b.x);
        n.z += (a.x - b.x) * (a.y + b.y);
    }
    n
}

/// `((b - a) x (c - a)) . n`: positive where a, b, c turn the polygon's way.
fn turn(a: DVec3, b: DVec3, c: DVec3, n: DVec3) -> f64 {
    (b - a).cross(c - a).dot(n)
}

/// Whether `p` lies in or on triangle a, b, c (which turns `n`'s way).
fn in_or_on(p: DVec3, a: DVec3, b: DVec3, c: DVec3, n: DVec3) -> bool {
    #[cfg(test)]
    tests::IN_OR_ON_CALLS.with(|calls| calls.set(calls.get() + 1));
    turn(a, b, p, n) >= 0.0 && turn(b, c, p, n) >= 0.0 && turn(c, a, p, n) >= 0.0
}

/// Whether vertex `p`, with ring neighbours `q`, keeps triangle `t` (which
/// turns `n`'s way, `p` not one of its corners) from being cut: a vertex
/// elsewhere when it lies in or on the triangle ([`in_or_on`]); one at a
/// corner's position, where the polygon touches itself (a hole's bridge, two
/// parts meeting at a point), when one of its two edges leaves that corner
/// into the triangle (a neighbour strictly inside the triangle's angle
/// there). Its edges along the triangle's sides or outside it do not.
fn blocks(p: DVec3, q: [DVec3; 2], t: [DVec3; 3], n: DVec3) -> bool {
    let [a, b, c] = t;
    if p != a && p != b && p != c {
        return in_or_on(p, a, b, c, n);
    }
    q.iter().any(|&q| {
        let (ab, bc, ca) = (
            turn(a, b, q, n) > 0.0,
            turn(b, c, q, n) > 0.0,
            turn(c, a, q, n) > 0.0,
        );
        (p == a && ab && ca) || (p == b && ab && bc) || (p == c && bc && ca)
    })
}

/// Triangulates a polygon (local corner indices), SCENE.md "Normals": the
/// fan (0, k, k+1) when every fan triangle turns the polygon's way strictly
/// and no other vertex lies in or on one; otherwise ear clipping in the
/// polygon's plane, cutting each time the first ear in vertex order. A
/// polygon with no ear (self-intersecting) cuts its first convex corner, or
/// its first corner. Where a polygon touches itself (a vertex visited
/// twice: a hole's bridge, parts meeting at a point), a vertex at a
/// triangle's corner is judged by its edges (`blocks`), and a spike out
/// and back (a corner whose neighbours are at one place) is cut first; the
/// contract is silent there, and this cuts such polygons into triangles
/// inside them.
///
/// The answer is that of the plain tests (every vertex against every fan
/// triangle, every remaining vertex against every candidate ear), each
/// `turn` evaluated as written; only fewer of them are evaluated: the fan
/// is usually proven empty from the angles around vertex 0 in linear time
/// (`fan_provably_empty`); otherwise the vertices go into a `VertexTree`,
/// whose searches pass over the boxes of vertices that no rounding can put
/// in or on the triangle. Ear clipping remembers what it learnt about each
/// corner (a blocked corner's search resumes after its blocker once that
/// is cut) and keeps the unknown corners, the ears and the convex corners
/// in index order, so a step costs a few searches, not a walk round the
/// polygon. A large convex or smooth polygon (say one the fan would do but
/// for rounding) costs about n log n; the worst case, many vertices near
/// the candidate ears (a comb), stays O(n^2) tests: between changes of a
/// corner's neighbours each vertex is tested against it at most once.
pub fn triangulate(pts: &[DVec3], n: DVec3) -> Vec<[u32; 3]> {
    let count = pts.len();
    let Ok(count32) = u32::try_from(count) else {
        return Vec::new();
    };
    if count < 3 {
        return Vec::new();
    }
    if count == 3 {
        return vec![[0, 1, 2]];
    }
    let fan_turns = (1..count - 1).all(|k| turn(pts[0], pts[k], pts[k + 1], n) > 0.0);
    let mut tree = None;
    let fan_ok = fan_turns
        && (fan_provably_empty(pts, n) || {
            let tree = tree.insert(VertexTree::new(pts));
            let prev: Vec<usize> = (0..count).map(|i| (i + count - 1) % count).collect();
            let next: Vec<usize> = (0..count).map(|i| (i + 1) % count).collect();
            (1..count - 1).all(|k| {
                tree.find(pts, [0, k, k + 1], 0, n, (&prev, &next))
                    .is_none()
            })
        });
    if fan_ok {
        return (1..count32 - 1).map(|k| [0, k, k + 1]).collect();
    }
    ear_clip(pts, n, tree.unwrap_or_else(|| VertexTree::new(pts)))
}

/// [`triangulate`] of a face's polygon after dropping each corner at the
/// same model position as the corner before it (a vertex repeated in a
/// row: an exporter's duplicate, or distinct points that the model's `f32`
/// positions made equal, as on a small cap placed millions away). Such a
/// corner bounds nothing, but its zero-area corners would leave ear
/// clipping without an ear and cut triangles outside the polygon. Corner
/// 0 is kept, so the fan is anchored where SCENE.md anchors it; a polygon
/// with no repeat is triangulated as it is.
pub fn triangulate_polygon(pts: &[DVec3], model: &[Vec3], n: DVec3) -> Vec<[u32; 3]> {
    let mut keep: Vec<u32> = (0..model.len())
        .filter(|&i| i == 0 || model[i] != model[i - 1])
        .filter_map(|i| u32::try_from(i).ok())
        .collect();
    while keep.len() > 1 && keep.last().is_some_and(|&i| model[i as usize] == model[0]) {
        keep.pop();
    }
    if keep.len() == pts.len() {
        return triangulate(pts, n);
    }
    let kept: Vec<DVec3> = keep.iter().map(|&i| pts[i as usize]).collect();
    triangulate(&kept, n)
        .into_iter()
        .map(|t| t.map(|k| keep[k as usize]))
        .collect()
}

/// Whether no vertex j (other than 0, k, k+1) can lie in or on fan triangle
/// (0, k, k+1) by [`in_or_on`] as evaluated in f64, for any k, given that
/// every fan triangle turns the polygon's way. `false` means "not proven":
/// the caller then tests the fan triangles against the vertices, through a
/// [`VertexTree`].
///
/// With `q_j = P_j - P_0` projected on the polygon's plane and `w_k` the
/// angle from `q_k` to `q_{k+1}`: if every `w_k` is in (0, pi) and they sum
/// to less than 2 pi, the directions of the `q_j` increase strictly around
/// P_0 and never come round again, so every other vertex is outside the
/// wedge of fan triangle k at P_0, at an angle of at least `margin` from
/// it; then one of `turn(P_0, P_k, P_j)` and `turn(P_{k+1}, P_0, P_j)` (the
/// two edges at P_0) is negative by at least `sin(margin)` times the
/// lengths. `margin` is chosen so that this is far beyond their rounding
/// errors (at most about 1.4e-15 of `|n| |u| |v|` for `(u x v) . n` with
/// the differences `u`, `v` as [`turn`] forms them; the second edge's `v`
/// is `q_j - q_{k+1}`, hence the ratio of the longest to the shortest
/// `q_j`), and each computed angle's error (about 1e-15 times the square of
/// how much longer a `q_j` is than its projection) is allowed for 1000
/// times over. Magnitudes are kept far from overflow and underflow, where
/// relative error bounds do not hold.
fn fan_provably_empty(pts: &[DVec3], n: DVec3) -> bool {
    let n_len = n.length();
    let unit = n / n_len;
    if !(n_len > 1e-100 && n_len < 1e100 && unit.is_finite()) {
        return false;
    }
    let q: Vec<DVec3> = pts[1..].iter().map(|&p| p - pts[0]).collect();
    // r: the most a q_j is longer than its projection; lo, hi: its lengths.
    let (mut r, mut lo, mut hi) = (1.0_f64, f64::INFINITY, 0.0_f64);
    for v in &q {
        let len = v.length();
        let flat = v.cross(unit).length();
        if !(flat > 0.0 && len.is_finite()) {
            return false;
        }
        r = r.max(len / flat);
        lo = lo.min(len);
        hi = hi.max(len);
    }
    if !(hi < 1e100 && n_len * hi * hi < 1e200 && n_len * lo * lo > 1e-200 * (1.0 + n_len)) {
        return false;
    }
    let slack = 1e-12 * r * r;
    let margin = 1e-11 * r * r * (1.0 + hi / lo);
    let mut total = 0.0;
    for w in q.windows(2) {
        let (a, b) = (w[0], w[1]);
        let sin = a.cross(b).dot(unit);
        let cos = a.dot(b) - a.dot(unit) * b.dot(unit);
        let angle = sin.atan2(cos);
        if !(angle > 2.0 * margin + slack && angle < std::f64::consts::PI - margin - slack) {
            return false;
        }
        total += angle + slack;
    }
    total < std::f64::consts::TAU - margin
}

/// The most that [`turn`]`(a, b, p, n)`, rounded as it is evaluated, can
/// be for any `p` in the box `lo..=hi` (NaN if that is unknown). Every
/// step of [`turn`] (`w = p - a`, `u x w`, the dot product with `n`, in
/// glam's order of operations) is a sum, difference or product of two
/// values, and rounding to nearest is monotonic, so with one argument fixed
/// or each in a range, the step's least and most are those at the ends of
/// the ranges: interval arithmetic in the same rounding bounds what [`turn`]
/// computes for every `p` in the box, with no error analysis. A NaN at any
/// step reaches the result, and a `p` for which [`turn`] is NaN is in or on
/// nothing.
fn turn_upper(a: DVec3, b: DVec3, lo: DVec3, hi: DVec3, n: DVec3) -> f64 {
    let u = b - a;
    let (wl, wh) = (lo - a, hi - a);
    // `s * w` for `w` in `l..=h`, as (least, most).
    let times = |s: f64, l: f64, h: f64| {
        if s >= 0.0 {
            (s * l, s * h)
        } else {
            (s * h, s * l)
        }
    };
    let minus = |(al, ah): (f64, f64), (bl, bh): (f64, f64)| (al - bh, ah - bl);
    // `u x w` as glam forms it: (u.y w.z - w.y u.z, u.z w.x - w.z u.x,
    // u.x w.y - w.x u.y).
    let cx = minus(times(u.y, wl.z, wh.z), times(u.z, wl.y, wh.y));
    let cy = minus(times(u.z, wl.x, wh.x), times(u.x, wl.z, wh.z));
    let cz = minus(times(u.x, wl.y, wh.y), times(u.y, wl.x, wh.x));
    // The most of `c * s` for `c` in `(l, h)`.
    let most = |(l, h): (f64, f64), s: f64| if s >= 0.0 { h * s } else { l * s };
    most(cx, n.x) + most(cy, n.y) + most(cz, n.z)
}

/// A polygon's vertices in a k-d tree of boxes, for "the first remaining
/// vertex, in the tree's order, that lies in or on this triangle" without
/// testing every one. The vertices are put in an order (`order`) in which
/// every node holds a run: each node splits its run at the median of its
/// box's widest coordinate. A search visits the nodes depth first, the
/// first child first, so it meets the vertices in that order; it passes
/// over a box when [`turn_upper`] shows that one of the triangle's three
/// edge tests is negative for every point in it, and tests the others
/// exactly, by [`in_or_on`]. A search can start from any place in the
/// order: one that resumes after a blocker that has since been cut tests no
/// vertex again.
struct VertexTree {
    /// Vertex indices; each node's are a contiguous run of them.
    order: Vec<u32>,
    /// Per vertex, its place in `order`.
    place: Vec<u32>,
    /// The nodes, the root first, each node's first child just after it.
    nodes: Vec<Node>,
    /// Per vertex, whether it is still in the polygon.
    live: Vec<bool>,
    /// The nodes still to visit, kept between searches.
    stack: Vec<u32>,
}

/// One box of [`VertexTree`].
#[derive(Debug, Clone, Copy)]
struct Node {
    /// The least coordinates of its vertices (NaN ones left out).
    lo: DVec3,
    /// The greatest.
    hi: DVec3,
    /// Its vertices: `order[start..end]`.
    start: u32,
    /// See `start`.
    end: u32,
    /// Its second child; 0 for a leaf.
    right: u32,
    /// How many of its vertices are still in the polygon.
    live: u32,
}

impl VertexTree {
    /// Vertices at most in a leaf.
    const LEAF: usize = 8;

    /// The tree of `pts` (at most `u32::MAX` of them), every one in the
    /// polygon.
    fn new(pts: &[DVec3]) -> Self {
        let count = pts.len();
        let index = |i: usize| u32::try_from(i).unwrap_or(u32::MAX);
        let mut tree = VertexTree {
            order: (0..count).map(index).collect(),
            place: vec![0; count],
            nodes: Vec::with_capacity(2 * count / Self::LEAF + 1),
            live: vec![true; count],
            stack: Vec::new(),
        };
        tree.build(pts, 0, count);
        for (k, &i) in tree.order.iter().enumerate() {
            tree.place[i as usize] = index(k);
        }
        tree
    }

    /// Adds the node of `order[start..end]` and those below it; returns
    /// its index.
    fn build(&mut self, pts: &[DVec3], start: usize, end: usize) -> u32 {
        let index = u32::try_from(self.nodes.len()).unwrap_or(u32::MAX);
        // `f64::min` and `max` pass over NaN (glam's `DVec3::min` would
        // not: a NaN would drop the coordinates before it).
        let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
        for &i in &self.order[start..end] {
            let p = pts[i as usize];
            lo = DVec3::new(lo.x.min(p.x), lo.y.min(p.y), lo.z.min(p.z));
            hi = DVec3::new(hi.x.max(p.x), hi.y.max(p.y), hi.z.max(p.z));
        }
        let span = |i: usize| u32::try_from(i).unwrap_or(u32::MAX);
        self.nodes.push(Node {
            lo,
            hi,
            start: span(start),
            end: span(end),
            right: 0,
            live: span(end - start),
        });
        if end - start <= Self::LEAF {
            return index;
        }
        let size = hi - lo;
        let axis = if size.x >= size.y && size.x >= size.z {
            0
        } else if size.y >= size.z {
            1
        } else {
            2
        };
        let mid = start + (end - start) / 2;
        self.order[start..end].select_nth_unstable_by(mid - start, |&i, &j| {
            pts[i as usize][axis].total_cmp(&pts[j as usize][axis])
        });
        self.build(pts, start, mid);
        let right = self.build(pts, mid, end);
        self.nodes[index as usize].right = right;
        index
    }

    /// Takes vertex `j` out of the polygon.
    fn remove(&mut self, j: usize) {
        if !std::mem::replace(&mut self.live[j], false) {
            return;
        }
        let place = self.place[j];
        let mut index = 0;
        loop {
            let node = &mut self.nodes[index];
            node.live -= 1;
            if node.right == 0 {
                break;
            }
            let right = node.right as usize;
            index = if place < self.nodes[right].start {
                index + 1
            } else {
                right
            };
        }
    }

    /// The first vertex from place `from` of the order on, still in the
    /// polygon and other than the three corners, that keeps triangle
    /// `corners` from being cut (by [`blocks`], with its neighbours in the
    /// ring `prev`, `next`), if there is one.
    fn find(
        &mut self,
        pts: &[DVec3],
        corners: [usize; 3],
        from: usize,
        n: DVec3,
        (prev, next): (&[usize], &[usize]),
    ) -> Option<usize> {
        let [a, b, c] = corners.map(|i| pts[i]);
        // Boxes are passed over only with finite inputs, which keeps the
        // reasoning of `turn_upper` about plain numbers.
        let prune = a.is_finite() && b.is_finite() && c.is_finite() && n.is_finite();
        self.stack.clear();
        self.stack.push(0);
        while let Some(index) = self.stack.pop() {
            #[cfg(test)]
            tests::NODE_VISITS.with(|visits| visits.set(visits.get() + 1));
            let node = self.nodes[index as usize];
            if node.live == 0 || node.end as usize <= from {
                continue;
            }
            let (lo, hi) = (node.lo, node.hi);
            if prune
                && lo.is_finite()
                && hi.is_finite()
                && (turn_upper(a, b, lo, hi, n) < 0.0
                    || turn_upper(b, c, lo, hi, n) < 0.0
                    || turn_upper(c, a, lo, hi, n) < 0.0)
            {
                continue;
            }
            if node.right == 0 {
                let run = from.max(node.start as usize)..node.end as usize;
                let found = self.order[run].iter().map(|&j| j as usize).find(|&j| {
                    self.live[j]
                        && !corners.contains(&j)
                        && blocks(pts[j], [pts[prev[j]], pts[next[j]]], [a, b, c], n)
                });
                if found.is_some() {
                    return found;
                }
            } else {
                // The first child is visited first: the tree's order.
                self.stack.extend([node.right, index + 1]);
            }
        }
        None
    }

    /// The place in the order just after vertex `j`'s.
    fn after(&self, j: usize) -> usize {
        self.place[j] as usize + 1
    }
}

/// What ear clipping knows about a corner while its neighbours stay the
/// same: the remaining vertices only ever shrink, so a reflex corner stays
/// reflex, an ear stays an ear, and a corner blocked by a vertex stays
/// blocked until that vertex is cut (the vertices before it, in the order
/// of [`VertexTree`], were tested and need not be again).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Corner {
    /// Not judged since its neighbours last changed (0), or since its
    /// blocker was cut: no remaining vertex before this place in the order
    /// of [`VertexTree`] blocks it.
    Unknown(usize),
    /// Does not turn the polygon's way (or is cut).
    Reflex,
    /// Turns the polygon's way; this vertex lies in or on its triangle.
    Blocked(usize),
    /// Turns the polygon's way and no remaining vertex lies in or on it.
    Ear,
}

/// Ear clipping in vertex order (see [`triangulate`]): the corners form a
/// ring in index order, and each step cuts the first ear from the lowest
/// remaining index, else the first convex corner, else the first corner.
///
/// Each corner's state is kept: a cut corner's two neighbours become
/// unknown again, and so does every corner that the cut vertex blocked
/// (its search to resume after that vertex). The unknown corners, the ears
/// and the blocked (convex) corners are kept in ordered sets: a step judges
/// the unknown corners below the first ear (all of them if there is no
/// ear), and then the first ear is at hand, else the first convex corner.
/// A corner's state is a fact about the polygon that remains, so judging
/// it at any time gives the same answer as the walk from the first corner
/// that the plain version makes each step.
fn ear_clip(pts: &[DVec3], n: DVec3, tree: VertexTree) -> Vec<[u32; 3]> {
    let count = pts.len();
    let mut clip = Clipper {
        pts,
        n,
        tree,
        next: (0..count).map(|i| (i + 1) % count).collect(),
        prev: (0..count).map(|i| (i + count - 1) % count).collect(),
        corners: vec![Corner::Unknown(0); count],
        unknown: (0..count).collect(),
        ears: BTreeSet::new(),
        convex: BTreeSet::new(),
        blocked_by: vec![Vec::new(); count],
        spikes: BTreeSet::new(),
    };
    for v in 0..count {
        clip.check_spike(v);
    }
    // The vertices at each place that more than one of them shares.
    let mut same: HashMap<[u64; 3], Vec<usize>> = HashMap::default();
    for (i, &p) in pts.iter().enumerate() {
        same.entry(place_key(p)).or_default().push(i);
    }
    same.retain(|_, group| group.len() > 1);
    // The first remaining vertex in index order.
    let mut head = 0;
    let mut out = Vec::with_capacity(count - 2);
    // Indices below `count`, which [`triangulate`] checked fits in u32.
    let tri =
        |a: usize, b: usize, c: usize| [a, b, c].map(|i| u32::try_from(i).unwrap_or(u32::MAX));
    for _ in 3..count {
        // A spike goes first: it covers nothing, and an ear beside it
        // could reach over the part of the polygon it points into.
        let spike = clip.spikes.first().copied();
        let cut = loop {
            if let Some(v) = spike {
                break v;
            }
            let ear = clip.ears.first().copied();
            match clip.unknown.first().copied() {
                Some(u) if ear.is_none_or(|e| u < e) => clip.judge(u),
                _ => break ear.or(clip.convex.first().copied()).unwrap_or(head),
            }
        };
        let (a, c) = (clip.prev[cut], clip.next[cut]);
        out.push(tri(a, cut, c));
        clip.set(cut, Corner::Reflex);
        clip.tree.remove(cut);
        clip.spikes.remove(&cut);
        clip.next[a] = c;
        clip.prev[c] = a;
        clip.check_spike(a);
        clip.check_spike(c);
        if cut == head {
            head = c;
        }
        clip.set(a, Corner::Unknown(0));
        clip.set(c, Corner::Unknown(0));
        for v in std::mem::take(&mut clip.blocked_by[cut]) {
            if clip.tree.live[v] && clip.corners[v] == Corner::Blocked(cut) {
                let from = clip.tree.after(cut);
                clip.set(v, Corner::Unknown(from));
            }
        }
        // Where the polygon touches itself, whether a vertex blocks depends
        // on its neighbours (see `blocks`), and `a` and `c` have new ones:
        // every corner whose triangle has a corner at their place (a
        // vertex there or beside one), and every corner they blocked, is
        // judged again from the start.
        for x in [a, c] {
            let Some(group) = same.get(&place_key(pts[x])) else {
                continue;
            };
            for &d in group {
                if d == x || !clip.tree.live[d] {
                    continue;
                }
                for v in [d, clip.prev[d], clip.next[d]] {
                    if clip.tree.live[v] {
                        clip.set(v, Corner::Unknown(0));
                    }
                }
            }
            for v in std::mem::take(&mut clip.blocked_by[x]) {
                if clip.tree.live[v] && clip.corners[v] == Corner::Blocked(x) {
                    clip.set(v, Corner::Unknown(0));
                }
            }
        }
    }
    let (b, c) = (clip.next[head], clip.next[clip.next[head]]);
    out.push(tri(head, b, c));
    out
}

/// The state of [`ear_clip`].
struct Clipper<'a> {
    /// The polygon's vertices.
    pts: &'a [DVec3],
    /// Its normal.
    n: DVec3,
    /// The remaining vertices.
    tree: VertexTree,
    /// The ring of remaining corners, in index order.
    next: Vec<usize>,
    /// See `next`.
    prev: Vec<usize>,
    /// Every remaining corner's state, as of its current neighbours.
    corners: Vec<Corner>,
    /// The corners whose state is unknown.
    unknown: BTreeSet<usize>,
    /// The corners that are ears.
    ears: BTreeSet<usize>,
    /// The corners that are blocked.
    convex: BTreeSet<usize>,
    /// Per vertex, the corners found blocked by it (some since judged
    /// again: their state says whether they still are).
    blocked_by: Vec<Vec<usize>>,
    /// The corners whose two neighbours are at one place (a spike out and
    /// back, only where the polygon touches itself).
    spikes: BTreeSet<usize>,
}

impl Clipper<'_> {
    /// Records whether corner `v` is a spike, with its current neighbours.
    fn check_spike(&mut self, v: usize) {
        if self.pts[self.prev[v]] == self.pts[self.next[v]] && self.prev[v] != v {
            self.spikes.insert(v);
        } else {
            self.spikes.remove(&v);
        }
    }

    /// Records `state` as corner `v`'s.
    fn set(&mut self, v: usize, state: Corner) {
        match self.corners[v] {
            Corner::Unknown(_) => self.unknown.remove(&v),
            Corner::Ear => self.ears.remove(&v),
            Corner::Blocked(_) => self.convex.remove(&v),
            Corner::Reflex => false,
        };
        match state {
            Corner::Unknown(_) => self.unknown.insert(v),
            Corner::Ear => self.ears.insert(v),
            Corner::Blocked(j) => {
                self.blocked_by[j].push(v);
                self.convex.insert(v)
            }
            Corner::Reflex => false,
        };
        self.corners[v] = state;
    }

    /// Judges corner `v` with its current neighbours and the remaining
    /// vertices.
    fn judge(&mut self, v: usize) {
        let (a, c) = (self.prev[v], self.next[v]);
        let from = match self.corners[v] {
            Corner::Unknown(from) => from,
            _ => 0,
        };
        let state = if turn(self.pts[a], self.pts[v], self.pts[c], self.n) > 0.0 {
            self.tree
                .find(self.pts, [a, v, c], from, self.n, (&self.prev, &self.next))
                .map_or(Corner::Ear, Corner::Blocked)
        } else {
            Corner::Reflex
        };
        self.set(v, state);
    }
}

/// A polygon vertex's place as bits (`+0` and `-0` the same), so that the
/// vertices at one place are found together.
fn place_key(p: DVec3) -> [u64; 3] {
    p.to_array().map(|x| if x == 0.0 { 0 } else { x.to_bits() })
}

/// A position's bit pattern, so that vertices at the same place weld.
fn weld_key(p: Vec3) -> [u32; 3] {
    // +0.0 and -0.0 are the same place.
    let bits = |x: f32| if x == 0.0 { 0 } else { x.to_bits() };
    [bits(p.x), bits(p.y), bits(p.z)]
}

/// Whether every pair of the nonzero unit normals of faces `here` has a
/// computed dot product above `cos_crease + 1e-6` (so that
/// [`compute_corner_normals`]' `within` says yes by its first test), shown
/// without measuring the pairs: every normal is within an angle `t` of
/// their normalised mean, so any two are within `2 t`, and
/// `cos(2 t)`, less margins far above the rounding of these unit vectors'
/// products (1e-15), is above the bound. A fan or a shallow cap passes; a
/// set that the crease really splits does not.
fn pairs_all_within(here: &[u32], units: &[DVec3], cos_crease: f64) -> bool {
    let nonzero = || {
        here.iter()
            .map(|&g| units[g as usize])
            .filter(|u| *u != DVec3::ZERO)
    };
    let axis = nonzero()
        .fold(DVec3::ZERO, |a, u| a + u)
        .normalize_or_zero();
    if axis == DVec3::ZERO {
        return false;
    }
    let nearest = nonzero().map(|u| axis.dot(u)).fold(f64::INFINITY, f64::min);
    // cos of the widest angle to the axis, on the safe side.
    let c = nearest - 1e-12;
    if c.is_nan() || c <= 0.0 {
        return false;
    }
    let t = c.min(1.0).acos();
    (2.0 * t).cos() - 1e-12 > cos_crease + 1e-6
}

/// How many faces at one position make [`compute_corner_normals`]
/// remember its sums there (below it, measuring every pair is cheaper than
/// hashing).
const REMEMBER_FROM: usize = 32;

/// Unit world vertex normal of every corner (SCENE.md "Normals"): the
/// file's `vn` by the normal matrix where given; otherwise the normalised
/// sum of the normals of the faces at that position within `crease_deg`;
/// zero-length ones replaced by the face normal. The corners of a face with
/// a zero normal, which has no triangles, take that zero normal.
fn compute_corner_normals(
    mesh: &Mesh,
    faces: &[WorldFace],
    normals64: &[DVec3],
    normal_from_model: &DMat3,
    crease_deg: f32,
) -> Vec<Vec3> {
    // Faces at each model-space position (welded by value), as one list
    // per welded position in face order, each face once (`start[w]..
    // start[w + 1]` of `at`): a weld id per vertex, then a count and a fill
    // pass over the corners.
    let mut ids: HashMap<[u32; 3], u32> =
        HashMap::with_capacity_and_hasher(mesh.positions.len(), Default::default());
    let weld: Vec<u32> = mesh
        .positions
        .iter()
        .map(|&p| {
            let n = u32::try_from(ids.len()).unwrap_or(u32::MAX);
            *ids.entry(weld_key(p)).or_insert(n)
        })
        .collect();
    let welded = ids.len();
    drop(ids);
    let weld_of = |c: &crate::mesh::Corner| weld.get(c.position as usize).map(|&w| w as usize);
    // Calls `each(w, f)` once for every welded position `w` of every face
    // `f`, faces in order (a face with two corners at one position counts
    // once there).
    let faces_at_positions = |each: &mut dyn FnMut(usize, u32)| {
        let mut last = vec![u32::MAX; welded];
        for (f, poly) in mesh.polygons.iter().enumerate() {
            let f = u32::try_from(f).unwrap_or(u32::MAX);
            for w in mesh.corners_of(poly).iter().filter_map(weld_of) {
                if last[w] != f {
                    last[w] = f;
                    each(w, f);
                }
            }
        }
    };
    let mut start = vec![0usize; welded + 1];
    faces_at_positions(&mut |w, _| start[w + 1] += 1);
    for w in 0..welded {
        start[w + 1] += start[w];
    }
    let mut at = vec![0u32; start[welded]];
    let mut fill = start.clone();
    faces_at_positions(&mut |w, f| {
        at[fill[w]] = f;
        fill[w] += 1;
    });
    drop(fill);
    // Every face's unit normal, once.
    let units: Vec<DVec3> = normals64.iter().map(|n| n.normalize_or_zero()).collect();
    let crease = f64::from(crease_deg).to_radians();
    let cos_crease = crease.cos();
    // "Within the crease angle", inclusive, measured robustly by atan2; the
    // dot product decides the cases far from the boundary (the unit
    // normals are within 1e-7 of length 1, so 1e-6 of margin is safe).
    let within = |a: DVec3, b: DVec3| {
        let dot = a.dot(b);
        if dot > cos_crease + 1e-6 {
            true
        } else if dot < cos_crease - 1e-6 {
            false
        } else {
            a.cross(b).length().atan2(dot) <= crease + 1e-9
        }
    };
    // Where many faces meet at one position (a fan's hub, a cone's apex,
    // a face repeated many times), the sums are remembered. A face with a
    // nonzero unit normal is within the crease angle of itself (its cross
    // product with itself is exactly zero), so which faces its sum takes,
    // and in which order, depends only on its unit normal's bits; with
    // `crease_deg = 180` every face with a nonzero normal is within, so
    // only on the position, as it does where every pair of a position's
    // nonzero unit normals is within by `within`'s first test (found from
    // a cone around their mean that holds them all). The same sums, so the
    // same bits, without remeasuring every pair.
    let every_face_within = crease_deg >= 180.0;
    // Per welded position with `REMEMBER_FROM` faces or more, once known:
    // whether every face with a nonzero normal is within of every other.
    let mut all_within: Vec<Option<bool>> = vec![None; welded];
    let mut remembered: HashMap<(usize, [u64; 3]), DVec3> = HashMap::default();
    let mut out = vec![Vec3::ZERO; mesh.corners.len()];
    for (f, poly) in mesh.polygons.iter().enumerate() {
        let face = &faces[f];
        let own = units[f];
        for (k, c) in mesh.corners_of(poly).iter().enumerate() {
            let n = match c.normal {
                Some(i) => *normal_from_model * mesh.normals[i as usize].as_dvec3(),
                // A face with a zero normal has no triangles, so its
                // corners' normals are never read: they take its own (zero)
                // normal rather than a sum over every face at the position
                // (which, for many such faces at one position, would be
                // quadratic).
                None if face.is_degenerate() => DVec3::ZERO,
                None => match weld_of(c) {
                    None => DVec3::ZERO,
                    Some(w) => {
                        let here = &at[start[w]..start[w + 1]];
                        let sum = || {
                            let mut sum = DVec3::ZERO;
                            for &g in here {
                                let u = units[g as usize];
                                if g as usize == f || (u != DVec3::ZERO && within(own, u)) {
                                    sum += normals64[g as usize];
                                }
                            }
                            sum
                        };
                        // `own` is nonzero here: a face whose unit normal
                        // is zero is degenerate and took the arm above.
                        if here.len() >= REMEMBER_FROM {
                            let by_position = *all_within[w].get_or_insert_with(|| {
                                every_face_within || pairs_all_within(here, &units, cos_crease)
                            });
                            let key = if by_position {
                                [0; 3]
                            } else {
                                own.to_array().map(f64::to_bits)
                            };
                            *remembered.entry((w, key)).or_insert_with(sum)
                        } else {
                            sum()
                        }
                    }
                },
            };
            let unit = n.normalize_or_zero();
            out[poly.first as usize + k] = if unit == DVec3::ZERO || !unit.is_finite() {
                face.unit_normal
            } else {
                #[allow(clippy::cast_possible_truncation)]
                unit.as_vec3()
            };
        }
    }
    out
}

/// Whether the drawn triangles (by welded world position) form closed
/// surfaces that are each oriented outward, so that seen from outside every
/// back face lies behind a front face:
/// - every directed edge of a triangle that can cover anything (three
///   distinct positions) is used exactly once, and its reverse exactly
///   once (the triangles, not the polygons: a polygon that touches itself
///   is triangulated into triangles that can stick out of it);
/// - every connected component has a positive signed volume, clearly above
///   rounding: a total over all components would accept an inside-out
///   shell beside a larger outward one, and a flat "solid" has its front
///   and back faces at the same depth, where a back face can win a tie.
///
/// `positions` are the world positions by vertex index and `corners` each
/// corner's vertex index (corner `c` is at `positions[corners[c]]`):
/// positions are welded once a vertex, not once a corner.
fn is_closed_outward(positions: &[Vec3], corners: &[u32], triangles: &[WorldTriangle]) -> bool {
    let mut ids: HashMap<[u32; 3], u32> =
        HashMap::with_capacity_and_hasher(positions.len(), Default::default());
    let mut id_of = |p: Vec3| {
        let n = u32::try_from(ids.len()).unwrap_or(u32::MAX);
        *ids.entry(weld_key(p)).or_insert(n)
    };
    let vertex_ids: Vec<u32> = positions.iter().map(|&p| id_of(p)).collect();
    let corner_ids: Vec<u32> = corners
        .iter()
        .map(|&v| vertex_ids.get(v as usize).copied().unwrap_or(u32::MAX))
        .collect();
    if corner_ids.contains(&u32::MAX) {
        return false;
    }
    // Every corner's vertex index is in range (checked just above).
    let corner_point = |c: u32| positions[corners[c as usize] as usize].as_dvec3();
    let n_ids = u32::try_from(ids.len()).unwrap_or(u32::MAX);
    drop(ids);
    // Connected components: union by size with path halving.
    let mut parent: Vec<u32> = (0..n_ids).collect();
    let mut size: Vec<u32> = vec![1; parent.len()];
    fn root(parent: &mut [u32], mut x: u32) -> u32 {
        while parent[x as usize] != x {
            let up = parent[parent[x as usize] as usize];
            parent[x as usize] = up;
            x = up;
        }
        x
    }
    // Directed edges as `from << 32 | to`.
    let mut edges: Vec<u64> = Vec::with_capacity(3 * triangles.len());
    let mut drawn: Vec<[u32; 3]> = Vec::with_capacity(triangles.len());
    for t in triangles {
        let [a, b, c] = t.corners.map(|i| corner_ids[i as usize]);
        if a == b || b == c || c == a {
            continue;
        }
        for (u, v) in [(a, b), (b, c), (c, a)] {
            edges.push((u64::from(u) << 32) | u64::from(v));
            let (ru, rv) = (root(&mut parent, u), root(&mut parent, v));
            if ru != rv {
                let (small, big) = if size[ru as usize] < size[rv as usize] {
                    (ru, rv)
                } else {
                    (rv, ru)
                };
                parent[small as usize] = big;
                size[big as usize] += size[small as usize];
            }
        }
        drawn.push(t.corners);
    }
    if drawn.is_empty() {
        return false;
    }
    // Every directed edge used exactly once, and its reverse exactly once:
    // the edges are distinct and, as a set, equal to their reverses.
    edges.sort_unstable();
    let once = edges.windows(2).all(|w| w[0] != w[1]);
    if !once {
        return false;
    }
    let mut reverses: Vec<u64> = edges.iter().map(|e| e.rotate_left(32)).collect();
    reverses.sort_unstable();
    if reverses != edges {
        return false;
    }
    drop((edges, reverses));
    // Each drawn triangle's component, numbered densely in order of first
    // appearance.
    let mut dense = vec![u32::MAX; parent.len()];
    let mut n_comps = 0usize;
    let comp: Vec<usize> = drawn
        .iter()
        .map(|t| {
            let r = root(&mut parent, corner_ids[t[0] as usize]) as usize;
            if dense[r] == u32::MAX {
                dense[r] = u32::try_from(n_comps).unwrap_or(u32::MAX);
                n_comps += 1;
            }
            dense[r] as usize
        })
        .collect();
    // Per component: bounds, then the signed volume about the bounds' low
    // corner (which keeps it precise far from the origin).
    let mut bounds = vec![(DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)); n_comps];
    for (t, &k) in drawn.iter().zip(&comp) {
        let b = &mut bounds[k];
        for &i in t {
            let p = corner_point(i);
            *b = (b.0.min(p), b.1.max(p));
        }
    }
    let mut volume = vec![0.0f64; n_comps];
    for (t, &k) in drawn.iter().zip(&comp) {
        let o = bounds[k].0;
        let [a, b, c] = t.map(|i| corner_point(i) - o);
        volume[k] += a.dot(b.cross(c));
    }
    let outward = volume.iter().zip(&bounds).all(|(&v, b)| {
        let extent = (b.1 - b.0).max_element();
        v.is_finite() && v > 1e-9 * extent * extent * extent
    });
    if !outward {
        return false;
    }
    // Closed and outward is not enough: a surface that passes through
    // itself (a vertex pushed through the far side) shows back faces from
    // outside. What is checked instead is sufficient and cheap: each
    // component is star-shaped about the centre of its bounds (every
    // triangle faces strictly away from it, so the radial projection from
    // it covers the sphere once and the surface cannot cross itself), and
    // the components' bounds are pairwise disjoint.
    for (t, &k) in drawn.iter().zip(&comp) {
        let (lo, hi) = bounds[k];
        let centre = (hi - lo) * 0.5;
        let [a, b, c] = t.map(|i| corner_point(i) - lo);
        let faces_away = (b - a).cross(c - a).dot(a - centre) > 0.0;
        if !faces_away {
            return false;
        }
    }
    let boxes = bounds;
    if boxes.len() > 256 {
        return false;
    }
    boxes.iter().enumerate().all(|(i, a)| {
        boxes[i + 1..].iter().all(|b| {
            a.1.x < b.0.x
                || b.1.x < a.0.x
                || a.1.y < b.0.y
                || b.1.y < a.0.y
                || a.1.z < b.0.z
                || b.1.z < a.0.z
        })
    })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    thread_local! {
        /// How many times this thread has called [`in_or_on`].
        pub(super) static IN_OR_ON_CALLS: std::cell::Cell<u64> = const { std::cell::Cell::new(0) };
        /// How many nodes of a [`VertexTree`] this thread has visited.
        pub(super) static NODE_VISITS: std::cell::Cell<u64> = const { std::cell::Cell::new(0) };
    }

    /// `triangulate(pts, n)` and the number of [`in_or_on`] tests it ran.
    fn counted(pts: &[DVec3], n: DVec3) -> (Vec<[u32; 3]>, u64) {
        let before = IN_OR_ON_CALLS.with(std::cell::Cell::get);
        let tris = triangulate(pts, n);
        (tris, IN_OR_ON_CALLS.with(std::cell::Cell::get) - before)
    }

    /// `triangulate(pts, n)` and its steps: [`in_or_on`] tests and
    /// [`VertexTree`] nodes visited.
    fn stepped(pts: &[DVec3], n: DVec3) -> (Vec<[u32; 3]>, u64) {
        let visits = || NODE_VISITS.with(std::cell::Cell::get);
        let before = visits();
        let (tris, tests) = counted(pts, n);
        (tris, tests + visits() - before)
    }

    /// The triangulation as it was written before it was made fast (every
    /// vertex against every fan triangle, every remaining vertex against
    /// every candidate ear, from the first corner each time): the oracle
    /// that the fast one must agree with, triangle for triangle.
    fn plain_triangulate(pts: &[DVec3], n: DVec3) -> Vec<[u32; 3]> {
        let count = u32::try_from(pts.len()).unwrap();
        if count == 3 {
            return vec![[0, 1, 2]];
        }
        let fan_ok = (1..count - 1).all(|k| {
            let (a, b, c) = (pts[0], pts[k as usize], pts[k as usize + 1]);
            turn(a, b, c, n) > 0.0
                && (0..count)
                    .filter(|&j| j != 0 && j != k && j != k + 1)
                    .all(|j| {
                        let q = [(j + count - 1) % count, (j + 1) % count].map(|i| pts[i as usize]);
                        !blocks(pts[j as usize], q, [a, b, c], n)
                    })
        });
        if fan_ok {
            return (1..count - 1).map(|k| [0, k, k + 1]).collect();
        }
        let mut remaining: Vec<u32> = (0..count).collect();
        let mut out = Vec::with_capacity(pts.len() - 2);
        while remaining.len() > 3 {
            let m = remaining.len();
            let corner = |i: usize| {
                (
                    remaining[(i + m - 1) % m],
                    remaining[i],
                    remaining[(i + 1) % m],
                )
            };
            let is_convex = |i: usize| {
                let (a, b, c) = corner(i);
                turn(pts[a as usize], pts[b as usize], pts[c as usize], n) > 0.0
            };
            let is_ear = |i: usize| {
                let (a, b, c) = corner(i);
                is_convex(i)
                    && (0..m)
                        .filter(|&k| ![a, b, c].contains(&remaining[k]))
                        .all(|k| {
                            let q = [remaining[(k + m - 1) % m], remaining[(k + 1) % m]];
                            !blocks(
                                pts[remaining[k] as usize],
                                q.map(|j| pts[j as usize]),
                                [a, b, c].map(|j| pts[j as usize]),
                                n,
                            )
                        })
            };
            let spike = |i: usize| {
                let (a, _, c) = corner(i);
                pts[a as usize] == pts[c as usize]
            };
            let cut = (0..m)
                .find(|&i| spike(i))
                .or_else(|| (0..m).find(|&i| is_ear(i)))
                .or_else(|| (0..m).find(|&i| is_convex(i)))
                .unwrap_or(0);
            let (a, b, c) = corner(cut);
            out.push([a, b, c]);
            remaining.remove(cut);
        }
        out.push([remaining[0], remaining[1], remaining[2]]);
        out
    }

    fn d(x: f64, y: f64) -> DVec3 {
        DVec3::new(x, y, 0.0)
    }

    /// A five-pointed star of ten vertices, counter-clockwise.
    fn five_point_star() -> Vec<DVec3> {
        (0..10)
            .map(|i| {
                let r = if i % 2 == 0 { 1.0 } else { 0.4 };
                let a = f64::from(i) * std::f64::consts::PI / 5.0 + 0.3;
                d(r * a.cos(), r * a.sin())
            })
            .collect()
    }

    /// Area covered by a triangulation, and whether each triangle turns +Z.
    fn check_cover(pts: &[DVec3], tris: &[[u32; 3]]) -> f64 {
        tris.iter()
            .map(|t| {
                let a = turn(
                    pts[t[0] as usize],
                    pts[t[1] as usize],
                    pts[t[2] as usize],
                    DVec3::Z,
                );
                assert!(a > 0.0, "triangle {t:?} does not turn the polygon's way");
                a / 2.0
            })
            .sum()
    }

    /// A vertex repeated in a row (an exporter's duplicate, or points the
    /// model's f32 positions made equal) is left out of the triangulation:
    /// the polygon's triangles are those of the polygon without the
    /// repeats, in the same positions, inside it and turning its way.
    /// (Without it, the concave quad `A B B D C C` got its notch filled;
    /// the reference leaves the repeats out by its own code.)
    #[test]
    fn a_vertex_repeated_in_a_row_is_left_out_of_the_triangulation() {
        let quad = [d(0.5, 0.75), d(0.75, 0.625), d(1.0, 0.0), d(0.75, 0.5)];
        let star = five_point_star();
        for mut plain in [quad.to_vec(), star] {
            // Counter-clockwise, as `check_cover` measures.
            if face_normal(&plain).z < 0.0 {
                plain.reverse();
            }
            let n = face_normal(&plain);
            let want: Vec<[DVec3; 3]> = triangulate(&plain, n)
                .iter()
                .map(|t| t.map(|k| plain[k as usize]))
                .collect();
            // Repeats in a row, at the start, the end and across the wrap.
            for repeats in [vec![1, 3], vec![0], vec![plain.len() - 1], vec![0, 2, 2]] {
                let mut pts = Vec::new();
                for (i, &p) in plain.iter().enumerate() {
                    pts.push(p);
                    for _ in repeats.iter().filter(|&&r| r == i) {
                        pts.push(p);
                    }
                }
                let model: Vec<Vec3> = pts.iter().map(|p| p.as_vec3()).collect();
                let tris = triangulate_polygon(&pts, &model, n);
                let got: Vec<[DVec3; 3]> =
                    tris.iter().map(|t| t.map(|k| pts[k as usize])).collect();
                assert_eq!(got, want, "repeats {repeats:?}");
                let area = check_cover(&pts, &tris);
                assert!((area - check_cover(&plain, &triangulate(&plain, n))).abs() < 1e-12);
                // The plain triangulation of the repeats is what went wrong.
                if repeats == [1, 3] && plain.len() == 4 {
                    assert_ne!(
                        triangulate(&pts, n)
                            .iter()
                            .map(|t| t.map(|k| pts[k as usize]))
                            .collect::<Vec<_>>(),
                        want
                    );
                }
            }
        }
    }

    #[test]
    fn newell_matches_the_lecture_cross_product_for_a_planar_convex_quad() {
        let quad = [d(0.0, 0.0), d(2.0, 0.0), d(2.0, 1.0), d(0.0, 1.0)];
        let newell = face_normal(&quad);
        let lecture = (quad[1] - quad[0]).cross(quad[3] - quad[0]);
        assert_eq!(newell.normalize(), lecture.normalize());
        assert!((newell.length() - 4.0).abs() < 1e-12, "twice the area");
    }

    #[test]
    fn convex_polygon_uses_the_fan() {
        let hex: Vec<DVec3> = (0..6)
            .map(|i| {
                let a = f64::from(i) * std::f64::consts::PI / 3.0;
                d(a.cos(), a.sin())
            })
            .collect();
        assert_eq!(
            triangulate(&hex, DVec3::Z),
            vec![[0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 4, 5]]
        );
    }

    #[test]
    fn concave_polygon_is_ear_clipped_not_fanned() {
        // An arrow: vertex 0 at the reflex notch, so the fan from 0 fails.
        let pts = [
            d(1.0, 0.5),
            d(0.0, 0.0),
            d(2.0, 0.0),
            d(2.0, 2.0),
            d(0.0, 2.0),
        ];
        let tris = triangulate(&pts, DVec3::Z);
        assert_eq!(tris.len(), 3);
        // Shoelace area: 4 - 1 (the notch triangle (0,2), (1,0.5), (0,0)) = 3.
        assert!((check_cover(&pts, &tris) - 3.0).abs() < 1e-12);
        // The first ear in vertex order is cut first: vertex 0 is reflex,
        // vertex 1 (0,0) has triangle (0.5 notch, 0,0, 2,0) with no vertex inside.
        assert_eq!(tris[0], [0, 1, 2]);
    }

    #[test]
    fn l_shape_star_and_comb_cover_their_area() {
        let l = [
            d(0.0, 0.0),
            d(2.0, 0.0),
            d(2.0, 1.0),
            d(1.0, 1.0),
            d(1.0, 2.0),
            d(0.0, 2.0),
        ];
        assert!((check_cover(&l, &triangulate(&l, DVec3::Z)) - 3.0).abs() < 1e-12);
        let star = five_point_star();
        let shoelace: f64 = (0..10)
            .map(|i| star[i].x * star[(i + 1) % 10].y - star[(i + 1) % 10].x * star[i].y)
            .sum::<f64>()
            / 2.0;
        let tris = triangulate(&star, DVec3::Z);
        assert_eq!(tris.len(), 8);
        assert!((check_cover(&star, &tris) - shoelace).abs() < 1e-12);
    }

    fn parse_obj(text: &str) -> Mesh {
        Mesh::parse(
            text,
            std::path::Path::new("m.obj"),
            &Material::MODEL_DEFAULT,
            &mut |_| Err(String::new()),
        )
        .unwrap()
    }

    fn cube_mesh() -> Mesh {
        let text = crate::gen::all_models()
            .into_iter()
            .find(|m| m.file_name == "cube.obj")
            .map(|m| m.obj)
            .unwrap();
        parse_obj(&text)
    }

    #[test]
    fn crease_angle_is_inclusive_and_by_position() {
        let mesh = cube_mesh();
        // Faces of a cube meet at exactly 90 degrees.
        for (crease, smoothed) in [(0.0, false), (89.9, false), (90.0, true), (180.0, true)] {
            let w = prepare_with(&DMat4::IDENTITY, crease, &mesh, true);
            for (k, n) in w.corner_normals.iter().enumerate() {
                let p = w.corner_positions[k];
                if smoothed {
                    // The normalised sum of the three faces at the corner.
                    assert!(
                        (*n - p.normalize()).length() < 1e-6,
                        "crease {crease}: {n} at {p}"
                    );
                } else {
                    assert!(
                        n.abs().max_element() > 0.999_999,
                        "crease {crease}: {n} is a face normal"
                    );
                }
            }
        }
    }

    #[test]
    fn coplanar_faces_smooth_at_crease_zero_and_zero_sums_fall_back() {
        // Two coplanar triangles of different areas share an edge: at crease
        // 0 their normals (unnormalised) are summed: still +Z.
        let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 3 3 0\nf 1 2 3\nf 2 4 3\n";
        let mesh = parse_obj(text);
        let w = prepare_with(&DMat4::IDENTITY, 0.0, &mesh, true);
        assert!(w
            .corner_normals
            .iter()
            .all(|n| (*n - Vec3::Z).length() < 1e-7));
        // A file normal of zero length is replaced by the face normal.
        let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 0\nf 1//1 2//1 3//1\n";
        let mesh = parse_obj(text);
        let w = prepare_with(&DMat4::IDENTITY, 30.0, &mesh, true);
        assert!(w.corner_normals.iter().all(|n| *n == Vec3::Z));
    }

    /// A square of two triangles (material 0) and a bent flap of two
    /// (`red`, at 45 degrees: a seam at crease 30) sharing an edge, one
    /// `red` triangle coplanar with the square, and a 40-triangle cone
    /// (`plain`) whose apex has 40 normals (each face's sum with its
    /// neighbours within the crease: more than the per-vertex chain holds).
    pub(crate) fn seam_mesh() -> Mesh {
        let mut obj = String::from(
            "mtllib a.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 1\nv 2 1 1\nv 0 -1 0\n\
             v 3 3 3\n",
        );
        for i in 0..40 {
            let a = std::f64::consts::TAU * f64::from(i) / 40.0;
            obj += &format!("v {} {} 2\n", 3.0 + a.cos(), 3.0 + a.sin());
        }
        obj += "f 1 2 3\nf 1 3 4\nusemtl red\nf 2 5 6\nf 2 6 3\nf 7 2 1\nusemtl plain\n";
        for i in 0..40 {
            obj += &format!("f 8 {} {}\n", 9 + i, 9 + (i + 1) % 40);
        }
        Mesh::parse(
            &obj,
            std::path::Path::new("m.obj"),
            &Material::MODEL_DEFAULT,
            &mut |_| Ok("newmtl red\nKd 1 0 0\nKs 0.5\nNs 20\nnewmtl plain\nKd 0 0 1\n".into()),
        )
        .unwrap()
    }

    #[test]
    fn corners_share_a_light_slot_exactly_when_their_keys_are_equal() {
        let mesh = seam_mesh();
        let w = prepare_with(&DMat4::IDENTITY, 30.0, &mesh, true);
        let n = mesh.corners.len();
        assert_eq!(w.corner_slot.len(), n);
        let mut material = vec![0; n];
        for p in &mesh.polygons {
            material[p.first as usize..(p.first + p.count) as usize].fill(p.material);
        }
        let key = |c: usize| {
            (
                w.corner_vertex[c],
                w.corner_normals[c].to_array().map(f32::to_bits),
                material[c],
            )
        };
        for a in 0..n {
            let k = w.light_keys[w.corner_slot[a] as usize];
            assert!(k.is(key(a).0, key(a).1, key(a).2), "corner {a}: {k:?}");
            for b in 0..n {
                assert_eq!(
                    w.corner_slot[a] == w.corner_slot[b],
                    key(a) == key(b),
                    "corners {a} and {b}"
                );
            }
        }
        // Every key is some corner's.
        let mut used = vec![false; w.light_keys.len()];
        w.corner_slot.iter().for_each(|&s| used[s as usize] = true);
        assert!(used.iter().all(|&u| u));
        // The seam, the two materials at one normal and the cone's apex all
        // split: vertex 1 (index 0) has two keys (material 0 and red, both
        // +Z), the shared edge's vertices three, the apex 40.
        let keys_at = |v: u32| w.light_keys.iter().filter(|k| k.vertex == v).count();
        assert_eq!(keys_at(0), 2);
        assert_eq!(keys_at(1), 3);
        assert_eq!(keys_at(2), 2);
        assert_eq!(keys_at(7), 40);
        // Without vertex normals there are none.
        let flat = prepare_with(&DMat4::IDENTITY, 30.0, &mesh, false);
        assert!(flat.corner_slot.is_empty() && flat.light_keys.is_empty());
    }

    // The plain twins of `compute_corner_normals` and `is_closed_outward`
    // (their first forms: a map of face lists per position, maps per
    // component), which the counting-pass and sorted-edge forms must match.

    /// The plain twin of [`compute_corner_normals`].
    fn compute_corner_normals_plain(
        mesh: &Mesh,
        faces: &[WorldFace],
        normals64: &[DVec3],
        normal_from_model: &DMat3,
        crease_deg: f32,
    ) -> Vec<Vec3> {
        // Faces at each model-space position (welded by value).
        let mut faces_at: HashMap<[u32; 3], Vec<u32>> = HashMap::default();
        for (f, poly) in mesh.polygons.iter().enumerate() {
            for c in mesh.corners_of(poly) {
                let list = faces_at
                    .entry(weld_key(mesh.positions[c.position as usize]))
                    .or_default();
                let f = u32::try_from(f).unwrap_or(u32::MAX);
                if list.last() != Some(&f) && !list.contains(&f) {
                    list.push(f);
                }
            }
        }
        let crease = f64::from(crease_deg).to_radians();
        let cos_crease = crease.cos();
        // "Within the crease angle", inclusive, measured robustly by atan2; the
        // dot product decides the cases far from the boundary (the unit
        // normals are within 1e-7 of length 1, so 1e-6 of margin is safe).
        let within = |a: DVec3, b: DVec3| {
            let dot = a.dot(b);
            if dot > cos_crease + 1e-6 {
                true
            } else if dot < cos_crease - 1e-6 {
                false
            } else {
                a.cross(b).length().atan2(dot) <= crease + 1e-9
            }
        };
        let mut out = vec![Vec3::ZERO; mesh.corners.len()];
        for (f, poly) in mesh.polygons.iter().enumerate() {
            let face = &faces[f];
            let own = normals64[f].normalize_or_zero();
            for (k, c) in mesh.corners_of(poly).iter().enumerate() {
                let n = match c.normal {
                    Some(i) => *normal_from_model * mesh.normals[i as usize].as_dvec3(),
                    // A degenerate face is never drawn: its corners take
                    // its (zero) normal, whatever the faces around it.
                    None if face.is_degenerate() => DVec3::ZERO,
                    None => {
                        let mut sum = DVec3::ZERO;
                        if let Some(list) =
                            faces_at.get(&weld_key(mesh.positions[c.position as usize]))
                        {
                            for &g in list {
                                let other = normals64[g as usize];
                                let u = other.normalize_or_zero();
                                if g as usize == f || (u != DVec3::ZERO && within(own, u)) {
                                    sum += other;
                                }
                            }
                        }
                        sum
                    }
                };
                let unit = n.normalize_or_zero();
                out[poly.first as usize + k] = if unit == DVec3::ZERO || !unit.is_finite() {
                    face.unit_normal
                } else {
                    #[allow(clippy::cast_possible_truncation)]
                    unit.as_vec3()
                };
            }
        }
        out
    }

    /// The plain twin of [`is_closed_outward`].
    fn is_closed_outward_plain(corner_positions: &[Vec3], triangles: &[WorldTriangle]) -> bool {
        let mut ids: HashMap<[u32; 3], u32> = HashMap::default();
        let mut id_of = |p: Vec3| {
            let n = u32::try_from(ids.len()).unwrap_or(u32::MAX);
            *ids.entry(weld_key(p)).or_insert(n)
        };
        let corner_ids: Vec<u32> = corner_positions.iter().map(|&p| id_of(p)).collect();
        let mut parent: Vec<u32> = (0..u32::try_from(ids.len()).unwrap_or(u32::MAX)).collect();
        fn root(parent: &mut [u32], mut x: u32) -> u32 {
            while parent[x as usize] != x {
                let up = parent[parent[x as usize] as usize];
                parent[x as usize] = up;
                x = up;
            }
            x
        }
        let mut edges: HashMap<(u32, u32), u32> = HashMap::default();
        let mut drawn: Vec<[u32; 3]> = Vec::with_capacity(triangles.len());
        for t in triangles {
            let [a, b, c] = t.corners.map(|i| corner_ids[i as usize]);
            if a == b || b == c || c == a {
                continue;
            }
            for (u, v) in [(a, b), (b, c), (c, a)] {
                *edges.entry((u, v)).or_insert(0) += 1;
                let (ru, rv) = (root(&mut parent, u), root(&mut parent, v));
                parent[ru as usize] = rv;
            }
            drawn.push(t.corners);
        }
        let closed = edges
            .iter()
            .all(|(&(a, b), &count)| count == 1 && edges.get(&(b, a)) == Some(&1));
        if !closed || edges.is_empty() {
            return false;
        }
        // Per component: bounds, then the signed volume about the bounds' low
        // corner (which keeps it precise far from the origin).
        let mut bounds: HashMap<u32, (DVec3, DVec3)> = HashMap::default();
        let component = |parent: &mut [u32], t: &[u32; 3]| root(parent, corner_ids[t[0] as usize]);
        for t in &drawn {
            let r = component(&mut parent, t);
            let b = bounds
                .entry(r)
                .or_insert((DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)));
            for &i in t {
                let p = corner_positions[i as usize].as_dvec3();
                *b = (b.0.min(p), b.1.max(p));
            }
        }
        let mut volume: HashMap<u32, f64> = HashMap::default();
        for t in &drawn {
            let r = component(&mut parent, t);
            let o = bounds.get(&r).map_or(DVec3::ZERO, |b| b.0);
            let [a, b, c] = t.map(|i| corner_positions[i as usize].as_dvec3() - o);
            *volume.entry(r).or_insert(0.0) += a.dot(b.cross(c));
        }
        let outward = volume.iter().all(|(r, &v)| {
            let extent = bounds.get(r).map_or(0.0, |b| (b.1 - b.0).max_element());
            v.is_finite() && v > 1e-9 * extent * extent * extent
        });
        if !outward {
            return false;
        }
        // Closed and outward is not enough: a surface that passes through
        // itself (a vertex pushed through the far side) shows back faces from
        // outside. What is checked instead is sufficient and cheap: each
        // component is star-shaped about the centre of its bounds (every
        // triangle faces strictly away from it, so the radial projection from
        // it covers the sphere once and the surface cannot cross itself), and
        // the components' bounds are pairwise disjoint.
        let mut star: HashMap<u32, bool> = HashMap::default();
        for t in &drawn {
            let r = component(&mut parent, t);
            let Some(&(lo, hi)) = bounds.get(&r) else {
                return false;
            };
            let centre = (hi - lo) * 0.5;
            let [a, b, c] = t.map(|i| corner_positions[i as usize].as_dvec3() - lo);
            let faces_away = (b - a).cross(c - a).dot(a - centre) > 0.0;
            let ok = star.entry(r).or_insert(true);
            *ok &= faces_away;
        }
        if !star.values().all(|&ok| ok) {
            return false;
        }
        let boxes: Vec<(DVec3, DVec3)> = bounds.values().copied().collect();
        if boxes.len() > 256 {
            return false;
        }
        boxes.iter().enumerate().all(|(i, a)| {
            boxes[i + 1..].iter().all(|b| {
                a.1.x < b.0.x
                    || b.1.x < a.0.x
                    || a.1.y < b.0.y
                    || b.1.y < a.0.y
                    || a.1.z < b.0.z
                    || b.1.z < a.0.z
            })
        })
    }

    /// The placement's vertex normals and closed-outward fact equal their
    /// plain twins' bit for bit: every generated model, the shared models
    /// when `../shared/models` is there, each under identity and a
    /// mirroring, sheared placement at crease angles 0, 30 and 180; and
    /// random polygon soups on a small grid of positions (welded
    /// duplicates, repeated corners in a face, given normals).
    #[test]
    fn vertex_normals_and_closedness_equal_their_plain_twins() {
        let mut meshes: Vec<(String, Mesh)> = crate::gen::all_models()
            .into_iter()
            .map(|m| (m.file_name.to_string(), parse_obj(&m.obj)))
            .collect();
        let shared = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/models");
        for name in [
            "stanford-bunny.obj",
            "spot.obj",
            "suzanne.obj",
            "cow.obj",
            "fandisk.obj",
        ] {
            if let Ok(text) = std::fs::read_to_string(shared.join(name)) {
                meshes.push((name.to_string(), parse_obj(&text)));
            }
        }
        // Two cubes side by side (closed, two components, disjoint
        // bounds), then overlapping (bounds not disjoint), one of them
        // mirrored (one component inside out).
        let cube = crate::gen::all_models()
            .into_iter()
            .find(|m| m.file_name == "cube.obj")
            .map(|m| m.obj)
            .unwrap_or_default();
        let nv = cube.lines().filter(|l| l.starts_with("v ")).count();
        for (label, dx, flip) in [
            ("two cubes", 3.0, 1.0),
            ("overlapping cubes", 0.5, 1.0),
            ("one cube inside out", 3.0, -1.0),
        ] {
            let mut text = cube.clone();
            for l in cube.lines() {
                let w: Vec<&str> = l.split_whitespace().collect();
                match w.first() {
                    Some(&"v") => {
                        let x: f64 = w[1].parse().unwrap();
                        text += &format!("v {} {} {}\n", flip * x + dx, w[2], w[3]);
                    }
                    Some(&"f") => {
                        let ids: Vec<String> = w[1..]
                            .iter()
                            .map(|c| {
                                (c.split('/').next().unwrap().parse::<usize>().unwrap() + nv)
                                    .to_string()
                            })
                            .collect();
                        text += &format!("f {}\n", ids.join(" "));
                    }
                    _ => {}
                }
            }
            meshes.push((label.to_string(), parse_obj(&text)));
        }
        // Many faces at one position (past `REMEMBER_FROM`): a planar fan
        // (one unit normal), a cone (every normal different) with each
        // face twice and a zero-area face at the apex, and one triangle
        // repeated, so that the remembered sums meet the plain twin.
        {
            let n = REMEMBER_FROM + 8;
            let ring = (0..n)
                .map(|i| {
                    let a = std::f64::consts::TAU * i as f64 / n as f64;
                    format!("v {} {} 0\n", a.cos(), a.sin())
                })
                .collect::<String>();
            let spokes = |twice: bool| {
                (0..n)
                    .map(|i| {
                        let f = format!("f 1 {} {}\n", i + 2, (i + 1) % n + 2);
                        if twice {
                            f.repeat(2)
                        } else {
                            f
                        }
                    })
                    .collect::<String>()
            };
            let fan = format!("v 0 0 0\n{ring}{}", spokes(false));
            // A shallow cap: every normal a little off the axis.
            let cap = format!("v 0 0 0.05\n{ring}{}", spokes(false));
            let cone = format!("v 0 0 1\n{ring}{}f 1 1 2\n", spokes(true));
            let repeated = format!("v 0 0 0\nv 1 0 0\nv 0 1 0\n{}", "f 1 2 3\n".repeat(n));
            // The fan with zero-area faces at its hub (a spoke twice, and
            // three collinear corners) between its faces.
            let degenerate = format!(
                "v 0 0 0\n{ring}v 0.5 0 0\n{}",
                (0..n)
                    .map(|i| format!(
                        "f 1 {} {}\nf 1 {} {}\nf 1 {} 2\n",
                        i + 2,
                        (i + 1) % n + 2,
                        i + 2,
                        i + 2,
                        n + 2
                    ))
                    .collect::<String>()
            );
            for (label, text) in [
                ("degenerate hub", degenerate),
                ("fan", fan),
                ("cap", cap),
                ("cone", cone),
                ("repeated", repeated),
            ] {
                meshes.push((label.to_string(), parse_obj(&text)));
            }
        }
        let mut seed = 4242u64;
        let mut rnd = |n: u64| {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 33) % n
        };
        for soup in 0..40 {
            let mut text = String::new();
            for _ in 0..30 {
                let c = [0; 3].map(|_| rnd(3) as f64 * 0.5 - 0.5);
                text += &format!("v {} {} {}\n", c[0], c[1], c[2]);
            }
            text += "vn 0 0 1\nvn 1 0 0\n";
            for _ in 0..25 {
                let k = 3 + rnd(3);
                let corners: Vec<String> = (0..k)
                    .map(|_| {
                        let v = 1 + rnd(30);
                        if rnd(7) == 0 {
                            format!("{v}//{}", 1 + rnd(2))
                        } else {
                            v.to_string()
                        }
                    })
                    .collect();
                text += &format!("f {}\n", corners.join(" "));
            }
            meshes.push((format!("soup {soup}"), parse_obj(&text)));
        }
        let sheared = DMat4::from_cols_array(&[
            -1.0, 0.0, 0.0, 0.0, 0.3, 1.0, 0.0, 0.0, 0.0, 0.2, 2.0, 0.0, 1.0, 2.0, 3.0, 1.0,
        ]);
        let mut closed = 0;
        for (name, mesh) in &meshes {
            for m in [DMat4::IDENTITY, sheared] {
                for crease in [0.0f32, 30.0, 180.0] {
                    let w = prepare_with(&m, crease, mesh, true);
                    let normals64: Vec<DVec3> = mesh
                        .polygons
                        .iter()
                        .map(|poly| {
                            let pts: Vec<DVec3> = mesh
                                .corners_of(poly)
                                .iter()
                                .map(|c| w.positions64[c.position as usize])
                                .collect();
                            face_normal(&pts)
                        })
                        .collect();
                    let twin = compute_corner_normals_plain(
                        mesh,
                        &w.faces,
                        &normals64,
                        &transform::normal_from_model(&m),
                        crease,
                    );
                    let bits = |v: &[Vec3]| {
                        v.iter()
                            .map(|n| n.to_array().map(f32::to_bits))
                            .collect::<Vec<_>>()
                    };
                    assert_eq!(
                        bits(&w.corner_normals),
                        bits(&twin),
                        "{name} crease {crease}"
                    );
                    let plain = is_closed_outward_plain(&w.corner_positions, &w.triangles);
                    assert_eq!(w.closed_outward, plain, "{name}");
                    closed += usize::from(plain);
                }
            }
        }
        // Both answers were seen; two disjoint cubes are closed outward,
        // overlapping or one inside out they are not.
        assert!(closed > 0 && closed < 6 * meshes.len(), "{closed}");
        let fact = |label: &str| {
            let (_, mesh) = meshes.iter().find(|(n, _)| n == label).unwrap();
            prepare_with(&DMat4::IDENTITY, 30.0, mesh, false).closed_outward
        };
        assert!(fact("two cubes"));
        assert!(!fact("overlapping cubes"));
        assert!(!fact("one cube inside out"));
    }

    #[test]
    fn closed_outward_is_detected_and_a_flipped_cube_is_not_outward() {
        let mesh = cube_mesh();
        assert!(prepare_with(&DMat4::IDENTITY, 30.0, &mesh, false).closed_outward);
        let mirrored = DMat4::from_scale(DVec3::new(-1.0, 1.0, 1.0));
        assert!(!prepare_with(&mirrored, 30.0, &mesh, false).closed_outward);
        let open = parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
        assert!(!prepare_with(&DMat4::IDENTITY, 30.0, &open, false).closed_outward);
    }

    /// `n` points evenly on a circle of radius `r` about `centre`, from
    /// angle `start`, counter-clockwise.
    fn circle(n: usize, r: f64, start: f64, centre: DVec3) -> Vec<DVec3> {
        (0..n)
            .map(|i| {
                let a = start + std::f64::consts::TAU * i as f64 / n as f64;
                centre + DVec3::new(r * a.cos(), r * a.sin(), 0.0)
            })
            .collect()
    }

    /// A thin band: `k` vertices on a half circle counter-clockwise, then
    /// `k - 1` back on a circle just inside it, each in the ear triangle of
    /// an outer corner: every outer corner is blocked by an inner vertex
    /// far along in index order (the case that made ear clipping cubic).
    fn band(k: usize) -> Vec<DVec3> {
        let step = std::f64::consts::PI / (k - 1) as f64;
        let inner = 1.0 - step * step / 4.0;
        let at = |r: f64, a: f64| DVec3::new(r * a.cos(), r * a.sin(), 0.0);
        let mut pts: Vec<DVec3> = (0..k).map(|i| at(1.0, i as f64 * step)).collect();
        pts.extend((0..k - 1).rev().map(|i| at(inner, (i as f64 + 0.5) * step)));
        pts
    }

    #[test]
    fn a_20000_vertex_convex_polygon_is_the_fan_without_testing_a_vertex() {
        let pts = circle(20_000, 1.0, 0.0, DVec3::ZERO);
        let (tris, tests) = counted(&pts, face_normal(&pts));
        let fan: Vec<[u32; 3]> = (1..19_999).map(|k| [0, k, k + 1]).collect();
        assert_eq!(tris, fan);
        // Proven from the angles at vertex 0; the plain test ran 20000^2.
        assert_eq!(tests, 0);
    }

    /// `n` points evenly on the unit circle about `centre`, rounded to f32
    /// as an OBJ file's are.
    fn circle_f32(n: usize, centre: DVec3) -> Vec<DVec3> {
        circle(n, 1.0, 0.0, centre)
            .into_iter()
            .map(|p| p.as_vec3().as_dvec3())
            .collect()
    }

    /// Checks that `tris` triangulate the planar polygon `pts` (normal
    /// +Z): n - 2 triangles, each turning +Z, every vertex used, covering
    /// the shoelace area.
    fn check_triangulation(pts: &[DVec3], tris: &[[u32; 3]]) {
        assert_eq!(tris.len(), pts.len() - 2);
        let mut used = vec![false; pts.len()];
        for t in tris {
            t.iter().for_each(|&k| used[k as usize] = true);
        }
        assert!(used.iter().all(|&u| u), "a vertex is in no triangle");
        let shoelace = face_normal(pts).z / 2.0;
        let area = check_cover(pts, tris);
        assert!(
            (area - shoelace).abs() < 1e-9 * shoelace,
            "{area} vs {shoelace}"
        );
    }

    /// The sweep's finding: a circle of 50 000 vertices as an OBJ file
    /// holds it (f32) has corners that rounding made reflex (2 and 49 997),
    /// so it is ear clipped; that took 2 n^2 tests (8.8 s to render), now
    /// about n log n steps.
    #[test]
    fn a_50000_vertex_circle_rounded_to_f32_is_ear_clipped_in_n_log_n_steps() {
        let pts = circle_f32(50_000, DVec3::ZERO);
        let n = face_normal(&pts);
        assert!(
            turn(pts[1], pts[2], pts[3], n) <= 0.0,
            "not the polygon of the finding"
        );
        let (tris, steps) = stepped(&pts, n);
        check_triangulation(&pts, &tris);
        assert!(
            tris.iter().any(|t| t[0] != 0),
            "the fan would be wrong here"
        );
        let m = pts.len() as u64;
        assert!(steps <= 20 * m * 16, "{steps} steps for {m} vertices");
    }

    /// The same kind of polygon, small enough for the plain tests: a circle
    /// 1000 from the origin, jagged by f32 rounding.
    #[test]
    fn a_circle_jagged_by_f32_rounding_cuts_the_plain_ears_in_n_log_n_steps() {
        let pts = circle_f32(3000, DVec3::new(1000.0, 0.0, 0.0));
        let n = face_normal(&pts);
        let (tris, steps) = stepped(&pts, n);
        assert_eq!(tris, plain_triangulate(&pts, n));
        check_triangulation(&pts, &tris);
        let m = pts.len() as u64;
        assert!(steps <= 20 * m * 12, "{steps} steps for {m} vertices");
    }

    /// A convex polygon that `fan_provably_empty` gives up on (its scale,
    /// 1e150, is beyond its error bounds): the fan is checked through the
    /// tree, not against every vertex (20 000^2 tests).
    #[test]
    fn a_huge_fan_that_the_angles_cannot_prove_is_checked_in_n_log_n_steps() {
        let pts = circle(20_000, 1e150, 0.0, DVec3::ZERO);
        let n = face_normal(&pts);
        assert!(!fan_provably_empty(&pts, n));
        let (tris, steps) = stepped(&pts, n);
        let fan: Vec<[u32; 3]> = (1..19_999).map(|k| [0, k, k + 1]).collect();
        assert_eq!(tris, fan);
        let m = pts.len() as u64;
        assert!(steps <= 20 * m * 15, "{steps} steps for {m} vertices");
    }

    #[test]
    fn ear_clipping_a_band_is_quadratic_and_cuts_the_same_ears() {
        let pts = band(300);
        let n = face_normal(&pts);
        let (tris, tests) = counted(&pts, n);
        assert_eq!(tris, plain_triangulate(&pts, n));
        assert_eq!(tris.len(), pts.len() - 2);
        // Each corner's triangle, between changes of its neighbours, is
        // tested against each vertex at most once: at most 3 n^2 tests in
        // all (the plain version runs about n^3 / 12).
        let m = pts.len() as u64;
        assert!(
            tests <= 3 * m * m,
            "{tests} in_or_on tests for {m} vertices"
        );
    }

    /// A small deterministic generator (xorshift64*).
    struct Rng(u64);

    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
        }

        fn below(&mut self, n: usize) -> usize {
            ((self.next() * n as f64) as usize).min(n - 1)
        }
    }

    /// Polygons of every kind the triangulation meets or could: convex,
    /// star-shaped about vertex 0 (reflex or not), concave, spirals that
    /// wind more than once, self-intersecting soups, with collinear runs,
    /// repeated vertices, vertices a rounding error off a fan edge, bent
    /// out of their plane, tiny, huge and far from the origin.
    fn polygons() -> Vec<Vec<DVec3>> {
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        let mut out = Vec::new();
        for case in 0..6000 {
            let n = 4 + rng.below(if case % 50 == 0 { 400 } else { 40 });
            let kind = case % 15;
            let mut pts: Vec<DVec3> = match kind {
                // Convex, evenly or unevenly spaced.
                0 | 1 => {
                    let mut a: Vec<f64> =
                        (0..n).map(|_| rng.next() * std::f64::consts::TAU).collect();
                    if kind == 0 {
                        a = (0..n)
                            .map(|i| i as f64 / n as f64 * std::f64::consts::TAU)
                            .collect();
                    }
                    a.sort_by(f64::total_cmp);
                    a.iter()
                        .map(|a| DVec3::new(a.cos(), a.sin(), 0.0))
                        .collect()
                }
                // Star-shaped about the origin, random radii.
                2 => (0..n)
                    .map(|i| {
                        let a = i as f64 / n as f64 * std::f64::consts::TAU;
                        let r = 0.2 + rng.next();
                        DVec3::new(r * a.cos(), r * a.sin(), 0.0)
                    })
                    .collect(),
                // Star-shaped about vertex 0, which is reflex: angles from
                // it spread over more than half a turn.
                3 => {
                    let spread = std::f64::consts::PI * (1.0 + rng.next() * 0.9);
                    let mut pts = vec![DVec3::ZERO];
                    pts.extend((1..n).map(|i| {
                        let a = -spread / 2.0 + spread * i as f64 / n as f64;
                        let r = 0.5 + rng.next();
                        DVec3::new(r * a.cos(), r * a.sin(), 0.0)
                    }));
                    pts
                }
                // A spiral about vertex 0 winding past a full turn.
                4 => {
                    let turns = 0.8 + rng.next() * 1.5;
                    let mut pts = vec![DVec3::ZERO];
                    pts.extend((1..n).map(|i| {
                        let t = i as f64 / n as f64;
                        let a = t * turns * std::f64::consts::TAU;
                        DVec3::new((0.3 + t) * a.cos(), (0.3 + t) * a.sin(), 0.0)
                    }));
                    pts
                }
                // A soup: self-intersecting.
                5 => (0..n)
                    .map(|_| DVec3::new(rng.next(), rng.next(), 0.0))
                    .collect(),
                // Convex with collinear runs and repeated vertices.
                6 => {
                    let mut pts = circle(n.max(6) / 2, 1.0, rng.next(), DVec3::ZERO);
                    let m = pts.len();
                    for _ in 0..3 {
                        let i = rng.below(m);
                        let (p, q) = (pts[i], pts[(i + 1) % m]);
                        if rng.next() < 0.5 {
                            pts.insert(i + 1, p.lerp(q, rng.next()));
                        } else {
                            pts.insert(i + 1, p);
                        }
                    }
                    pts
                }
                // Convex, one vertex put on (or a rounding error off) the
                // line through vertex 0 and another vertex, or onto vertex 0.
                7 => {
                    let mut pts = circle(n, 1.0, rng.next(), DVec3::ZERO);
                    let (i, k) = (1 + rng.below(n - 1), 1 + rng.below(n - 1));
                    let t = rng.next();
                    let on = pts[0].lerp(pts[k], t);
                    let nudge = (rng.next() - 0.5) * 4e-16 * (rng.below(3) as f64);
                    pts[i] = if rng.next() < 0.1 {
                        pts[0]
                    } else {
                        on + DVec3::new(nudge, -nudge, 0.0)
                    };
                    pts
                }
                // Convex, vertex k + 1 turned about vertex 0 to a hair
                // (either way) from the direction of vertex k: fan
                // triangle k nearly flat, its sign a matter of rounding.
                8 => {
                    let mut pts = circle(n, 1.0, rng.next(), DVec3::ZERO);
                    let k = 1 + rng.below(n - 2);
                    let hair = (rng.next() - 0.5) * 10f64.powi(-(11 + rng.below(7) as i32));
                    let d = (pts[k] - pts[0]) * (0.3 + 1.4 * rng.next());
                    let (s, c) = hair.sin_cos();
                    pts[k + 1] = pts[0] + DVec3::new(c * d.x - s * d.y, s * d.x + c * d.y, 0.0);
                    pts
                }
                // The band, and a comb: concave, many blocked corners.
                12 => band(n / 2 + 2),
                9 => {
                    let teeth = n / 4 + 1;
                    let mut pts = Vec::new();
                    for t in 0..teeth {
                        let x = 2.0 * t as f64;
                        pts.extend([
                            DVec3::new(x, 1.0, 0.0),
                            DVec3::new(x + 1.0, 1.0, 0.0),
                            DVec3::new(x + 1.0, 10.0, 0.0),
                            DVec3::new(x + 2.0, 10.0, 0.0),
                        ]);
                    }
                    pts.push(DVec3::new(2.0 * teeth as f64, 0.0, 0.0));
                    pts.push(DVec3::ZERO);
                    pts.reverse();
                    pts
                }
                // Nearly degenerate: a convex polygon squashed flat, or
                // with a vertex a hair from vertex 0.
                10 => {
                    let mut pts = circle(n, 1.0, rng.next(), DVec3::ZERO);
                    if rng.next() < 0.5 {
                        let squash = 10f64.powi(-(rng.below(16) as i32));
                        pts.iter_mut().for_each(|p| p.y *= squash);
                    } else {
                        pts[1] = pts[0] + (pts[1] - pts[0]) * 10f64.powi(-(rng.below(17) as i32));
                    }
                    pts
                }
                // A hole joined to the outside by a bridge (its two ends
                // each visited twice), either way round.
                13 => {
                    let outer = circle(n / 2 + 3, 1.0, rng.next(), DVec3::ZERO);
                    let mut hole =
                        circle(n / 2 + 3, 0.2 + 0.5 * rng.next(), rng.next(), DVec3::ZERO);
                    hole.reverse();
                    let (i, k) = (rng.below(outer.len()), rng.below(hole.len()));
                    let mut pts: Vec<DVec3> = outer[..=i].to_vec();
                    pts.extend(hole[k..].iter().chain(&hole[..=k]));
                    pts.extend(&outer[i..]);
                    if rng.next() < 0.5 {
                        pts.reverse();
                    }
                    pts
                }
                // A star-shaped polygon that comes back to one of its
                // vertices (parts meeting at a point, or a spike).
                14 => {
                    let mut pts: Vec<DVec3> = (0..n)
                        .map(|i| {
                            let a = i as f64 / n as f64 * std::f64::consts::TAU;
                            let r = 0.2 + rng.next();
                            DVec3::new(r * a.cos(), r * a.sin(), 0.0)
                        })
                        .collect();
                    for _ in 0..1 + rng.below(3) {
                        let (i, j) = (rng.below(pts.len()), rng.below(pts.len()));
                        pts.insert(j, pts[i]);
                    }
                    pts
                }
                // Convex, jittered.
                _ => circle(n, 1.0, rng.next(), DVec3::ZERO)
                    .into_iter()
                    .map(|p| p + DVec3::new(rng.next(), rng.next(), 0.0) * 0.05)
                    .collect(),
            };
            // Out of the plane, turned in space, scaled, moved.
            let bend = [0.0, 0.0, 1e-6, 0.3][rng.below(4)];
            pts.iter_mut()
                .for_each(|p| p.z += bend * (rng.next() - 0.5));
            let turn_by = glam::DQuat::from_euler(
                glam::EulerRot::XYZ,
                rng.next() * 6.0,
                rng.next() * 6.0,
                rng.next() * 6.0,
            );
            let scale = [1.0, 1e-30, 1e-150, 1e30, 1e150][rng.below(5)];
            let offset = DVec3::splat([0.0, 0.0, 1e6, 1e12][rng.below(4)]);
            let keep_flat = rng.next() < 0.3;
            for p in &mut pts {
                let q = if keep_flat { *p } else { turn_by * *p };
                *p = q * scale + offset;
            }
            out.push(pts);
        }
        out
    }

    /// Polygons that touch themselves (a hole joined to the outside by a
    /// bridge, two triangles meeting at a point, a spike out and back)
    /// are cut into triangles inside them: none turns against the polygon,
    /// the ones that turn its way cover its area, and the plain twin and
    /// the reference renderer's own triangulation cut the same ones.
    #[test]
    fn polygons_that_touch_themselves_triangulate_inside_them() {
        let keyhole = [
            d(1.0, 0.0),
            d(1.0, 1.0),
            d(-1.0, 1.0),
            d(-1.0, -1.0),
            d(1.0, -1.0),
            d(1.0, 0.0),
            d(0.5, 0.0),
            d(0.5, -0.5),
            d(-0.5, -0.5),
            d(-0.5, 0.5),
            d(0.5, 0.5),
            d(0.5, 0.0),
        ];
        let touch = [
            d(-1.0, -1.0),
            d(0.0, -1.0),
            d(1.0, -1.0),
            d(1.0, 1.0),
            d(0.0, -1.0),
            d(-1.0, 1.0),
        ];
        let spike = [
            d(-1.0, -1.0),
            d(1.0, -1.0),
            d(1.0, 0.0),
            d(1.5, 0.0),
            d(1.0, 0.0),
            d(1.0, 1.0),
            d(-1.0, 1.0),
        ];
        for (name, pts, area) in [
            ("keyhole", &keyhole[..], 3.0),
            ("touch", &touch[..], 2.0),
            ("spike", &spike[..], 4.0),
        ] {
            let tris = triangulate(pts, DVec3::Z);
            assert_eq!(tris.len(), pts.len() - 2, "{name}");
            let mut covered = 0.0;
            for t in &tris {
                let a = turn(
                    pts[t[0] as usize],
                    pts[t[1] as usize],
                    pts[t[2] as usize],
                    DVec3::Z,
                );
                assert!(a >= 0.0, "{name}: {t:?} turns against the polygon");
                covered += a / 2.0;
            }
            assert!(
                (covered - area).abs() < 1e-12,
                "{name}: covers {covered}, not {area}"
            );
            assert_eq!(plain_triangulate(pts, DVec3::Z), tris, "{name}");
            let reference: Vec<[u32; 3]> = crate::reference::faces::triangulate(pts, DVec3::Z)
                .iter()
                .map(|t| t.map(|i| i as u32))
                .collect();
            assert_eq!(reference, tris, "{name}");
        }
    }

    #[test]
    fn triangulation_agrees_with_the_plain_tests_triangle_for_triangle() {
        let mut fans = 0;
        for (i, pts) in polygons().iter().enumerate() {
            let newell = face_normal(pts);
            for n in [newell, -newell, DVec3::ZERO, newell * 1e-200] {
                let want = plain_triangulate(pts, n);
                fans += usize::from(want.iter().all(|t| t[0] == 0) && n == newell);
                assert_eq!(triangulate(pts, n), want, "polygon {i}, n = {n}: {pts:?}");
            }
        }
        // Both paths are exercised.
        assert!(fans > 1000 && fans < 5000, "{fans} fans");
    }

    /// Polygons larger than [`polygons`] makes, where [`VertexTree`] is
    /// deep, of the kinds hard for it: jagged by rounding, combs and bands
    /// (many blocked corners), random radii, spirals, collinear runs with
    /// repeated vertices, soups, bent out of their plane, fans that only
    /// the tree can check (scales of 1e150 and 1e-150), NaN and infinite
    /// vertices; each also turned in space and moved.
    fn large_polygons() -> Vec<(String, Vec<DVec3>)> {
        let mut rng = Rng(0x2545_f491_4f6c_dd1d);
        let mut out = vec![
            (
                "f32 circle at 10".to_string(),
                circle_f32(1500, DVec3::X * 10.0),
            ),
            (
                "f32 circle at 1000".to_string(),
                circle_f32(1500, DVec3::X * 1000.0),
            ),
            ("band".to_string(), band(200)),
            (
                "fan at 1e150".to_string(),
                circle(1500, 1e150, 0.3, DVec3::ZERO),
            ),
            (
                "fan at 1e-150".to_string(),
                circle(1500, 1e-150, 0.3, DVec3::ZERO),
            ),
        ];
        let mut comb = Vec::new();
        for t in 0..100 {
            let x = 2.0 * f64::from(t);
            comb.extend([
                d(x, 1.0),
                d(x + 1.0, 1.0),
                d(x + 1.0, 10.0),
                d(x + 2.0, 10.0),
            ]);
        }
        comb.extend([d(200.0, 0.0), d(0.0, 0.0)]);
        out.push(("comb".to_string(), comb.clone()));
        comb.reverse();
        out.push(("comb reversed".to_string(), comb));
        let star = (0..1000)
            .map(|i| {
                let a = std::f64::consts::TAU * f64::from(i) / 1000.0;
                let r = 0.2 + rng.next();
                d(r * a.cos(), r * a.sin())
            })
            .collect();
        out.push(("star".to_string(), star));
        let spiral = (0..1000)
            .map(|i| {
                let t = f64::from(i) / 1000.0;
                let a = t * 2.3 * std::f64::consts::TAU;
                d((0.3 + t) * a.cos(), (0.3 + t) * a.sin())
            })
            .collect();
        out.push(("spiral".to_string(), spiral));
        let side = |i: usize| i as f64 / 300.0;
        let mut rect: Vec<DVec3> = (0..300).map(|i| d(side(i), 0.0)).collect();
        rect.extend((0..300).map(|i| d(1.0, side(i))));
        rect.extend((0..300).map(|i| d(1.0 - side(i), 1.0)));
        rect.extend((0..300).map(|i| d(0.0, 1.0 - side(i))));
        for _ in 0..20 {
            let i = rng.below(rect.len());
            rect.insert(i, rect[i]);
        }
        out.push(("collinear sides, repeats".to_string(), rect));
        let soup = (0..500).map(|_| d(rng.next(), rng.next())).collect();
        out.push(("soup".to_string(), soup));
        let bent = circle(1500, 1.0, 0.0, DVec3::ZERO)
            .into_iter()
            .map(|p| p + DVec3::Z * 0.3 * (rng.next() - 0.5))
            .collect();
        out.push(("bent".to_string(), bent));
        let mut odd = circle(800, 1.0, 0.0, DVec3::ZERO);
        odd[5] = DVec3::NAN;
        odd[300].x = f64::NAN;
        odd[500] = DVec3::new(f64::INFINITY, 0.0, 0.0);
        odd[700].y = f64::NEG_INFINITY;
        out.push(("NaN and infinite vertices".to_string(), odd));
        let turn_by = glam::DQuat::from_euler(glam::EulerRot::XYZ, 0.3, 1.1, 2.0);
        let turned: Vec<_> = out
            .iter()
            .map(|(name, pts)| {
                let moved = pts.iter().map(|&p| turn_by * p + DVec3::splat(1e6));
                (format!("{name}, turned"), moved.collect())
            })
            .collect();
        out.extend(turned);
        out
    }

    #[test]
    fn large_polygons_triangulate_as_the_plain_tests_do() {
        let mut ears = 0;
        for (name, pts) in large_polygons() {
            let newell = face_normal(&pts);
            for n in [newell, -newell, newell * 1e-200] {
                let want = plain_triangulate(&pts, n);
                ears += usize::from(want.iter().any(|t| t[0] != 0));
                assert_eq!(triangulate(&pts, n), want, "{name}, n = {n}");
            }
        }
        assert!(ears > 20, "{ears} ear clipped");
    }

    /// [`turn_upper`] bounds [`turn`] as evaluated at every point of a box
    /// (its corners, points just inside them and random ones), for edges
    /// and boxes at every scale, boxes across the edge's line by a rounding
    /// error or less, and normals with zero components; it is the turn
    /// itself at a box of one point.
    #[test]
    fn turn_upper_bounds_turn_over_a_box() {
        let mut rng = Rng(0x0123_4567_89ab_cdef);
        let (mut pruned, mut kept) = (0, 0);
        for case in 0..20_000 {
            let scale = 10f64.powi(rng.below(61) as i32 - 30);
            let thin = 10f64.powi(-(rng.below(18) as i32));
            let off = 10f64.powi(-(rng.below(18) as i32));
            let mut rand3 = || DVec3::new(rng.next(), rng.next(), rng.next()) - 0.5;
            let (a, b) = (rand3() * scale, rand3() * scale);
            let mut n = rand3();
            if case % 3 == 0 {
                n = DVec3::new(0.0, 0.0, n.z);
            } else if case % 3 == 1 {
                n.x = 0.0;
            }
            let centre = a.lerp(b, rand3().x * 3.0) + rand3() * scale * off;
            let half = (rand3() + 0.5) * scale * thin;
            let (lo, hi) = (centre - half, centre + half);
            let up = turn_upper(a, b, lo, hi, n);
            let at = |t: DVec3| (lo + (hi - lo) * t).clamp(lo, hi);
            let mut points: Vec<DVec3> = (0..8)
                .map(|k| DVec3::new(f64::from(k & 1), f64::from(k >> 1 & 1), f64::from(k >> 2)))
                .map(at)
                .collect();
            let inward = |p: DVec3| {
                let step = |x: f64, lo: f64| if x == lo { x.next_up() } else { x.next_down() };
                DVec3::new(step(p.x, lo.x), step(p.y, lo.y), step(p.z, lo.z)).clamp(lo, hi)
            };
            points.extend(points.clone().into_iter().map(inward));
            points.extend((0..16).map(|_| at(rand3() + 0.5)));
            for p in points {
                let t = turn(a, b, p, n);
                assert!(
                    t <= up,
                    "turn {t} above {up} at {p:?}: {a:?} {b:?} {lo:?} {hi:?} {n:?}"
                );
            }
            if up < 0.0 {
                pruned += 1;
            } else {
                kept += 1;
            }
            let p = at(rand3() + 0.5);
            assert_eq!(
                turn_upper(a, b, p, p, n).to_bits(),
                turn(a, b, p, n).to_bits()
            );
        }
        assert!(pruned > 2000 && kept > 2000, "{pruned} pruned, {kept} kept");
    }

    #[test]
    fn fan_with_a_zero_area_triangle_is_broken() {
        // Collinear vertices 0, 1, 2 make fan triangle (0,1,2) zero-area.
        let pts = [
            d(0.0, 0.0),
            d(1.0, 0.0),
            d(2.0, 0.0),
            d(2.0, 2.0),
            d(0.0, 2.0),
        ];
        let tris = triangulate(&pts, DVec3::Z);
        assert!((check_cover(&pts, &tris) - 4.0).abs() < 1e-12);
    }

    #[test]
    fn many_zero_area_faces_at_one_position_take_their_zero_normal() {
        // 100 000 zero-area faces (collinear corners) at the position of
        // one real triangle's first corner: the real triangle's normals
        // are its face normal at every crease, the degenerate faces'
        // corners zero (they have no triangles). Summing over every face
        // at the position for each degenerate face took minutes.
        let n = 100_000;
        let mut text = String::from("v 0 0 0\nv 1 0 0\nv 0 1 0\n");
        for i in 0..=n {
            let t = 2.0 + f64::from(i) / 1024.0;
            text += &format!("v {t} {t} 0\n");
        }
        text += "f 1 2 3\n";
        for i in 0..n {
            text += &format!("f 1 {} {}\n", i + 4, i + 5);
        }
        let mesh = parse_obj(&text);
        for crease in [0.0f32, 60.0, 180.0] {
            let w = prepare_with(&DMat4::IDENTITY, crease, &mesh, true);
            assert_eq!(w.triangles.len(), 1, "crease {crease}");
            assert_eq!(&w.corner_normals[..3], &[Vec3::Z; 3], "crease {crease}");
            assert!(w.corner_normals[3..].iter().all(|&v| v == Vec3::ZERO));
        }
    }
}
