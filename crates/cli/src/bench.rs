//! `softgrasp bench`: median time per call of each dynamics kernel.
//!
//! Timed the way `../shared/bench/pin_timings.cpp` times Pinocchio, so the two compare:
//! 31 batches of 2000 calls, the median batch's time per call, at one fixed state.

use crate::input::load_model;
use nalgebra::Vector3;
use softgrasp_multibody::{self as mb, Data};
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;

#[derive(clap::Args)]
pub struct Args {
    /// The robot's URDF.
    #[arg(long)]
    urdf: PathBuf,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
}

const INNER: usize = 2000;
const OUTER: usize = 31;

/// Median over `OUTER` batches of the mean time of `INNER` calls, in ns.
fn median_ns(mut f: impl FnMut()) -> f64 {
    for _ in 0..INNER {
        f();
    }
    let mut t: Vec<f64> = (0..OUTER)
        .map(|_| {
            let start = Instant::now();
            for _ in 0..INNER {
                f();
            }
            start.elapsed().as_nanos() as f64 / INNER as f64
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

pub fn run(args: &Args) -> Result<(), String> {
    let model = load_model(&args.urdf)?;
    let mut data = Data::new(&model);
    let nv = model.nv();
    // A fixed, generic state in [-1, 1]: no symmetry a kernel could exploit.
    let wave =
        |phase: f64| -> Vec<f64> { (0..nv).map(|i| (1.3 * i as f64 + phase).sin()).collect() };
    let (q, v, a, tau) = (wave(0.5), wave(1.7), wave(2.9), wave(4.1));
    let g = Vector3::zeros();
    let d = &mut data;
    let kernels: [(&str, f64); 5] = [
        ("fk", median_ns(|| mb::forward_kinematics(&model, black_box(d), black_box(&q)))),
        ("jacobians", median_ns(|| mb::joint_jacobians(&model, black_box(d), black_box(&q)))),
        (
            "crba",
            median_ns(|| {
                black_box(mb::crba(&model, black_box(d), black_box(&q)));
            }),
        ),
        (
            "rnea",
            median_ns(|| {
                black_box(mb::rnea(&model, black_box(d), black_box(&q), &v, &a, &g));
            }),
        ),
        (
            "aba",
            median_ns(|| {
                black_box(mb::aba(&model, black_box(d), black_box(&q), &v, &tau, &g));
            }),
        ),
    ];
    let file = args.urdf.display().to_string();
    if args.json {
        let mut obj = serde_json::Map::new();
        obj.insert("model".into(), file.into());
        obj.insert("nq".into(), model.nq().into());
        obj.insert("nv".into(), nv.into());
        for (name, ns) in kernels {
            obj.insert(format!("{name}_ns"), ns.into());
        }
        crate::print_line(&serde_json::Value::Object(obj).to_string())?;
    } else {
        let mut table = format!("model {file} nq={} nv={nv}", model.nq());
        for (name, ns) in kernels {
            table.push_str(&format!("\n{name:<10} {ns:>10.1} ns"));
        }
        crate::print_line(&table)?;
    }
    Ok(())
}
