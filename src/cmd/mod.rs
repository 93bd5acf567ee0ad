//! One module per command.

pub mod analyze;
pub mod bench;
pub mod collide;
pub mod converge;
pub mod info;
pub mod predict;
pub mod run;
pub mod scene;
pub mod sweep;
