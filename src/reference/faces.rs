//! Reference faces, from SCENE.md "Normals" alone: world positions, face
//! normals (the cross product, or Newell's vector measured from vertex 0),
//! centroids, the triangulation (the fan when it is valid strictly, else
//! ear clipping that cuts the first ear in vertex order) and vertex normals
//! (the file's `vn` by the inverse transpose, else the crease-angle sum over
//! the faces at a welded position).

use std::collections::HashMap;

use glam::DVec3;

use super::geometry::Placement;
use crate::mesh::Mesh;
use crate::scene::{Material, ModelSpec};

/// One polygon in world space.
#[derive(Debug, Clone, PartialEq)]
pub struct Face {
    /// `(P1 - P0) x (P2 - P0)`, or Newell's vector: twice the area.
    pub normal: DVec3,
    /// `normal` normalised; zero for a degenerate face.
    pub unit_normal: DVec3,
    /// Mean of the polygon's vertices.
    pub centroid: DVec3,
    /// Its material (resolved by the mesh loader).
    pub material: Material,
    /// Triangles, as corner indices local to the polygon.
    pub triangles: Vec<[usize; 3]>,
    /// World position of every corner.
    pub positions: Vec<DVec3>,
    /// Unit world vertex normal of every corner (empty unless asked for).
    pub corner_normals: Vec<DVec3>,
}

/// Newell's vector of a polygon, each vertex taken relative to vertex 0;
/// for a triangle the plain cross product.
pub fn face_normal(pts: &[DVec3]) -> DVec3 {
    if pts.len() == 3 {
        return (pts[1] - pts[0]).cross(pts[2] - pts[0]);
    }
    let mut n = DVec3::ZERO;
    for i in 0..pts.len() {
        let a = pts[i] - pts[0];
        let b = pts[(i + 1) % pts.len()] - pts[0];
        // Newell: sum of (y_a - y_b)(z_a + z_b), and cyclically.
        n += DVec3::new(
            (a.y - b.y) * (a.z + b.z),
            (a.z - b.z) * (a.x + b.x),
            (a.x - b.x) * (a.y + b.y),
        );
    }
    n
}

/// `((b - a) x (c - a)) . n`: positive where a, b, c turn the polygon's way.
fn turn(a: DVec3, b: DVec3, c: DVec3, n: DVec3) -> f64 {
    (b - a).cross(c - a).dot(n)
}

/// Whether `p` is in or on triangle `a, b, c` (which turns `n`'s way).
fn in_or_on(p: DVec3, a: DVec3, b: DVec3, c: DVec3, n: DVec3) -> bool {
    turn(a, b, p, n) >= 0.0 && turn(b, c, p, n) >= 0.0 && turn(c, a, p, n) >= 0.0
}

/// Whether vertex `p` (ring neighbours `q`) stops triangle `t` being cut:
/// elsewhere, when in or on it; at one of its corners (the polygon touching
/// itself there), when an edge of `p` leaves that corner strictly into the
/// triangle's angle.
fn stops(p: DVec3, q: [DVec3; 2], t: [DVec3; 3], n: DVec3) -> bool {
    let [a, b, c] = t;
    if ![a, b, c].contains(&p) {
        return in_or_on(p, a, b, c, n);
    }
    let inside = |x: DVec3, y: DVec3, r: DVec3| turn(x, y, r, n) > 0.0;
    q.iter().any(|&r| {
        (p == a && inside(a, b, r) && inside(c, a, r))
            || (p == b && inside(a, b, r) && inside(b, c, r))
            || (p == c && inside(b, c, r) && inside(c, a, r))
    })
}

