//! Play: what a player does with the world, Bevy-free under thin plugins. The sandbox's edits
//! and their undo ([`sandbox`]) and the share codes that carry a maze to anyone ([`code`]).

pub mod code;
pub mod sandbox;
