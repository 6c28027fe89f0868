//! Model generators: the bundled `models/*.obj`, made by code (see models/README.md).
//!
//! Every generator is deterministic: it uses `f64` arithmetic, fixed iteration orders and
//! prints coordinates with six decimals (with `-0.000000` normalised to `0.000000`), so the
//! text is byte-stable and can be checked into the repository and compared in a test.
//! Only `std` is used for the bundled models.
//!
//! [`uv_sphere_mesh`] is the exception: a sphere of an exact, chosen triangle count built
//! straight into a [`crate::mesh::Mesh`] (no OBJ text), for benchmarks that need meshes of
//! up to tens of millions of triangles (`examples/growth.rs`), where writing and parsing
//! an OBJ file would cost more than the frames being measured.

use std::collections::HashMap;
use std::f64::consts::{PI, TAU};
use std::path::{Path, PathBuf};

use crate::scene::Material;

/// One generated model: file name (e.g. "cube.obj") and its OBJ text.
pub struct GeneratedModel {
    /// File name inside `models/`, e.g. `"cube.obj"`.
    pub file_name: &'static str,
    /// One-line description, also written as the header comment of the file.
    pub description: &'static str,
    /// The Wavefront OBJ text.
    pub obj: String,
}

/// Every bundled model, in a fixed order.
pub fn all_models() -> Vec<GeneratedModel> {
    vec![
        model("cube.obj", CUBE_DESC, cube()),
        model("icosphere.obj", ICOSPHERE_DESC, icosphere(3)),
        model("torus.obj", TORUS_DESC, torus(1.0, 0.35, 48, 24)),
        model("concave.obj", CONCAVE_DESC, concave()),
        model("menger.obj", MENGER_DESC, menger(3)),
        model(
            "default.obj",
            DEFAULT_DESC,
            trefoil_tube(KNOT_RINGS, KNOT_SIDES),
        ),
    ]
}

/// Writes every model into `dir` (creating it), returning the paths written.
pub fn write_all(dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir)?;
    let mut written = Vec::new();
    for m in all_models() {
        let path = dir.join(m.file_name);
        std::fs::write(&path, m.obj.as_bytes())?;
        written.push(path);
    }
    Ok(written)
}

const CUBE_DESC: &str = "unit cube [-1,1]^3, 6 quads, 8 vertices";
const ICOSPHERE_DESC: &str =
    "icosphere, radius 1, icosahedron subdivided 3 times (1280 triangles), vertex normals";
const TORUS_DESC: &str = "torus around +Y, major radius 1, minor radius 0.35, 48 x 24 quads";
const CONCAVE_DESC: &str = "concave test polygons (L, 5-point star, E comb, U) in the z = 0 plane \
facing +Z, one CCW polygon per shape; OPEN surface (not closed); a naive fan from vertex 0 \
covers outside each polygon";
const MENGER_DESC: &str =
    "Menger sponge level 3 (8000 cubes), boundary quads only, welded vertices, in [-1,1]^3";
const DEFAULT_DESC: &str = "trefoil knot tube ((3,2) torus knot around +Z), 256 x 16 quads, \
vertex normals";

/// OBJ text of a unit icosphere subdivided `subdivisions` times
/// (20 * 4^subdivisions triangles), for tests and benches that need a
/// mesh of a chosen size.
pub fn icosphere_obj(subdivisions: u32) -> String {
    icosphere(subdivisions).to_obj("icosphere (generated on demand)")
}

/// Triangles of [`uv_sphere_mesh`]`(slices, bands, ..)`: `2 * slices * (bands - 1)`
/// (a fan of `slices` triangles at each pole, two per quad in between), saturating at
/// `u64::MAX`.
pub fn uv_sphere_triangles(slices: u32, bands: u32) -> u64 {
    (2 * u64::from(slices)).saturating_mul(u64::from(bands.saturating_sub(1)))
}

/// A closed, outward-oriented unit UV sphere around +Y as an in-memory mesh of
/// triangles: `slices` steps of longitude, `bands` bands of latitude, one vertex at
/// each pole, so exactly [`uv_sphere_triangles`] triangles and
/// `2 + slices * (bands - 1)` vertices, no vertex normals (vertex normals are computed
/// when placing it, as for an OBJ without `vn`). `material` plays the role of the
/// scene's fallback material (material 0). The polygons' `line` is the line each `f`
/// would have in an OBJ file with every `v` first, so the mesh equals what
/// [`crate::mesh::Mesh::parse`] returns for such a file.
///
/// Triangle counts of e.g. 10k, 100k, 1M and 10M are exact with `(100, 51)`,
/// `(250, 201)`, `(1000, 501)` and `(2500, 2001)`. `None` when `slices < 3`,
/// `bands < 2`, or the corner count does not fit in `u32`.
pub fn uv_sphere_mesh(slices: u32, bands: u32, material: &Material) -> Option<crate::mesh::Mesh> {
    if slices < 3 || bands < 2 {
        return None;
    }
    let triangles = uv_sphere_triangles(slices, bands);
    let rings = bands - 1;
    let vertices = 2 + u64::from(slices) * u64::from(rings);
    // Every index, corner and line number below stays below this bound.
    let bound = triangles.checked_mul(3)?.checked_add(vertices + 1)?;
    u32::try_from(bound).ok()?;
    let mut positions = Vec::with_capacity(usize::try_from(vertices).ok()?);
    positions.push(glam::Vec3::Y);
    for k in 1..bands {
        let theta = PI * f64::from(k) / f64::from(bands);
        let (r, y) = theta.sin_cos();
        for j in 0..slices {
            let phi = TAU * f64::from(j) / f64::from(slices);
            let (s, c) = phi.sin_cos();
            #[allow(clippy::cast_possible_truncation)]
            positions.push(glam::Vec3::new((r * c) as f32, y as f32, (r * s) as f32));
        }
    }
    positions.push(glam::Vec3::NEG_Y);
    let north = 0u32;
    let south = 1 + slices * rings;
    // Vertex j of ring k (1..=rings), wrapping around in j.
    let at = |k: u32, j: u32| 1 + (k - 1) * slices + j % slices;
    let mut tris: Vec<[u32; 3]> = Vec::with_capacity(usize::try_from(triangles).ok()?);
    // Along +phi then +theta (downwards) is counter-clockwise seen from outside:
    // d/dphi x d/dtheta points away from the centre.
    for j in 0..slices {
        tris.push([north, at(1, j + 1), at(1, j)]);
    }
    for k in 1..rings {
        for j in 0..slices {
            tris.push([at(k, j), at(k, j + 1), at(k + 1, j)]);
            tris.push([at(k, j + 1), at(k + 1, j + 1), at(k + 1, j)]);
        }
    }
    for j in 0..slices {
        tris.push([at(rings, j), at(rings, j + 1), south]);
    }
    let first_line = u32::try_from(positions.len()).ok()? + 1;
    let faces = u32::try_from(tris.len()).ok()?;
    let corners = tris
        .iter()
        .flatten()
        .map(|&position| crate::mesh::Corner {
            position,
            normal: None,
        })
        .collect();
    let polygons = (0..faces)
        .map(|f| crate::mesh::Polygon {
            first: 3 * f,
            count: 3,
            material: 0,
            line: first_line + f,
        })
        .collect();
    Some(crate::mesh::Mesh {
        path: PathBuf::from(format!("uv-sphere-{slices}x{bands}.obj")),
        positions,
        normals: Vec::new(),
        corners,
        polygons,
        materials: vec![*material],
        warnings: Vec::new(),
    })
}

