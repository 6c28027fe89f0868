//! Lighting: the Phong model of SCENE.md "Lighting", per RGB channel,
//!
//! ```text
//! I = Ia*Ka + sum over lights of f_att(d) * Is * (Kd * max(0, N.L) + Ks * max(0, R.V)^n)
//! ```
//!
//! with `R = 2 (N.L) N - L` written out (glam's `reflect` reflects an
//! incident vector, which is `-R` here), `f_att = min(1, 1 / (c0 + c1 d + c2
//! d^2))`, and the contract's edge cases: `f_att = 1` where the denominator is
//! 0, no diffuse or specular from a light exactly at P, `0^0 = 1`.
//!
//! The shaders evaluate it relative to the eye: P arrives as `P - eye`
//! (formed in f64 from the f64 world positions, interpolated in f32, small
//! wherever the surface is near the eye), point lights are precomputed once
//! a frame as `light - eye` in f64 ([`EyeLight`]), and `V = -(P - eye)`,
//! `light - P = (light - eye) - (P - eye)`. Mathematically the same vectors;
//! numerically a scene translated far from the origin (eye, lights and
//! models together) lights as it does at the origin, where a world-space
//! f32 P is only as fine as the f32 step at its distance from the origin
//! (1 unit at 1e7). The rounding of P now scales with its distance from the
//! eye instead.

use glam::{DVec3, Vec3};
use wide::{f32x4, f64x4};

use crate::scene::{Light, LightKind, Material};

/// The lecture's cross product, written out:
/// `(a x b) = (a.y b.z - a.z b.y, a.z b.x - a.x b.z, a.x b.y - a.y b.x)`.
/// (The lecture's j component has a sign slip; this is the correct one.)
pub fn cross(a: Vec3, b: Vec3) -> Vec3 {
    Vec3::new(
        a.y * b.z - a.z * b.y,
        a.z * b.x - a.x * b.z,
        a.x * b.y - a.y * b.x,
    )
}

/// Phong's mirror direction `R = 2 (N.L) N - L` of unit `l` about unit `n`.
pub fn reflect(l: Vec3, n: Vec3) -> Vec3 {
    2.0 * n.dot(l) * n - l
}

/// `f_att = min(1, 1 / (c0 + c1 d + c2 d^2))`, and 1 where the denominator
/// is 0. In f64, where `d^2` cannot overflow, and a zero coefficient's term
/// is 0 even for an infinite `d`.
pub fn attenuation(c: [f32; 3], d: f32) -> f32 {
    let d = f64::from(d);
    let term = |c: f32, x: f64| if c == 0.0 { 0.0 } else { f64::from(c) * x };
    let denom = term(c[0], 1.0) + term(c[1], d) + term(c[2], d * d);
    if denom > 0.0 {
        #[allow(clippy::cast_possible_truncation)]
        let f = (1.0 / denom).min(1.0) as f32;
        f
    } else {
        1.0
    }
}

/// `normalize(v)` in f64: a vector of any finite length (1e-30 or 1e30,
/// whose squared length f32 cannot hold) gets its direction; zero stays
/// zero. Returns the unit vector and the length.
pub fn unit_and_length(v: DVec3) -> (Vec3, f64) {
    let d = v.length();
    if d > 0.0 && d.is_finite() {
        #[allow(clippy::cast_possible_truncation)]
        let u = (v / d).as_vec3();
        (u, d)
    } else {
        (Vec3::ZERO, d)
    }
}

/// Which terms a scene needs: each `false` is a term that is exactly zero
/// or exactly one for every pixel, so skipping it cannot change a byte.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Terms {
    /// Whether the specular term can be non-zero (some `Ks` > 0).
    pub specular: bool,
}

impl Terms {
    /// Every term evaluated (the reference setting for exactness tests).
    pub const ALL: Terms = Terms { specular: true };
}

/// One light's contribution broken into the contract's quantities.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LightTerms {
    /// Unit vector to the light (zero where the light is exactly at P).
    pub l: Vec3,
    /// `R = 2 (N.L) N - L`.
    pub r: Vec3,
    /// Distance to the light (infinite for a directional one).
    pub d: f32,
    /// The attenuation factor.
    pub f_att: f32,
    /// `N.L`.
    pub n_dot_l: f32,
    /// `R.V`.
    pub r_dot_v: f32,
    /// `f_att * Is * Kd * max(0, N.L)`.
    pub diffuse: Vec3,
    /// `f_att * Is * Ks * max(0, R.V)^n` (0 where `N.L <= 0`).
    pub specular: Vec3,
}

/// A light as the shaders use it, relative to the eye (once a frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EyeLight {
    /// Where the light comes from.
    pub to: ToLight,
    /// `Is`.
    pub intensity: Vec3,
    /// `c0, c1, c2`.
    pub attenuation: [f32; 3],
    /// `f_att` when it does not depend on the distance (`c1 = c2 = 0`):
    /// the same value [`attenuation`] gives at any distance, made once.
    pub constant_attenuation: Option<f32>,
}

