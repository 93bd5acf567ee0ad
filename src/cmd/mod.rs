//! One module per command.

pub mod bench;
pub mod collide;
pub mod info;
pub mod run;
pub mod scene;
