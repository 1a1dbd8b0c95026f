//! The pointer, mouse or finger: the active tool at the pointer's place in the world, sent as
//! messages ([`UseTool`] for the water, [`WorldInput`] for the world), the view's zoom and pan,
//! and what a click will do drawn at the pointer. Runs after egui has read the frame's input, and
//! not at all while the pointer is over the panel.
//!
//! One finger is the left button. Two fingers pinch to zoom and drag to pan; ctrl + wheel zooms
//! and alt + drag pans with a mouse. The right button pours and the middle one (or ctrl + left)
//! erases water whatever the tool.

use super::tools::{ActiveTool, ToolKind};
use crate::plugins::sandbox_plugin::{SandboxState, WorldInput};
use crate::plugins::tool_plugin::UseTool;
use crate::sim::geom::Aabb;
use crate::sim::maze::edits::Edit;
use crate::sim::play::sandbox::{Change, Input, Sandbox};
use crate::sim::scene::pour::POUR_SPACING;
use crate::sim::tools::Tool;
use crate::view::{MainCamera, ViewZoom};
use bevy::ecs::system::SystemParam;
use bevy::input::mouse::AccumulatedMouseScroll;
use bevy::input::touch::Touches;
use bevy::prelude::*;
use bevy::window::PrimaryWindow;

/// The mouse's shortcuts, as the panel lists them.
pub const POINTER: [(&str, &str); 7] = [
    ("left / one finger", "the active tool (1–9)"),
    ("shift + left", "pull water in (stir)"),
    ("right button", "pour water"),
    ("middle / ctrl + left", "erase water"),
    ("wheel", "brush size"),
    ("ctrl + wheel, pinch", "zoom"),
    ("alt + drag, two fingers, arrows", "pan"),
];

/// The thickness of a wall drawn as a line (m): the maze's own walls'.
pub const LINE: f32 = 2.0 * POUR_SPACING;

/// The pointer brush and the gesture in progress.
#[derive(Resource, Debug)]
pub struct Brush {
    /// Radius (m, 0.02..=1). Default: `0.12`.
    pub radius: f32,
    /// Water poured per second while pouring (particles/s). Default: `1500`.
    pub pour_rate: f32,
    /// Where the pointer was last frame, for the push's velocity.
    last: Option<Vec2>,
    /// Where the primary drag started and where it was last frame (world m).
    drag: Option<(Vec2, Vec2)>,
    /// The two fingers' screen positions last frame, for a pinch.
    pinch: Option<(Vec2, Vec2)>,
    /// Where the last erasure of walls was sent: a drag cuts again only half a brush on, so a
    /// stroke is a short list of squares, not one a frame.
    erased_at: Option<Vec2>,
}

impl Default for Brush {
    fn default() -> Self {
        Self { radius: 0.12, pour_rate: 1500.0, last: None, drag: None, pinch: None, erased_at: None }
    }
}

/// The buttons and modifiers held this frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Held {
    /// Left button, or one finger.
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

/// The water tools `held` asks for at `at` with `tool` active: erase (middle, ctrl + left, or
/// left with the eraser), pull (shift + left while stirring), push (left while stirring, at the
/// pointer's velocity since `last` over `real_dt`), and pour (right, or left with the pour tool,
/// for `sim_dt` of simulated time, so nothing pours while paused).
pub fn tools_for(
    held: Held,
    tool: ToolKind,
    at: Vec2,
    last: Option<Vec2>,
    brush: &Brush,
    real_dt: f32,
    sim_dt: f32,
) -> Vec<Tool> {
    let radius = brush.radius;
    let mut tools = Vec::new();
    let left = |t: ToolKind| held.left && !held.ctrl && tool == t;
    if held.middle || (held.left && held.ctrl) || left(ToolKind::EraseWater) {
        tools.push(Tool::Erase { at, radius });
    } else if left(ToolKind::Stir) && held.shift {
        tools.push(Tool::Pull { at, radius });
    } else if left(ToolKind::Stir)
        && let Some(last) = last.filter(|_| real_dt > 0.0)
    {
        tools.push(Tool::Push { at, radius, velocity: (at - last) / real_dt });
    }
    if held.right || left(ToolKind::Pour) {
        tools.push(Tool::Pour { at, radius, rate: brush.pour_rate, seconds: sim_dt });
    }
    tools
}

/// Where a primary gesture is this frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// It just began.
    Press,
    /// It goes on and moved.
    Drag,
    /// It just ended.
    Release,
}

/// The wall a drag from `start` to `end` draws: the rectangle they span, or a line of the maze's
/// wall thickness where the drag is thinner than that.
pub fn drawn_wall(start: Vec2, end: Vec2) -> Aabb {
    let mut r = Aabb::from_corners(start, end);
    for axis in 0..2 {
        if r.size()[axis] < LINE {
            let mid = 0.5 * (r.min[axis] + r.max[axis]);
            (r.min[axis], r.max[axis]) = (mid - 0.5 * LINE, mid + 0.5 * LINE);
        }
    }
    r
}

