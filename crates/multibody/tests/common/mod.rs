//! Test models: random URDF trees and the project's robots, and random states.
#![allow(dead_code)]

use softgrasp_multibody::Model;
use std::fmt::Write;
use std::path::PathBuf;

/// A small deterministic generator (xorshift64*), so every test case is reproducible.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    /// Uniform in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
    pub fn vec(&mut self, n: usize, lo: f64, hi: f64) -> Vec<f64> {
        (0..n).map(|_| self.uniform(lo, hi)).collect()
    }
}

fn triple(rng: &mut Rng, lo: f64, hi: f64) -> String {
    format!("{} {} {}", rng.uniform(lo, hi), rng.uniform(lo, hi), rng.uniform(lo, hi))
}

/// A random tree URDF: revolute, continuous, prismatic and fixed joints with general axes,
/// rotated origins, offset and rotated full inertias, massless frame links, branching.
pub fn random_urdf(seed: u64, links: usize) -> String {
    let mut rng = Rng::new(seed);
    let mut s = String::from("<robot name=\"random\">\n<link name=\"root\"/>\n");
    for i in 1..links {
        let parent = if i == 1 { "root".to_string() } else { format!("l{}", rng.below(i - 1) + 1) };
        let parent = if i > 1 && rng.below(4) == 0 { "root".to_string() } else { parent };
        let kind = match rng.below(8) {
            0 => "fixed",
            1 => "prismatic",
            2 => "continuous",
            _ => "revolute",
        };
        let _ = write!(s, "<link name=\"l{i}\">");
        // Every third fixed-joint child is a massless frame; moving joints always carry mass.
        if kind != "fixed" || rng.below(3) != 0 {
            let (a, b, c) =
                (rng.uniform(0.05, 0.5), rng.uniform(0.05, 0.5), rng.uniform(0.05, 0.5));
            // Principal moments from positive "half-moments" satisfy the triangle inequality;
            // the inertial rpy rotates them into a full tensor.
            let _ = write!(
                s,
                "<inertial><origin xyz=\"{}\" rpy=\"{}\"/><mass value=\"{}\"/>\
                 <inertia ixx=\"{}\" ixy=\"0\" ixz=\"0\" iyy=\"{}\" iyz=\"0\" izz=\"{}\"/></inertial>",
                triple(&mut rng, -0.3, 0.3),
                triple(&mut rng, -3.0, 3.0),
                rng.uniform(0.2, 2.0),
                a + b,
                b + c,
                a + c
            );
        }
        let _ = writeln!(s, "</link>");
        let _ = writeln!(
            s,
            "<joint name=\"j{i}\" type=\"{kind}\"><parent link=\"{parent}\"/><child link=\"l{i}\"/>\
             <origin xyz=\"{}\" rpy=\"{}\"/><axis xyz=\"{}\"/>\
             <limit lower=\"-2\" upper=\"2\" effort=\"10\" velocity=\"5\"/></joint>",
            triple(&mut rng, -0.5, 0.5),
            triple(&mut rng, -3.0, 3.0),
            triple(&mut rng, -1.0, 1.0)
        );
    }
    s.push_str("</robot>\n");
    s
}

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

/// Every test model: the robots, and random trees of several sizes.
pub fn models() -> Vec<(String, Model)> {
    let mut out: Vec<(String, Model)> = robot_files()
        .into_iter()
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
