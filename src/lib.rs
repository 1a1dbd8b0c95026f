//! mazeflow: water-like SPH fluid poured through procedurally generated mazes.
//!
//! | module | what |
//! |---|---|
//! | [`sim`] | the Bevy-free simulation core: the fluid, walls, physics settings, scenes, mazes |
//! | [`trade`] | the speed/accuracy sweep behind `mazeflow trade`, on the core |
//! | [`plugins`] | the Bevy plugins over the core, gathered in `MazeflowPlugins` (feature `app`) |
//! | [`view`] | `ViewPlugin`: camera, wall sprites, the water and the debug view (feature `app`) |
//! | [`ui`] | `UiPlugin`: the egui panel, keys and pointer tools (feature `app`) |
//! | [`demo`] | the windowed demo (feature `app`) |
//! | [`headless`] | the window-less runner behind `mazeflow headless` (feature `app`) |
//! | [`soak`] | a long run with regenerations, checked every frame: `mazeflow soak` (feature `app`) |
//! | [`cli`] | the command line (feature `app`) |
//! | [`web`] | the browser build's status line to its page (feature `app`) |
#![warn(missing_docs)]

pub mod sim;
pub mod trade;

#[cfg(feature = "app")]
pub mod cli;
#[cfg(feature = "app")]
pub mod demo;
#[cfg(feature = "app")]
pub mod headless;
#[cfg(feature = "app")]
pub mod plugins;
#[cfg(feature = "app")]
pub mod soak;
#[cfg(feature = "app")]
pub mod ui;
#[cfg(feature = "app")]
pub mod view;
#[cfg(feature = "app")]
pub mod web;
