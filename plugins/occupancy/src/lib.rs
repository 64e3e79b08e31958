//! mlmap-occupancy
