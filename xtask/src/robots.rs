//! `cargo xtask robots [--check]`: the generated robot descriptions.
//!
//! `robots` writes every generated file (deterministically: each is a pure function of the
//! generator's constants). `robots --check` regenerates them in memory and fails on the first
//! committed file that differs, naming it and the line; then loads every URDF with the project's
//! loader (which refuses unphysical inertias and joints that move no mass) and runs the grasp
//! checks of docs/robots.md, one line per check with what it measured.
//!
//! | module | writes |
//! |---|---|
//! | [`paper_hand_arm`] | `robots/paper_hand_arm.urdf` and its grasp check |
//! | [`arm7`] | `robots/arm7.urdf` |
//! | [`mixed_tree`] | `robots/mixed_tree.urdf` |
//! | [`four_finger_hand`] | `robots/four_finger_hand.urdf` and its grasp check |
//! | [`scaling`] | `robots/scaling/hand_N.urdf`, `scenarios/scaling/hand_N.toml` and their grasp check |

mod arm7;
mod checks;
mod four_finger_hand;
mod mixed_tree;
mod paper_hand_arm;
mod pyfmt;
mod scaling;
mod solids;
mod urdf;

use checks::Report;
use softgrasp_multibody::{LoadOptions, Model};
use std::path::Path;

/// One generated file: its path relative to the workspace root, and its text.
struct Generated {
    path: String,
    text: String,
}

/// Every generated file, in a fixed order.
fn generate() -> Result<Vec<Generated>, String> {
    let urdf = |path: String, u: urdf::Urdf| Generated { path, text: u.text() };
    let mut files = vec![
        urdf("robots/paper_hand_arm.urdf".into(), paper_hand_arm::urdf()),
        urdf("robots/arm7.urdf".into(), arm7::urdf()),
        urdf("robots/mixed_tree.urdf".into(), mixed_tree::urdf()),
        urdf("robots/four_finger_hand.urdf".into(), four_finger_hand::urdf()),
    ];
    for n in scaling::FINGER_COUNTS {
        let hand = urdf(format!("robots/scaling/{}.urdf", scaling::stem(n)), scaling::urdf(n));
        let text = scaling::scenario(n, &hand.text)?;
        files.push(hand);
        files
            .push(Generated { path: format!("scenarios/scaling/{}.toml", scaling::stem(n)), text });
    }
    Ok(files)
}

/// `robots [--check]` under the workspace root `root`.
pub fn task(root: &Path, check: bool) -> Result<(), String> {
    let files = generate()?;
    if check { check_files(root, &files) } else { write_files(root, &files) }
}

fn write_files(root: &Path, files: &[Generated]) -> Result<(), String> {
    for f in files {
        let path = root.join(&f.path);
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        }
        std::fs::write(&path, &f.text).map_err(|e| format!("{}: {e}", f.path))?;
        println!("wrote {}", f.path);
    }
    Ok(())
}

/// `Err` naming the file and its first line that differs from the generated text.
fn compare(root: &Path, f: &Generated) -> Result<(), String> {
    let have = std::fs::read_to_string(root.join(&f.path))
        .map_err(|e| format!("{}: cannot read it ({e}); run `cargo xtask robots`", f.path))?;
    if have == f.text {
        return Ok(());
    }
    let (mut have_lines, mut want_lines) =
        (have.split_inclusive('\n'), f.text.split_inclusive('\n'));
    let mut line = 1;
    while have_lines.next() == want_lines.next() {
        line += 1;
    }
    Err(format!(
        "{}: line {line} differs from what the generator writes; run `cargo xtask robots`",
        f.path
    ))
}

