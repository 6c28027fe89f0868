//! Stage 4, world faces: world positions, face normals (cross product, or
//! Newell's vector for polygons), centroids, triangulation (fan where valid,
//! else ear clipping), vertex normals with the crease angle, and the facts
//! `cull = "auto"` needs (SCENE.md "Normals" and "Exactness of every
//! shortcut").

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
    /// Every world vertex position, by the file's vertex index.
    pub positions: Vec<Vec3>,
    /// The same in f64, as transformed: projection and snapping start from
    /// these (rounding them to f32 first would move a snapped vertex by a
    /// step now and then), and normals and triangulation are computed from
    /// them.
    pub positions64: Vec<DVec3>,
    /// The vertex index of every corner (into [`WorldModel::positions`]).
    pub corner_vertex: Vec<u32>,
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
            for t in triangulate(&pts, normal) {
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

    let closed_outward = is_closed_outward(&corner_positions, &triangles);
    WorldModel {
        corner_positions,
        corner_normals,
        faces,
        triangles,
        materials: mesh.materials.clone(),
        closed_outward,
        positions,
        positions64,
        corner_vertex: mesh.corners.iter().map(|c| c.position).collect(),
    }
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
    turn(a, b, p, n) >= 0.0 && turn(b, c, p, n) >= 0.0 && turn(c, a, p, n) >= 0.0
}

/// Triangulates a polygon (local corner indices), SCENE.md "Normals": the
/// fan (0, k, k+1) when every fan triangle turns the polygon's way strictly
/// and no other vertex lies in or on one; otherwise ear clipping in the
/// polygon's plane, cutting each time the first ear in vertex order. A
/// polygon with no ear (self-intersecting) cuts its first convex corner, or
/// its first corner.
pub fn triangulate(pts: &[DVec3], n: DVec3) -> Vec<[u32; 3]> {
    let count = u32::try_from(pts.len()).unwrap_or(0);
    if count == 3 {
        return vec![[0, 1, 2]];
    }
    let fan_ok = (1..count - 1).all(|k| {
        let (a, b, c) = (pts[0], pts[k as usize], pts[k as usize + 1]);
        turn(a, b, c, n) > 0.0
            && (0..count)
                .filter(|&j| j != 0 && j != k && j != k + 1)
                .all(|j| !in_or_on(pts[j as usize], a, b, c, n))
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
                && remaining
                    .iter()
                    .filter(|&&j| j != a && j != b && j != c)
                    .all(|&j| {
                        !in_or_on(
                            pts[j as usize],
                            pts[a as usize],
                            pts[b as usize],
                            pts[c as usize],
                            n,
                        )
                    })
        };
        let cut = (0..m)
            .find(|&i| is_ear(i))
            .or_else(|| (0..m).find(|&i| is_convex(i)))
            .unwrap_or(0);
        let (a, b, c) = corner(cut);
        out.push([a, b, c]);
        remaining.remove(cut);
    }
    out.push([remaining[0], remaining[1], remaining[2]]);
    out
}

/// A position's bit pattern, so that vertices at the same place weld.
fn weld_key(p: Vec3) -> [u32; 3] {
    // +0.0 and -0.0 are the same place.
    let bits = |x: f32| if x == 0.0 { 0 } else { x.to_bits() };
    [bits(p.x), bits(p.y), bits(p.z)]
}

/// Unit world vertex normal of every corner (SCENE.md "Normals"): the
/// file's `vn` by the normal matrix where given; otherwise the normalised
/// sum of the normals of the faces at that position within `crease_deg`;
/// zero-length ones replaced by the face normal.
fn compute_corner_normals(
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
                None => {
                    let mut sum = DVec3::ZERO;
                    if let Some(list) = faces_at.get(&weld_key(mesh.positions[c.position as usize]))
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
fn is_closed_outward(corner_positions: &[Vec3], triangles: &[WorldTriangle]) -> bool {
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

#[cfg(test)]
mod tests {
    use super::*;

    fn d(x: f64, y: f64) -> DVec3 {
        DVec3::new(x, y, 0.0)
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
        let star: Vec<DVec3> = (0..10)
            .map(|i| {
                let r = if i % 2 == 0 { 1.0 } else { 0.4 };
                let a = f64::from(i) * std::f64::consts::PI / 5.0 + 0.3;
                d(r * a.cos(), r * a.sin())
            })
            .collect();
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

    #[test]
    fn closed_outward_is_detected_and_a_flipped_cube_is_not_outward() {
        let mesh = cube_mesh();
        assert!(prepare_with(&DMat4::IDENTITY, 30.0, &mesh, false).closed_outward);
        let mirrored = DMat4::from_scale(DVec3::new(-1.0, 1.0, 1.0));
        assert!(!prepare_with(&mirrored, 30.0, &mesh, false).closed_outward);
        let open = parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
        assert!(!prepare_with(&DMat4::IDENTITY, 30.0, &open, false).closed_outward);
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
}
