//! Helpers shared by the integration tests of mlmap-datasets; each test binary uses a part.
#![allow(dead_code)]

pub mod bag_writer;
pub mod ros_messages;