/// An [`EyeLight`]'s position or direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ToLight {
    /// A point light at `light - eye` (in f64, from the f32 scene values:
    /// exact for any eye and light of ordinary magnitudes).
    Point(DVec3),
    /// A directional light's `L = -normalize(direction)`.
    Directional(Vec3),
}

impl EyeLight {
    /// `light` seen from `eye`.
    pub fn new(light: &Light, eye: DVec3) -> EyeLight {
        EyeLight {
            to: match light.kind {
                LightKind::Point(pos) => ToLight::Point(pos.as_dvec3() - eye),
                LightKind::Directional(dir) => {
                    ToLight::Directional(-unit_and_length(dir.as_dvec3()).0)
                }
            },
            intensity: light.intensity,
            attenuation: light.attenuation,
            constant_attenuation: (light.attenuation[1] == 0.0 && light.attenuation[2] == 0.0)
                .then(|| attenuation(light.attenuation, 0.0)),
        }
    }
}

/// Every light of a scene seen from `eye`, in scene order.
pub fn eye_lights(lights: &[Light], eye: DVec3) -> Vec<EyeLight> {
    lights.iter().map(|l| EyeLight::new(l, eye)).collect()
}

/// `V = normalize(eye - P)` from `p = P - eye`: `normalize(-p)`, in f64.
#[inline]
pub fn view_vector(p: DVec3) -> Vec3 {
    unit_and_length(-p).0
}

/// `(L, d, f_att)` of one light at the point `p = P - eye`: the unit
/// vector to the light, its distance (infinite for a directional light)
/// and the attenuation. What [`light_terms`] and [`phong_from_eye`] share.
#[inline(always)]
fn to_light(light: &EyeLight, p: DVec3) -> (Vec3, f32, f32) {
    match light.to {
        ToLight::Point(pos) => {
            // light - P = (light - eye) - (P - eye).
            let (l, d) = unit_and_length(pos - p);
            #[allow(clippy::cast_possible_truncation)]
            let d = d as f32;
            let f_att = match light.constant_attenuation {
                Some(f) => f,
                None => attenuation(light.attenuation, d),
            };
            (l, d, f_att)
        }
        ToLight::Directional(l) => (l, f32::INFINITY, 1.0),
    }
}

/// The contribution of one light at the point `p = P - eye` with unit
/// normal `n`, unit view vector `v` (from [`view_vector`]).
pub fn light_terms(
    light: &EyeLight,
    p: DVec3,
    n: Vec3,
    v: Vec3,
    m: &Material,
    terms: Terms,
) -> LightTerms {
    let (l, d, f_att) = to_light(light, p);
    let n_dot_l = n.dot(l);
    let r = reflect(l, n);
    let r_dot_v = r.dot(v);
    let scale = f_att * light.intensity;
    let diffuse = scale * m.kd * n_dot_l.max(0.0);
    let specular = if terms.specular && n_dot_l > 0.0 {
        // R.V <= 1 for unit vectors; rounding can land it a hair above,
        // and (1 + 1e-7)^n is infinite for a large n (Ks = 0 then gave NaN).
        scale * m.ks * r_dot_v.clamp(0.0, 1.0).powf(m.shininess)
    } else {
        Vec3::ZERO
    };
    LightTerms {
        l,
        r,
        d,
        f_att,
        n_dot_l,
        r_dot_v,
        diffuse,
        specular,
    }
}

/// `diffuse + specular` of [`light_terms`] (the same operations in the same
/// order, so the same bits), without the quantities only [`LightTerms`]
/// reports: `R` and `R.V` are made only where the specular term is, and `v`
/// is read only then.
#[inline(always)]
fn contribution(light: &EyeLight, p: DVec3, n: Vec3, v: Vec3, m: &Material, terms: Terms) -> Vec3 {
    let (l, _, f_att) = to_light(light, p);
    side_contribution(light, l, f_att, n, v, m, terms)
}

/// [`contribution`] past [`to_light`] (whose `L` and `f_att` do not depend
/// on the normal, so that both sides of a point can share them).
#[inline(always)]
fn side_contribution(
    light: &EyeLight,
    l: Vec3,
    f_att: f32,
    n: Vec3,
    v: Vec3,
    m: &Material,
    terms: Terms,
) -> Vec3 {
    let n_dot_l = n.dot(l);
    let scale = f_att * light.intensity;
    let diffuse = scale * m.kd * n_dot_l.max(0.0);
    let specular = if terms.specular && n_dot_l > 0.0 {
        let r_dot_v = reflect(l, n).dot(v);
        scale * m.ks * r_dot_v.clamp(0.0, 1.0).powf(m.shininess)
    } else {
        Vec3::ZERO
    };
    diffuse + specular
}

