//! The pointer: which tool the held buttons ask for, at the pointer's place in the world, sent
//! as [`UseTool`] messages for the tool plugin to apply. Runs after egui has read the frame's
//! input, and not at all while the pointer is over the panel.

use crate::plugins::tool_plugin::UseTool;
use crate::sim::tools::Tool;
use crate::view::MainCamera;
use bevy::ecs::system::SystemParam;
use bevy::input::mouse::AccumulatedMouseScroll;
use bevy::prelude::*;
use bevy::window::PrimaryWindow;

/// The pointer, as the panel lists it.
pub const POINTER: [(&str, &str); 5] = [
    ("left drag", "push the water along"),
    ("shift + left", "pull water to the pointer"),
    ("right button", "pour water"),
    ("middle / ctrl + left", "erase water"),
    ("wheel", "brush size"),
];

/// The pointer brush.
#[derive(Resource, Debug)]
pub struct Brush {
    /// Radius (m, 0.02..=1). Default: `0.12`.
    pub radius: f32,
    /// Water poured per second while the right button is held (particles/s). Default: `1500`.
    pub pour_rate: f32,
    /// Where the pointer was last frame, for the push's velocity.
    last: Option<Vec2>,
}

impl Default for Brush {
    fn default() -> Self {
        Self { radius: 0.12, pour_rate: 1500.0, last: None }
    }
}

/// The buttons and modifiers held this frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Held {
    /// Left button.
    pub left: bool,
    /// Right button.
    pub right: bool,
    /// Middle button.
    pub middle: bool,
    /// Either shift key.
    pub shift: bool,
    /// Either control key.
    pub ctrl: bool,
}

/// The tools `held` asks for at `at`: erase (middle, or ctrl + left), pull (shift + left) or push
/// (left, at the pointer's velocity since `last` over `real_dt`), and pour (right, for `sim_dt`
/// of simulated time, so nothing pours while paused).
pub fn tools_for(held: Held, at: Vec2, last: Option<Vec2>, brush: &Brush, real_dt: f32, sim_dt: f32) -> Vec<Tool> {
    let radius = brush.radius;
    let mut tools = Vec::new();
    if held.middle || (held.left && held.ctrl) {
        tools.push(Tool::Erase { at, radius });
    } else if held.left && held.shift {
        tools.push(Tool::Pull { at, radius });
    } else if held.left
        && let Some(last) = last.filter(|_| real_dt > 0.0)
    {
        tools.push(Tool::Push { at, radius, velocity: (at - last) / real_dt });
    }
    if held.right {
        tools.push(Tool::Pour { at, radius, rate: brush.pour_rate, seconds: sim_dt });
    }
    tools
}

#[derive(SystemParam)]
pub(super) struct PointerParams<'w, 's> {
    buttons: Res<'w, ButtonInput<MouseButton>>,
    keys: Res<'w, ButtonInput<KeyCode>>,
    scroll: Res<'w, AccumulatedMouseScroll>,
    window: Single<'w, 's, &'static Window, With<PrimaryWindow>>,
    camera: Single<'w, 's, (&'static Camera, &'static GlobalTransform), With<MainCamera>>,
    time: Res<'w, Time<Virtual>>,
    real: Res<'w, Time<Real>>,
    brush: ResMut<'w, Brush>,
    uses: MessageWriter<'w, UseTool>,
    gizmos: Gizmos<'w, 's>,
}

/// Sends the frame's tool uses; the wheel sizes the brush, drawn as a circle at the pointer.
pub(super) fn pointer(mut p: PointerParams) {
    let (camera, transform) = *p.camera;
    let Some(at) = p.window.cursor_position().and_then(|c| camera.viewport_to_world_2d(transform, c).ok()) else {
        p.brush.last = None;
        return;
    };
    if p.scroll.delta.y != 0.0 {
        p.brush.radius = (p.brush.radius * 1.1f32.powf(p.scroll.delta.y.clamp(-10.0, 10.0))).clamp(0.02, 1.0);
    }
    p.gizmos.circle_2d(at, p.brush.radius, Color::srgba(1.0, 1.0, 1.0, 0.35));
    let held = Held {
        left: p.buttons.pressed(MouseButton::Left),
        right: p.buttons.pressed(MouseButton::Right),
        middle: p.buttons.pressed(MouseButton::Middle),
        shift: p.keys.any_pressed([KeyCode::ShiftLeft, KeyCode::ShiftRight]),
        ctrl: p.keys.any_pressed([KeyCode::ControlLeft, KeyCode::ControlRight]),
    };
    let last = p.brush.last.replace(at);
    for tool in tools_for(held, at, last, &p.brush, p.real.delta_secs(), p.time.delta_secs()) {
        p.uses.write(UseTool(tool));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_buttons_pick_the_tools_the_help_lists() {
        let brush = Brush::default();
        let at = Vec2::new(1.0, 2.0);
        let last = Some(Vec2::new(0.9, 2.0));
        let pick = |held: Held| tools_for(held, at, last, &brush, 0.02, 1.0 / 60.0);
        let radius = brush.radius;
        assert_eq!(pick(Held::default()), []);
        assert_eq!(pick(Held { middle: true, ..default() }), [Tool::Erase { at, radius }]);
        assert_eq!(pick(Held { left: true, ctrl: true, ..default() }), [Tool::Erase { at, radius }]);
        assert_eq!(pick(Held { left: true, shift: true, ..default() }), [Tool::Pull { at, radius }]);
        let push = pick(Held { left: true, ..default() });
        let Tool::Push { velocity, .. } = push[0] else { panic!("{push:?}") };
        assert!((velocity - Vec2::new(5.0, 0.0)).length() < 1e-4, "0.1 m in 0.02 s: {velocity}");
        let both = pick(Held { left: true, right: true, ..default() });
        assert!(matches!(both[..], [Tool::Push { .. }, Tool::Pour { seconds, .. }] if seconds == 1.0 / 60.0));
        // No push before the pointer has moved from somewhere, nor over a zero-length frame.
        assert_eq!(tools_for(Held { left: true, ..default() }, at, None, &brush, 0.02, 0.0), []);
        assert_eq!(tools_for(Held { left: true, ..default() }, at, last, &brush, 0.0, 0.0), []);
    }
}