/// The square an erasure at `at` cuts with a brush of `radius`.
pub fn erased_square(at: Vec2, radius: f32) -> Aabb {
    Aabb { min: at - Vec2::splat(radius), max: at + Vec2::splat(radius) }
}

/// The world input `tool` makes in `phase` at `at` (the gesture began at `start`): a toggle on
/// press, a wall on release, an erasure or a move on press and as a stroke while dragging.
pub fn world_input(
    tool: ToolKind,
    phase: Phase,
    at: Vec2,
    start: Vec2,
    radius: f32,
    sandbox: &Sandbox,
) -> Option<Input> {
    let stroke = |c: Change| if phase == Phase::Press { Input::Change(c) } else { Input::Stroke(c) };
    match (tool, phase) {
        (ToolKind::ToggleWall, Phase::Press) => {
            sandbox.edge_at(at).map(|e| Input::Change(Change::Edit(Edit::Toggle(e))))
        }
        (ToolKind::DrawWall, Phase::Release) => Some(Input::Change(Change::Edit(Edit::Draw(drawn_wall(start, at))))),
        (ToolKind::EraseWalls, Phase::Press | Phase::Drag) => {
            Some(stroke(Change::Edit(Edit::Erase(erased_square(at, radius)))))
        }
        (ToolKind::MoveSource, Phase::Press | Phase::Drag) => Some(stroke(Change::MoveSource(at))),
        (ToolKind::MoveDrain, Phase::Press | Phase::Drag) => Some(stroke(Change::MoveDrain(at))),
        _ => None,
    }
}

#[derive(SystemParam)]
pub(super) struct PointerParams<'w, 's> {
    buttons: Res<'w, ButtonInput<MouseButton>>,
    keys: Res<'w, ButtonInput<KeyCode>>,
    scroll: Res<'w, AccumulatedMouseScroll>,
    touches: Res<'w, Touches>,
    window: Single<'w, 's, &'static Window, With<PrimaryWindow>>,
    camera: Single<'w, 's, (&'static Camera, &'static GlobalTransform), With<MainCamera>>,
    time: Res<'w, Time<Virtual>>,
    real: Res<'w, Time<Real>>,
    brush: ResMut<'w, Brush>,
    tool: Res<'w, ActiveTool>,
    zoom: ResMut<'w, ViewZoom>,
    sandbox: Option<Res<'w, SandboxState>>,
    uses: MessageWriter<'w, UseTool>,
    inputs: MessageWriter<'w, WorldInput>,
    gizmos: Gizmos<'w, 's>,
}

/// The primary pointer this frame: its screen position, whether it is down, and whether it
/// went down or came up this frame (a quick tap does both in one frame). One finger counts; two
/// make a pinch instead.
fn primary(p: &PointerParams) -> (Option<Vec2>, bool, bool, bool) {
    let fingers: Vec<_> = p.touches.iter().collect();
    if let [one] = fingers[..] {
        let down = p.touches.just_pressed(one.id());
        return (Some(one.position()), true, down, false);
    }
    if let Some(up) = p.touches.iter_just_released().next().filter(|_| fingers.is_empty()) {
        return (Some(up.position()), false, p.touches.just_pressed(up.id()), true);
    }
    if !fingers.is_empty() {
        return (None, false, false, false);
    }
    let b = &p.buttons;
    (
        p.window.cursor_position(),
        b.pressed(MouseButton::Left),
        b.just_pressed(MouseButton::Left),
        b.just_released(MouseButton::Left),
    )
}