/// `I` before clamping at the point `p = P - eye` with unit normal `n`,
/// lit by `lights` (from [`eye_lights`] with the same eye): what every
/// shader computes. The sum of [`light_terms`]' `diffuse + specular` over
/// the lights (bit for bit; `V` is made only if the specular term is).
#[inline]
pub fn phong_from_eye(
    p: DVec3,
    n: Vec3,
    m: &Material,
    ambient: Vec3,
    lights: &[EyeLight],
    terms: Terms,
) -> Vec3 {
    let v = view_if_needed(p, terms);
    let mut i = ambient * m.ka;
    for light in lights {
        i += contribution(light, p, n, v, m, terms);
    }
    i
}

/// The unit view vector at `p = P - eye` where the specular term is lit
/// (else zero, never read).
#[inline(always)]
fn view_if_needed(p: DVec3, terms: Terms) -> Vec3 {
    if terms.specular {
        view_vector(p)
    } else {
        Vec3::ZERO
    }
}

/// [`phong_from_eye`] with the normal `n` and with `-n` (front and back),
/// the same bits as two calls: the view vector and each light's `L`,
/// distance and attenuation (which do not depend on the normal) are made
/// once for both.
pub fn phong_from_eye_two_sided(
    p: DVec3,
    n: Vec3,
    m: &Material,
    ambient: Vec3,
    lights: &[EyeLight],
    terms: Terms,
) -> (Vec3, Vec3) {
    let v = view_if_needed(p, terms);
    let (mut front, mut back) = (ambient * m.ka, ambient * m.ka);
    let nb = -n;
    for light in lights {
        let (l, _, f_att) = to_light(light, p);
        front += side_contribution(light, l, f_att, n, v, m, terms);
        back += side_contribution(light, l, f_att, nb, v, m, terms);
    }
    (front, back)
}

/// `(u, d)` of [`unit_and_length`] in each of four lanes (`x`, `y`, `z`
/// the vectors' components): the same operations lane by lane.
#[inline(always)]
fn unit_and_length_x4(x: f64x4, y: f64x4, z: f64x4) -> ([f32x4; 3], f64x4) {
    let d = (x * x + y * y + z * z).sqrt();
    // `d > 0 && d.is_finite()`: past `d > 0` (which NaN fails), finite
    // is below infinity.
    let ok = d.simd_gt(f64x4::ZERO) & d.simd_lt(f64x4::splat(f64::INFINITY));
    let unit = |c: f64x4| {
        #[allow(clippy::cast_possible_truncation)]
        let a = ok.select(c / d, f64x4::ZERO).to_array().map(|v| v as f32);
        f32x4::new(a)
    };
    ([unit(x), unit(y), unit(z)], d)
}

/// Up to four points to light together, by component and lane: `P - eye`
/// (as interpolated in f32 per pixel, or a face's centroid in f64), the unit
/// normal (after the two-sided negation) and the material.
#[derive(Clone, Copy)]
pub struct Points4<'a> {
    /// `p[axis][lane]`.
    pub p: [[f64; 4]; 3],
    /// `n[axis][lane]`.
    pub n: [[f32; 4]; 3],
    /// The materials.
    pub m: [&'a Material; 4],
}

impl<'a> Points4<'a> {
    /// Four lanes of zeros with the model's default material, to be
    /// filled by [`Points4::set`].
    pub fn empty() -> Points4<'static> {
        const NOTHING: Material = Material::MODEL_DEFAULT;
        Points4 {
            p: [[0.0; 4]; 3],
            n: [[0.0; 4]; 3],
            m: [&NOTHING; 4],
        }
    }

    /// Copies lane 0 into lanes `live..4`, as [`phong_from_eye_x4`] wants
    /// of the lanes it does not light.
    #[inline(always)]
    pub fn repeat_first_past(&mut self, live: usize) {
        for k in live..4 {
            for a in 0..3 {
                self.p[a][k] = self.p[a][0];
                self.n[a][k] = self.n[a][0];
            }
            self.m[k] = self.m[0];
        }
    }

    /// Puts `P - eye`, the unit normal and the material in lane `k`.
    #[inline(always)]
    pub fn set(&mut self, k: usize, p: DVec3, n: Vec3, m: &'a Material) {
        (self.p[0][k], self.p[1][k], self.p[2][k]) = (p.x, p.y, p.z);
        (self.n[0][k], self.n[1][k], self.n[2][k]) = (n.x, n.y, n.z);
        self.m[k] = m;
    }
}