fn model(file_name: &'static str, description: &'static str, mesh: Mesh) -> GeneratedModel {
    GeneratedModel {
        file_name,
        description,
        obj: mesh.to_obj(description),
    }
}

type V3 = [f64; 3];

fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn scale(a: V3, s: f64) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}

fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn normalize(a: V3) -> V3 {
    let len = dot(a, a).sqrt();
    if len > 0.0 {
        scale(a, 1.0 / len)
    } else {
        a
    }
}

/// An indexed polygon mesh. When `with_normals` is set, normal `i` belongs to vertex `i`
/// and faces are written as `f a//a b//b ...`.
struct Mesh {
    positions: Vec<V3>,
    normals: Vec<V3>,
    faces: Vec<Vec<usize>>,
}

impl Mesh {
    fn new() -> Self {
        Mesh {
            positions: Vec::new(),
            normals: Vec::new(),
            faces: Vec::new(),
        }
    }

    fn vertex(&mut self, p: V3) -> usize {
        self.positions.push(p);
        self.positions.len() - 1
    }

    fn to_obj(&self, description: &str) -> String {
        let with_normals = !self.normals.is_empty();
        let mut s = String::with_capacity(64 * (self.positions.len() + self.faces.len()));
        s.push_str(&format!("# generated by scanline gen: {description}\n"));
        s.push_str(&format!(
            "# {} vertices, {} faces\n",
            self.positions.len(),
            self.faces.len()
        ));
        for p in &self.positions {
            push_vec3(&mut s, "v", *p);
        }
        for n in &self.normals {
            push_vec3(&mut s, "vn", *n);
        }
        for f in &self.faces {
            s.push('f');
            for &i in f {
                let k = i + 1;
                if with_normals {
                    s.push_str(&format!(" {k}//{k}"));
                } else {
                    s.push_str(&format!(" {k}"));
                }
            }
            s.push('\n');
        }
        s
    }
}

fn push_vec3(s: &mut String, tag: &str, p: V3) {
    s.push_str(&format!(
        "{tag} {} {} {}\n",
        fmt_coord(p[0]),
        fmt_coord(p[1]),
        fmt_coord(p[2])
    ));
}

/// Fixed six-decimal format with negative zero normalised, so output is byte-stable.
fn fmt_coord(x: f64) -> String {
    let s = format!("{x:.6}");
    if s == "-0.000000" {
        "0.000000".to_string()
    } else {
        s
    }
}

// ---------------------------------------------------------------------------------------
// Voxel surfaces (cube, Menger sponge)
// ---------------------------------------------------------------------------------------

/// Boundary surface of a set of filled cells in an `n`^3 grid, mapped onto [-1,1]^3.
/// One quad per face between a filled cell and an empty cell (or the outside), counter-
/// clockwise seen from the empty side; vertices are welded by integer grid coordinates
/// and numbered in order of first use.
fn voxel_surface(n: usize, filled: impl Fn(usize, usize, usize) -> bool) -> Mesh {
    let mut mesh = Mesh::new();
    let mut index: HashMap<[usize; 3], usize> = HashMap::new();
    let is_filled = |c: [i64; 3]| -> bool {
        let inside = c.iter().all(|&v| v >= 0 && (v as usize) < n);
        inside && filled(c[0] as usize, c[1] as usize, c[2] as usize)
    };
    let step = 2.0 / n as f64;
    for z in 0..n {
        for y in 0..n {
            for x in 0..n {
                if !filled(x, y, z) {
                    continue;
                }
                let cell = [x, y, z];
                for axis in 0..3 {
                    for positive in [false, true] {
                        let mut nb = [x as i64, y as i64, z as i64];
                        nb[axis] += if positive { 1 } else { -1 };
                        if is_filled(nb) {
                            continue;
                        }
                        let u = (axis + 1) % 3;
                        let v = (axis + 2) % 3;
                        // e_u x e_v = e_axis, so (0,0),(1,0),(1,1),(0,1) in (u,v) is CCW
                        // around +axis; reversed for the negative side.
                        let corners: [(usize, usize); 4] = if positive {
                            [(0, 0), (1, 0), (1, 1), (0, 1)]
                        } else {
                            [(0, 0), (0, 1), (1, 1), (1, 0)]
                        };
                        let mut face = Vec::with_capacity(4);
                        for (du, dv) in corners {
                            let mut g = cell;
                            if positive {
                                g[axis] += 1;
                            }
                            g[u] += du;
                            g[v] += dv;
                            let next = mesh.positions.len();
                            let id = *index.entry(g).or_insert(next);
                            if id == next {
                                mesh.positions.push([
                                    -1.0 + step * g[0] as f64,
                                    -1.0 + step * g[1] as f64,
                                    -1.0 + step * g[2] as f64,
                                ]);
                            }
                            face.push(id);
                        }
                        mesh.faces.push(face);
                    }
                }
            }
        }
    }
    mesh
}

