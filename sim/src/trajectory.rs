//! Smooth ground-plane curves through control points (centripetal Catmull–Rom,
//! which neither overshoots nor loops), used for the gravel path and for the
//! robot's trajectory, and poses sampled evenly along them by arc length.

use mlmap_core::Transform;
use nalgebra::Matrix3;

/// Points along the centripetal Catmull–Rom curve through `control`, about
/// `spacing` apart (the ends are extended by mirroring).
pub(crate) fn smooth_curve(control: &[[f64; 2]], spacing: f64) -> Vec<[f64; 2]> {
    if control.len() < 2 {
        return control.to_vec();
    }
    let n = control.len();
    let mirror = |a: [f64; 2], b: [f64; 2]| [2.0 * a[0] - b[0], 2.0 * a[1] - b[1]];
    let mut pts = Vec::with_capacity(n + 2);
    pts.push(mirror(control[0], control[1]));
    pts.extend_from_slice(control);
    pts.push(mirror(control[n - 1], control[n - 2]));
    let mut out = vec![control[0]];
    for i in 1..n {
        let (p0, p1, p2, p3) = (pts[i - 1], pts[i], pts[i + 1], pts[i + 2]);
        let steps = ((distance(p1, p2) / spacing).ceil() as usize).max(1);
        for s in 1..=steps {
            out.push(catmull_rom(p0, p1, p2, p3, s as f64 / steps as f64));
        }
    }
    out
}

fn distance(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

/// The centripetal (alpha = 1/2) Catmull–Rom segment from `p1` (u = 0) to `p2` (u = 1).
fn catmull_rom(p0: [f64; 2], p1: [f64; 2], p2: [f64; 2], p3: [f64; 2], u: f64) -> [f64; 2] {
    let knot = |a: [f64; 2], b: [f64; 2]| distance(a, b).sqrt().max(1e-9);
    let t0 = 0.0;
    let t1 = t0 + knot(p0, p1);
    let t2 = t1 + knot(p1, p2);
    let t3 = t2 + knot(p2, p3);
    let t = t1 + u * (t2 - t1);
    let lerp = |a: [f64; 2], b: [f64; 2], ta: f64, tb: f64| {
        let w = (t - ta) / (tb - ta);
        [a[0] + w * (b[0] - a[0]), a[1] + w * (b[1] - a[1])]
    };
    let a1 = lerp(p0, p1, t0, t1);
    let a2 = lerp(p1, p2, t1, t2);
    let a3 = lerp(p2, p3, t2, t3);
    let b1 = lerp(a1, a2, t0, t2);
    let b2 = lerp(a2, a3, t1, t3);
    lerp(b1, b2, t1, t2)
}

/// `count` points evenly spaced by arc length along a polyline, each with the
/// heading (yaw, rad) of the polyline there.
pub(crate) fn sample_by_arc_length(polyline: &[[f64; 2]], count: usize) -> Vec<([f64; 2], f64)> {
    let mut cumulative = vec![0.0];
    for w in polyline.windows(2) {
        cumulative.push(cumulative.last().copied().unwrap_or(0.0) + distance(w[0], w[1]));
    }
    let total = cumulative.last().copied().unwrap_or(0.0);
    let heading_of = |i: usize| {
        let (a, b) = (polyline[i], polyline[i + 1]);
        (b[1] - a[1]).atan2(b[0] - a[0])
    };
    (0..count)
        .map(|k| {
            let s = if count > 1 { total * k as f64 / (count - 1) as f64 } else { 0.0 };
            let i = cumulative.partition_point(|&c| c <= s).saturating_sub(1).min(polyline.len().saturating_sub(2));
            if polyline.len() < 2 {
                return (polyline.first().copied().unwrap_or([0.0; 2]), 0.0);
            }
            let seg = cumulative[i + 1] - cumulative[i];
            let w = if seg > 0.0 { ((s - cumulative[i]) / seg).clamp(0.0, 1.0) } else { 0.0 };
            let (a, b) = (polyline[i], polyline[i + 1]);
            ([a[0] + w * (b[0] - a[0]), a[1] + w * (b[1] - a[1])], heading_of(i))
        })
        .collect()
}

/// A level pose at `position` facing `yaw`: x forward, y left, z up.
pub(crate) fn level_pose(position: [f64; 3], yaw: f64) -> Transform {
    let (c, s) = (yaw.cos(), yaw.sin());
    Transform::from_rows([[c, -s, 0.0, position[0]], [s, c, 0.0, position[1]], [0.0, 0.0, 1.0, position[2]]])
}

/// LiDAR frame → camera optical frame (x right, y down, z forward) for a camera
/// at `offset` in the LiDAR frame, its axis tilted down by `pitch_down` (rad).
pub(crate) fn camera_mount(offset: [f64; 3], pitch_down: f64) -> Transform {
    // Columns: where the optical x, y, z axes point in the LiDAR frame before
    // the tilt (−y, −z, x); `new` takes rows.
    let optical = Matrix3::new(0.0, 0.0, 1.0, -1.0, 0.0, 0.0, 0.0, -1.0, 0.0);
    // Tilting about the LiDAR y axis by +pitch turns forward (x) towards down (-z).
    let (c, s) = (pitch_down.cos(), pitch_down.sin());
    let tilt = Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c);
    Transform::new(tilt * optical, offset.into())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn curve_passes_through_control_points_and_samples_are_even() {
        let control = [[0.0, 0.0], [10.0, 0.0], [12.0, 5.0], [20.0, 6.0]];
        let curve = smooth_curve(&control, 0.2);
        for c in control {
            assert!(curve.iter().any(|p| distance(*p, c) < 1e-9), "{c:?}");
        }
        let samples = sample_by_arc_length(&curve, 11);
        assert_eq!(samples.len(), 11);
        assert!(distance(samples[0].0, control[0]) < 1e-9);
        assert!(distance(samples[10].0, control[3]) < 1e-6);
        let gaps: Vec<f64> = samples.windows(2).map(|w| distance(w[0].0, w[1].0)).collect();
        let (lo, hi) = gaps.iter().fold((f64::INFINITY, 0.0f64), |(a, b), &g| (a.min(g), b.max(g)));
        // Chords across bends are a little shorter than the arc between samples.
        assert!(hi - lo < 0.15, "{gaps:?}");
        assert!(samples[0].1.abs() < 0.05);
    }

    #[test]
    fn camera_looks_forward_and_slightly_down() {
        let mount = camera_mount([0.1, 0.0, -0.2], 10f64.to_radians());
        // The optical axis (z) in the LiDAR frame.
        let axis = mount.rotation().column(2);
        assert!(axis[0] > 0.98 && axis[2] < -0.17 && axis[2] > -0.18);
        // Optical x is to the right (LiDAR -y), optical y points down-ish.
        assert!((mount.rotation()[(1, 0)] + 1.0).abs() < 1e-12);
        assert!(mount.rotation()[(2, 1)] < -0.98);
        let id = mount.compose(&mount.inverse());
        assert!((id.rotation()[(0, 0)] - 1.0).abs() < 1e-12 && id.rotation()[(0, 1)].abs() < 1e-12);
    }
}
