//! The game's screens: the level list in the panel (stars earned, later levels unlocked by
//! earlier ones, the daily maze), the goal bar always on screen while a level is played, and the
//! win and lose screens (retry, next level, back to the list; the run's replay code and file).

use super::actions::DemoAction;
use super::storage;
use super::world_panel::copy_field;
use crate::plugins::level_plugin::LevelState;
use crate::sim::maze::MazeSettings;
use crate::sim::play::level::{Goal, Level, LevelTool, Outcome};
use crate::sim::play::pack::{self, Progress};
use bevy::prelude::*;
use bevy_egui::{EguiContexts, egui};

/// The stars the player has earned, as kept between runs.
#[derive(Resource, Debug, Clone, Default)]
pub struct PlayerProgress {
    /// The stars by level.
    pub progress: Progress,
    /// Why the last save failed, if it did.
    pub message: Option<String>,
}

/// Stars as text: ★ earned, ☆ not.
pub fn stars(n: u8) -> String {
    (0..3).map(|k| if k < n { '★' } else { '☆' }).collect()
}

/// The panel's level list.
pub(super) fn levels_section(
    ui: &mut egui::Ui,
    progress: &Progress,
    level: Option<&LevelState>,
    actions: &mut Vec<DemoAction>,
) {
    egui::CollapsingHeader::new("Levels").default_open(level.is_none()).show(ui, |ui| {
        for (k, l) in pack::pack().iter().enumerate() {
            let open = progress.unlocked(k);
            let label = format!("{:2}. {} {}", k + 1, l.name, stars(progress.stars(&l.name)));
            let tip = if open { l.hint.as_str() } else { "Win the level before it to play this one." };
            if ui.add_enabled(open, egui::Button::new(label)).on_hover_text(tip).on_disabled_hover_text(tip).clicked() {
                actions.push(DemoAction::OpenLevel(k));
            }
        }
        ui.horizontal(|ui| {
            if ui.button("Daily maze").on_hover_text("Today's maze (UTC), the same for everyone").clicked() {
                actions.push(DemoAction::Daily);
            }
            if level.is_some() && ui.button("Back to the sandbox").clicked() {
                actions.push(DemoAction::Sandbox);
            }
        });
    });
}

/// The panel's maze section in a level: the maze is fixed, but for its down bias where the level
/// lets it change.
pub(super) fn level_maze_section(
    ui: &mut egui::Ui,
    maze: &mut MazeSettings,
    level: &Level,
    actions: &mut Vec<DemoAction>,
) {
    egui::CollapsingHeader::new("Maze").default_open(true).show(ui, |ui| {
        if !level.limits.tools.as_ref().is_none_or(|t| t.contains(&LevelTool::Bias)) {
            ui.label("This level's maze is fixed: change it with the tools.");
            return;
        }
        ui.add(egui::Slider::new(&mut maze.bias, MazeSettings::BOUNDS.bias).text("down bias"));
        if ui.button("Rebuild the maze").on_hover_text("The same maze with this down bias: one edit").clicked() {
            actions.push(DemoAction::Rebias);
        }
    });
}