fn cube() -> Mesh {
    voxel_surface(1, |_, _, _| true)
}

/// Whether cell (x,y,z) of the 3^level grid belongs to the Menger sponge: at no base-3
/// digit position are two or more of the coordinates' digits equal to 1.
fn menger_cell(level: u32, x: usize, y: usize, z: usize) -> bool {
    let (mut x, mut y, mut z) = (x, y, z);
    for _ in 0..level {
        let ones = [x % 3, y % 3, z % 3].iter().filter(|&&d| d == 1).count();
        if ones >= 2 {
            return false;
        }
        x /= 3;
        y /= 3;
        z /= 3;
    }
    true
}

fn menger(level: u32) -> Mesh {
    let n = 3usize.pow(level);
    voxel_surface(n, |x, y, z| menger_cell(level, x, y, z))
}

// ---------------------------------------------------------------------------------------
// Icosphere
// ---------------------------------------------------------------------------------------

fn icosphere(subdivisions: u32) -> Mesh {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let base: [V3; 12] = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ];
    let mut positions: Vec<V3> = base.iter().map(|&p| normalize(p)).collect();
    let mut tris: Vec<[usize; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..subdivisions {
        let mut mid: HashMap<(usize, usize), usize> = HashMap::new();
        let mut midpoint = |a: usize, b: usize, positions: &mut Vec<V3>| -> usize {
            let key = (a.min(b), a.max(b));
            *mid.entry(key).or_insert_with(|| {
                positions.push(normalize(scale(add(positions[a], positions[b]), 0.5)));
                positions.len() - 1
            })
        };
        let mut next = Vec::with_capacity(tris.len() * 4);
        for &[a, b, c] in &tris {
            let ab = midpoint(a, b, &mut positions);
            let bc = midpoint(b, c, &mut positions);
            let ca = midpoint(c, a, &mut positions);
            next.push([a, ab, ca]);
            next.push([b, bc, ab]);
            next.push([c, ca, bc]);
            next.push([ab, bc, ca]);
        }
        tris = next;
    }
    Mesh {
        normals: positions.clone(),
        positions,
        faces: tris.iter().map(|t| t.to_vec()).collect(),
    }
}

// ---------------------------------------------------------------------------------------
// Torus
// ---------------------------------------------------------------------------------------

/// Torus around the +Y axis: `major_segments` steps around Y, `minor_segments` around
/// the tube.
fn torus(major: f64, minor: f64, major_segments: usize, minor_segments: usize) -> Mesh {
    let mut mesh = Mesh::new();
    for i in 0..major_segments {
        let u = TAU * i as f64 / major_segments as f64;
        for j in 0..minor_segments {
            let v = TAU * j as f64 / minor_segments as f64;
            let r = major + minor * v.cos();
            mesh.vertex([r * u.cos(), minor * v.sin(), r * u.sin()]);
        }
    }
    let id = |i: usize, j: usize| (i % major_segments) * minor_segments + (j % minor_segments);
    for i in 0..major_segments {
        for j in 0..minor_segments {
            // d/dv x d/du points away from the tube centre.
            mesh.faces
                .push(vec![id(i, j), id(i, j + 1), id(i + 1, j + 1), id(i + 1, j)]);
        }
    }
    mesh
}

// ---------------------------------------------------------------------------------------
// Concave polygons
// ---------------------------------------------------------------------------------------

