//! Reference lighting and spheres, from SCENE.md "Lighting" and "Normals"
//! alone, in f64:
//!
//! ```text
//! I = Ia*Ka + sum over lights of f_att(d) * Is * (Kd * max(0, N.L) + Ks * max(0, R.V)^n)
//! ```
//!
//! with `L = normalize(light - P)`, `V = normalize(eye - P)`,
//! `R = 2 (N.L) N - L`, no specular where `N.L <= 0`,
//! `f_att = min(1, 1 / (c0 + c1 d + c2 d^2))` (1 where that denominator is 0;
//! 1 for a directional light, whose `L = -normalize(direction)`), no diffuse
//! or specular from a light exactly at P, and `0^0 = 1`.

use glam::DVec3;

use super::faces::unit_or_zero;
use super::geometry::View;
use crate::scene::{Light, LightKind, Material, Scene, Sphere};

/// What the Phong model needs of the scene, in f64.
#[derive(Debug, Clone, PartialEq)]
pub struct Lighting {
    /// Eye, world space.
    pub eye: DVec3,
    /// `Ia`.
    pub ambient: DVec3,
    /// The lights.
    pub lights: Vec<Light>,
}

/// A material in f64.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coefficients {
    /// `Ka`.
    pub ka: DVec3,
    /// `Kd`.
    pub kd: DVec3,
    /// `Ks`.
    pub ks: DVec3,
    /// `n`.
    pub shininess: f64,
}

impl From<&Material> for Coefficients {
    fn from(m: &Material) -> Self {
        Coefficients {
            ka: m.ka.as_dvec3(),
            kd: m.kd.as_dvec3(),
            ks: m.ks.as_dvec3(),
            shininess: f64::from(m.shininess),
        }
    }
}

impl Lighting {
    /// The lighting of `scene`.
    pub fn new(scene: &Scene) -> Lighting {
        Lighting {
            eye: scene.camera.eye.as_dvec3(),
            ambient: scene.ambient.as_dvec3(),
            lights: scene.lights.clone(),
        }
    }

    /// `I` before clamping at point `p` with unit normal `n`.
    pub fn phong(&self, p: DVec3, n: DVec3, m: &Coefficients) -> DVec3 {
        let v = unit_or_zero(self.eye - p);
        let mut i = self.ambient * m.ka;
        for light in &self.lights {
            let (l, f_att) = match light.kind {
                LightKind::Point(pos) => {
                    let to_light = pos.as_dvec3() - p;
                    let d = to_light.length();
                    let [c0, c1, c2] = light.attenuation.map(f64::from);
                    let denom = c0 + c1 * d + c2 * d * d;
                    let f_att = if denom == 0.0 {
                        1.0
                    } else {
                        (1.0 / denom).min(1.0)
                    };
                    (unit_or_zero(to_light), f_att)
                }
                LightKind::Directional(dir) => (unit_or_zero(-dir.as_dvec3()), 1.0),
            };
            if l == DVec3::ZERO {
                // The light is exactly at P: no diffuse, no specular.
                continue;
            }
            let n_dot_l = n.dot(l);
            let is = light.intensity.as_dvec3();
            let diffuse = m.kd * n_dot_l.max(0.0);
            let specular = if n_dot_l > 0.0 {
                let r = 2.0 * n_dot_l * n - l;
                // powf(0, 0) = 1, as the contract says.
                m.ks * r.dot(v).max(0.0).powf(m.shininess)
            } else {
                DVec3::ZERO
            };
            i += f_att * is * (diffuse + specular);
        }
        i
    }
}

/// `I` clamped to [0, 1] per channel.
pub fn clamp01(i: DVec3) -> DVec3 {
    let c = |x: f64| if x > 0.0 { x.min(1.0) } else { 0.0 };
    DVec3::new(c(i.x), c(i.y), c(i.z))
}

/// The 8-bit value `floor(255 * I + 0.5)` of a clamped intensity.
pub fn to_byte(i: f64) -> u8 {
    // Within [0, 255] for I in [0, 1]: the cast is exact.
    (255.0 * i + 0.5).floor().clamp(0.0, 255.0) as u8
}

/// Where an eye ray meets a sphere.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SphereHit {
    /// View depth of the hit.
    pub t: f64,
    /// The far root: the inside shows (lit with `N` negated).
    pub inside: bool,
}

