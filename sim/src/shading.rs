//! Colours of the rendered camera images: a per-material albedo with texture
//! (grass blades, gravel speckle, wet mud, tile seams, lane markings, windows,
//! bricks, car glass), lit by a sun and sky, hazed with distance. Textures are
//! fixed in the world, so the same surface looks the same in every frame, and
//! classes differ in colour and texture enough for a small CNN to learn them.

use super::classes::class;
use super::hash::{combine, key, signed_unit, unit, value_noise3, Stream};
use super::moving::MovingKind;
use super::primitives::{Face, Shape};
use super::scene::{Hit, Scene, SurfaceRef};

/// Direction towards the sun (normalised below).
const SUN: [f64; 3] = [0.45, 0.3, 0.84];
const HORIZON: [f64; 3] = [0.80, 0.85, 0.90];
const ZENITH: [f64; 3] = [0.42, 0.60, 0.86];

/// Colour of the sky along unit direction `d`.
pub(crate) fn sky(d: [f64; 3]) -> [f64; 3] {
    let up = d[2].clamp(0.0, 1.0).sqrt();
    mix(HORIZON, ZENITH, up)
}

fn mix(a: [f64; 3], b: [f64; 3], w: f64) -> [f64; 3] {
    [a[0] + w * (b[0] - a[0]), a[1] + w * (b[1] - a[1]), a[2] + w * (b[2] - a[2])]
}

fn scale(c: [f64; 3], s: f64) -> [f64; 3] {
    [c[0] * s, c[1] * s, c[2] * s]
}

fn tint(c: [f64; 3], t: [f64; 3]) -> [f64; 3] {
    [c[0] + t[0], c[1] + t[1], c[2] + t[2]]
}

pub(crate) struct Shader {
    texture_key: u64,
    sun: [f64; 3],
}

impl Shader {
    pub(crate) fn new(seed: u64) -> Self {
        let n = (SUN[0] * SUN[0] + SUN[1] * SUN[1] + SUN[2] * SUN[2]).sqrt();
        Shader { texture_key: key(seed, Stream::Texture, 0), sun: [SUN[0] / n, SUN[1] / n, SUN[2] / n] }
    }

    fn noise(&self, salt: u64, p: [f64; 3], scale: f64) -> f64 {
        let s = 1.0 / scale;
        value_noise3(combine(self.texture_key, salt), [p[0] * s, p[1] * s, p[2] * s])
    }

    /// The linear RGB colour of a hit of class `class` seen along `d` at distance
    /// `t`; `haze_range` is where distant surfaces have faded most into the sky.
    pub(crate) fn shade(&self, scene: &Scene, hit: &Hit, class: u32, d: [f64; 3], haze_range: f64) -> [f64; 3] {
        let albedo = self.albedo(scene, hit, class);
        let n = hit.normal;
        let sun = (n[0] * self.sun[0] + n[1] * self.sun[1] + n[2] * self.sun[2]).max(0.0);
        let sky_light = 0.5 + 0.5 * n[2];
        let lit = scale(albedo, 0.30 + 0.62 * sun + 0.18 * sky_light);
        let haze = 0.35 * (hit.t / haze_range).clamp(0.0, 1.0).powi(2);
        mix(lit, sky(d), haze)
    }