/// The concave test outlines in the xy plane, CCW, each starting at a vertex whose naive
/// fan (0, k, k+1) contains a clockwise triangle (so the fan covers area outside).
fn concave_outlines() -> Vec<Vec<[f64; 2]>> {
    // L shape, starting at the outer corner of the lower arm (not next to the reflex
    // corner (1,1)): the fan triangle (2,0),(1,1),(1,2) is clockwise, and the fan's
    // diagonal (2,0)-(1,2) leaves the polygon.
    let l = vec![
        [2.0, 0.0],
        [2.0, 1.0],
        [1.0, 1.0],
        [1.0, 2.0],
        [0.0, 2.0],
        [0.0, 0.0],
    ];
    // Five-pointed star starting at the top tip; the first fan triangle (tip, inner, tip)
    // is clockwise because the inner vertex is reflex.
    let star: Vec<[f64; 2]> = (0..10)
        .map(|k| {
            let a = PI / 2.0 + PI * k as f64 / 5.0;
            let r = if k % 2 == 0 { 1.0 } else { 0.4 };
            [1.0 + r * a.cos(), 1.0 + r * a.sin()]
        })
        .collect();
    // E / comb with three prongs pointing +X, starting at the tip of the bottom prong.
    let e: Vec<[f64; 2]> = [
        [3.0, 1.0],
        [1.0, 1.0],
        [1.0, 2.0],
        [2.5, 2.0],
        [2.5, 3.0],
        [1.0, 3.0],
        [1.0, 4.0],
        [3.0, 4.0],
        [3.0, 5.0],
        [0.0, 5.0],
        [0.0, 0.0],
        [3.0, 0.0],
    ]
    .iter()
    .map(|p| [p[0] * 0.4, p[1] * 0.4])
    .collect();
    // U shape, starting at the top of the right arm's inner side.
    let u: Vec<[f64; 2]> = [
        [2.0, 3.0],
        [2.0, 1.0],
        [1.0, 1.0],
        [1.0, 3.0],
        [0.0, 3.0],
        [0.0, 0.0],
        [3.0, 0.0],
        [3.0, 3.0],
    ]
    .iter()
    .map(|p| [p[0] * 2.0 / 3.0, p[1] * 2.0 / 3.0])
    .collect();

    // Side by side in slots 2.5 wide centred on x = -3.75, -1.25, 1.25, 3.75, with each
    // shape's bounding box centred horizontally in its slot and y shifted down by 1.
    let mut placed = Vec::new();
    for (k, shape) in [l, star, e, u].into_iter().enumerate() {
        let min_x = shape.iter().map(|p| p[0]).fold(f64::INFINITY, f64::min);
        let max_x = shape.iter().map(|p| p[0]).fold(f64::NEG_INFINITY, f64::max);
        let dx = -3.75 + 2.5 * k as f64 - (min_x + max_x) / 2.0;
        placed.push(
            shape
                .iter()
                .map(|p| [p[0] + dx, p[1] - 1.0])
                .collect::<Vec<_>>(),
        );
    }
    placed
}

fn concave() -> Mesh {
    let mut mesh = Mesh::new();
    for outline in concave_outlines() {
        let face = outline
            .iter()
            .map(|p| mesh.vertex([p[0], p[1], 0.0]))
            .collect();
        mesh.faces.push(face);
    }
    mesh
}

// ---------------------------------------------------------------------------------------
// Default model: trefoil knot tube
// ---------------------------------------------------------------------------------------

const KNOT_RINGS: usize = 256;
const KNOT_SIDES: usize = 16;
const KNOT_R: f64 = 0.56;
const KNOT_A: f64 = 0.28;
const KNOT_TUBE: f64 = 0.14;

/// Centre line of the trefoil: winds 2 times around +Z and 3 times around the torus tube.
/// Returns the point and its (unnormalised) derivative.
fn knot_curve(t: f64) -> (V3, V3) {
    let rho = KNOT_R + KNOT_A * (3.0 * t).cos();
    let drho = -3.0 * KNOT_A * (3.0 * t).sin();
    let (s2, c2) = (2.0 * t).sin_cos();
    let p = [rho * c2, rho * s2, KNOT_A * (3.0 * t).sin()];
    let d = [
        drho * c2 - 2.0 * rho * s2,
        drho * s2 + 2.0 * rho * c2,
        3.0 * KNOT_A * (3.0 * t).cos(),
    ];
    (p, d)
}

/// Tube of radius `KNOT_TUBE` around the knot, with a rotation-minimising frame
/// (double-reflection parallel transport) whose closing twist is spread evenly over the
/// rings, so the seam matches.
fn trefoil_tube(rings: usize, sides: usize) -> Mesh {
    let samples: Vec<(V3, V3)> = (0..rings)
        .map(|i| {
            let (p, d) = knot_curve(TAU * i as f64 / rings as f64);
            (p, normalize(d))
        })
        .collect();
    // Initial normal: any unit vector perpendicular to the first tangent.
    let t0 = samples[0].1;
    let reference = if t0[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let r0 = normalize(sub(reference, scale(t0, dot(reference, t0))));
    let transport = |r: V3, (x0, t0): (V3, V3), (x1, t1): (V3, V3)| -> V3 {
        let v1 = sub(x1, x0);
        let c1 = dot(v1, v1);
        let r_l = sub(r, scale(v1, 2.0 / c1 * dot(v1, r)));
        let t_l = sub(t0, scale(v1, 2.0 / c1 * dot(v1, t0)));
        let v2 = sub(t1, t_l);
        let c2 = dot(v2, v2);
        let r1 = if c2 > 0.0 {
            sub(r_l, scale(v2, 2.0 / c2 * dot(v2, r_l)))
        } else {
            r_l
        };
        normalize(sub(r1, scale(t1, dot(r1, t1))))
    };
    let mut frames = vec![r0];
    for i in 1..rings {
        let r = transport(frames[i - 1], samples[i - 1], samples[i]);
        frames.push(r);
    }
    let r_end = transport(frames[rings - 1], samples[rings - 1], samples[0]);
    let twist = dot(t0, cross(r0, r_end)).atan2(dot(r0, r_end));

    let mut mesh = Mesh::new();
    for (i, &(p, t)) in samples.iter().enumerate() {
        let alpha = -twist * i as f64 / rings as f64;
        let r = frames[i];
        // Rotate r about t by alpha (r is perpendicular to t).
        let n = add(scale(r, alpha.cos()), scale(cross(t, r), alpha.sin()));
        let b = cross(t, n);
        for j in 0..sides {
            let phi = TAU * j as f64 / sides as f64;
            let dir = add(scale(n, phi.cos()), scale(b, phi.sin()));
            mesh.vertex(add(p, scale(dir, KNOT_TUBE)));
            mesh.normals.push(dir);
        }
    }
    let id = |i: usize, j: usize| (i % rings) * sides + (j % sides);
    for i in 0..rings {
        for j in 0..sides {
            // d/dphi x d/dt = b x t = n: outward.
            mesh.faces
                .push(vec![id(i, j), id(i, j + 1), id(i + 1, j + 1), id(i + 1, j)]);
        }
    }
    mesh
}

#[cfg(test)]
// Tests may unwrap, and compare exact values the generators produce exactly.
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::float_cmp)]
mod tests {
    use super::*;
    use std::collections::{HashMap, HashSet};

