//! Where the panel saves scenes: natively, RON files in a folder of the user's data directory
//! (`mazeflow/scenes`, shown in the panel); in the browser, the page's local storage, and a
//! download.

/// Longest name a saved scene may have (characters).
pub const MAX_NAME: usize = 40;

/// A saved scene: its name, and where it is.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Saved {
    /// The name it was saved under.
    pub name: String,
    /// The file (natively) or local storage key (in the browser).
    pub key: String,
}

/// `name` as a file name: letters, digits, spaces, `-` and `_` kept, at most [`MAX_NAME`] of
/// them; `None` when nothing is left.
pub fn clean_name(name: &str) -> Option<String> {
    let clean: String =
        name.chars().filter(|c| c.is_ascii_alphanumeric() || matches!(c, ' ' | '-' | '_')).take(MAX_NAME).collect();
    let clean = clean.trim().to_string();
    (!clean.is_empty()).then_some(clean)
}

/// The player's progress (the stars earned), as saved.
pub fn progress() -> crate::sim::play::pack::Progress {
    crate::sim::play::pack::Progress::read(&load_progress().unwrap_or_default())
}

/// Saves the player's progress; why not, if it could not be.
pub fn save_progress(progress: &crate::sim::play::pack::Progress) -> Result<(), String> {
    store_progress(&progress.to_ron())
}

#[cfg(not(target_arch = "wasm32"))]
mod store {
    use super::Saved;
    use std::path::PathBuf;

    /// The folder saved scenes go in.
    pub fn folder() -> Option<PathBuf> {
        dirs::data_dir().map(|d| d.join("mazeflow").join("scenes"))
    }

    /// Where saved scenes go, in words.
    pub fn place() -> String {
        folder().map_or_else(|| "no data directory on this machine".into(), |f| f.display().to_string())
    }

    /// The saved scenes, by name.
    pub fn list() -> Vec<Saved> {
        let Some(dir) = folder() else { return Vec::new() };
        let mut saved: Vec<Saved> = std::fs::read_dir(dir)
            .into_iter()
            .flatten()
            .flatten()
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|x| x == "ron"))
            .filter_map(|p| {
                let name = p.file_stem()?.to_string_lossy().into_owned();
                Some(Saved { name, key: p.display().to_string() })
            })
            .collect();
        saved.sort_by(|a, b| a.name.cmp(&b.name));
        saved
    }

    /// Writes `text` as the scene `name`; says where it went.
    pub fn save(name: &str, text: &str) -> Result<String, String> {
        let dir = folder().ok_or("this machine has no data directory to save in")?;
        std::fs::create_dir_all(&dir).map_err(|e| format!("cannot make {}: {e}", dir.display()))?;
        let path = dir.join(format!("{name}.ron"));
        std::fs::write(&path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        Ok(path.display().to_string())
    }

    /// The text of the saved scene at `key`.
    pub fn load(key: &str) -> Result<String, String> {
        std::fs::read_to_string(key).map_err(|e| format!("cannot read {key}: {e}"))
    }

    /// The progress file.
    fn progress_path() -> Option<PathBuf> {
        dirs::data_dir().map(|d| d.join("mazeflow").join("progress.ron"))
    }

    /// The progress file's text, if there is one.
    pub fn load_progress() -> Option<String> {
        std::fs::read_to_string(progress_path()?).ok()
    }

    /// Writes the progress file.
    pub fn store_progress(text: &str) -> Result<(), String> {
        let path = progress_path().ok_or("this machine has no data directory")?;
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(|e| format!("cannot make {}: {e}", dir.display()))?;
        }
        std::fs::write(&path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))
    }

    /// Writes a replay into the replays folder; says where it went.
    pub fn save_replay(name: &str, text: &str) -> Result<String, String> {
        let dir = dirs::data_dir().ok_or("this machine has no data directory")?.join("mazeflow").join("replays");
        std::fs::create_dir_all(&dir).map_err(|e| format!("cannot make {}: {e}", dir.display()))?;
        let path = dir.join(format!("{name}.ron"));
        std::fs::write(&path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        Ok(path.display().to_string())
    }
}

