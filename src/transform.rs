//! Stage 3, transforms: `world_from_model = T * R * S * F`, the normal
//! matrix, `view_from_world` (look-at) and `clip_from_view` (perspective),
//! and NDC to pixels (SCENE.md "Placement" and "Camera and pixels").
//!
//! Every convention is written out here rather than taken from glam's camera
//! helpers, whose names and handedness moved between versions. Matrices are
//! f64 and named destination-from-source, so products read right to left.

use glam::{DMat3, DMat4, DVec3, DVec4, Vec3};

use crate::mesh::Mesh;
use crate::scene::{Camera, ModelSpec};

/// `F`: moves the centre of the bounding box of all of `mesh`'s vertices to
/// the origin and scales uniformly so that its largest extent is 2. A mesh
/// of zero extent (one point) is only moved.
pub fn fit_from_model(mesh: &Mesh) -> DMat4 {
    let (lo, hi) = mesh.bounds();
    let (lo, hi) = (lo.as_dvec3(), hi.as_dvec3());
    let centre = (lo + hi) * 0.5;
    let extent = (hi - lo).max_element();
    let scale = if extent > 0.0 && extent.is_finite() {
        2.0 / extent
    } else {
        1.0
    };
    DMat4::from_scale(DVec3::splat(scale)) * DMat4::from_translation(-centre)
}

/// `R = Rz(z) * Ry(y) * Rx(x)` for `rotate_deg = [x, y, z]`.
pub fn rotation(rotate_deg: Vec3) -> DMat4 {
    let r = rotate_deg.as_dvec3() * (std::f64::consts::PI / 180.0);
    DMat4::from_rotation_z(r.z) * DMat4::from_rotation_y(r.y) * DMat4::from_rotation_x(r.x)
}

/// `world_from_model = T * R * S * F` (F only when `fit`).
pub fn world_from_model(spec: &ModelSpec, mesh: &Mesh) -> DMat4 {
    let t = DMat4::from_translation(spec.translate.as_dvec3());
    let s = DMat4::from_scale(spec.scale.as_dvec3());
    let f = if spec.fit {
        fit_from_model(mesh)
    } else {
        DMat4::IDENTITY
    };
    t * rotation(spec.rotate_deg) * s * f
}

/// The matrix that carries file normals to world space: the inverse
/// transpose of the upper 3x3 of `world_from_model`.
pub fn normal_from_model(world_from_model: &DMat4) -> DMat3 {
    DMat3::from_mat4(*world_from_model).inverse().transpose()
}

/// The camera's unit axes in world space, as the look-at builds them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraBasis {
    /// `normalize(target - eye)`: the view direction (the camera's -Z).
    pub forward: DVec3,
    /// `normalize(forward x up)`: the camera's +X.
    pub right: DVec3,
    /// `right x forward`: the camera's +Y, the scene's `up` made orthogonal.
    pub up: DVec3,
}

/// The basis of [`view_from_world`], in f64 from the camera's f32 values
/// (the reference renderer writes the same formula out on its own). The
/// scene's camera check calls this very function and refuses `up` parallel
/// to the view direction exactly when [`CameraBasis::is_finite`] fails, so
/// no tolerance of its own can disagree with what is built here.
pub fn camera_basis(camera: &Camera) -> CameraBasis {
    let forward = (camera.target.as_dvec3() - camera.eye.as_dvec3()).normalize();
    let right = forward.cross(camera.up.as_dvec3()).normalize();
    let up = right.cross(forward);
    CameraBasis { forward, right, up }
}

impl CameraBasis {
    /// Whether every axis is finite and none is zero: `normalize` of a zero
    /// (or too short) vector gives NaN or infinity, never a quiet zero, but
    /// both are ruled out.
    pub fn is_finite(&self) -> bool {
        [self.forward, self.right, self.up]
            .iter()
            .all(|v| v.is_finite() && *v != DVec3::ZERO)
    }
}

/// Right-handed look-at: the camera sits at `eye` and looks down its -Z
/// towards `target`, with +Y as close to `up` as possible.
pub fn view_from_world(camera: &Camera) -> DMat4 {
    let eye = camera.eye.as_dvec3();
    let CameraBasis { forward, right, up } = camera_basis(camera);
    // Rows: right, up, -forward; the translation moves the eye to the origin.
    DMat4::from_cols(
        DVec4::new(right.x, up.x, -forward.x, 0.0),
        DVec4::new(right.y, up.y, -forward.y, 0.0),
        DVec4::new(right.z, up.z, -forward.z, 0.0),
        DVec4::new(-right.dot(eye), -up.dot(eye), forward.dot(eye), 1.0),
    )
}

