//! The colour part of a [`ColorOcTree`].

use crate::error::Error;
use crate::ffi;
use crate::tree::ColorOcTree;

impl ColorOcTree {
    /// Sets the colour of the existing node containing `(x, y, z)` (a pruned leaf takes
    /// the colour as a whole). OctoMap colours only existing nodes, so set the node's
    /// log-odds (or insert a scan) first. Inner-node colours are averaged later, as with
    /// [`set_node_log_odds`](crate::Tree::set_node_log_odds).
    pub fn set_node_color(&mut self, x: f64, y: f64, z: f64, rgb: [u8; 3]) -> Result<(), Error> {
        if !(x.is_finite() && y.is_finite() && z.is_finite()) {
            return Err(Error::OutOfBounds { x, y, z });
        }
        let [r, g, b] = rgb;
        let colored = ffi::set_node_color(self.native_mut(), x, y, z, r, g, b)
            .map_err(|exception| Error::octomap("setting a node colour", exception))?;
        if !colored {
            return Err(Error::NoNodeAt { x, y, z });
        }
        self.mark_inner_nodes_stale();
        Ok(())
    }
}