/// SCENE.md "Normals": the fan `(0, k, k+1)` when every fan triangle turns
/// the polygon's way strictly and no other vertex is in or on one of them
/// (a vertex at one of its corners' positions, where the polygon touches
/// itself, is not another);
/// otherwise ear clipping in the plane of `n`, cutting each time the first
/// ear in vertex order (with no ear: the first convex corner, else the
/// first corner).
pub fn triangulate(pts: &[DVec3], n: DVec3) -> Vec<[usize; 3]> {
    let count = pts.len();
    let fan_ok = (1..count - 1).all(|k| {
        let (a, b, c) = (pts[0], pts[k], pts[k + 1]);
        turn(a, b, c, n) > 0.0
            && (0..count)
                .filter(|&j| j != 0 && j != k && j != k + 1)
                .all(|j| {
                    let q = [pts[(j + count - 1) % count], pts[(j + 1) % count]];
                    !stops(pts[j], q, [a, b, c], n)
                })
    });
    if fan_ok {
        return (1..count - 1).map(|k| [0, k, k + 1]).collect();
    }
    let mut left: Vec<usize> = (0..count).collect();
    let mut out = Vec::with_capacity(count - 2);
    while left.len() > 3 {
        let m = left.len();
        let corner = |i: usize| [left[(i + m - 1) % m], left[i], left[(i + 1) % m]];
        let convex = |i: usize| {
            let [a, b, c] = corner(i);
            turn(pts[a], pts[b], pts[c], n) > 0.0
        };
        let ear = |i: usize| {
            let [a, b, c] = corner(i);
            convex(i)
                && (0..m).filter(|&k| ![a, b, c].contains(&left[k])).all(|k| {
                    let q = [pts[left[(k + m - 1) % m]], pts[left[(k + 1) % m]]];
                    !stops(pts[left[k]], q, [a, b, c].map(|j| pts[j]), n)
                })
        };
        // A spike out and back (the polygon touching itself) first.
        let spike = |i: usize| {
            let [a, _, c] = corner(i);
            pts[a] == pts[c]
        };
        let cut = (0..m)
            .find(|&i| spike(i))
            .or_else(|| (0..m).find(|&i| ear(i)))
            .or_else(|| (0..m).find(|&i| convex(i)))
            .unwrap_or(0);
        out.push(corner(cut));
        left.remove(cut);
    }
    out.push([left[0], left[1], left[2]]);
    out
}

/// A model-space position as a key: vertices weld by exact value, with
/// `+0` and `-0` the same place.
fn weld_key(p: glam::Vec3) -> [u32; 3] {
    let bits = |x: f32| if x == 0.0 { 0 } else { x.to_bits() };
    [bits(p.x), bits(p.y), bits(p.z)]
}

/// Angle between two unit vectors, robust near 0 and 180 degrees.
fn angle_between(a: DVec3, b: DVec3) -> f64 {
    a.cross(b).length().atan2(a.dot(b))
}

/// `v` normalised, or zero where it has no direction.
pub fn unit_or_zero(v: DVec3) -> DVec3 {
    let len = v.length();
    if len > 0.0 && len.is_finite() {
        let u = v / len;
        if u.is_finite() {
            return u;
        }
    }
    DVec3::ZERO
}

/// Places `mesh` and builds its faces; vertex normals only when
/// `vertex_normals` (gouraud and phong).
pub fn build_faces(spec: &ModelSpec, mesh: &Mesh, vertex_normals: bool) -> Vec<Face> {
    let placement = Placement::new(spec, mesh);
    let world: Vec<DVec3> = mesh
        .positions
        .iter()
        .map(|p| placement.world_from_model(p.as_dvec3()))
        .collect();

    // Step 1: each polygon's positions, normal, centroid and triangles.
    let mut faces: Vec<Face> = mesh
        .polygons
        .iter()
        .map(|poly| {
            let positions: Vec<DVec3> = mesh
                .corners_of(poly)
                .iter()
                .map(|c| world[c.position as usize])
                .collect();
            let normal = face_normal(&positions);
            let unit_normal = unit_or_zero(normal);
            let centroid = positions.iter().sum::<DVec3>() / positions.len() as f64;
            // A face with a zero normal covers nothing. A corner at the
            // model position of the one before it (a vertex repeated in a
            // row) bounds nothing and is left out of the triangulation,
            // corner 0 kept (it anchors the fan).
            let model: Vec<glam::Vec3> = mesh
                .corners_of(poly)
                .iter()
                .map(|c| mesh.positions[c.position as usize])
                .collect();
            let mut keep: Vec<usize> = (0..model.len())
                .filter(|&i| i == 0 || model[i] != model[i - 1])
                .collect();
            while keep.len() > 1 && model[keep[keep.len() - 1]] == model[0] {
                keep.pop();
            }
            let triangles = if unit_normal == DVec3::ZERO || keep.len() < 3 {
                Vec::new()
            } else {
                let kept: Vec<DVec3> = keep.iter().map(|&i| positions[i]).collect();
                triangulate(&kept, normal)
                    .into_iter()
                    .map(|t| t.map(|k| keep[k]))
                    .collect()
            };
            let material = mesh
                .materials
                .get(poly.material as usize)
                .copied()
                .unwrap_or(spec.material);
            Face {
                normal,
                unit_normal,
                centroid,
                material,
                triangles,
                positions,
                corner_normals: Vec::new(),
            }
        })
        .collect();
    if !vertex_normals {
        return faces;
    }

    // Step 2: the faces at each welded position, each once.
    let mut faces_at: HashMap<[u32; 3], Vec<usize>> = HashMap::new();
    for (f, poly) in mesh.polygons.iter().enumerate() {
        for c in mesh.corners_of(poly) {
            let list = faces_at
                .entry(weld_key(mesh.positions[c.position as usize]))
                .or_default();
            if !list.contains(&f) {
                list.push(f);
            }
        }
    }

    // Step 3: every corner's normal.
    let crease = f64::from(spec.crease_deg) * std::f64::consts::PI / 180.0;
    let mut all_normals = Vec::with_capacity(faces.len());
    for (f, poly) in mesh.polygons.iter().enumerate() {
        let own = faces[f].unit_normal;
        let normals: Vec<DVec3> = mesh
            .corners_of(poly)
            .iter()
            .map(|c| {
                let n = match c.normal {
                    Some(i) => placement.world_normal(mesh.normals[i as usize].as_dvec3()),
                    None => faces_at
                        .get(&weld_key(mesh.positions[c.position as usize]))
                        .map_or(DVec3::ZERO, |list| {
                            list.iter()
                                .filter(|&&g| {
                                    g == f
                                        || angle_between(own, faces[g].unit_normal) <= crease + 1e-9
                                })
                                .map(|&g| faces[g].normal)
                                .sum()
                        }),
                };
                // A zero-length vertex normal is replaced by the face's.
                let unit = unit_or_zero(n);
                if unit == DVec3::ZERO {
                    own
                } else {
                    unit
                }
            })
            .collect();
        all_normals.push(normals);
    }
    for (face, normals) in faces.iter_mut().zip(all_normals) {
        face.corner_normals = normals;
    }
    faces
}

