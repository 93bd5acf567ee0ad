//! One module per command.

pub mod analyze;
pub mod bench;
pub mod collide;
pub mod converge;
pub mod design;
pub mod export;
pub mod import;
pub mod info;
pub mod mesh;
pub mod predict;
pub mod run;
pub mod scene;
pub mod sweep;