/// The hit of the ray `eye + t * dir` with `sphere`: the nearer root when
/// it lies within `[near, far]`, else the farther one when it does (the
/// inside, where the near plane cuts the sphere or the eye is in it).
pub fn sphere_hit(view: &View, sphere: &Sphere, dir: DVec3) -> Option<SphereHit> {
    let oc = view.eye - sphere.center.as_dvec3();
    let r = f64::from(sphere.radius);
    // |oc + t dir|^2 = r^2: a t^2 + 2 b t + c = 0.
    let a = dir.dot(dir);
    let b = dir.dot(oc);
    let c = oc.dot(oc) - r * r;
    let disc = b * b - a * c;
    if disc < 0.0 {
        return None;
    }
    let root = disc.sqrt();
    // The stable pair: q = -(b + sign(b) sqrt(disc)), roots q / a and c / q.
    let q = -(b + if b < 0.0 { -root } else { root });
    let (t1, t2) = if q == 0.0 {
        (0.0, 0.0)
    } else {
        let (x, y) = (q / a, c / q);
        (x.min(y), x.max(y))
    };
    let visible = |t: f64| t >= view.near && t <= view.far;
    if visible(t1) {
        Some(SphereHit {
            t: t1,
            inside: false,
        })
    } else if visible(t2) {
        Some(SphereHit {
            t: t2,
            inside: true,
        })
    } else {
        None
    }
}

/// Distance in pixels from pixel point `(px, py)` to the outline of
/// `sphere` on screen (where the ray grazes it), to first order: the
/// squared miss distance `h = |oc|^2 - (dir.oc)^2 / |dir|^2 - r^2` over its
/// gradient.
pub fn sphere_outline_margin(view: &View, sphere: &Sphere, px: f64, py: f64) -> f64 {
    let oc = view.eye - sphere.center.as_dvec3();
    let r = f64::from(sphere.radius);
    let h = |x: f64, y: f64| {
        let d = view.ray_dir(x, y);
        let b = d.dot(oc);
        oc.dot(oc) - b * b / d.dot(d) - r * r
    };
    let step = 1e-3;
    let gx = (h(px + step, py) - h(px - step, py)) / (2.0 * step);
    let gy = (h(px, py + step) - h(px, py - step)) / (2.0 * step);
    let grad = gx.hypot(gy);
    if grad > 0.0 {
        h(px, py).abs() / grad
    } else {
        f64::INFINITY
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn coefficients(ka: f64, kd: f64, ks: f64, n: f64) -> Coefficients {
        Coefficients {
            ka: DVec3::splat(ka),
            kd: DVec3::splat(kd),
            ks: DVec3::splat(ks),
            shininess: n,
        }
    }

    fn point_light(p: DVec3, att: [f32; 3]) -> Light {
        Light {
            kind: LightKind::Point(p.as_vec3()),
            intensity: glam::Vec3::ONE,
            attenuation: att,
        }
    }

    #[test]
    fn every_edge_case_of_the_model() {
        let lit = |eye: DVec3, lights: Vec<Light>, m: Coefficients| {
            Lighting {
                eye,
                ambient: DVec3::splat(0.2),
                lights,
            }
            .phong(DVec3::ZERO, DVec3::Y, &m)
            .x
        };
        let m = coefficients(0.5, 0.8, 0.4, 2.0);
        // Overhead light at d = 2, inverse square: f_att = 1/4, N.L = R.V = 1.
        let got = lit(
            DVec3::Y * 3.0,
            vec![point_light(DVec3::Y * 2.0, [0.0, 0.0, 1.0])],
            m,
        );
        assert!((got - (0.1 + 0.25 * (0.8 + 0.4))).abs() < 1e-12);
        // Light on the surface with c0 = 0: no diffuse, no specular.
        let got = lit(DVec3::Y, vec![point_light(DVec3::ZERO, [0.0, 1.0, 0.0])], m);
        assert!((got - 0.1).abs() < 1e-12);
        // Below the surface: only ambient, even though R.V > 0.
        let got = lit(
            DVec3::NEG_Y,
            vec![point_light(DVec3::NEG_Y, [1.0, 0.0, 0.0])],
            m,
        );
        assert!((got - 0.1).abs() < 1e-12);
        // 0^0 = 1: shininess 0 gives Ks wherever N.L > 0, even with R.V < 0.
        let m0 = coefficients(0.0, 0.0, 0.6, 0.0);
        let light = point_light(DVec3::new(-1.0, 1.0, 0.0), [1.0, 0.0, 0.0]);
        let got = lit(DVec3::new(-1.0, 0.01, 0.0), vec![light], m0);
        assert!((got - 0.6).abs() < 1e-12);
        // A directional light along -Y: N.L = 1, f_att = 1.
        let sun = Light {
            kind: LightKind::Directional(glam::Vec3::new(0.0, -2.0, 0.0)),
            intensity: glam::Vec3::ONE,
            attenuation: [0.0, 0.0, 1.0],
        };
        let got = lit(DVec3::Y, vec![sun], coefficients(0.0, 0.5, 0.0, 1.0));
        assert!((got - 0.5).abs() < 1e-12);
    }

    #[test]
    fn bytes_round_half_up() {
        assert_eq!(to_byte(0.0), 0);
        assert_eq!(to_byte(0.5), 128);
        assert_eq!(to_byte(1.0), 255);
        assert_eq!(
            clamp01(DVec3::new(-1.0, 2.0, 0.5)),
            DVec3::new(0.0, 1.0, 0.5)
        );
    }
}
