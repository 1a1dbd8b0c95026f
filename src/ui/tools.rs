//! The toolbar's tools: what the left button (or one finger) does, picked with keys 1–9 or the
//! panel's buttons.

use crate::sim::play::level::LevelTool;
use bevy::prelude::*;

/// A tool of the toolbar.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum ToolKind {
    /// Drag the water along (with shift: pull it in).
    #[default]
    Stir,
    /// Pour water under the pointer.
    Pour,
    /// Remove the water under the brush.
    EraseWater,
    /// Click a maze wall to remove it, or an empty slot to restore one.
    ToggleWall,
    /// Drag a rectangle to draw a wall.
    DrawWall,
    /// Cut away the walls under the brush.
    EraseWalls,
    /// Drag the source where the water comes from.
    MoveSource,
    /// Drag the drain where the water leaves.
    MoveDrain,
    /// Drag to move the view.
    Pan,
}

impl ToolKind {
    /// Every tool, in the toolbar's order: key 1 is the first.
    pub const ALL: [ToolKind; 9] = [
        Self::Stir,
        Self::Pour,
        Self::EraseWater,
        Self::ToggleWall,
        Self::DrawWall,
        Self::EraseWalls,
        Self::MoveSource,
        Self::MoveDrain,
        Self::Pan,
    ];

    /// The digit key that picks it.
    pub fn key(self) -> KeyCode {
        const KEYS: [KeyCode; 9] = [
            KeyCode::Digit1,
            KeyCode::Digit2,
            KeyCode::Digit3,
            KeyCode::Digit4,
            KeyCode::Digit5,
            KeyCode::Digit6,
            KeyCode::Digit7,
            KeyCode::Digit8,
            KeyCode::Digit9,
        ];
        KEYS[self.index()]
    }

    /// Its place in [`Self::ALL`].
    pub fn index(self) -> usize {
        Self::ALL.iter().position(|&t| t == self).unwrap_or(0)
    }

    /// A short name, for the toolbar's button and the label at the pointer.
    pub fn name(self) -> &'static str {
        match self {
            Self::Stir => "stir",
            Self::Pour => "pour",
            Self::EraseWater => "erase water",
            Self::ToggleWall => "toggle wall",
            Self::DrawWall => "draw wall",
            Self::EraseWalls => "erase walls",
            Self::MoveSource => "move source",
            Self::MoveDrain => "move drain",
            Self::Pan => "pan",
        }
    }

    /// What a click or drag does with it, for the toolbar's tooltip.
    pub fn tip(self) -> &'static str {
        match self {
            Self::Stir => "Drag to push the water along; with shift, pull it toward the pointer.",
            Self::Pour => "Hold to pour water under the pointer (while the simulation runs).",
            Self::EraseWater => "Hold to remove the water under the brush.",
            Self::ToggleWall => "Click a maze wall to remove it, or an empty slot to restore it (the border too).",
            Self::DrawWall => {
                "Drag a rectangle to draw a wall, snapped to the particle spacing; a thin drag draws a wall line."
            }
            Self::EraseWalls => "Drag to cut away the walls under the square brush (the domain's edges stay).",
            Self::MoveSource => "Drag to move the source, where the water comes in.",
            Self::MoveDrain => "Drag to move the drain, where the water leaves.",
            Self::Pan => "Drag to move the view (zoom with ctrl + wheel or a pinch).",
        }
    }

    /// The level tool it is, which a level may forbid (`None`: panning, always allowed).
    pub fn level_tool(self) -> Option<LevelTool> {
        Some(match self {
            Self::Stir => LevelTool::Stir,
            Self::Pour => LevelTool::Pour,
            Self::EraseWater => LevelTool::EraseWater,
            Self::ToggleWall => LevelTool::Toggle,
            Self::DrawWall => LevelTool::Draw,
            Self::EraseWalls => LevelTool::EraseWalls,
            Self::MoveSource => LevelTool::MoveSource,
            Self::MoveDrain => LevelTool::MoveDrain,
            Self::Pan => return None,
        })
    }

    /// Whether `allowed` (a level's tools; `None`: all) lets it be used.
    pub fn allowed(self, allowed: Option<&[LevelTool]>) -> bool {
        match (self.level_tool(), allowed) {
            (Some(t), Some(list)) => list.contains(&t),
            _ => true,
        }
    }

    /// Whether it works on the water (and acts every frame it is held) rather than the world.
    pub fn on_water(self) -> bool {
        matches!(self, Self::Stir | Self::Pour | Self::EraseWater)
    }
}

/// The tool the left button uses now.
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq, Eq, Deref, DerefMut)]
pub struct ActiveTool(pub ToolKind);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_tool_has_its_own_key_in_order() {
        let keys: Vec<KeyCode> = ToolKind::ALL.iter().map(|t| t.key()).collect();
        assert_eq!(keys[0], KeyCode::Digit1);
        assert_eq!(keys[8], KeyCode::Digit9);
        for (k, t) in ToolKind::ALL.iter().enumerate() {
            assert_eq!(t.index(), k);
            assert!(!t.name().is_empty() && t.tip().ends_with('.'));
        }
    }
}
