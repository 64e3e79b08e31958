//! Walks the node structure of a `.bt` / `.ot` body without building a tree. liboctomap's
//! readers trust their input: they recurse as deep as the bits say and keep going past
//! the end of the data, so a truncated or random file could crash them. Here such a
//! file becomes an error before liboctomap sees it.

/// Depth of the finest voxels; liboctomap's trees have exactly 16 levels below the root.
const TREE_DEPTH: u8 = 16;

/// Bytes of one node's value in an `.ot` file: a `f32` log-odds, plus `r g b` for a
/// ColorOcTree.
pub(crate) const OCTREE_VALUE_BYTES: usize = 4;
pub(crate) const COLOR_OCTREE_VALUE_BYTES: usize = 7;

/// Number of nodes (root included) a `.bt` body encodes. Each inner node is two bytes,
/// two bits per child: 00 absent, 01 free leaf, 10 occupied leaf, 11 inner node whose own
/// two bytes follow, in child order, depth first.
pub(crate) fn count_binary_nodes(body: &[u8]) -> Result<usize, String> {
    let mut walk = Walk::new(body);
    walk.nodes = 1;
    walk.binary_node(0)?;
    Ok(walk.nodes)
}

/// Number of nodes (root included) an `.ot` body encodes. Each node is its value, then a
/// byte with one bit per existing child; the children follow, depth first.
pub(crate) fn count_full_nodes(body: &[u8], value_bytes: usize) -> Result<usize, String> {
    let mut walk = Walk::new(body);
    walk.full_node(0, value_bytes)?;
    Ok(walk.nodes)
}

struct Walk<'a> {
    body: &'a [u8],
    position: usize,
    nodes: usize,
}

impl<'a> Walk<'a> {
    fn new(body: &'a [u8]) -> Self {
        Walk { body, position: 0, nodes: 0 }
    }

    fn take(&mut self, length: usize, depth: u8) -> Result<&'a [u8], String> {
        let record = self.body.get(self.position..self.position + length).ok_or_else(|| {
            format!("the tree data ends at byte {} of a node at depth {depth} (file truncated?)", self.body.len())
        })?;
        self.position += length;
        Ok(record)
    }

    fn binary_node(&mut self, depth: u8) -> Result<(), String> {
        let record = self.take(2, depth)?;
        let child_codes = u16::from_le_bytes([record[0], record[1]]);
        let child_depth = depth + 1;
        let mut inner_children = 0;
        for child in 0..8 {
            match (child_codes >> (2 * child)) & 0b11 {
                0b00 => {}
                0b01 | 0b10 => self.nodes += 1,
                _ => {
                    if child_depth >= TREE_DEPTH {
                        return Err(too_deep(child_depth + 1));
                    }
                    self.nodes += 1;
                    inner_children += 1;
                }
            }
        }
        for _ in 0..inner_children {
            self.binary_node(child_depth)?;
        }
        Ok(())
    }

    fn full_node(&mut self, depth: u8, value_bytes: usize) -> Result<(), String> {
        self.nodes += 1;
        let record = self.take(value_bytes + 1, depth)?;
        let log_odds = f32::from_le_bytes([record[0], record[1], record[2], record[3]]);
        if !log_odds.is_finite() {
            return Err(format!("node {} at depth {depth} has log-odds {log_odds}", self.nodes));
        }
        let children = record[value_bytes];
        if children != 0 && depth >= TREE_DEPTH {
            return Err(too_deep(depth + 1));
        }
        for _ in 0..children.count_ones() {
            self.full_node(depth + 1, value_bytes)?;
        }
        Ok(())
    }
}

fn too_deep(depth: u8) -> String {
    format!("the tree data has a node at depth {depth}, deeper than liboctomap's {TREE_DEPTH} levels")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_a_binary_body() {
        // Root: child 0 free, child 1 occupied, child 2 inner; the inner child has two
        // free children (0 and 7).
        let body = [0b0011_1001, 0b0000_0000, 0b0000_0001, 0b0100_0000];
        assert_eq!(count_binary_nodes(&body), Ok(1 + 3 + 2));
    }

    #[test]
    fn counts_a_full_body() {
        let free = (-2.0_f32).to_le_bytes();
        let mut body = Vec::new();
        body.extend_from_slice(&free);
        body.push(0b1000_0001); // root with children 0 and 7
        for _ in 0..2 {
            body.extend_from_slice(&free);
            body.push(0);
        }
        assert_eq!(count_full_nodes(&body, OCTREE_VALUE_BYTES), Ok(3));
    }

    #[test]
    fn rejects_truncated_bodies() {
        let error = count_binary_nodes(&[0xff, 0xff, 0x00]).unwrap_err();
        assert!(error.contains("truncated"), "{error}");
        let error = count_full_nodes(&[0, 0, 0, 0], OCTREE_VALUE_BYTES).unwrap_err();
        assert!(error.contains("truncated"), "{error}");
    }

    #[test]
    fn rejects_nodes_below_the_finest_depth() {
        // All children inner, forever: liboctomap would recurse until the data ran out.
        let error = count_binary_nodes(&[0xff; 4096]).unwrap_err();
        assert!(error.contains("depth 17"), "{error}");
        let mut chain = Vec::new();
        for _ in 0..20 {
            chain.extend_from_slice(&0.0_f32.to_le_bytes());
            chain.push(1);
        }
        let error = count_full_nodes(&chain, OCTREE_VALUE_BYTES).unwrap_err();
        assert!(error.contains("depth 17"), "{error}");
    }

    #[test]
    fn rejects_non_finite_log_odds() {
        let mut body = f32::NAN.to_le_bytes().to_vec();
        body.push(0);
        assert!(count_full_nodes(&body, OCTREE_VALUE_BYTES).is_err());
    }
}