    struct Parsed {
        positions: Vec<V3>,
        normals: Vec<V3>,
        /// Per face: (position index, optional normal index), 0-based.
        faces: Vec<Vec<(usize, Option<usize>)>>,
        vertex_lines: Vec<String>,
    }

    fn parse(obj: &str) -> Parsed {
        let mut p = Parsed {
            positions: Vec::new(),
            normals: Vec::new(),
            faces: Vec::new(),
            vertex_lines: Vec::new(),
        };
        for line in obj.lines() {
            let mut it = line.split_whitespace();
            match it.next() {
                Some("v") => {
                    let c: Vec<f64> = it.map(|s| s.parse().unwrap()).collect();
                    assert_eq!(c.len(), 3, "bad vertex line {line:?}");
                    p.positions.push([c[0], c[1], c[2]]);
                    p.vertex_lines.push(line.to_string());
                }
                Some("vn") => {
                    let c: Vec<f64> = it.map(|s| s.parse().unwrap()).collect();
                    assert_eq!(c.len(), 3, "bad normal line {line:?}");
                    p.normals.push([c[0], c[1], c[2]]);
                }
                Some("f") => {
                    let face = it
                        .map(|tok| {
                            let parts: Vec<&str> = tok.split('/').collect();
                            let v: usize = parts[0].parse().unwrap();
                            assert!(v >= 1, "OBJ indices are 1-based: {line:?}");
                            let n = parts
                                .get(2)
                                .filter(|s| !s.is_empty())
                                .map(|s| s.parse::<usize>().unwrap() - 1);
                            (v - 1, n)
                        })
                        .collect();
                    p.faces.push(face);
                }
                Some(tag) if tag.starts_with('#') => {}
                None => {}
                Some(other) => panic!("unexpected OBJ statement {other:?}"),
            }
        }
        p
    }

    fn get(name: &str) -> (GeneratedModel, Parsed) {
        let m = all_models()
            .into_iter()
            .find(|m| m.file_name == name)
            .unwrap();
        let p = parse(&m.obj);
        (m, p)
    }

    fn face_positions(p: &Parsed, f: &[(usize, Option<usize>)]) -> Vec<V3> {
        f.iter().map(|&(i, _)| p.positions[i]).collect()
    }

    /// Checks that hold for every model: header, indices in range, >= 3 vertices per
    /// face, no duplicate positions, normals (if any) indexed like positions.
    fn check_basic(m: &GeneratedModel, p: &Parsed) {
        let first = m.obj.lines().next().unwrap();
        assert_eq!(
            first,
            format!("# generated by scanline gen: {}", m.description)
        );
        assert!(m.obj.ends_with('\n'));
        assert!(
            !m.obj.contains("-0.000000"),
            "{}: negative zero",
            m.file_name
        );
        assert!(!p.positions.is_empty());
        for f in &p.faces {
            assert!(
                f.len() >= 3,
                "{}: face with {} vertices",
                m.file_name,
                f.len()
            );
            for &(v, n) in f {
                assert!(
                    v < p.positions.len(),
                    "{}: index {v} out of range",
                    m.file_name
                );
                if let Some(n) = n {
                    assert!(n < p.normals.len());
                    assert_eq!(n, v, "{}: normal index differs", m.file_name);
                }
            }
            let distinct: HashSet<usize> = f.iter().map(|&(v, _)| v).collect();
            assert_eq!(distinct.len(), f.len(), "{}: repeated vertex", m.file_name);
        }
        let unique: HashSet<&str> = p.vertex_lines.iter().map(|s| s.as_str()).collect();
        assert_eq!(
            unique.len(),
            p.vertex_lines.len(),
            "{}: duplicate positions",
            m.file_name
        );
        if !p.normals.is_empty() {
            assert_eq!(p.normals.len(), p.positions.len());
            for n in &p.normals {
                assert!((dot(*n, *n).sqrt() - 1.0).abs() < 1e-5);
            }
        }
        // Every vertex is used by some face.
        let used: HashSet<usize> = p.faces.iter().flatten().map(|&(v, _)| v).collect();
        assert_eq!(
            used.len(),
            p.positions.len(),
            "{}: unused vertex",
            m.file_name
        );
    }

    /// Every undirected edge is used by exactly two faces, once in each direction.
    fn check_closed_oriented(name: &str, p: &Parsed) {
        let mut directed: HashMap<(usize, usize), usize> = HashMap::new();
        for f in &p.faces {
            for k in 0..f.len() {
                let a = f[k].0;
                let b = f[(k + 1) % f.len()].0;
                *directed.entry((a, b)).or_insert(0) += 1;
            }
        }
        for (&(a, b), &count) in &directed {
            assert_eq!(
                count, 1,
                "{name}: directed edge {a}->{b} used {count} times"
            );
            assert_eq!(
                directed.get(&(b, a)).copied(),
                Some(1),
                "{name}: edge {a}-{b} has no opposite half-edge"
            );
        }
        // Vertex manifold: around each vertex the faces form one single fan. For a face
        // corner at v with neighbours (prev, next), step from `next` to `prev`; the
        // corners around v must form exactly one cycle.
        let mut step: HashMap<(usize, usize), usize> = HashMap::new();
        for f in &p.faces {
            let n = f.len();
            for k in 0..n {
                let prev = f[(k + n - 1) % n].0;
                let v = f[k].0;
                let next = f[(k + 1) % n].0;
                step.insert((v, next), prev);
            }
        }
        let mut corners_at: HashMap<usize, (usize, usize)> = HashMap::new();
        for &(v, next) in step.keys() {
            corners_at.entry(v).or_insert((0, next)).0 += 1;
        }
        for (&v, &(count, first)) in &corners_at {
            let start = Some(first);
            let mut cur = first;
            let mut len = 0;
            loop {
                cur = step[&(v, cur)];
                len += 1;
                if Some(cur) == start || len > count {
                    break;
                }
            }
            assert_eq!(len, count, "{name}: vertex {v} is not manifold");
        }
    }

