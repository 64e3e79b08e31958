//! Evaluation protocols (design.md §6): point-query mIoU, traversability IoU
//! by image reprojection or by point query, and voxel IoU against a
//! ground-truth grid.
mod binary;
mod confusion;
mod dataset_table;
mod occupancy;
mod points;
mod reprojection;
mod synthetic_truth;
mod voxel;

pub use binary::{BinaryIou, IouRow};
pub use dataset_table::{traversability_table, voxel_table};
pub use occupancy::{
    count_ghosts, eval_occupancy, eval_occupancy_map, eval_occupancy_octree, run_occupancy_cli, ClassMetrics,
    GhostCount, OccupancyEvaluation,
};
pub use points::{
    eval_points, eval_points_with, map_and_eval_points, map_and_eval_source, ClassScore, Confusion, OnlineScores,
    PointEvaluation, PointOptions, Protocol, Scores,
};
pub use reprojection::{eval_reprojection, eval_traversability_points, TraversabilityTable};
pub use synthetic_truth::{synthetic_truth, SyntheticTruth};
pub use voxel::{cell_truth, eval_voxels, last_network_call, mean_variance, CellTruth, VoxelEvaluation};
