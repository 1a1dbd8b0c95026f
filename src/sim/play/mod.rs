//! Play: what a player does with the world, Bevy-free under thin plugins. The sandbox's edits
//! and their undo ([`sandbox`]), the share codes that carry a maze to anyone ([`code`]), levels
//! with goals, limits and stars ([`level`]) and their pack ([`pack`]), the daily maze
//! ([`daily`]), a session of inputs stepped with a level's rules ([`session`]) and the replays
//! that prove a score ([`replay`]).

pub mod code;
pub mod daily;
pub mod level;
pub mod pack;
pub mod replay;
pub mod sandbox;
pub mod session;
