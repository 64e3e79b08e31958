//! One marker topic kept up to date incrementally: the drawn cells of every
//! block, grouped in tiles, each tile one marker. After a scan, only the
//! blocks it touched are read again (under the map lock, by the server with
//! [`crate::drawings::block_cells`]); building the markers of the tiles that
//! changed happens outside it ([`LiveDrawing::update`]), and a tile whose
//! cubes and colours came out as last sent is not sent again.
//!
//! Colour scales (variance, mean, height) only widen, by a quarter of their
//! span past what is drawn, so most scans leave them alone; when one must
//! widen, every tile of that drawing is sent again, the other drawings not.

use std::collections::{BTreeMap, BTreeSet};

use mlmap_core::rng::mix;
use mlmap_core::{BlockKey, Map};

use crate::drawings::{extent, Drawing, DrawnCell, ScaleKind};
use crate::markers::{tile_marker, Cubes, TILE_BLOCKS};
use crate::msg::visualization_msgs::MarkerArray;

/// A drawn cell as kept between updates: centre (f32 is enough to draw) and value.
type Kept = ([f32; 3], f32);

#[derive(Default)]
struct Tile {
    id: i32,
    blocks: BTreeMap<BlockKey, Vec<Kept>>,
    /// The extent of its values, `None` when it draws nothing.
    extent: Option<(f64, f64)>,
    /// Shown by subscribers (an empty tile sent once as DELETE is not).
    shown: bool,
    /// Hash of the cubes last sent (positions, 8-bit colours).
    sent: u64,
}

/// One incrementally drawn marker topic.
pub struct LiveDrawing {
    pub layer: String,
    pub drawing: Drawing,
    tiles: BTreeMap<[i32; 3], Tile>,
    next_id: i32,
    /// The scale the shown colours use.
    scale: Option<(f64, f64)>,
    /// A scale set by the configuration (occupancy heights `min_z < max_z`).
    fixed: Option<(f64, f64)>,
}

fn tile_of(key: BlockKey) -> [i32; 3] {
    let c = key.coord().0;
    [c[0].div_euclid(TILE_BLOCKS), c[1].div_euclid(TILE_BLOCKS), c[2].div_euclid(TILE_BLOCKS)]
}

/// The scale to draw `extent` on, when `current` cannot: widened past it by a
/// quarter of the span, so that the next few scans fit.
fn widened(kind: ScaleKind, current: Option<(f64, f64)>, extent: (f64, f64)) -> Option<(f64, f64)> {
    if kind == ScaleKind::None {
        return current.is_none().then_some((0.0, 1.0));
    }
    if current.is_some_and(|(lo, hi)| lo <= extent.0 && extent.1 <= hi) {
        return None;
    }
    let (lo, hi) = current.map_or(extent, |(lo, hi)| (lo.min(extent.0), hi.max(extent.1)));
    let pad = 0.25 * (hi - lo).max(f64::EPSILON * hi.abs().max(1.0));
    let lo = if kind == ScaleKind::FromZero { 0.0 } else { lo - pad };
    Some((lo, hi + pad))
}

impl LiveDrawing {
    pub fn new(layer: String, drawing: Drawing, z_range: (f64, f64)) -> Self {
        let fixed = (matches!(drawing, Drawing::Occupied) && z_range.0 < z_range.1).then_some(z_range);
        LiveDrawing { layer, drawing, tiles: BTreeMap::new(), next_id: 0, scale: fixed, fixed }
    }

    /// Every block this drawing's layer has, for a full redraw.
    pub fn all_blocks(&self, map: &Map) -> Vec<BlockKey> {
        let (_, grid) = map.layer(&self.layer).expect("topic of a map layer");
        let mut keys: BTreeSet<BlockKey> = grid.sorted_keys().into_iter().collect();
        keys.extend(self.tiles.values().flat_map(|t| t.blocks.keys().copied()));
        keys.into_iter().collect()
    }

