//! Semantics-based noise filtering of the projected labels.
//!
//! The paper removes geometric false positives (sky or buildings labelled
//! traversable) by ANDing the projected labels with a traversability image
//! derived from semantic segmentation. With "unknown" in play the AND is
//! applied only where the geometry gave a label:
//!
//! | geometric \ semantic | 1 | 0 | 255 (or other) |
//! |---|---|---|---|
//! | 1   | 1 | 0 | 255 |
//! | 0   | 0 | 0 | 0   |
//! | 255 | 255 | 255 | 255 |
//!
//! A geometric 0 stays 0 whatever the semantics say; a geometric 1 survives
//! only if the semantics confirm it.

use crate::error::{require_len, Result};
use crate::projection::{TRAVERSABLE, UNKNOWN, UNTRAVERSABLE};

/// The filtered labels of one frame; both images must have the same size.
pub fn and_with_semantic_traversability(geometric: &[u8], semantic: &[u8]) -> Result<Vec<u8>> {
    require_len("semantic traversability image", geometric.len(), semantic.len())?;
    Ok(geometric
        .iter()
        .zip(semantic)
        .map(|(&g, &s)| match (g, s) {
            (TRAVERSABLE, TRAVERSABLE) => TRAVERSABLE,
            (TRAVERSABLE, UNTRAVERSABLE) => UNTRAVERSABLE,
            (UNTRAVERSABLE, _) => UNTRAVERSABLE,
            _ => UNKNOWN,
        })
        .collect())
}

/// A semantic traversability image from per-pixel class ids: 1 for ids in
/// `traversable`, 0 for ids in `untraversable`, 255 for every other id.
pub fn semantic_traversability(class_ids: &[u32], traversable: &[u32], untraversable: &[u32]) -> Vec<u8> {
    class_ids
        .iter()
        .map(|id| {
            if traversable.contains(id) {
                TRAVERSABLE
            } else if untraversable.contains(id) {
                UNTRAVERSABLE
            } else {
                UNKNOWN
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn and_follows_the_table() {
        let g = [1, 1, 1, 0, 0, 0, 255, 255, 255];
        let s = [1, 0, 255, 1, 0, 255, 1, 0, 255];
        let out = and_with_semantic_traversability(&g, &s).unwrap();
        assert_eq!(out, vec![1, 0, 255, 0, 0, 0, 255, 255, 255]);
        assert!(and_with_semantic_traversability(&g, &s[..3]).is_err());
    }

    #[test]
    fn class_ids_map_to_labels() {
        let out = semantic_traversability(&[7, 11, 23, 0], &[7], &[11, 23]);
        assert_eq!(out, vec![1, 0, 0, 255]);
    }
}