    #[test]
    fn closed_check_rejects_bad_meshes() {
        let run = |mesh: Mesh| {
            let p = parse(&mesh.to_obj("test"));
            std::panic::catch_unwind(|| check_closed_oriented("test", &p)).is_err()
        };
        // Two cubes sharing only a corner: edges fine, the shared vertex is not manifold.
        assert!(run(voxel_surface(2, |x, y, z| x == y && y == z)));
        // Two cubes sharing only an edge.
        assert!(run(voxel_surface(2, |x, y, z| x == y && z == 0)));
        // A flipped face.
        let mut flipped = super::cube();
        flipped.faces[0].reverse();
        assert!(run(flipped));
        assert!(!run(super::cube()));
    }

    fn signed_volume(p: &Parsed) -> f64 {
        let mut vol = 0.0;
        for f in &p.faces {
            let q = face_positions(p, f);
            for k in 1..q.len() - 1 {
                vol += dot(q[0], cross(q[k], q[k + 1])) / 6.0;
            }
        }
        vol
    }

    fn check_closed_model(name: &str, faces: usize, volume: Option<(f64, f64)>) -> Parsed {
        let (m, p) = get(name);
        check_basic(&m, &p);
        assert_eq!(p.faces.len(), faces, "{name}: face count");
        check_closed_oriented(name, &p);
        let vol = signed_volume(&p);
        assert!(vol > 0.0, "{name}: signed volume {vol} not positive");
        if let Some((expected, tol)) = volume {
            assert!(
                (vol - expected).abs() <= tol,
                "{name}: volume {vol}, expected {expected}"
            );
        }
        p
    }

    #[test]
    fn model_list_is_fixed() {
        let names: Vec<&str> = all_models().iter().map(|m| m.file_name).collect();
        assert_eq!(
            names,
            [
                "cube.obj",
                "icosphere.obj",
                "torus.obj",
                "concave.obj",
                "menger.obj",
                "default.obj"
            ]
        );
    }

    #[test]
    fn cube() {
        let p = check_closed_model("cube.obj", 6, Some((8.0, 1e-9)));
        assert_eq!(p.positions.len(), 8);
        assert!(p.faces.iter().all(|f| f.len() == 4));
        for q in &p.positions {
            assert!(q.iter().all(|c| c.abs() == 1.0));
        }
    }

    #[test]
    fn icosphere() {
        // Volume of the inscribed polyhedron: a bit less than 4/3 pi.
        let p = check_closed_model("icosphere.obj", 1280, Some((4.0 / 3.0 * PI - 0.03, 0.03)));
        assert_eq!(p.positions.len(), 642);
        assert!(p.faces.iter().all(|f| f.len() == 3 && f[0].1.is_some()));
        for (q, n) in p.positions.iter().zip(&p.normals) {
            assert!((dot(*q, *q).sqrt() - 1.0).abs() < 1e-5);
            assert!(dist(*q, *n) < 1e-5);
        }
    }

    #[test]
    fn torus() {
        let exact = 2.0 * PI * PI * 1.0 * 0.35 * 0.35;
        let p = check_closed_model("torus.obj", 48 * 24, Some((exact, 0.03 * exact)));
        assert_eq!(p.positions.len(), 48 * 24);
        assert!(p.faces.iter().all(|f| f.len() == 4));
    }

    #[test]
    fn default_knot() {
        let p = check_closed_model("default.obj", KNOT_RINGS * KNOT_SIDES, None);
        assert_eq!(p.positions.len(), KNOT_RINGS * KNOT_SIDES);
        let ymax = p.positions.iter().map(|q| q[1]).fold(0.0, f64::max);
        assert!(ymax > 0.7 && ymax <= 1.0, "knot extent {ymax}");
        assert!(p.positions.iter().all(|q| q.iter().all(|c| c.abs() <= 1.0)));
        // Outward normals: each vertex normal points away from its ring centre.
        for i in 0..KNOT_RINGS {
            let centre = knot_curve(TAU * i as f64 / KNOT_RINGS as f64).0;
            for j in 0..KNOT_SIDES {
                let k = i * KNOT_SIDES + j;
                let off = sub(p.positions[k], centre);
                assert!((dot(off, off).sqrt() - KNOT_TUBE).abs() < 1e-5);
                assert!(dot(off, p.normals[k]) > 0.99 * KNOT_TUBE);
            }
        }
        // Seam: the last ring's frame matches the first ring's (no visible twist), i.e.
        // the quads across the seam are about as wide as their neighbours.
        let edge = |a: usize, b: usize| dist(p.positions[a], p.positions[b]);
        let seam = edge((KNOT_RINGS - 1) * KNOT_SIDES, 0);
        let before = edge((KNOT_RINGS - 2) * KNOT_SIDES, (KNOT_RINGS - 1) * KNOT_SIDES);
        assert!(
            (seam - before).abs() < 0.2 * before,
            "seam {seam} vs {before}"
        );
    }

