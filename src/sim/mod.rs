//! The simulation core: plain Rust over glam, with no Bevy (it builds and is tested with
//! `--no-default-features`). With the `app` feature its settings types also derive `Reflect`,
//! so the Bevy resources hold them unchanged.
//!
//! The core is layered, and each layer imports only from the layers below it (a test reads
//! the sources and holds that):
//!
//! | layer | modules | what |
//! |---|---|---|
//! | 0. settings | [`settings`], [`physics`] | declaring settings with one set of bounds; every setting the solver reads, presets and materials as data |
//! | 1. geometry | [`geom`], [`kernels`], [`reference`], [`quadtree`], [`maze`] | rectangles and grids, the SPH kernels, published data, the quadtree the benchmark compares, the maze generators (nothing of fluids) |
//! | 2. walls | [`walls`] | walls and domain: lookups, the kernel share they hide, swept collision |
//! | 3. fluid | [`fluid`] | the particle store, neighbour grid, WCSPH and PBF, the substep stages and the driver |
//! | 4. scene | [`scene`], [`catalog`], [`simulation`], [`tools`] | the scene file model, its sources and the pour scene, the scenes known by name, a whole scene stepped without Bevy, what the pointer does to the water |
//! | 5. play | [`play`] | the sandbox's edits and undo, share codes |

pub mod catalog;
pub mod fluid;
pub mod geom;
pub mod kernels;
pub mod maze;
pub mod physics;
pub mod play;
pub mod quadtree;
pub mod reference;
pub mod scene;
pub mod settings;
pub mod simulation;
pub mod tools;
pub mod walls;

#[cfg(test)]
mod tests {
    use std::collections::BTreeSet;
    use std::path::{Path, PathBuf};

    /// Each top-level module of the core and its rank: a module may use only modules of a lower
    /// rank (the table in this module's doc groups them into layers).
    const RANKS: [(&str, u32); 14] = [
        ("settings", 0),
        ("physics", 1),
        ("geom", 2),
        ("kernels", 2),
        ("reference", 2),
        ("quadtree", 3),
        ("maze", 3),
        ("walls", 4),
        ("fluid", 5),
        ("scene", 6),
        ("tools", 7),
        ("simulation", 8),
        ("catalog", 8),
        ("play", 9),
    ];

    fn rank(module: &str) -> Option<u32> {
        RANKS.iter().find(|(m, _)| *m == module).map(|&(_, r)| r)
    }

    fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                sources(&path, out);
            } else if path.extension().is_some_and(|e| e == "rs") {
                out.push(path);
            }
        }
    }

    /// The module path of a source file under `src/sim`: `fluid/pbf/mod.rs` is [fluid, pbf].
    fn module_path(root: &Path, file: &Path) -> Vec<String> {
        let rel = file.strip_prefix(root).unwrap().with_extension("");
        let mut parts: Vec<String> = rel.iter().map(|p| p.to_string_lossy().into_owned()).collect();
        if parts.last().is_some_and(|p| p == "mod") {
            parts.pop();
        }
        parts
    }

    /// The top-level core modules a file's code (tests and comments left out) names, by
    /// `crate::sim::` and by `super::` paths.
    fn uses(module: &[String], text: &str) -> BTreeSet<String> {
        // Test modules sit at the end of a file, after a top-level `#[cfg(test)]`.
        let code = text.split("\n#[cfg(test)]\n").next().unwrap_or(text);
        let mut found = BTreeSet::new();
        for line in code.lines().map(str::trim).filter(|l| !l.starts_with("//")) {
            for (k, _) in line.match_indices("crate::sim::") {
                let rest = &line[k + "crate::sim::".len()..];
                let name: String = rest.chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
                found.insert(name);
            }
            let mut at = 0;
            while let Some(k) = line[at..].find("super::") {
                let start = at + k;
                // Only the first `super` of a chain, not one preceded by another path segment.
                let before = line[..start].chars().last();
                let mut depth = 0;
                let mut rest = &line[start..];
                while let Some(r) = rest.strip_prefix("super::") {
                    depth += 1;
                    rest = r;
                }
                at = start + 7 * depth;
                if before.is_some_and(|c| c == ':' || c.is_alphanumeric()) {
                    continue;
                }
                let base = &module[..module.len().saturating_sub(depth)];
                let name: String = rest.chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
                let top = base.first().cloned().unwrap_or(name);
                found.insert(top);
            }
        }
        found
    }

    #[test]
    fn every_layer_uses_only_the_layers_below_it() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src/sim");
        let mut files = Vec::new();
        sources(&root, &mut files);
        let mut wrong = Vec::new();
        let mut checked = 0;
        for file in &files {
            let module = module_path(&root, file);
            let Some(top) = module.first() else { continue };
            let Some(own) = rank(top) else {
                wrong.push(format!("{}: module {top} has no rank", file.display()));
                continue;
            };
            for used in uses(&module, &std::fs::read_to_string(file).unwrap()) {
                if &used == top {
                    continue;
                }
                match rank(&used) {
                    Some(r) if r < own => checked += 1,
                    _ => wrong.push(format!("{}: {top} uses {used}", file.display())),
                }
            }
        }
        assert!(wrong.is_empty(), "imports against the layers:\n{}", wrong.join("\n"));
        assert!(checked > 30, "only {checked} imports checked: the scan is broken");
    }

    #[test]
    fn the_scan_sees_super_and_crate_paths() {
        let module = vec!["fluid".to_string(), "pbf".to_string(), "iterate".to_string()];
        let text = "use super::super::grid::X;\nuse crate::sim::walls::WallSet;\n// use crate::sim::scene::Y;\n";
        let found = uses(&module, text);
        assert_eq!(found.into_iter().collect::<Vec<_>>(), ["fluid", "walls"]);
        let top = vec!["physics".to_string()];
        assert_eq!(uses(&top, "use super::settings::Z;").into_iter().collect::<Vec<_>>(), ["settings"]);
    }
}