/// The goal bar at the top of the view, and the end screen when the run is over.
pub(super) fn level_screens(
    mut cx: EguiContexts,
    level: Option<Res<LevelState>>,
    time: Res<Time<Virtual>>,
    mut actions: MessageWriter<DemoAction>,
    mut notice: Local<Option<String>>,
) -> Result {
    let ctx = cx.ctx_mut()?;
    let Some(state) = level else { return Ok(()) };
    let run = &state.run;
    let p = &run.progress;
    let goal = match run.level.goal {
        Goal::Deliver { count, .. } => format!("deliver {} / {count}", p.count.min(count)),
        Goal::Fill { count, hold, .. } => {
            format!("cup {} / {count}, held {:.1} / {hold:.0} s", p.count.min(count), p.held)
        }
    };
    let mut line = format!("{}  —  {goal}  —  {:.1} / {:.0} s", run.level.name, p.seconds, p.within);
    if let Some(w) = p.water_left {
        line.push_str(&format!("  —  water left {w}"));
    }
    if let Some(e) = p.edits_left {
        line.push_str(&format!("  —  edits left {e}"));
    }
    if let Some(s) = &run.level.spill {
        line.push_str(&format!("  —  spilled {} / {}", p.spilled, s.most));
    }
    egui::Area::new("goal bar".into()).anchor(egui::Align2::CENTER_TOP, egui::vec2(0.0, 6.0)).interactable(false).show(
        ctx,
        |ui| {
            egui::Frame::popup(&ctx.global_style()).show(ui, |ui| {
                // Wrapped to the window, so a phone shows all of it.
                ui.set_max_width((ctx.viewport_rect().width() - 40.0).clamp(200.0, 760.0));
                ui.label(egui::RichText::new(line).strong());
                if !run.level.hint.is_empty() && run.outcome.is_none() {
                    ui.label(egui::RichText::new(&run.level.hint).small());
                }
            });
        },
    );
    let mut wanted = Vec::new();
    if run.outcome.is_none() && time.is_paused() {
        egui::Area::new("start".into()).anchor(egui::Align2::CENTER_TOP, egui::vec2(0.0, 64.0)).show(ctx, |ui| {
            let label = if p.seconds == 0.0 { "▶ Start the water (Space)" } else { "▶ Resume (Space)" };
            if ui.button(egui::RichText::new(label).heading()).clicked() {
                wanted.push(DemoAction::TogglePause);
            }
        });
    }
    let Some(outcome) = &run.outcome else {
        actions.write_batch(wanted);
        return Ok(());
    };
    egui::Window::new(match outcome {
        Outcome::Won { .. } => "Level won",
        Outcome::Lost { .. } => "Level lost",
    })
    .collapsible(false)
    .resizable(false)
    .anchor(egui::Align2::CENTER_CENTER, egui::Vec2::ZERO)
    .show(ctx, |ui| {
        match outcome {
            Outcome::Won { seconds, stars: n } => {
                ui.heading(stars(*n));
                let r = state.result.as_ref();
                ui.label(format!(
                    "in {seconds:.1} s, {} edits, {} particles of water",
                    r.map_or(0, |r| r.edits),
                    r.map_or(0, |r| r.water_used)
                ));
            }
            Outcome::Lost { why } => {
                ui.label(why);
            }
        }
        if let Some(replay) = &state.replay {
            let code = replay.code();
            ui.horizontal(|ui| {
                if copy_field(ui, "replay", &code, 160.0) {
                    *notice = Some("the replay code is on the clipboard".into());
                }
                if ui.button("Save").clicked() {
                    let name = storage::clean_name(&format!("{} {:.1}s", run.level.name, p.seconds))
                        .unwrap_or_else(|| "replay".into());
                    *notice = Some(match storage::save_replay(&name, &replay.to_ron()) {
                        Ok(place) => format!("saved to {place}"),
                        Err(why) => format!("not saved: {why}"),
                    });
                }
            });
        }
        if let Some(n) = notice.as_ref() {
            ui.label(n);
        }
        ui.horizontal(|ui| {
            if ui.button("Retry (R)").clicked() {
                wanted.push(DemoAction::Restart);
            }
            let next = match &state.level_ref {
                Some(crate::sim::play::replay::LevelRef::Pack(n)) if (*n as usize) < pack::pack().len() => {
                    Some(*n as usize)
                }
                _ => None,
            };
            if let (Some(k), Outcome::Won { .. }) = (next, outcome)
                && ui.button("Next level").clicked()
            {
                wanted.push(DemoAction::OpenLevel(k));
            }
            if ui.button("Levels").clicked() {
                wanted.push(DemoAction::Sandbox);
            }
        });
    });
    if !wanted.is_empty() {
        *notice = None;
    }
    actions.write_batch(wanted);
    Ok(())
}

/// Keeps the stars of a run that was just won.
pub(super) fn keep_progress(
    level: Option<Res<LevelState>>,
    mut progress: ResMut<PlayerProgress>,
    mut seen: Local<bool>,
) {
    let Some(state) = level else {
        *seen = false;
        return;
    };
    match (&state.run.outcome, *seen) {
        (Some(Outcome::Won { stars, .. }), false) => {
            *seen = true;
            if progress.progress.won(&state.run.level.name, *stars) {
                progress.message = storage::save_progress(&progress.progress).err();
            }
        }
        (None, true) => *seen = false,
        _ => {}
    }
}

/// The level's regions in the world: the cup to fill in green, the basin to keep dry in red,
/// each crossed so it reads as a region and not a wall.
pub(super) fn draw_regions(level: Option<Res<LevelState>>, mut gizmos: Gizmos) {
    let Some(state) = level else { return };
    let mut mark = |r: crate::sim::geom::Aabb, color: Color| {
        gizmos.rect_2d(r.center(), r.size(), color);
        gizmos.line_2d(r.min, r.max, color.with_alpha(0.3));
        gizmos.line_2d(Vec2::new(r.min.x, r.max.y), Vec2::new(r.max.x, r.min.y), color.with_alpha(0.3));
    };
    if let Goal::Fill { region, .. } = state.run.level.goal {
        mark(region, Color::srgb(0.3, 0.9, 0.4));
    }
    if let Some(spill) = &state.run.level.spill {
        mark(spill.region, Color::srgb(1.0, 0.3, 0.25));
    }
}
