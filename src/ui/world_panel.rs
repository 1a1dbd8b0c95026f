//! The panel's sandbox sections: the toolbar, undo and redo, and the world's share code, saved
//! scenes and loading. Everything a player pastes or opens is checked by the core, and a refusal
//! is shown here in one line with nothing changed.

use super::actions::{DemoAction, OpenScene};
use super::storage;
use super::tools::{ActiveTool, ToolKind};
use crate::plugins::fluid_plugin::FluidConfig;
use crate::plugins::sandbox_plugin::SandboxState;
use crate::sim::play::code;
use crate::sim::play::level::LevelTool;
use crate::sim::scene::Scene;
use bevy::prelude::*;
use bevy_egui::egui;

/// What the panel last had to say: a refusal, or where a scene was saved.
#[derive(Resource, Default, Debug, Clone, PartialEq, Eq)]
pub struct Notice(pub Option<String>);

/// The world section's own state: the text fields, and the code it last showed.
#[derive(Default, Debug)]
pub(super) struct WorldFields {
    paste: String,
    name: String,
    /// (sandbox changes, physics) the code was made for, and the code.
    code: Option<((u64, u64), Option<String>)>,
    saved: Option<Vec<storage::Saved>>,
}

/// The share code of the world as it stands, if it is a maze; kept until the world or the
/// physics change.
pub fn current_code(
    state: &SandboxState,
    config: &FluidConfig,
    cache: &mut Option<((u64, u64), Option<String>)>,
) -> Option<String> {
    let key = (state.changes, physics_key(config));
    if let Some((k, code)) = cache.as_ref()
        && *k == key
    {
        return code.clone();
    }
    let code = state.sandbox.spec().map(|spec| code::shortest(spec, &config.0));
    *cache = Some((key, code.clone()));
    code
}

/// A hash of the physics, so the code follows a change of settings.
fn physics_key(config: &FluidConfig) -> u64 {
    config
        .0
        .values()
        .iter()
        .flat_map(|v| v.bytes())
        .fold(0xcbf2_9ce4_8422_2325u64, |h, b| (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3))
}

/// The toolbar: a button per tool with its key and tooltip, and undo, redo and revert.
pub(super) fn tools_section(
    ui: &mut egui::Ui,
    tool: &mut ActiveTool,
    allowed: Option<&[LevelTool]>,
    in_level: bool,
    state: Option<&SandboxState>,
    actions: &mut Vec<DemoAction>,
) {
    ui.horizontal_wrapped(|ui| {
        for t in ToolKind::ALL {
            let label = format!("{} {}", t.index() + 1, t.name());
            let button = ui.add_enabled(t.allowed(allowed), egui::Button::selectable(tool.0 == t, label));
            if button.on_hover_text(t.tip()).on_disabled_hover_text("This level does not allow it.").clicked() {
                tool.0 = t;
            }
        }
    });
    let (undo, redo) = state.map_or((0, 0), |s| s.sandbox.history());
    let rewind = "Changes to the world only: the water is not rewound.";
    ui.horizontal(|ui| {
        if ui.add_enabled(undo > 0, egui::Button::new("Undo")).on_hover_text(format!("Ctrl+Z. {rewind}")).clicked() {
            actions.push(DemoAction::Undo);
        }
        if ui
            .add_enabled(redo > 0, egui::Button::new("Redo"))
            .on_hover_text(format!("Ctrl+Shift+Z or Ctrl+Y. {rewind}"))
            .clicked()
        {
            actions.push(DemoAction::Redo);
        }
        if in_level {
            if ui.button("Restart (R)").on_hover_text("The level again from its start").clicked() {
                actions.push(DemoAction::Restart);
            }
        } else {
            let tip = format!("Every edit and move undone, as one step (undo brings them back). {rewind}");
            if ui.button("Back to generated").on_hover_text(tip).clicked() {
                actions.push(DemoAction::Revert);
            }
        }
    });
    if let Some(why) = state.and_then(|s| s.message.as_ref()) {
        ui.colored_label(egui::Color32::from_rgb(240, 150, 120), why);
    }
}

