//! mlmap-semantic
