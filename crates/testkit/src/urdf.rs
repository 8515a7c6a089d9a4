//! Random URDF trees for the multibody tests.

use crate::Rng;
use std::fmt::Write;

fn triple(rng: &mut Rng, lo: f64, hi: f64) -> String {
    format!("{} {} {}", rng.range(lo, hi), rng.range(lo, hi), rng.range(lo, hi))
}

/// A random tree URDF: revolute, continuous, prismatic and fixed joints with general axes,
/// rotated origins, offset and rotated full inertias, massless frame links, branching.
pub fn random_urdf(seed: u64, links: usize) -> String {
    generate(seed, links, false)
}

/// As [`random_urdf`], and about one moving joint in three (after the first) is a `<mimic>`
/// of an earlier independent joint (its ancestor or on another branch), with a multiplier in
/// ±[0.3, 2] and an offset in [-0.5, 0.5]; a continuous joint mimics only a continuous one.
pub fn random_urdf_with_mimics(seed: u64, links: usize) -> String {
    generate(seed, links, true)
}

fn generate(seed: u64, links: usize, mimics: bool) -> String {
    let mut rng = Rng::new(seed);
    // Independent moving joints so far: (index, continuous).
    let mut masters: Vec<(usize, bool)> = Vec::new();
    let mut mimic_rng = Rng::new(seed ^ 0x9e37_79b9_7f4a_7c15);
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
            let (a, b, c) = (rng.range(0.05, 0.5), rng.range(0.05, 0.5), rng.range(0.05, 0.5));
            // Principal moments from positive "half-moments" satisfy the triangle inequality;
            // the inertial rpy rotates them into a full tensor.
            let _ = write!(
                s,
                "<inertial><origin xyz=\"{}\" rpy=\"{}\"/><mass value=\"{}\"/>\
                 <inertia ixx=\"{}\" ixy=\"0\" ixz=\"0\" iyy=\"{}\" iyz=\"0\" izz=\"{}\"/></inertial>",
                triple(&mut rng, -0.3, 0.3),
                triple(&mut rng, -3.0, 3.0),
                rng.range(0.2, 2.0),
                a + b,
                b + c,
                a + c
            );
        }
        let _ = writeln!(s, "</link>");
        // A second generator decides the mimics, so that `random_urdf` keeps its trees.
        let mut mimic = String::new();
        if kind != "fixed" {
            let continuous = kind == "continuous";
            let candidates: Vec<usize> =
                masters.iter().filter(|m| m.1 == continuous).map(|m| m.0).collect();
            if mimics && !candidates.is_empty() && mimic_rng.below(3) == 0 {
                let master = candidates[mimic_rng.below(candidates.len())];
                let sign = if mimic_rng.below(2) == 0 { -1.0 } else { 1.0 };
                let _ = write!(
                    mimic,
                    "<mimic joint=\"j{master}\" multiplier=\"{}\" offset=\"{}\"/>",
                    sign * mimic_rng.range(0.3, 2.0),
                    mimic_rng.range(-0.5, 0.5)
                );
            } else {
                masters.push((i, continuous));
            }
        }
        let _ = writeln!(
            s,
            "<joint name=\"j{i}\" type=\"{kind}\"><parent link=\"{parent}\"/><child link=\"l{i}\"/>\
             <origin xyz=\"{}\" rpy=\"{}\"/><axis xyz=\"{}\"/>\
             <limit lower=\"-2\" upper=\"2\" effort=\"10\" velocity=\"5\"/>{mimic}</joint>",
            triple(&mut rng, -0.5, 0.5),
            triple(&mut rng, -3.0, 3.0),
            triple(&mut rng, -1.0, 1.0)
        );
    }
    s.push_str("</robot>\n");
    s
}