    fn albedo(&self, scene: &Scene, hit: &Hit, class: u32) -> [f64; 3] {
        let p = hit.point;
        let fine = |salt, scale| self.noise(salt, p, scale);
        match class {
            class::ROAD => {
                let marking = lane_marking(p[0], p[1], scene.ground.road_half_width);
                if marking {
                    scale([0.86, 0.86, 0.82], 1.0 + 0.04 * fine(1, 0.05))
                } else {
                    scale([0.27, 0.27, 0.29], 1.0 + 0.10 * fine(2, 0.04) + 0.06 * fine(3, 1.5))
                }
            }
            class::SIDEWALK => {
                let seam = near_grid_line(p[0], 1.0, 0.02) || near_grid_line(p[1], 0.8, 0.02);
                let base = scale([0.63, 0.61, 0.58], 1.0 + 0.05 * fine(4, 0.1));
                if seam && matches!(hit.surface, SurfaceRef::Solid { face: Face::Top, .. }) {
                    scale(base, 0.72)
                } else {
                    base
                }
            }
            class::CURB => scale([0.76, 0.76, 0.73], 1.0 + 0.05 * fine(5, 0.08)),
            class::STAIRS => {
                let nosing = matches!(hit.surface, SurfaceRef::Solid { face: Face::Side, .. });
                scale([0.68, 0.64, 0.58], if nosing { 0.8 } else { 1.0 } + 0.05 * fine(6, 0.1))
            }
            class::TERRAIN => {
                let patch = fine(7, 2.5);
                let blades = fine(8, 0.06);
                let base = tint([0.24, 0.47, 0.15], [0.05 * patch, 0.03 * patch, -0.01 * patch]);
                scale(base, 1.0 + 0.18 * blades)
            }
            class::GRAVEL => {
                let speckle = fine(9, 0.03);
                scale(tint([0.60, 0.55, 0.46], [0.03 * fine(10, 0.5), 0.0, 0.0]), 1.0 + 0.22 * speckle)
            }
            class::MUD => {
                let wet = (fine(11, 0.8) - 0.3).max(0.0);
                scale(tint([0.32, 0.22, 0.13], [-0.05 * wet, -0.03 * wet, 0.02 * wet]), 1.0 + 0.08 * fine(12, 0.1))
            }
            class::BUILDING => self.facade(scene, hit),
            class::WALL => {
                let q = p;
                let course = near_grid_line(q[2], 0.25, 0.015);
                let shifted = if (q[2] / 0.25).floor() as i64 % 2 == 0 { 0.0 } else { 0.25 };
                let joint = near_grid_line(q[0] + q[1] + shifted, 0.5, 0.015);
                let base = scale([0.56, 0.40, 0.33], 1.0 + 0.08 * fine(13, 0.2));
                if course || joint {
                    [0.72, 0.70, 0.66]
                } else {
                    base
                }
            }
            class::CAR => self.car(scene, hit),
            class::POLE => scale([0.36, 0.37, 0.40], 1.0 + 0.05 * fine(14, 0.3)),
            class::TRUNK => {
                let streaks = self.noise(15, [p[0] * 4.0, p[1] * 4.0, p[2] * 0.25], 0.2);
                scale([0.34, 0.23, 0.14], 1.0 + 0.2 * streaks)
            }
            class::VEGETATION => {
                let leaves = fine(16, 0.08);
                let style = self.style_of(hit);
                let hue = signed_unit(style);
                scale(tint([0.13, 0.34, 0.10], [0.03 * hue, 0.04 * hue, 0.0]), 1.0 + 0.28 * leaves)
            }
            _ => [0.5, 0.5, 0.5],
        }
    }

    fn style_of(&self, hit: &Hit) -> u64 {
        match hit.surface {
            SurfaceRef::Solid { index, .. } => index as u64,
            SurfaceRef::Terrain => 0,
            // Apart from the solids' styles: a moving object keeps its look in every frame.
            SurfaceRef::Moving { index, .. } => combine(self.texture_key, index as u64),
        }
    }

