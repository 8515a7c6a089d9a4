//! Test models: random URDF trees and the project's robots, and random states.
#![allow(dead_code)]

use softgrasp_multibody::Model;
use std::path::PathBuf;

pub use softgrasp_testkit::{Rng, random_urdf, random_urdf_with_mimics};

/// The project's robot files.
pub fn robot_files() -> Vec<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../robots");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .map(|rd| rd.filter_map(|e| e.ok().map(|e| e.path())).collect())
        .unwrap_or_default();
    files.retain(|p| p.extension().is_some_and(|e| e == "urdf"));
    files.sort();
    files
}

/// The vendored robots from example-robot-data: `tests/robots/*/*.urdf`.
pub fn vendored_robot_files() -> Vec<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/robots");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("tests/robots exists")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|d| d.is_dir())
        .flat_map(|d| std::fs::read_dir(d).unwrap().filter_map(|e| e.ok().map(|e| e.path())))
        .filter(|p| p.extension().is_some_and(|e| e == "urdf"))
        .collect();
    files.sort();
    assert_eq!(files.len(), 4, "{files:?}");
    files
}

/// Every test model: the robots, the vendored robots, and random trees of several sizes.
pub fn models() -> Vec<(String, Model)> {
    let mut out: Vec<(String, Model)> = robot_files()
        .into_iter()
        .chain(vendored_robot_files())
        .map(|p| {
            let m = Model::from_urdf_file(&p).unwrap_or_else(|e| panic!("{e}"));
            (p.display().to_string(), m)
        })
        .collect();
    for (seed, links) in [(1, 4), (2, 8), (3, 12), (4, 16), (5, 20)] {
        let urdf = random_urdf(seed, links);
        let m =
            Model::from_urdf_str(&urdf, "random.urdf").unwrap_or_else(|e| panic!("{e}\n{urdf}"));
        if m.nv() > 0 {
            out.push((format!("random tree seed {seed}, {links} links"), m));
        }
    }
    // Trees with mimic joints: bodies outnumber coordinates.
    for (seed, links) in [(6, 8), (7, 14), (8, 20), (9, 26)] {
        let urdf = random_urdf_with_mimics(seed, links);
        let m = Model::from_urdf_str(&urdf, "mimic.urdf").unwrap_or_else(|e| panic!("{e}\n{urdf}"));
        assert!(m.has_mimics(), "seed {seed} drew no mimic joint");
        out.push((format!("random tree with mimics seed {seed}, {links} links"), m));
    }
    out
}

/// A random state: positions in [-1.5, 1.5] (inside the generated limits), velocities and
/// accelerations in [-2, 2].
pub fn state(rng: &mut Rng, nv: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    (rng.vec(nv, -1.5, 1.5), rng.vec(nv, -2.0, 2.0), rng.vec(nv, -2.0, 2.0))
}

pub fn max_abs_diff<'a>(
    a: impl IntoIterator<Item = &'a f64>,
    b: impl IntoIterator<Item = &'a f64>,
) -> f64 {
    a.into_iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}