/// Sends the frame's tool uses and world inputs, zooms and pans the view, and draws the brush,
/// the wall a click would toggle, the ghost of a wall being drawn and the sources' handles.
pub(super) fn pointer(mut p: PointerParams) {
    let (camera, transform) = *p.camera;
    let to_world = |c: Vec2| camera.viewport_to_world_2d(transform, c).ok();
    pinch(&mut p, &to_world);
    let (screen, down, pressed, released) = primary(&p);
    let Some(at) = screen.and_then(to_world) else {
        (p.brush.last, p.brush.drag) = (None, None);
        return;
    };
    let ctrl = p.keys.any_pressed([KeyCode::ControlLeft, KeyCode::ControlRight]);
    let alt = p.keys.any_pressed([KeyCode::AltLeft, KeyCode::AltRight]);
    if p.scroll.delta.y != 0.0 {
        let steps = p.scroll.delta.y.clamp(-10.0, 10.0);
        if ctrl {
            p.zoom.zoom_about(1.15f32.powf(steps), at);
        } else {
            p.brush.radius = (p.brush.radius * 1.1f32.powf(steps)).clamp(0.02, 1.0);
        }
    }
    let tool = p.tool.0;
    let panning = tool == ToolKind::Pan || alt;
    // The gesture: where it began, where it was last frame.
    let mut phases = Vec::new();
    if pressed {
        p.brush.drag = Some((at, at));
        phases.push(Phase::Press);
    }
    if released {
        phases.push(Phase::Release);
    } else if !pressed && down && p.brush.drag.is_some_and(|(_, last)| last != at) {
        phases.push(Phase::Drag);
    }
    let phase = phases.last().copied();
    let (start, last_at) = p.brush.drag.unwrap_or((at, at));
    if panning && down && phase == Some(Phase::Drag) {
        // The world stays under the finger: the view moves the other way.
        p.zoom.pan_by(last_at - at);
        // Panning moved the camera, so the pointer's world place is the last one.
        p.brush.drag = Some((start, last_at));
    } else if let Some(drag) = p.brush.drag.as_mut() {
        drag.1 = at;
    }
    for phase in phases {
        let far_enough = match (tool, phase) {
            (ToolKind::EraseWalls, Phase::Drag) => {
                p.brush.erased_at.is_none_or(|e| e.distance(at) >= 0.5 * p.brush.radius)
            }
            _ => true,
        };
        // A gesture that began over the panel has no drag and makes nothing in the world.
        if !panning
            && far_enough
            && p.brush.drag.is_some()
            && let Some(state) = p.sandbox.as_deref()
            && let Some(input) = world_input(tool, phase, at, start, p.brush.radius, &state.sandbox)
        {
            if tool == ToolKind::EraseWalls {
                p.brush.erased_at = Some(at);
            }
            p.inputs.write(WorldInput(input));
        }
    }
    if released {
        (p.brush.drag, p.brush.erased_at) = (None, None);
    }
    draw_hints(&mut p, tool, at, start, down);
    let held = Held {
        left: down && !panning,
        right: p.buttons.pressed(MouseButton::Right),
        middle: p.buttons.pressed(MouseButton::Middle),
        shift: p.keys.any_pressed([KeyCode::ShiftLeft, KeyCode::ShiftRight]),
        ctrl,
    };
    let last = p.brush.last.replace(at);
    for tool in tools_for(held, tool, at, last, &p.brush, p.real.delta_secs(), p.time.delta_secs()) {
        p.uses.write(UseTool(tool));
    }
}

/// Two fingers: the change of their distance zooms about their middle, its move pans.
fn pinch(p: &mut PointerParams, to_world: &impl Fn(Vec2) -> Option<Vec2>) {
    let fingers: Vec<Vec2> = p.touches.iter().map(|t| t.position()).take(3).collect();
    let [a, b] = fingers[..] else {
        p.brush.pinch = None;
        return;
    };
    if let Some((a0, b0)) = p.brush.pinch {
        let (d0, d) = ((a0 - b0).length(), (a - b).length());
        let (mid0, mid) = (0.5 * (a0 + b0), 0.5 * (a + b));
        if let (Some(w0), Some(w)) = (to_world(mid0), to_world(mid)) {
            p.zoom.pan_by(w0 - w);
            if d0 > 1.0 && d > 1.0 {
                p.zoom.zoom_about(d / d0, w0);
            }
        }
    }
    p.brush.pinch = Some((a, b));
}