#[cfg(target_arch = "wasm32")]
mod store {
    use super::Saved;
    use wasm_bindgen::JsCast;

    /// What every saved scene's local storage key starts with.
    const PREFIX: &str = "mazeflow.scene.";

    fn storage() -> Option<web_sys::Storage> {
        web_sys::window()?.local_storage().ok().flatten()
    }

    /// Where saved scenes go, in words.
    pub fn place() -> String {
        "this browser's local storage".into()
    }

    /// The saved scenes, by name.
    pub fn list() -> Vec<Saved> {
        let Some(s) = storage() else { return Vec::new() };
        let n = s.length().unwrap_or(0);
        let mut saved: Vec<Saved> = (0..n)
            .filter_map(|k| s.key(k).ok().flatten())
            .filter_map(|key| Some(Saved { name: key.strip_prefix(PREFIX)?.to_string(), key }))
            .collect();
        saved.sort_by(|a, b| a.name.cmp(&b.name));
        saved
    }

    /// Keeps `text` as the scene `name`; says where it went.
    pub fn save(name: &str, text: &str) -> Result<String, String> {
        let s = storage().ok_or("this browser keeps no local storage for the page")?;
        s.set_item(&format!("{PREFIX}{name}"), text).map_err(|_| "the browser's local storage is full".to_string())?;
        Ok(format!("local storage, as '{name}'"))
    }

    /// The text of the saved scene at `key`.
    pub fn load(key: &str) -> Result<String, String> {
        storage().and_then(|s| s.get_item(key).ok().flatten()).ok_or_else(|| format!("nothing is saved as {key}"))
    }

    /// Offers `text` to the user as a download named `name`.ron.
    pub fn download(name: &str, text: &str) -> Result<(), String> {
        let fail = |_| "the browser refused the download".to_string();
        let document = web_sys::window().and_then(|w| w.document()).ok_or("no page to download from")?;
        let parts = js_sys_array(text);
        let options = web_sys::BlobPropertyBag::new();
        options.set_type("text/plain");
        let blob = web_sys::Blob::new_with_str_sequence_and_options(&parts, &options).map_err(fail)?;
        let url = web_sys::Url::create_object_url_with_blob(&blob).map_err(fail)?;
        let a: web_sys::HtmlAnchorElement =
            document.create_element("a").map_err(fail)?.dyn_into().map_err(|_| "no link".to_string())?;
        a.set_href(&url);
        a.set_download(&format!("{name}.ron"));
        a.click();
        let _ = web_sys::Url::revoke_object_url(&url);
        Ok(())
    }

    /// The progress kept in local storage, if any.
    pub fn load_progress() -> Option<String> {
        storage()?.get_item("mazeflow.progress").ok().flatten()
    }

    /// Keeps the progress in local storage.
    pub fn store_progress(text: &str) -> Result<(), String> {
        let s = storage().ok_or("this browser keeps no local storage for the page")?;
        s.set_item("mazeflow.progress", text).map_err(|_| "the browser's local storage is full".to_string())
    }

    /// Offers a replay as a download; says so.
    pub fn save_replay(name: &str, text: &str) -> Result<String, String> {
        download(name, text).map(|()| format!("downloaded {name}.ron"))
    }

    /// A one-string JavaScript array, the blob's parts.
    fn js_sys_array(text: &str) -> wasm_bindgen::JsValue {
        let array = js_sys::Array::new();
        array.push(&wasm_bindgen::JsValue::from_str(text));
        array.into()
    }
}

pub use store::*;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_keep_only_what_a_file_name_can_hold() {
        assert_eq!(clean_name("my maze 2"), Some("my maze 2".into()));
        assert_eq!(clean_name("../../etc/passwd"), Some("etcpasswd".into()));
        assert_eq!(clean_name("  "), None);
        assert_eq!(clean_name(&"x".repeat(100)).unwrap().len(), MAX_NAME);
    }
}