/// The world section: the share code with Copy, a field to paste one into, and saving and
/// loading scenes.
pub(super) fn world_section(
    ui: &mut egui::Ui,
    state: Option<&SandboxState>,
    config: &FluidConfig,
    fields: &mut WorldFields,
    notice: &mut Notice,
    open: &mut Vec<OpenScene>,
) {
    egui::CollapsingHeader::new("Share and save").default_open(false).show(ui, |ui| {
        let code = state.and_then(|s| current_code(s, config, &mut fields.code));
        match &code {
            Some(c) => {
                ui.horizontal(|ui| {
                    if copy_field(ui, "code", c, 170.0) {
                        notice.0 = Some("the code is on the clipboard".into());
                    }
                });
            }
            None => {
                ui.label("(a scene without a maze has no share code)");
            }
        }
        ui.horizontal(|ui| {
            ui.add(egui::TextEdit::singleline(&mut fields.paste).hint_text("paste a code").desired_width(170.0));
            if ui.button("Load").clicked() {
                match code::decode(&fields.paste).and_then(|s| s.scene()) {
                    Ok(scene) => {
                        open.push(OpenScene(scene));
                        notice.0 = Some("loaded the maze of the code".into());
                    }
                    Err(why) => notice.0 = Some(format!("not loaded: {why}")),
                }
            }
        });
        ui.separator();
        ui.horizontal(|ui| {
            ui.add(egui::TextEdit::singleline(&mut fields.name).hint_text("name").desired_width(130.0));
            if ui.button("Save").on_hover_text(format!("into {}", storage::place())).clicked() {
                notice.0 = Some(save(state, config, &fields.name));
                fields.saved = None;
            }
            #[cfg(target_arch = "wasm32")]
            if ui.button("Download").clicked() {
                notice.0 = download(state, config, &fields.name).err();
            }
        });
        let saved = fields.saved.get_or_insert_with(storage::list);
        if saved.is_empty() {
            ui.label(format!("nothing saved in {} yet", storage::place()));
        }
        for s in saved.iter() {
            ui.horizontal(|ui| {
                ui.label(&s.name);
                if ui.small_button("Load").clicked() {
                    match storage::load(&s.key).and_then(|text| Scene::from_ron(&text, &s.name).map_err(|e| e.0)) {
                        Ok(scene) => {
                            open.push(OpenScene(scene));
                            notice.0 = Some(format!("loaded '{}'", s.name));
                        }
                        Err(why) => notice.0 = Some(format!("not loaded: {why}")),
                    }
                }
            });
        }
    });
    if let Some(n) = &notice.0 {
        ui.label(n);
    }
}

/// The scene as it stands with the panel's physics, in RON.
fn scene_text(state: Option<&SandboxState>, config: &FluidConfig) -> Option<String> {
    let mut scene = state?.sandbox.scene().clone();
    scene.physics = config.0;
    Some(scene.to_ron())
}

/// Saves the scene as `name`; what to tell the player.
fn save(state: Option<&SandboxState>, config: &FluidConfig, name: &str) -> String {
    let Some(name) = storage::clean_name(name) else {
        return "give the scene a name (letters, digits, spaces, - and _)".into();
    };
    let Some(text) = scene_text(state, config) else { return "there is no scene to save".into() };
    match storage::save(&name, &text) {
        Ok(place) => format!("saved to {place}"),
        Err(why) => format!("not saved: {why}"),
    }
}

/// Offers the scene as a download.
#[cfg(target_arch = "wasm32")]
fn download(state: Option<&SandboxState>, config: &FluidConfig, name: &str) -> Result<(), String> {
    let name = storage::clean_name(name).unwrap_or_else(|| "maze".into());
    let text = scene_text(state, config).ok_or("there is no scene to save")?;
    storage::download(&name, &text)
}

/// A code shown in a read-only field after `label`, with a Copy button that puts it on the
/// clipboard; whether it was pressed, so the caller can say so.
pub(super) fn copy_field(ui: &mut egui::Ui, label: &str, code: &str, width: f32) -> bool {
    ui.label(label);
    let mut shown = code.to_string();
    ui.add(egui::TextEdit::singleline(&mut shown).desired_width(width));
    let copied = ui.button("Copy").clicked();
    if copied {
        ui.ctx().copy_text(code.to_string());
    }
    copied
}