fn check_files(root: &Path, files: &[Generated]) -> Result<(), String> {
    for f in files {
        compare(root, f)?;
    }
    println!("{} generated files match the generator", files.len());
    let mut report = Report::default();
    let mut models = Vec::new();
    for f in files.iter().filter(|f| f.path.ends_with(".urdf")) {
        // Strict: a doubtful inertia or a massless joint, which otherwise load with a
        // warning, fail the check.
        match Model::from_urdf_str_with(&f.text, &f.path, &LoadOptions { strict: true }) {
            Ok(model) => {
                let mass: f64 = model.inertias.iter().map(|i| i.mass).sum();
                report.check(
                    true,
                    format!(
                        "{}: loads, {} links, {} DOF, moving mass {mass:.4} kg, every inertia physical",
                        f.path,
                        model.frames.len(),
                        model.nq()
                    ),
                );
                models.push((f.path.as_str(), model));
            }
            Err(e) => report.check(false, e.to_string()),
        }
    }
    // A robot that did not load has its failure in the report already.
    let loaded = |path: &str| models.iter().find(|(p, _)| *p == path).map(|(_, m)| m);
    if let Some(model) = loaded("robots/paper_hand_arm.urdf") {
        paper_hand_arm::check_grasp(model, &mut report)?;
    }
    if let Some(model) = loaded("robots/four_finger_hand.urdf") {
        four_finger_hand::check_grasp(model, &mut report)?;
    }
    for n in scaling::FINGER_COUNTS {
        scaling::check(root, n, &mut report)?;
    }
    report.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_root(name: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("xtask-robots-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        dir
    }

    #[test]
    fn committed_files_are_what_the_generator_writes() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        for f in generate().unwrap() {
            compare(&root, &f).unwrap();
        }
    }

    #[test]
    fn check_names_the_first_differing_file_and_line() {
        let root = temp_root("differs");
        let files = generate().unwrap();
        write_files(&root, &files).unwrap();
        let path = root.join("robots/arm7.urdf");
        let text = std::fs::read_to_string(&path).unwrap();
        let mut lines: Vec<&str> = text.lines().collect();
        lines[40] = "  <!-- edited by hand -->";
        std::fs::write(&path, lines.join("\n") + "\n").unwrap();
        let err = check_files(&root, &files).unwrap_err();
        assert_eq!(
            err,
            "robots/arm7.urdf: line 41 differs from what the generator writes; run `cargo xtask robots`"
        );
        // A file cut short differs at its first missing line.
        std::fs::write(&path, lines[..10].join("\n") + "\n").unwrap();
        let err = check_files(&root, &files).unwrap_err();
        assert!(err.starts_with("robots/arm7.urdf: line 11 differs"), "{err}");
        std::fs::remove_file(&path).unwrap();
        let err = check_files(&root, &files).unwrap_err();
        assert!(
            err.starts_with("robots/arm7.urdf: cannot read it (") && !err.contains('\n'),
            "{err}"
        );
        std::fs::remove_dir_all(&root).unwrap();
    }

    type GraspCheck = fn(&Model, &mut Report) -> Result<(), String>;

    /// The grasp checks pass on the generated robot and fail when the fingertips are not where
    /// the documented grasp needs them: every tip frame 4 cm further out along its last link.
    #[test]
    fn grasp_checks_fail_on_moved_fingertips() {
        let cases: [(urdf::Urdf, f64, GraspCheck); 2] = [
            (paper_hand_arm::urdf(), 0.14, paper_hand_arm::check_grasp),
            (four_finger_hand::urdf(), 0.035, four_finger_hand::check_grasp),
        ];
        for (u, tip_z, check) in cases {
            let text = u.text();
            let tip_origin = |z: f64| {
                format!(
                    "<origin xyz=\"0 0 {}\" rpy=\"0 0 0\"/>\n  </joint>\n  <!-- massless frame: hemisphere",
                    pyfmt::fmt(z)
                )
            };
            let moved = text.replace(&tip_origin(tip_z), &tip_origin(tip_z + 0.04));
            assert_ne!(moved, text, "test setup: no tip joint found");
            let (mut good, mut bad) = (Report::default(), Report::default());
            check(&Model::from_urdf_str(&text, "good.urdf").unwrap(), &mut good).unwrap();
            check(&Model::from_urdf_str(&moved, "moved.urdf").unwrap(), &mut bad).unwrap();
            good.finish().unwrap();
            let err = bad.finish().unwrap_err();
            assert!(err.starts_with("robots --check: ") && !err.contains('\n'), "{err}");
        }
    }
}