/// [`phong_from_eye`] at `p` of each of up to four points (lane
/// `k`, `k < live`; the other lanes must hold a copy of a live lane's
/// values, and call nothing): every lane does the scalar path's operations
/// in its order and precision, and `powf` is the same call for each lane
/// where the scalar path makes it, so each lane has the scalar path's
/// bits. Returns `I` per channel and lane.
#[inline(always)]
pub fn phong_from_eye_x4(
    points: &Points4<'_>,
    live: usize,
    ambient: Vec3,
    lights: &[EyeLight],
    terms: Terms,
) -> [f32x4; 3] {
    let (px, py, pz) = (
        f64x4::new(points.p[0]),
        f64x4::new(points.p[1]),
        f64x4::new(points.p[2]),
    );
    let n = points.n.map(f32x4::new);
    let m = &points.m;
    let one_material = m.iter().all(|x| std::ptr::eq(*x, m[0]));
    let per_lane = |f: &dyn Fn(&Material) -> Vec3| -> [f32x4; 3] {
        if one_material {
            let v = f(m[0]);
            [f32x4::splat(v.x), f32x4::splat(v.y), f32x4::splat(v.z)]
        } else {
            let v = m.map(f);
            [
                f32x4::new(v.map(|v| v.x)),
                f32x4::new(v.map(|v| v.y)),
                f32x4::new(v.map(|v| v.z)),
            ]
        }
    };
    let ka = per_lane(&|x| x.ka);
    let kd = per_lane(&|x| x.kd);
    let ks = per_lane(&|x| x.ks);
    let zero = f32x4::ZERO;
    let v = if terms.specular {
        unit_and_length_x4(-px, -py, -pz).0
    } else {
        [zero; 3]
    };
    let amb = ambient.to_array();
    let mut i = [0, 1, 2].map(|c| f32x4::splat(amb[c]) * ka[c]);
    for light in lights {
        let (l, f_att) = match light.to {
            ToLight::Point(pos) => {
                let (l, d) = unit_and_length_x4(
                    f64x4::splat(pos.x) - px,
                    f64x4::splat(pos.y) - py,
                    f64x4::splat(pos.z) - pz,
                );
                let f_att = match light.constant_attenuation {
                    Some(f) => f32x4::splat(f),
                    None => {
                        let d = d.to_array();
                        #[allow(clippy::cast_possible_truncation)]
                        f32x4::new(
                            [0, 1, 2, 3].map(|k| attenuation(light.attenuation, d[k] as f32)),
                        )
                    }
                };
                (l, f_att)
            }
            ToLight::Directional(l) => (
                [f32x4::splat(l.x), f32x4::splat(l.y), f32x4::splat(l.z)],
                f32x4::ONE,
            ),
        };
        let n_dot_l = n[0] * l[0] + n[1] * l[1] + n[2] * l[2];
        let is = light.intensity.to_array();
        let scale = [0, 1, 2].map(|c| f_att * f32x4::splat(is[c]));
        // `max(N.L, 0)` as the scalar path's `maxss`: N.L where it is above
        // 0, else +0 (a -0 there gives a -0 diffuse term, to which the
        // specular +0 is added: the same +0 either way).
        let lit = n_dot_l.simd_gt(zero);
        let clamped = lit.select(n_dot_l, zero);
        let diffuse = [0, 1, 2].map(|c| scale[c] * kd[c] * clamped);
        let mut specular = [zero; 3];
        if terms.specular && lit.any() {
            let two_ndl = f32x4::splat(2.0) * n_dot_l;
            let r = [0, 1, 2].map(|c| two_ndl * n[c] - l[c]);
            let r_dot_v = r[0] * v[0] + r[1] * v[1] + r[2] * v[2];
            // `clamp(0, 1)`: below 0 is 0, above 1 is 1, else (NaN too) kept.
            let c0 = r_dot_v.simd_lt(zero).select(zero, r_dot_v);
            let c01 = c0.simd_gt(f32x4::ONE).select(f32x4::ONE, c0);
            let base = c01.to_array();
            let lit_lanes = lit.to_bitmask();
            let mut pw = [0.0f32; 4];
            for (k, (w, q)) in pw.iter_mut().zip(m).enumerate().take(live) {
                if lit_lanes & (1 << k) != 0 {
                    *w = base[k].powf(q.shininess);
                }
            }
            let pw = f32x4::new(pw);
            specular = [0, 1, 2].map(|c| lit.select(scale[c] * ks[c] * pw, zero));
        }
        for c in 0..3 {
            i[c] += diffuse[c] + specular[c];
        }
    }
    i
}

/// [`to_u8`] of [`clamp01`] in each lane: the same bytes.
#[inline(always)]
pub fn clamped_u8_x4(i: f32x4) -> [u8; 4] {
    // `x > 0 ? min(x, 1) : 0`: `fast_min` is exact for the x > 0 it keeps
    // (which are not NaN).
    let c = i
        .simd_gt(f32x4::ZERO)
        .select(i.fast_min(f32x4::ONE), f32x4::ZERO);
    // 255 c + 0.5 lies in [0.5, 255.5]: truncation is the cast's floor.
    let b = (f32x4::splat(255.0) * c + f32x4::splat(0.5)).fast_trunc_int();
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    b.to_array().map(|v| v as u8)
}