    /// Facades in one of a few tints with a grid of windows; darker roofs.
    fn facade(&self, scene: &Scene, hit: &Hit) -> [f64; 3] {
        let SurfaceRef::Solid { index, face } = hit.surface else {
            return [0.6, 0.6, 0.6];
        };
        let prim = &scene.primitives[index as usize];
        const TINTS: [[f64; 3]; 5] =
            [[0.76, 0.68, 0.54], [0.62, 0.36, 0.28], [0.56, 0.58, 0.62], [0.82, 0.79, 0.72], [0.70, 0.55, 0.42]];
        let tint_of = TINTS[(prim.style % TINTS.len() as u64) as usize];
        if face != Face::Side {
            return [0.33, 0.31, 0.30];
        }
        let Shape::Box(b) = &prim.shape else {
            return tint_of;
        };
        let q = b.to_local(hit.point);
        let along = if q[0].abs() / b.half[0] > q[1].abs() / b.half[1] { q[1] } else { q[0] };
        let height = hit.point[2];
        let u = (along / 2.6).rem_euclid(1.0);
        let v = (height / 3.0).rem_euclid(1.0);
        let window = height > 1.0 && (0.25..0.75).contains(&u) && (0.3..0.8).contains(&v);
        if window {
            let glint =
                unit(combine(prim.style, ((along / 2.6).floor() as i64 + 1000 * (height / 3.0).floor() as i64) as u64));
            [0.14 + 0.1 * glint, 0.18 + 0.1 * glint, 0.26 + 0.1 * glint]
        } else {
            scale(tint_of, 1.0 + 0.05 * self.noise(17, hit.point, 0.15))
        }
    }

    /// Paint in one of a few colours, dark glass on the cabin's sides (moving
    /// cars and pedestrians: [`Shader::moving`]).
    fn car(&self, scene: &Scene, hit: &Hit) -> [f64; 3] {
        let SurfaceRef::Solid { index, face } = hit.surface else {
            return self.moving(hit);
        };
        let prim = &scene.primitives[index as usize];
        const PAINTS: [[f64; 3]; 6] = [
            [0.62, 0.08, 0.07],
            [0.10, 0.20, 0.50],
            [0.85, 0.85, 0.86],
            [0.07, 0.07, 0.08],
            [0.55, 0.57, 0.60],
            [0.15, 0.35, 0.20],
        ];
        let paint = PAINTS[(prim.style % PAINTS.len() as u64) as usize];
        let is_cabin = matches!(&prim.shape, Shape::Box(b) if b.half[2] < 0.3);
        if is_cabin && face == Face::Side {
            [0.09, 0.11, 0.14]
        } else {
            paint
        }
    }

    /// Moving cars in one of a few paints (roofs a little darker), pedestrians
    /// in one of a few clothes colours.
    fn moving(&self, hit: &Hit) -> [f64; 3] {
        let SurfaceRef::Moving { kind, face, .. } = hit.surface else {
            return [0.5, 0.5, 0.5];
        };
        const PAINTS: [[f64; 3]; 4] = [[0.70, 0.12, 0.10], [0.12, 0.25, 0.55], [0.88, 0.88, 0.86], [0.20, 0.20, 0.22]];
        const CLOTHES: [[f64; 3]; 4] = [[0.15, 0.18, 0.35], [0.45, 0.12, 0.12], [0.30, 0.30, 0.28], [0.55, 0.50, 0.35]];
        let style = self.style_of(hit);
        let pick = |colours: &[[f64; 3]; 4]| colours[(style % 4) as usize];
        match kind {
            MovingKind::Car if face == Face::Top => scale(pick(&PAINTS), 0.8),
            MovingKind::Car => pick(&PAINTS),
            MovingKind::Pedestrian => pick(&CLOTHES),
        }
    }
}

/// White dashed centre line and solid edge lines.
fn lane_marking(x: f64, y: f64, road_half_width: f64) -> bool {
    let centre = y.abs() < 0.07 && x.rem_euclid(6.0) < 3.0;
    let edge = (y.abs() - (road_half_width - 0.3)).abs() < 0.06;
    centre || edge
}

fn near_grid_line(v: f64, period: f64, half_width: f64) -> bool {
    let r = v.rem_euclid(period);
    r < half_width || r > period - half_width
}

/// Linear colour to 8-bit with a little per-pixel sensor noise.
pub(crate) fn to_rgb8(c: [f64; 3], noise: u64) -> [u8; 3] {
    let mut out = [0u8; 3];
    for (k, v) in out.iter_mut().enumerate() {
        let n = 0.012 * signed_unit(combine(noise, k as u64));
        *v = ((c[k] + n).clamp(0.0, 1.0) * 255.0).round() as u8;
    }
    out
}