/// OpenGL-style perspective: `w_clip = -z_view` (the distance in front of
/// the eye), `-w <= z_clip <= w` between `near` and `far`, and x, y in
/// [-w, w] inside the vertical field of view at aspect `width / height`.
pub fn clip_from_view(camera: &Camera, aspect: f64) -> DMat4 {
    let f = 1.0 / (f64::from(camera.fov_y_deg).to_radians() * 0.5).tan();
    let (n, fa) = (f64::from(camera.near), f64::from(camera.far));
    DMat4::from_cols(
        DVec4::new(f / aspect, 0.0, 0.0, 0.0),
        DVec4::new(0.0, f, 0.0, 0.0),
        DVec4::new(0.0, 0.0, (fa + n) / (n - fa), -1.0),
        DVec4::new(0.0, 0.0, 2.0 * fa * n / (n - fa), 0.0),
    )
}

/// `clip_from_world` for a `width x height` image.
pub fn clip_from_world(camera: &Camera, width: u32, height: u32) -> DMat4 {
    clip_from_view(camera, f64::from(width) / f64::from(height)) * view_from_world(camera)
}

/// NDC to pixel coordinates: `px = (x + 1) / 2 * width`,
/// `py = (1 - y) / 2 * height` (row 0 on top).
pub fn pixel_from_ndc(ndc_x: f64, ndc_y: f64, width: u32, height: u32) -> (f64, f64) {
    (
        (ndc_x + 1.0) * 0.5 * f64::from(width),
        (1.0 - ndc_y) * 0.5 * f64::from(height),
    )
}