    #[test]
    fn knot_tube_does_not_self_intersect() {
        let n = 1024;
        let pts: Vec<V3> = (0..n)
            .map(|i| knot_curve(TAU * i as f64 / n as f64).0)
            .collect();
        // Points further apart along the curve than 4 tube radii (arc length) must stay
        // more than 2 tube radii apart in space.
        let mut arc = vec![0.0; n + 1];
        for i in 0..n {
            arc[i + 1] = arc[i] + dist(pts[i], pts[(i + 1) % n]);
        }
        let total = arc[n];
        let mut min = f64::INFINITY;
        for i in 0..n {
            for j in i + 1..n {
                let along = (arc[j] - arc[i]).min(total - (arc[j] - arc[i]));
                if along > 4.0 * KNOT_TUBE {
                    min = min.min(dist(pts[i], pts[j]));
                }
            }
        }
        assert!(min > 2.2 * KNOT_TUBE, "strands {min} apart");
    }

    fn dist(a: V3, b: V3) -> f64 {
        let d = sub(a, b);
        dot(d, d).sqrt()
    }

    #[test]
    fn menger() {
        let level = 3usize;
        let n = 27usize;
        // Independent brute force: carve 27^3 by removing, at every scale, the centre and
        // face-centre sub-blocks of each block, then count filled/empty cell pairs.
        let mut solid = vec![true; n * n * n];
        let at = |x: usize, y: usize, z: usize| (z * n + y) * n + x;
        let mut size = n;
        while size > 1 {
            let sub_size = size / 3;
            for z in 0..n {
                for y in 0..n {
                    for x in 0..n {
                        let local = [x, y, z].map(|c| (c % size) / sub_size);
                        if local.iter().filter(|&&d| d == 1).count() >= 2 {
                            solid[at(x, y, z)] = false;
                        }
                    }
                }
            }
            size = sub_size;
        }
        assert_eq!(solid.iter().filter(|&&s| s).count(), 8000);
        let filled = |c: [i64; 3]| {
            c.iter().all(|&v| (0..n as i64).contains(&v))
                && solid[at(c[0] as usize, c[1] as usize, c[2] as usize)]
        };
        let mut boundary = 0;
        for z in 0..n as i64 {
            for y in 0..n as i64 {
                for x in 0..n as i64 {
                    if !filled([x, y, z]) {
                        continue;
                    }
                    for d in [
                        [1, 0, 0],
                        [-1, 0, 0],
                        [0, 1, 0],
                        [0, -1, 0],
                        [0, 0, 1],
                        [0, 0, -1],
                    ] {
                        if !filled([x + d[0], y + d[1], z + d[2]]) {
                            boundary += 1;
                        }
                    }
                }
            }
        }
        // Closed form: 2 * 20^n + 4 * 8^n unit faces.
        assert_eq!(
            boundary,
            2 * 20usize.pow(level as u32) + 4 * 8usize.pow(level as u32)
        );
        let volume = 8.0 * 8000.0 / (n * n * n) as f64;
        let p = check_closed_model("menger.obj", boundary, Some((volume, 1e-4)));
        assert!(p.faces.iter().all(|f| f.len() == 4));
        assert!(p.positions.iter().all(|q| q.iter().all(|c| c.abs() <= 1.0)));
        // Welded: every position lies on the 28^3 lattice.
        for q in &p.positions {
            for c in q {
                let g = (c + 1.0) * 13.5;
                assert!((g - g.round()).abs() < 1e-4);
            }
        }
    }

    fn shoelace(poly: &[[f64; 2]]) -> f64 {
        let mut a = 0.0;
        for k in 0..poly.len() {
            let p = poly[k];
            let q = poly[(k + 1) % poly.len()];
            a += p[0] * q[1] - q[0] * p[1];
        }
        a / 2.0
    }