    /// Takes new cells in; returns the markers of the tiles that changed, or
    /// of every tile when `all` is set or the colour scale had to widen.
    pub fn update(
        &mut self,
        cells: Vec<(BlockKey, Vec<DrawnCell>)>,
        all: bool,
        resolution: f64,
        frame: &str,
        stamp: rosrust::Time,
    ) -> MarkerArray {
        let mut changed: BTreeSet<[i32; 3]> = BTreeSet::new();
        for (key, drawn) in cells {
            let kept: Vec<Kept> =
                drawn.into_iter().map(|(p, v)| ([p[0] as f32, p[1] as f32, p[2] as f32], v)).collect();
            let t = tile_of(key);
            let tile = self.tiles.entry(t).or_insert_with(|| {
                self.next_id += 1;
                Tile { id: self.next_id, ..Default::default() }
            });
            let had = tile.blocks.contains_key(&key);
            if kept.is_empty() && !had {
                continue;
            }
            if kept.is_empty() {
                tile.blocks.remove(&key);
            } else {
                tile.blocks.insert(key, kept);
            }
            changed.insert(t);
        }
        let kind = self.drawing.scale_kind();
        for t in &changed {
            let tile = self.tiles.get_mut(t).expect("changed tile exists");
            tile.extent = extent(kind, tile.blocks.values().flatten().map(|c| c.1));
        }
        let mut rescaled = false;
        if self.fixed.is_none() {
            let whole = self.tiles.values().filter_map(|t| t.extent).reduce(|a, b| (a.0.min(b.0), a.1.max(b.1)));
            if let Some(new) = whole.and_then(|e| widened(kind, self.scale, e)) {
                rescaled = self.scale.is_some();
                self.scale = Some(new);
            }
        }
        let scale = self.scale.unwrap_or((0.0, 1.0));
        let forced = all || rescaled;
        let send: Vec<[i32; 3]> = if forced {
            self.tiles.iter().filter(|(t, tile)| tile.shown || changed.contains(*t)).map(|(t, _)| *t).collect()
        } else {
            changed.into_iter().collect()
        };
        let markers = send
            .into_iter()
            .filter_map(|t| {
                let tile = self.tiles.get_mut(&t).expect("tile exists");
                let cubes: Cubes = tile
                    .blocks
                    .values()
                    .flatten()
                    .map(|(p, v)| ([p[0] as f64, p[1] as f64, p[2] as f64], self.drawing.colour(*v, scale)))
                    .collect();
                let hash = cubes_hash(&cubes);
                // An empty tile nobody was shown needs no DELETE; an unchanged one no resend.
                let send = (tile.shown || !cubes.is_empty()) && (forced || hash != tile.sent);
                (tile.shown, tile.sent) = (!cubes.is_empty(), hash);
                send.then(|| tile_marker(tile.id, &cubes, resolution, frame, stamp))
            })
            .collect();
        MarkerArray { markers }
    }

    /// Forgets every cell; returns the DELETEs of the tiles shown.
    pub fn clear(&mut self, resolution: f64, frame: &str, stamp: rosrust::Time) -> MarkerArray {
        let markers =
            self.tiles.values().filter(|t| t.shown).map(|t| tile_marker(t.id, &[], resolution, frame, stamp)).collect();
        for t in self.tiles.values_mut() {
            (t.blocks, t.extent, t.shown, t.sent) = (BTreeMap::new(), None, false, 0);
        }
        self.scale = self.fixed;
        MarkerArray { markers }
    }
}

/// What a display would show of `cubes`: positions and colours at 8 bits.
fn cubes_hash(cubes: &Cubes) -> u64 {
    cubes.iter().fold(cubes.len() as u64, |h, (p, c)| {
        let rgba = c.map(|v| (v * 255.0).round() as u8);
        let h = mix(h ^ (p[0] as f32).to_bits() as u64 ^ ((p[1] as f32).to_bits() as u64) << 32);
        mix(h ^ (p[2] as f32).to_bits() as u64 ^ (u32::from_le_bytes(rgba) as u64) << 32)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scales_widen_past_what_is_drawn_and_only_when_needed() {
        let s = widened(ScaleKind::FromZero, None, (0.0, 0.4)).unwrap();
        assert_eq!(s, (0.0, 0.5));
        assert_eq!(widened(ScaleKind::FromZero, Some(s), (0.0, 0.45)), None);
        assert_eq!(widened(ScaleKind::FromZero, Some(s), (0.0, 0.6)), Some((0.0, 0.75)));
        let r = widened(ScaleKind::Range, None, (1.0, 3.0)).unwrap();
        assert!(r.0 < 1.0 && r.1 > 3.0, "{r:?}");
        assert_eq!(widened(ScaleKind::None, None, (4.0, 9.0)), Some((0.0, 1.0)));
        assert_eq!(widened(ScaleKind::None, Some((0.0, 1.0)), (4.0, 9.0)), None);
    }
}