/// `I` before clamping at world point `p` with unit normal `n`, seen from
/// `eye`: the same numbers as [`phong_from_eye`] at `p - eye` (formed in
/// f64), without a light list made first.
pub fn phong(
    p: Vec3,
    n: Vec3,
    eye: Vec3,
    m: &Material,
    ambient: Vec3,
    lights: &[Light],
    terms: Terms,
) -> Vec3 {
    let eye = eye.as_dvec3();
    let p = p.as_dvec3() - eye;
    let v = view_vector(p);
    let mut i = ambient * m.ka;
    for light in lights {
        let t = light_terms(&EyeLight::new(light, eye), p, n, v, m, terms);
        i += t.diffuse + t.specular;
    }
    i
}

/// `I` clamped to [0, 1] (a NaN, which no valid input makes, becomes 0).
pub fn clamp01(i: Vec3) -> Vec3 {
    let c = |x: f32| if x > 0.0 { x.min(1.0) } else { 0.0 };
    Vec3::new(c(i.x), c(i.y), c(i.z))
}

/// The mean of a pixel's `n` clamped sample intensities given their sum in
/// f64 (SCENE.md "Lighting": averaged before the rounding), as the f32
/// intensity its byte is made of ([`to_u8`]). The sum of up to 256 values
/// in [0, 1] is exact in f64 where they are equal, and so is the division:
/// a pixel of equal samples gets the byte of one sample, whatever the
/// sample count. (In f32, 25 samples of background 0.1 summed to a mean
/// whose byte was 25, against 26 at one sample.)
#[inline]
pub fn box_mean(sum: DVec3, n: u32) -> Vec3 {
    (sum / f64::from(n)).as_vec3()
}

/// The 8-bit value of a clamped intensity: `floor(255 * I + 0.5)`.
#[inline]
pub fn to_u8(i: f32) -> u8 {
    // For the clamped (non-negative) input the cast's truncation is the
    // floor; the cast saturates at 255 and sends NaN to 0.
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let b = (255.0 * i + 0.5) as u8;
    b
}

#[cfg(test)]
mod tests {
    /// A pixel whose samples are all equal gets the byte of one sample,
    /// at every sample count (1 to 16 a side), for values on and near the
    /// byte boundaries and the common decimal colours.
    #[test]
    fn a_mean_of_equal_samples_has_the_byte_of_one() {
        let mut values: Vec<f32> = (0..=1000).map(|k| k as f32 / 1000.0).collect();
        for k in 0..255 {
            let edge = (k as f32 + 0.5) / 255.0;
            values.extend([
                edge,
                f32::from_bits(edge.to_bits() - 1),
                f32::from_bits(edge.to_bits() + 1),
            ]);
        }
        for v in values {
            for s in 1..=16u32 {
                let n = s * s;
                let sum = (0..n).fold(glam::DVec3::ZERO, |a, _| {
                    a + glam::DVec3::splat(f64::from(v))
                });
                let mean = super::box_mean(sum, n);
                assert_eq!(
                    super::to_u8(mean.x),
                    super::to_u8(v),
                    "{v} at {s}x{s} samples"
                );
            }
        }
    }