#[cfg(test)]
mod tests {
    use super::*;

    fn d(x: f64, y: f64) -> DVec3 {
        DVec3::new(x, y, 0.0)
    }

    #[test]
    fn newell_of_a_quad_is_twice_its_area_along_the_lecture_normal() {
        let quad = [d(0.0, 0.0), d(2.0, 0.0), d(2.0, 1.0), d(0.0, 1.0)];
        assert_eq!(face_normal(&quad), DVec3::new(0.0, 0.0, 4.0));
    }

    #[test]
    fn fan_for_convex_ears_for_concave() {
        let quad = [d(0.0, 0.0), d(2.0, 0.0), d(2.0, 1.0), d(0.0, 1.0)];
        assert_eq!(triangulate(&quad, DVec3::Z), vec![[0, 1, 2], [0, 2, 3]]);
        // Vertex 0 is the reflex notch of an arrow: its fan leaves the polygon.
        let arrow = [
            d(1.0, 0.5),
            d(0.0, 0.0),
            d(2.0, 0.0),
            d(2.0, 2.0),
            d(0.0, 2.0),
        ];
        // Corner 0 (reflex) is no ear; corner 1, triangle (0, 1, 2), is.
        let tris = triangulate(&arrow, DVec3::Z);
        assert_eq!(tris[0], [0, 1, 2]);
        let area: f64 = tris
            .iter()
            .map(|t| turn(arrow[t[0]], arrow[t[1]], arrow[t[2]], DVec3::Z) / 2.0)
            .sum();
        assert!((area - 3.0).abs() < 1e-12);
        // Collinear 0, 1, 2: a zero-area fan triangle breaks the fan.
        let flat = [
            d(0.0, 0.0),
            d(1.0, 0.0),
            d(2.0, 0.0),
            d(2.0, 2.0),
            d(0.0, 2.0),
        ];
        assert_ne!(triangulate(&flat, DVec3::Z)[0], [0, 1, 2]);
    }

    #[test]
    fn crease_angle_is_inclusive_and_welds_by_value() {
        // Two triangles folded by 90 degrees along the edge x = 0, given
        // with separate (duplicated) vertices.
        let obj = "v 0 0 0\nv 0 1 0\nv 1 0 0\nv 0 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 4 5 6\n";
        let mesh = Mesh::parse(
            obj,
            std::path::Path::new("fold.obj"),
            &Material::MODEL_DEFAULT,
            &mut |_| Err("none".into()),
        )
        .unwrap();
        let mut spec = ModelSpec::new("fold.obj");
        spec.fit = false;
        for (crease, smooth) in [(89.0, false), (90.0, true), (180.0, true)] {
            spec.crease_deg = crease;
            let faces = build_faces(&spec, &mesh, true);
            let n = faces[0].corner_normals[0];
            let want = if smooth {
                (faces[0].unit_normal + faces[1].unit_normal).normalize()
            } else {
                faces[0].unit_normal
            };
            assert!((n - want).length() < 1e-12, "crease {crease}: {n}");
            // The corner at (1, 0, 0) belongs to face 0 only.
            assert!((faces[0].corner_normals[1] - faces[0].unit_normal).length() < 1e-12);
        }
    }
}
