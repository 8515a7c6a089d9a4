//! `cargo xtask doc-examples`: every library crate's doc example (the code blocks of its
//! `src/lib.rs` crate docs) type-checked in a fresh project that depends on that crate alone,
//! as a user who copies it would build it. A doctest cannot show this: it sees the crate's
//! dev-dependencies too.
//!
//! The projects go under `target/doc-examples/` (one per crate, a binary per example, the
//! workspace's `Cargo.lock` for the same versions) and share one target directory there.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The crates whose examples are checked: the libraries a user depends on.
const CRATES: [&str; 10] = [
    "spatial",
    "message",
    "record",
    "multibody",
    "contact",
    "spec",
    "control",
    "sim",
    "scenario",
    "view",
];

/// Where a line of the crate docs is.
enum Place {
    Text,
    /// In a Rust block, with its code so far.
    Rust(String),
    /// In a block of another language (or `ignore`, `text`).
    Other,
}

/// The Rust code blocks of a crate's `//!` docs, their hidden lines (`# `) shown as rustdoc
/// compiles them.
fn examples(lib_rs: &str) -> Vec<String> {
    let mut blocks = Vec::new();
    let mut place = Place::Text;
    for line in lib_rs.lines().filter_map(|l| l.trim_start().strip_prefix("//!")) {
        let line = line.strip_prefix(' ').unwrap_or(line);
        let fence = line.trim_start().strip_prefix("```");
        place = match (place, fence) {
            (Place::Text, Some(info)) => {
                let rust = info.split(',').all(|t| matches!(t.trim(), "" | "rust" | "no_run"));
                if rust { Place::Rust(String::new()) } else { Place::Other }
            }
            (Place::Rust(code), Some(_)) => {
                blocks.push(code);
                Place::Text
            }
            (Place::Rust(mut code), None) => {
                code.push_str(if line == "#" {
                    ""
                } else {
                    line.strip_prefix("# ").unwrap_or(line)
                });
                code.push('\n');
                Place::Rust(code)
            }
            (Place::Other, Some(_)) => Place::Text,
            (place, _) => place,
        };
    }
    blocks
}

/// An example as a program: rustdoc's wrapping in `fn main` (its `use` items, being items,
/// stay valid inside), a body ending in `Ok::<(), E>(())` run as a closure whose error ends
/// the program.
fn program(code: &str) -> String {
    if code.contains("fn main") {
        return code.to_string();
    }
    let fallible = code.trim_end().lines().last().is_some_and(|l| l.starts_with("Ok::<"));
    if fallible {
        format!(
            "fn main() {{\n    let example = || {{\n{code}    }};\n    example().expect(\"the example runs\");\n}}\n"
        )
    } else {
        format!("fn main() {{\n{code}}}\n")
    }
}

/// Writes the projects and type-checks each; the crates whose examples do not compile.
pub fn run(root: &Path) -> Result<(), String> {
    let base = root.join("target/doc-examples");
    let io = |p: &Path, e: std::io::Error| format!("{}: {e}", p.display());
    let lock = root.join("Cargo.lock");
    let mut failed = Vec::new();
    let mut checked = 0;
    for name in CRATES {
        let dir = root.join("crates").join(name);
        let lib = dir.join("src/lib.rs");
        let text = std::fs::read_to_string(&lib).map_err(|e| io(&lib, e))?;
        let blocks = examples(&text);
        if blocks.is_empty() {
            continue;
        }
        let package = format!("softgrasp-{name}");
        let project = base.join(name);
        let bin = project.join("src/bin");
        // A fresh project each time: no example of an earlier run stays.
        let _ = std::fs::remove_dir_all(&project);
        std::fs::create_dir_all(&bin).map_err(|e| io(&bin, e))?;
        let manifest = format!(
            "[package]\nname = \"doc-example-{name}\"\nversion = \"0.0.0\"\nedition = \"2024\"\npublish = false\n\n\
             [dependencies]\n{package} = {{ path = {:?} }}\n\n# Not a member of the softgrasp workspace above it.\n[workspace]\n",
            dir.display().to_string()
        );
        let write =
            |path: PathBuf, text: &str| std::fs::write(&path, text).map_err(|e| io(&path, e));
        write(project.join("Cargo.toml"), &manifest)?;
        std::fs::copy(&lock, project.join("Cargo.lock")).map_err(|e| io(&lock, e))?;
        for (k, code) in blocks.iter().enumerate() {
            write(bin.join(format!("example_{k}.rs")), &program(code))?;
        }
        eprintln!("doc-examples: {package}: {} example(s)", blocks.len());
        let status = Command::new(env!("CARGO"))
            .args(["check", "--quiet", "--bins", "--manifest-path"])
            .arg(project.join("Cargo.toml"))
            .env("CARGO_TARGET_DIR", base.join("target"))
            .status()
            .map_err(|e| format!("cannot start cargo: {e}"))?;
        checked += blocks.len();
        if !status.success() {
            failed.push(package);
        }
    }
    if failed.is_empty() {
        eprintln!("doc-examples: {checked} examples compile in projects of their crate alone");
        Ok(())
    } else {
        Err(format!("doc examples that need more than their crate: {}", failed.join(", ")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rust_blocks_are_taken_with_their_hidden_lines_and_others_skipped() {
        let lib = "//! Text.\n//!\n//! ```\n//! use a::b;\n//! let x = 1;\n//! # Ok::<(), E>(())\n//! ```\n\
                   //! ```toml\n//! key = 1\n//! ```\n//! ```no_run\n//! fn main() {}\n//! ```\nmod m;\n";
        let blocks = examples(lib);
        assert_eq!(blocks, ["use a::b;\nlet x = 1;\nOk::<(), E>(())\n", "fn main() {}\n"]);
        let p = program(&blocks[0]);
        assert!(p.starts_with("fn main() {\n    let example = || {\nuse a::b;\nlet x = 1;"), "{p}");
        assert!(p.ends_with("    };\n    example().expect(\"the example runs\");\n}\n"), "{p}");
        assert_eq!(program(&blocks[1]), "fn main() {}\n");
        assert_eq!(program("let y = 2;\n"), "fn main() {\nlet y = 2;\n}\n");
    }
}