/// Where a world point lands in pixels, or `None` behind the eye.
pub fn pixel_from_world(
    clip_from_world: &DMat4,
    p_world: DVec3,
    width: u32,
    height: u32,
) -> Option<(f64, f64)> {
    let c = *clip_from_world * p_world.extend(1.0);
    (c.w > 0.0).then(|| pixel_from_ndc(c.x / c.w, c.y / c.w, width, height))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Camera;

    fn camera_at_origin_looking_down_minus_z() -> Camera {
        Camera {
            eye: Vec3::ZERO,
            target: Vec3::new(0.0, 0.0, -1.0),
            up: Vec3::Y,
            fov_y_deg: 90.0,
            near: 0.5,
            far: 10.0,
        }
    }

    #[test]
    fn convention_table_camera_and_viewport() {
        // fov 90 degrees: at distance 2 the view spans y in [-2, 2]; width 200,
        // height 100 (aspect 2) so x spans [-4, 4].
        let cam = camera_at_origin_looking_down_minus_z();
        let m = clip_from_world(&cam, 200, 100);
        let table: [(&str, DVec3, (f64, f64)); 6] = [
            (
                "straight ahead -> centre",
                DVec3::new(0.0, 0.0, -2.0),
                (100.0, 50.0),
            ),
            ("left -> small px", DVec3::new(-4.0, 0.0, -2.0), (0.0, 50.0)),
            (
                "right -> large px",
                DVec3::new(4.0, 0.0, -2.0),
                (200.0, 50.0),
            ),
            (
                "above -> row 0 (top)",
                DVec3::new(0.0, 2.0, -2.0),
                (100.0, 0.0),
            ),
            (
                "below -> last row",
                DVec3::new(0.0, -2.0, -2.0),
                (100.0, 100.0),
            ),
            ("up-left quarter", DVec3::new(-2.0, 1.0, -2.0), (50.0, 25.0)),
        ];
        for (what, p, want) in table {
            let got = pixel_from_world(&m, p, 200, 100).unwrap();
            assert!(
                (got.0 - want.0).abs() < 1e-9 && (got.1 - want.1).abs() < 1e-9,
                "{what}: {got:?} != {want:?}"
            );
        }
        assert!(
            pixel_from_world(&m, DVec3::new(0.0, 0.0, 2.0), 200, 100).is_none(),
            "behind the eye"
        );
    }

    #[test]
    fn depth_convention_w_is_distance_and_z_spans_near_far() {
        let cam = camera_at_origin_looking_down_minus_z();
        let m = clip_from_world(&cam, 100, 100);
        let near = m * DVec4::new(0.0, 0.0, -0.5, 1.0);
        let far = m * DVec4::new(0.0, 0.0, -10.0, 1.0);
        assert!((near.w - 0.5).abs() < 1e-12 && (near.z / near.w + 1.0).abs() < 1e-12);
        assert!((far.w - 10.0).abs() < 1e-12 && (far.z / far.w - 1.0).abs() < 1e-12);
    }

    #[test]
    fn look_at_is_right_handed() {
        let cam = Camera {
            eye: Vec3::new(0.0, 0.0, 5.0),
            target: Vec3::ZERO,
            ..Camera::default()
        };
        let v = view_from_world(&cam);
        let p = |x: f64, y: f64, z: f64| v.transform_point3(DVec3::new(x, y, z));
        assert!(
            (p(0.0, 0.0, 0.0) - DVec3::new(0.0, 0.0, -5.0)).length() < 1e-12,
            "target is at -Z"
        );
        assert!(
            (p(1.0, 0.0, 0.0) - DVec3::new(1.0, 0.0, -5.0)).length() < 1e-12,
            "+X world is camera right"
        );
        assert!(
            (p(0.0, 1.0, 0.0) - DVec3::new(0.0, 1.0, -5.0)).length() < 1e-12,
            "+Y world is camera up"
        );
        // Looking from +X towards the origin, world -Z is on the right.
        let side = view_from_world(&Camera {
            eye: Vec3::new(5.0, 0.0, 0.0),
            ..cam
        });
        assert!(side.transform_point3(DVec3::new(0.0, 0.0, -1.0)).x > 0.0);
    }

    #[test]
    fn placement_table_t_r_s_f() {
        let mesh = Mesh {
            path: "m.obj".into(),
            positions: vec![Vec3::new(10.0, 20.0, 30.0), Vec3::new(14.0, 21.0, 31.0)],
            normals: vec![],
            corners: vec![],
            polygons: vec![],
            materials: vec![],
            warnings: vec![],
        };
        // F: centre (12, 20.5, 30.5) -> origin, extent 4 -> 2.
        let f = fit_from_model(&mesh);
        assert!(
            (f.transform_point3(DVec3::new(14.0, 21.0, 31.0)) - DVec3::new(1.0, 0.25, 0.25))
                .length()
                < 1e-12
        );
        let mut spec = ModelSpec::new("m.obj");
        spec.scale = Vec3::new(2.0, 1.0, 1.0);
        spec.rotate_deg = Vec3::new(0.0, 0.0, 90.0);
        spec.translate = Vec3::new(0.0, 0.0, 5.0);
        // (1, .25, .25) -F-> S: (2, .25, .25) -R z 90: (-.25, 2, .25) -T: (-.25, 2, 5.25)
        let m = world_from_model(&spec, &mesh);
        let got = m.transform_point3(DVec3::new(14.0, 21.0, 31.0));
        assert!(
            (got - DVec3::new(-0.25, 2.0, 5.25)).length() < 1e-12,
            "{got}"
        );
        // R = Rz * Ry * Rx: x first. Rx 90 takes +Y to +Z, then Ry 90 takes +Z to +X.
        let r = rotation(Vec3::new(90.0, 90.0, 0.0));
        assert!((r.transform_vector3(DVec3::Y) - DVec3::X).length() < 1e-12);
        spec.fit = false;
        let m = world_from_model(&spec, &mesh);
        assert!((m.transform_point3(DVec3::ZERO) - DVec3::new(0.0, 0.0, 5.0)).length() < 1e-12);
    }

    #[test]
    fn normals_use_the_inverse_transpose() {
        let mut spec = ModelSpec::new("m.obj");
        spec.fit = false;
        spec.scale = Vec3::new(2.0, 1.0, 1.0);
        let mesh = Mesh {
            path: "m.obj".into(),
            positions: vec![Vec3::ZERO],
            normals: vec![],
            corners: vec![],
            polygons: vec![],
            materials: vec![],
            warnings: vec![],
        };
        let n = normal_from_model(&world_from_model(&spec, &mesh));
        // The plane x + y = 0 has normal (1, 1, 0); stretched by 2 in x it
        // becomes x/2 + y = 0, normal (0.5, 1, 0).
        let got = (n * DVec3::new(1.0, 1.0, 0.0)).normalize();
        assert!((got - DVec3::new(0.5, 1.0, 0.0).normalize()).length() < 1e-12);
    }
}