/// What a click would do, drawn at the pointer.
fn draw_hints(p: &mut PointerParams, tool: ToolKind, at: Vec2, start: Vec2, down: bool) {
    let faint = Color::srgba(1.0, 1.0, 1.0, 0.35);
    let bright = Color::srgba(1.0, 0.85, 0.3, 0.9);
    let sandbox = p.sandbox.as_deref().map(|s| &s.sandbox);
    match tool {
        ToolKind::Stir | ToolKind::Pour | ToolKind::EraseWater => {
            p.gizmos.circle_2d(at, p.brush.radius, faint);
        }
        ToolKind::ToggleWall => {
            if let Some(view) = sandbox.and_then(|s| s.maze())
                && let Some(e) = sandbox.and_then(|s| s.edge_at(at))
            {
                let r = view.layout.edge_rect(e);
                p.gizmos.rect_2d(r.center(), r.size().max(Vec2::splat(0.01)), bright);
            }
        }
        ToolKind::DrawWall => {
            let r = if down { drawn_wall(start, at) } else { drawn_wall(at, at) };
            p.gizmos.rect_2d(r.center(), r.size(), bright);
        }
        ToolKind::EraseWalls => {
            let r = erased_square(at, p.brush.radius);
            p.gizmos.rect_2d(r.center(), r.size(), Color::srgba(1.0, 0.4, 0.3, 0.8));
        }
        ToolKind::MoveSource | ToolKind::MoveDrain => {}
        ToolKind::Pan => {}
    }
    // The source's and the drain's handles, always, so a player sees what can be moved.
    if let Some(scene) = sandbox.map(|s| s.scene()) {
        let strong = |on: bool| if on { bright } else { faint };
        if let Some(e) = scene.emitters.first() {
            p.gizmos.circle_2d(e.area.center(), 0.08, strong(tool == ToolKind::MoveSource));
        }
        if let Some(s) = scene.sinks.first() {
            p.gizmos.rect_2d(s.area.center(), s.area.size(), strong(tool == ToolKind::MoveDrain));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::catalog;
    use crate::sim::maze::edits::Edge;

    #[test]
    fn the_buttons_pick_the_tools_the_help_lists() {
        let brush = Brush::default();
        let at = Vec2::new(1.0, 2.0);
        let last = Some(Vec2::new(0.9, 2.0));
        let pick = |held: Held, tool| tools_for(held, tool, at, last, &brush, 0.02, 1.0 / 60.0);
        let radius = brush.radius;
        let stir = ToolKind::Stir;
        assert_eq!(pick(Held::default(), stir), []);
        assert_eq!(pick(Held { middle: true, ..default() }, stir), [Tool::Erase { at, radius }]);
        assert_eq!(pick(Held { left: true, ctrl: true, ..default() }, stir), [Tool::Erase { at, radius }]);
        assert_eq!(pick(Held { left: true, shift: true, ..default() }, stir), [Tool::Pull { at, radius }]);
        let push = pick(Held { left: true, ..default() }, stir);
        let Tool::Push { velocity, .. } = push[0] else { panic!("{push:?}") };
        assert!((velocity - Vec2::new(5.0, 0.0)).length() < 1e-4, "0.1 m in 0.02 s: {velocity}");
        let both = pick(Held { left: true, right: true, ..default() }, stir);
        assert!(matches!(both[..], [Tool::Push { .. }, Tool::Pour { seconds, .. }] if seconds == 1.0 / 60.0));
        // The water tools on the left button, and none for the world's.
        assert_eq!(pick(Held { left: true, ..default() }, ToolKind::EraseWater), [Tool::Erase { at, radius }]);
        assert!(matches!(pick(Held { left: true, ..default() }, ToolKind::Pour)[..], [Tool::Pour { .. }]));
        assert_eq!(pick(Held { left: true, ..default() }, ToolKind::ToggleWall), []);
        // No push before the pointer has moved from somewhere, nor over a zero-length frame.
        assert_eq!(tools_for(Held { left: true, ..default() }, stir, at, None, &brush, 0.02, 0.0), []);
        assert_eq!(tools_for(Held { left: true, ..default() }, stir, at, last, &brush, 0.0, 0.0), []);
    }

    #[test]
    fn the_world_tools_make_one_step_per_gesture() {
        let sandbox = Sandbox::new(&catalog::load(catalog::POUR).unwrap());
        let view = sandbox.maze().unwrap();
        let e = Edge::Vertical { col: 3, row: 4 };
        let on_edge = view.layout.edge_rect(e).center();
        let make = |tool, phase| world_input(tool, phase, on_edge, on_edge - Vec2::new(0.5, 0.3), 0.1, &sandbox);
        assert_eq!(make(ToolKind::ToggleWall, Phase::Press), Some(Input::Change(Change::Edit(Edit::Toggle(e)))));
        assert_eq!(make(ToolKind::ToggleWall, Phase::Release), None);
        assert_eq!(make(ToolKind::DrawWall, Phase::Press), None);
        assert!(matches!(make(ToolKind::DrawWall, Phase::Release), Some(Input::Change(Change::Edit(Edit::Draw(_))))));
        assert!(matches!(make(ToolKind::EraseWalls, Phase::Press), Some(Input::Change(_))));
        assert!(matches!(make(ToolKind::EraseWalls, Phase::Drag), Some(Input::Stroke(_))));
        assert!(matches!(make(ToolKind::MoveSource, Phase::Drag), Some(Input::Stroke(Change::MoveSource(_)))));
        assert_eq!(make(ToolKind::Stir, Phase::Press), None);
        // A click far from every edge toggles nothing.
        assert_eq!(
            world_input(ToolKind::ToggleWall, Phase::Press, Vec2::splat(-50.0), Vec2::ZERO, 0.1, &sandbox),
            None
        );
    }

    #[test]
    fn a_thin_drag_draws_a_wall_line() {
        let line = drawn_wall(Vec2::new(0.0, 1.0), Vec2::new(1.0, 1.01));
        assert!((line.size().y - LINE).abs() < 1e-6 && (line.size().x - 1.0).abs() < 1e-6);
        let dot = drawn_wall(Vec2::ONE, Vec2::ONE);
        assert!((dot.size() - Vec2::splat(LINE)).length() < 1e-6);
    }
}
