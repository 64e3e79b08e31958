//! mlmap-datasets: readers that turn files on disk into [`mlmap_core::Scan`]s.
