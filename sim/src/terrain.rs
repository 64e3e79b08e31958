//! The terrain: one continuous height field z = h(x, y) under everything.
//!
//! The road band is flat at z = 0; beside it the ground rises to a verge level
//! and, north of the road, a park adds a hill (a gentle slope on its west side,
//! a steep embankment on its east side), rolling bumps and a small relief.
//! Raised pavements, curbs and stairs are boxes on top (see `layout`), so the
//! height field itself never jumps: that keeps ray marching exact.

use super::hash::value_noise2;

/// Hermite smoothstep from 0 at `edge0` to 1 at `edge1`.
#[inline]
pub(crate) fn smoothstep(edge0: f64, edge1: f64, x: f64) -> f64 {
    let t = ((x - edge0) / (edge1 - edge0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// A hill with a flat top: along x it rises over `gentle_run` to the plateau,
/// stays flat for `plateau_length` and drops over `steep_run`; across (y) it is
/// flat within `half_width` of `center_y` and falls off over `lateral_run`.
#[derive(Clone, Debug)]
pub(crate) struct Hill {
    pub plateau_start_x: f64,
    pub plateau_length: f64,
    pub gentle_run: f64,
    pub steep_run: f64,
    pub center_y: f64,
    pub half_width: f64,
    pub lateral_run: f64,
    pub height: f64,
}

impl Hill {
    fn height_at(&self, x: f64, y: f64) -> f64 {
        let x0 = self.plateau_start_x;
        let x1 = x0 + self.plateau_length;
        let along =
            if x < x1 { smoothstep(x0 - self.gentle_run, x0, x) } else { 1.0 - smoothstep(x1, x1 + self.steep_run, x) };
        if along == 0.0 {
            return 0.0;
        }
        let off = (y - self.center_y).abs();
        let across = 1.0 - smoothstep(self.half_width, self.half_width + self.lateral_run, off);
        self.height * along * across
    }

    /// x-range of the steep face, where the slope exceeds any sensible robot limit.
    pub(crate) fn steep_face_x(&self) -> (f64, f64) {
        let x1 = self.plateau_start_x + self.plateau_length;
        (x1, x1 + self.steep_run)
    }
}

/// A smooth round bump with compact support: `amplitude · (1 − r²/radius²)²`.
#[derive(Clone, Debug)]
pub(crate) struct Bump {
    pub x: f64,
    pub y: f64,
    pub radius: f64,
    pub amplitude: f64,
}

#[derive(Clone, Debug)]
pub(crate) struct Terrain {
    /// |y| below which the road is exactly flat at z = 0.
    pub road_half_width: f64,
    /// Ground level beside the road, under sidewalks and verges.
    pub verge_height: f64,
    /// Distance over which the ground rises from the road to the verge level.
    pub verge_rise: f64,
    /// |y| range over which the small relief fades in (it stays off the road and
    /// out from under the sidewalks, so the terrain never pierces a slab).
    pub relief_start: f64,
    pub relief_full: f64,
    pub relief_key: u64,
    pub relief_scale: f64,
    pub relief_amplitude: f64,
    /// y range over which the park features (hill, bumps) fade in.
    pub park_start: f64,
    pub park_full: f64,
    pub hill: Hill,
    pub bumps: Vec<Bump>,
}

impl Terrain {
    pub(crate) fn height(&self, x: f64, y: f64) -> f64 {
        let a = y.abs();
        let mut h = self.verge_height * smoothstep(self.road_half_width, self.road_half_width + self.verge_rise, a);
        let relief = smoothstep(self.relief_start, self.relief_full, a);
        if relief > 0.0 {
            let s = 1.0 / self.relief_scale;
            h += relief * self.relief_amplitude * value_noise2(self.relief_key, x * s, y * s);
        }
        let park = smoothstep(self.park_start, self.park_full, y);
        if park > 0.0 {
            let mut features = self.hill.height_at(x, y);
            for b in &self.bumps {
                let r2 = ((x - b.x).powi(2) + (y - b.y).powi(2)) / (b.radius * b.radius);
                if r2 < 1.0 {
                    features += b.amplitude * (1.0 - r2) * (1.0 - r2);
                }
            }
            h += park * features;
        }
        h
    }

    /// The gradient by central differences over ±`SLOPE_BASELINE`: the slope a
    /// robot's footprint feels, not that of sub-decimetre wiggles.
    pub(crate) fn gradient(&self, x: f64, y: f64) -> [f64; 2] {
        let d = SLOPE_BASELINE;
        [
            (self.height(x + d, y) - self.height(x - d, y)) / (2.0 * d),
            (self.height(x, y + d) - self.height(x, y - d)) / (2.0 * d),
        ]
    }

    /// Slope angle (rad) from [`Terrain::gradient`].
    pub(crate) fn slope(&self, x: f64, y: f64) -> f64 {
        let [gx, gy] = self.gradient(x, y);
        (gx * gx + gy * gy).sqrt().atan()
    }

    /// Upward unit normal.
    pub(crate) fn normal(&self, x: f64, y: f64) -> [f64; 3] {
        let [gx, gy] = self.gradient(x, y);
        let n = (gx * gx + gy * gy + 1.0).sqrt();
        [-gx / n, -gy / n, 1.0 / n]
    }
}

/// Half the baseline of the slope estimate (m).
pub(crate) const SLOPE_BASELINE: f64 = 0.1;

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A road with verges, a park and the hill; no relief noise, no bumps.
    pub(crate) fn flat_with_hill() -> Terrain {
        Terrain {
            road_half_width: 3.5,
            verge_height: 0.12,
            verge_rise: 1.0,
            relief_start: 6.0,
            relief_full: 7.5,
            relief_key: 1,
            relief_scale: 1.5,
            relief_amplitude: 0.0,
            park_start: 6.0,
            park_full: 9.0,
            hill: Hill {
                plateau_start_x: 0.0,
                plateau_length: 4.0,
                gentle_run: 12.0,
                steep_run: 2.5,
                center_y: 20.0,
                half_width: 2.0,
                lateral_run: 7.0,
                height: 2.0,
            },
            bumps: vec![],
        }
    }

    #[test]
    fn road_is_flat_and_the_hill_has_a_gentle_and_a_steep_side() {
        let t = flat_with_hill();
        assert_eq!(t.height(3.0, 0.0), 0.0);
        assert_eq!(t.slope(-10.0, 2.0), 0.0);
        assert!((t.height(2.0, 20.0) - 2.12).abs() < 1e-9);
        let gentle = t.slope(-6.0, 20.0);
        let steep = t.slope(5.25, 20.0);
        assert!(gentle < 0.3 && gentle > 0.1, "gentle {gentle}");
        assert!(steep > 0.8, "steep {steep}");
        let n = t.normal(-6.0, 20.0);
        assert!(n[0] < 0.0 && n[2] > 0.9);
    }
}