    fn orient(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
        (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
    }

    /// Closed segments ab and cd share a point.
    fn segments_touch(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> bool {
        let on = |p: [f64; 2], q: [f64; 2], r: [f64; 2]| {
            r[0] >= p[0].min(q[0])
                && r[0] <= p[0].max(q[0])
                && r[1] >= p[1].min(q[1])
                && r[1] <= p[1].max(q[1])
        };
        let (d1, d2) = (orient(c, d, a), orient(c, d, b));
        let (d3, d4) = (orient(a, b, c), orient(a, b, d));
        if d1 * d2 < 0.0 && d3 * d4 < 0.0 {
            return true;
        }
        (d1 == 0.0 && on(c, d, a))
            || (d2 == 0.0 && on(c, d, b))
            || (d3 == 0.0 && on(a, b, c))
            || (d4 == 0.0 && on(a, b, d))
    }

    #[test]
    fn concave() {
        let (m, p) = get("concave.obj");
        check_basic(&m, &p);
        assert!(m.description.contains("OPEN"));
        assert_eq!(p.faces.len(), 4);
        let sizes: Vec<usize> = p.faces.iter().map(|f| f.len()).collect();
        assert_eq!(sizes, [6, 10, 12, 8]);
        let mut polys = Vec::new();
        for f in &p.faces {
            let pts = face_positions(&p, f);
            assert!(pts.iter().all(|q| q[2] == 0.0), "not in z = 0");
            let poly: Vec<[f64; 2]> = pts.iter().map(|q| [q[0], q[1]]).collect();
            let n = poly.len();
            // CCW seen from +Z.
            assert!(shoelace(&poly) > 0.0);
            // Simple: non-adjacent edges do not touch, adjacent ones only at their
            // shared vertex (no collinear fold-back).
            for i in 0..n {
                for j in i + 1..n {
                    let adjacent = j == i + 1 || (i == 0 && j == n - 1);
                    let (a, b) = (poly[i], poly[(i + 1) % n]);
                    let (c, d) = (poly[j], poly[(j + 1) % n]);
                    if adjacent {
                        assert_ne!(a, b);
                    } else {
                        assert!(!segments_touch(a, b, c, d), "edges {i} and {j} touch");
                    }
                }
                let (prev, cur, next) = (poly[(i + n - 1) % n], poly[i], poly[(i + 1) % n]);
                assert!(orient(prev, cur, next) != 0.0, "collinear vertex {i}");
            }
            // Concave: at least one reflex vertex (right turn on a CCW outline).
            let reflex = (0..n)
                .filter(|&i| orient(poly[(i + n - 1) % n], poly[i], poly[(i + 1) % n]) < 0.0)
                .count();
            assert!(reflex >= 1);
            // The naive fan from vertex 0 contains a clockwise triangle, so its triangles
            // cover more than the polygon, i.e. area outside it.
            let cw = (1..n - 1).any(|k| orient(poly[0], poly[k], poly[k + 1]) < 0.0);
            assert!(cw, "fan from vertex 0 would be a valid triangulation");
            polys.push(poly);
        }
        // Laid out side by side without overlapping.
        for w in polys.windows(2) {
            let max_left = w[0].iter().map(|q| q[0]).fold(f64::NEG_INFINITY, f64::max);
            let min_right = w[1].iter().map(|q| q[0]).fold(f64::INFINITY, f64::min);
            assert!(max_left < min_right);
        }
    }

    #[test]
    fn deterministic() {
        let a = all_models();
        let b = all_models();
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(&b) {
            assert_eq!(x.file_name, y.file_name);
            assert!(x.obj == y.obj, "{} differs between calls", x.file_name);
        }
    }

    /// OBJ text of an in-memory mesh: every `v` (f32 `Display`, which round-trips), then
    /// every `f`.
    fn obj_of(mesh: &crate::mesh::Mesh) -> String {
        let mut s = String::new();
        for p in &mesh.positions {
            s.push_str(&format!("v {} {} {}\n", p.x, p.y, p.z));
        }
        for poly in &mesh.polygons {
            s.push('f');
            for c in mesh.corners_of(poly) {
                s.push_str(&format!(" {}", c.position + 1));
            }
            s.push('\n');
        }
        s
    }

    #[test]
    fn uv_sphere_counts_are_exact() {
        for (slices, bands, want) in [
            (100, 51, 10_000),
            (250, 201, 100_000),
            (1000, 501, 1_000_000),
            (2500, 2001, 10_000_000),
        ] {
            assert_eq!(uv_sphere_triangles(slices, bands), want);
        }
        let m = Material::MODEL_DEFAULT;
        for (slices, bands) in [(3, 2), (4, 3), (7, 5), (100, 51)] {
            let mesh = uv_sphere_mesh(slices, bands, &m).unwrap();
            let tris = uv_sphere_triangles(slices, bands);
            assert_eq!(mesh.polygons.len() as u64, tris);
            assert_eq!(mesh.corners.len() as u64, 3 * tris);
            assert_eq!(
                mesh.positions.len() as u64,
                2 + u64::from(slices) * u64::from(bands - 1)
            );
            assert!(mesh.polygons.iter().all(|p| p.count == 3));
        }
        assert!(uv_sphere_mesh(2, 10, &m).is_none());
        assert!(uv_sphere_mesh(10, 1, &m).is_none());
        assert!(uv_sphere_mesh(u32::MAX, u32::MAX, &m).is_none());
    }

    #[test]
    fn uv_sphere_is_closed_outward_and_parses_back() {
        let m = Material::MODEL_DEFAULT;
        for (slices, bands) in [(3, 2), (5, 4), (100, 51)] {
            let mesh = uv_sphere_mesh(slices, bands, &m).unwrap();
            let name = format!("uv sphere {slices}x{bands}");
            let obj = obj_of(&mesh);
            // The same mesh as the crate's OBJ parser makes of that text, line numbers
            // included.
            let parsed =
                crate::mesh::Mesh::parse(&obj, &mesh.path, &m, &mut |_| Err("no MTL".to_string()))
                    .unwrap();
            assert_eq!(parsed, mesh, "{name}");
            // Closed, oriented, manifold; no degenerate or repeated-vertex faces.
            let p = parse(&obj);
            check_closed_oriented(&name, &p);
            for f in &p.faces {
                let q = face_positions(&p, f);
                assert_eq!(
                    f.iter().map(|c| c.0).collect::<HashSet<_>>().len(),
                    3,
                    "{name}"
                );
                // Outward: the face normal points away from the centre.
                let n = cross(sub(q[1], q[0]), sub(q[2], q[0]));
                assert!(dot(n, add(add(q[0], q[1]), q[2])) > 0.0, "{name}");
            }
            // Euler characteristic of a sphere, every vertex on the unit sphere.
            let v = p.positions.len() as i64;
            let f = p.faces.len() as i64;
            assert_eq!(v - 3 * f / 2 + f, 2, "{name}");
            for q in &p.positions {
                assert!((dot(*q, *q).sqrt() - 1.0).abs() < 1e-6, "{name}");
            }
            // The crate's own cull fact agrees, and every face is drawn.
            let world =
                crate::prepare::prepare(&crate::scene::ModelSpec::new("s.obj"), &mesh, true);
            assert!(world.closed_outward, "{name}");
            assert_eq!(world.triangles.len(), mesh.polygons.len(), "{name}");
        }
    }

    #[test]
    fn negative_zero_is_normalised() {
        assert_eq!(fmt_coord(-0.0), "0.000000");
        assert_eq!(fmt_coord(-1e-9), "0.000000");
        assert_eq!(fmt_coord(-0.5), "-0.500000");
    }

    #[test]
    fn write_all_writes_every_model() {
        let dir = std::env::temp_dir().join(format!("scanline-gen-test-{}", std::process::id()));
        let paths = write_all(&dir.join("models")).unwrap();
        assert_eq!(paths.len(), all_models().len());
        for (path, m) in paths.iter().zip(all_models()) {
            assert_eq!(std::fs::read_to_string(path).unwrap(), m.obj);
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
