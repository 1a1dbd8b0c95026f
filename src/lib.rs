//! mazeflow: water-like SPH fluid poured through procedurally generated mazes.
//!
//! | module | what |
//! |---|---|
//! | [`sim`] | the Bevy-free core: kernels, spatial hash, WCSPH, walls, scenes |
//! | [`fluid`] | `FluidPlugin`: the core's stages as Bevy systems in a fixed-step substep loop |
//! | [`maze`] | `MazePlugin`: maze walls, regenerated on request while the water flows |
//! | [`scene`] | `ScenePlugin`: loads a scene into the world, runs its emitters and sinks |
//! | [`headless`] | the window-less runner behind `mazeflow headless` |
//! | [`demo`] | the windowed demo: `DefaultPlugins` plus the plugins above |
//! | [`render`] | `RenderPlugin`: camera, wall sprites, the water shader and the debug view |
//! | [`ui`] | `UiPlugin`: the egui panel, keys and pointer tools |
//! | [`trade`] | the speed/accuracy sweep behind `mazeflow trade` |
#![warn(missing_docs)]

pub mod demo;
pub mod fluid;
pub mod headless;
pub mod maze;
pub mod render;
pub mod scene;
pub mod sim;
pub mod trade;
pub mod ui;
