//! The simulation core: plain Rust over glam, with no Bevy (it builds and is tested with
//! `--no-default-features`). With the `app` feature its settings types also derive `Reflect`,
//! so the Bevy resources hold them unchanged.
//!
//! | module | what |
//! |---|---|
//! | [`fluid`] | the particle store, neighbour grid, kernels, WCSPH and PBF, the substep stages |
//! | [`walls`] | walls and domain: lookups, the kernel share they hide, swept collision |
//! | [`physics`] | every setting the solver reads, with its bounds; presets and materials |
//! | [`scene`] | the scene file model, its checks, and the emitters and sinks |
//! | [`maze`] | the maze generators, their statistics and layout (nothing of fluids) |
//! | [`catalog`] | the scenes known by name: built-ins and the pour scene through a maze |
//! | [`simulation`] | a whole scene stepped without Bevy |
//! | [`tools`] | what the pointer does to the water |
//! | [`settings`] | declaring settings with one set of bounds |
//! | [`geom`], [`quadtree`], [`reference`] | rectangles, the quadtree the benchmark compares, published data |

pub mod catalog;
pub mod fluid;
pub mod geom;
pub mod maze;
pub mod physics;
pub mod quadtree;
pub mod reference;
pub mod scene;
pub mod settings;
pub mod simulation;
pub mod tools;
pub mod walls;