    /// Both sides lit at once are the two one-sided calls, bit for bit:
    /// point and directional lights, with and without attenuation and the
    /// specular term, normals of every direction (zero included), points
    /// at a light.
    #[test]
    fn two_sided_lighting_equals_two_calls() {
        use super::*;
        let mut seed = 5u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 40) as f32 / (1u64 << 24) as f32 - 0.5
        };
        let eye = Vec3::new(0.5, 1.0, 4.0);
        let lights = [
            Light::default(),
            Light {
                kind: LightKind::Directional(Vec3::new(1.0, -2.0, 0.5)),
                ..Light::default()
            },
            Light {
                kind: LightKind::Point(Vec3::new(-1.0, 3.0, 1.0)),
                attenuation: [0.5, 0.2, 0.05],
                intensity: Vec3::new(0.7, 0.6, 0.2),
            },
        ];
        for case in 0..3000 {
            let lights = eye_lights(&lights[..1 + case % 3], eye.as_dvec3());
            let terms = Terms {
                specular: case % 5 != 0,
            };
            let m = Material {
                ka: Vec3::new(0.1, 0.2, 0.3),
                kd: Vec3::new(rnd() + 0.5, 0.4, 0.6),
                ks: Vec3::splat(rnd() + 0.5),
                shininess: [0.0, 1.0, 7.0, 64.0][case % 4],
            };
            let p = if case % 17 == 3 {
                // At the default light, (4, 5, 6).
                DVec3::new(4.0, 5.0, 6.0) - eye.as_dvec3()
            } else {
                DVec3::new(f64::from(rnd()), f64::from(rnd()), f64::from(rnd())) * 3.0
            };
            let n = if case % 13 == 1 {
                Vec3::ZERO
            } else {
                Vec3::new(rnd(), rnd(), rnd()).normalize_or_zero()
            };
            let a = Vec3::new(0.05, 0.1, 0.02);
            let (f, b) = phong_from_eye_two_sided(p, n, &m, a, &lights, terms);
            let (wf, wb) = (
                phong_from_eye(p, n, &m, a, &lights, terms),
                phong_from_eye(p, -n, &m, a, &lights, terms),
            );
            let bits = |v: Vec3| v.to_array().map(f32::to_bits);
            assert_eq!((bits(f), bits(b)), (bits(wf), bits(wb)), "case {case}");
        }
    }

    use super::*;

    const EPS: f32 = 1e-6;

    fn white_light_at(p: Vec3, att: [f32; 3]) -> Light {
        Light {
            kind: LightKind::Point(p),
            intensity: Vec3::ONE,
            attenuation: att,
        }
    }

    fn mat(ka: f32, kd: f32, ks: f32, n: f32) -> Material {
        Material {
            ka: Vec3::splat(ka),
            kd: Vec3::splat(kd),
            ks: Vec3::splat(ks),
            shininess: n,
        }
    }

    #[test]
    fn cross_product_j_component_has_no_sign_slip() {
        let a = Vec3::new(1.0, 2.0, 3.0);
        let b = Vec3::new(4.0, 5.0, 6.0);
        // j = a.z b.x - a.x b.z = 3*4 - 1*6 = 6 (the slip gives -6).
        assert_eq!(cross(a, b), Vec3::new(-3.0, 6.0, -3.0));
        assert_eq!(cross(Vec3::Z, Vec3::X), Vec3::Y);
        assert_eq!(cross(a, b), a.cross(b));
    }

    #[test]
    fn reflect_is_phongs_r_not_glams_incident_reflection() {
        let n = Vec3::Y;
        let l = Vec3::new(1.0, 1.0, 0.0).normalize();
        let r = reflect(l, n);
        assert!((r - Vec3::new(-1.0, 1.0, 0.0).normalize()).length() < EPS);
        assert!((r + l.reflect(n)).length() < EPS, "glam's reflect is -R");
    }

    #[test]
    fn lambert_kd_is_n_dot_l_with_clamp_at_zero() {
        // N.L = cos 60 = 0.5; Kd = 0.8, Is = 1 -> 0.4
        let n = Vec3::Y;
        let p = Vec3::ZERO;
        let lp = Vec3::new(3f32.sqrt(), 1.0, 0.0) * 10.0;
        let m = mat(0.0, 0.8, 0.0, 1.0);
        let i = phong(
            p,
            n,
            Vec3::new(0.0, 5.0, 0.0),
            &m,
            Vec3::ZERO,
            &[white_light_at(lp, [1.0, 0.0, 0.0])],
            Terms::ALL,
        );
        assert!((i.x - 0.4).abs() < EPS, "{i}");
        // A light below the surface gives no negative light.
        let i = phong(
            p,
            n,
            Vec3::Y,
            &m,
            Vec3::ZERO,
            &[white_light_at(-lp, [1.0, 0.0, 0.0])],
            Terms::ALL,
        );
        assert_eq!(i, Vec3::ZERO);
    }

    #[test]
    fn ambient_plus_diffuse() {
        let m = mat(0.5, 0.8, 0.0, 1.0);
        let light = white_light_at(Vec3::new(0.0, 2.0, 0.0), [1.0, 0.0, 0.0]);
        let i = phong(
            Vec3::ZERO,
            Vec3::Y,
            Vec3::Y,
            &m,
            Vec3::splat(0.2),
            &[light],
            Terms::ALL,
        );
        // 0.2 * 0.5 + 1 * 0.8 * 1 = 0.9
        assert!((i.x - 0.9).abs() < EPS, "{i}");
    }

    #[test]
    fn attenuation_factor() {
        assert_eq!(attenuation([1.0, 0.0, 0.0], 7.0), 1.0);
        assert!(
            (attenuation([0.0, 0.0, 1.0], 4.0) - 1.0 / 16.0).abs() < EPS,
            "pure inverse square"
        );
        assert!(
            (attenuation([0.0, 1.0, 0.0], 4.0) - 0.25).abs() < EPS,
            "pure 1/d"
        );
        assert!((attenuation([1.0, 0.5, 0.25], 2.0) - 1.0 / 3.0).abs() < EPS);
        // The constant case is the same at every distance (so a light can
        // make it once).
        for c0 in [0.0f32, 0.3, 1.0, 2.5, 1e30] {
            let at0 = attenuation([c0, 0.0, 0.0], 0.0);
            for d in [0.0f32, 1e-30, 0.5, 3.0, 1e20, f32::MAX, f32::INFINITY] {
                assert_eq!(attenuation([c0, 0.0, 0.0], d), at0, "c0 {c0} d {d}");
            }
        }
        assert_eq!(attenuation([0.0, 0.0, 1.0], 0.5), 1.0, "min(1, 4) = 1");
        assert_eq!(attenuation([0.0, 1.0, 1.0], 0.0), 1.0, "denominator 0 -> 1");
        // In the model: inverse square at d = 2 quarters the diffuse term.
        let m = mat(0.0, 1.0, 0.0, 1.0);
        let light = white_light_at(Vec3::new(0.0, 2.0, 0.0), [0.0, 0.0, 1.0]);
        let i = phong(
            Vec3::ZERO,
            Vec3::Y,
            Vec3::Y,
            &m,
            Vec3::ZERO,
            &[light],
            Terms::ALL,
        );
        assert!((i.x - 0.25).abs() < EPS, "{i}");
    }

    #[test]
    fn specular_ks_r_dot_v_to_the_n() {
        // L at 45 degrees in the xy plane, R mirrored; V at 30 degrees off R.
        let n = Vec3::Y;
        let lp = Vec3::new(-1.0, 1.0, 0.0) * 100.0;
        let r = Vec3::new(1.0, 1.0, 0.0).normalize();
        let ang = 30f32.to_radians();
        // Rotate R by 30 degrees about z towards +y.
        let v_dir = Vec3::new(
            r.x * ang.cos() - r.y * ang.sin(),
            r.x * ang.sin() + r.y * ang.cos(),
            0.0,
        );
        let eye = v_dir * 10.0;
        let m = mat(0.0, 0.0, 0.6, 8.0);
        let i = phong(
            Vec3::ZERO,
            n,
            eye,
            &m,
            Vec3::ZERO,
            &[white_light_at(lp, [1.0, 0.0, 0.0])],
            Terms::ALL,
        );
        let want = 0.6 * ang.cos().powf(8.0);
        assert!((i.x - want).abs() < 1e-5, "{} vs {want}", i.x);
        // No specular where N.L <= 0, even if R.V > 0.
        let i = phong(
            Vec3::ZERO,
            n,
            -eye,
            &m,
            Vec3::ZERO,
            &[white_light_at(-lp, [1.0, 0.0, 0.0])],
            Terms::ALL,
        );
        assert_eq!(i, Vec3::ZERO);
        // 0^0 = 1: shininess 0 gives Ks wherever N.L > 0, even with R.V <= 0.
        let m0 = mat(0.0, 0.0, 0.6, 0.0);
        let i = phong(
            Vec3::ZERO,
            n,
            Vec3::new(-1.0, 0.001, 0.0),
            &m0,
            Vec3::ZERO,
            &[white_light_at(lp, [1.0, 0.0, 0.0])],
            Terms::ALL,
        );
        assert!((i.x - 0.6).abs() < EPS, "{i}");
    }

    #[test]
    fn the_full_sum_over_two_lights() {
        let m = mat(0.5, 0.6, 0.4, 2.0);
        let eye = Vec3::new(0.0, 4.0, 0.0);
        let l1 = white_light_at(Vec3::new(0.0, 2.0, 0.0), [0.0, 0.0, 1.0]);
        let l2 = Light {
            kind: LightKind::Directional(Vec3::new(-1.0, -1.0, 0.0)),
            intensity: Vec3::new(1.0, 0.5, 0.0),
            attenuation: [1.0, 0.0, 0.0],
        };
        let i = phong(
            Vec3::ZERO,
            Vec3::Y,
            eye,
            &m,
            Vec3::splat(0.1),
            &[l1, l2],
            Terms::ALL,
        );
        // Light 1: overhead, d = 2: f_att = 1/4; N.L = 1, R = N, R.V = 1.
        let t1 = 0.25 * (0.6 + 0.4);
        // Light 2: L = (1,1,0)/sqrt2, N.L = 1/sqrt2, R = (-1,1,0)/sqrt2,
        // V = Y: R.V = 1/sqrt2.
        let c = std::f32::consts::FRAC_1_SQRT_2;
        let t2 = 0.6 * c + 0.4 * c * c;
        let want = Vec3::new(0.05 + t1 + t2, 0.05 + t1 + 0.5 * t2, 0.05 + t1);
        assert!((i - want).length() < 1e-5, "{i} vs {want}");
    }

    #[test]
    fn light_at_the_point_gives_no_diffuse_or_specular() {
        let m = mat(0.5, 0.8, 0.8, 4.0);
        let light = white_light_at(Vec3::ZERO, [0.0, 1.0, 0.0]);
        let i = phong(
            Vec3::ZERO,
            Vec3::Y,
            Vec3::Y,
            &m,
            Vec3::splat(0.2),
            &[light],
            Terms::ALL,
        );
        assert!((i.x - 0.1).abs() < EPS);
    }

    /// The four-lane path gives every lane the scalar path's bits: points
    /// near and far, at a light, zero normals, shininess 0 and large,
    /// point lights with constant and distance attenuation, directional
    /// lights, several materials in one batch, specular on and off.
    #[test]
    fn four_lanes_equal_the_scalar_path_bit_for_bit() {
        let mut seed = 7u64;
        let mut rnd = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            #[allow(clippy::cast_precision_loss)]
            let u = (seed >> 40) as f32 / (1u64 << 24) as f32;
            u
        };
        let lights = [
            white_light_at(Vec3::new(4.0, 5.0, 6.0), [1.0, 0.0, 0.0]),
            white_light_at(Vec3::new(-2.0, 0.5, 1.0), [0.2, 0.3, 0.05]),
            Light {
                kind: LightKind::Directional(Vec3::new(-1.0, -2.0, 0.5)),
                intensity: Vec3::new(0.9, 0.4, 0.2),
                attenuation: [1.0, 0.0, 0.0],
            },
            white_light_at(Vec3::ZERO, [0.0, 1.0, 0.0]),
        ];
        let eye = DVec3::new(0.3, -0.2, 0.7);
        let materials: Vec<Material> = (0..6)
            .map(|k| {
                let n = [0.0, 1.0, 8.0, 32.0, 200.0, 1000.0][k];
                Material {
                    ka: Vec3::new(rnd(), rnd(), rnd()),
                    kd: Vec3::new(rnd(), rnd(), rnd()),
                    ks: if k == 2 {
                        Vec3::ZERO
                    } else {
                        Vec3::new(rnd(), rnd(), rnd())
                    },
                    shininess: n,
                }
            })
            .collect();
        let mut checked = 0;
        for case in 0..4000 {
            let lights = eye_lights(&lights[..1 + case % lights.len()], eye);
            let terms = Terms {
                specular: case % 7 != 3,
            };
            let ambient = Vec3::new(0.2, 0.1, 0.3);
            let mut q = Points4::empty();
            let live = 1 + case % 4;
            for k in 0..4 {
                let scale: f64 = [1e-3, 0.5, 3.0, 1e4][(case / 4 + k) % 4];
                // In f64, as a face's centroid less the eye is: most of
                // these are not f32 values.
                let mut p = Vec3::new(rnd() - 0.5, rnd() - 0.5, rnd() - 0.5).as_dvec3() * scale
                    + DVec3::new(1.0, -2.0, 3.0) * (1e-9 * f64::from(rnd()));
                if case % 13 == 5 {
                    p = DVec3::ZERO;
                }
                if case % 17 == 2 {
                    // At the point light at the origin, seen from the eye.
                    p = -eye;
                }
                let mut n = Vec3::new(rnd() - 0.5, rnd() - 0.5, rnd() - 0.5).normalize_or_zero();
                if case % 11 == 4 {
                    n = Vec3::ZERO;
                }
                let m = &materials[(case + k * (case % 3)) % materials.len()];
                if k < live {
                    q.set(k, p, n, m);
                }
            }
            q.repeat_first_past(live);
            let got = phong_from_eye_x4(&q, live, ambient, &lights, terms).map(f32x4::to_array);
            for k in 0..live {
                let p = DVec3::new(q.p[0][k], q.p[1][k], q.p[2][k]);
                let n = Vec3::new(q.n[0][k], q.n[1][k], q.n[2][k]);
                let want = phong_from_eye(p, n, q.m[k], ambient, &lights, terms);
                let got = Vec3::new(got[0][k], got[1][k], got[2][k]);
                assert_eq!(
                    got.to_array().map(f32::to_bits),
                    want.to_array().map(f32::to_bits),
                    "case {case} lane {k}: {got} vs {want}"
                );
                checked += 1;
            }
        }
        assert!(checked > 9000);
    }

    /// The four-lane clamp and rounding gives [`clamp01`] and [`to_u8`]'s
    /// bytes, NaN, zeros of both signs and out-of-range values included.
    #[test]
    fn four_lane_bytes_equal_clamp_and_round() {
        let mut values = vec![
            f32::NAN,
            -f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            0.0,
            -0.0,
            f32::MIN_POSITIVE,
            1e-45,
            1.0,
            1.0 + f32::EPSILON,
            1.0 - f32::EPSILON / 2.0,
            -1e-30,
            2.0,
            0.5,
            1.0 / 255.0 * 0.5,
        ];
        // Every bytes' boundary and its neighbours.
        for b in 0..=255u32 {
            #[allow(clippy::cast_precision_loss)]
            let x = (b as f32 + 0.5) / 255.0;
            values.extend([
                x,
                f32::from_bits(x.to_bits() - 1),
                f32::from_bits(x.to_bits() + 1),
            ]);
        }
        values.extend(std::iter::repeat_n(0.25, 4));
        for chunk in values.chunks_exact(4) {
            let got = clamped_u8_x4(f32x4::new([chunk[0], chunk[1], chunk[2], chunk[3]]));
            for k in 0..4 {
                let c = clamp01(Vec3::splat(chunk[k])).x;
                assert_eq!(got[k], to_u8(c), "{}", chunk[k]);
            }
        }
    }

    #[test]
    fn eight_bit_rounding_and_clamp() {
        assert_eq!(to_u8(0.0), 0);
        assert_eq!(to_u8(1.0), 255);
        assert_eq!(to_u8(0.5), 128); // floor(127.5 + 0.5)
        assert_eq!(to_u8(1.0 / 255.0 * 0.49), 0);
        assert_eq!(
            clamp01(Vec3::new(-1.0, 2.0, f32::NAN)),
            Vec3::new(0.0, 1.0, 0.0)
        );
    }
}
