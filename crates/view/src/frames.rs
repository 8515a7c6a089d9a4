//! The replay's frames: every body placed by the multibody forward kinematics at the recorded
//! joint angles, the object's and the desired attitude's poses, contact points and the plotted
//! series.

use crate::input::{RESOLVED, Run};
use crate::scene::Scene;
use crate::{ViewError, round};
use serde::Serialize;
use softgrasp_multibody::{Data, forward_kinematics, frame_placement};
use std::path::Path;

/// One array per quantity, one entry per frame (poses `[x, y, z, qx, qy, qz, qw]`, flattened
/// per frame).
#[derive(Debug, Default, Serialize)]
pub struct Frames {
    pub t: Vec<f64>,
    /// Every body's world pose, 7 numbers per body.
    pub bodies: Vec<Vec<f64>>,
    pub object: Vec<[f64; 7]>,
    /// `R_d` placed at the object's centre; none for a controller without one.
    pub desired: Option<Vec<[f64; 7]>>,
    /// Per finger: the fingertip centre `x_0i` and its contact point on the face, 6 numbers.
    pub contacts: Vec<Vec<f64>>,
    /// Per finger `f_i`, N.
    pub force: Vec<Vec<f64>>,
    pub attitude_error: Option<Vec<f64>>,
    pub energy: Vec<f64>,
}

impl Frames {
    pub fn new(run: &Run, scene: &Scene) -> Result<Frames, ViewError> {
        let model = &run.model;
        let mut data = Data::new(model);
        let mut frames = Frames {
            desired: run.samples[0].R_d.map(|_| Vec::new()),
            attitude_error: run.samples[0].attitude_error.map(|_| Vec::new()),
            ..Frames::default()
        };
        for s in &run.samples {
            forward_kinematics(model, &mut data, &s.q).map_err(|e| {
                ViewError::new(Path::new(RESOLVED), format!("field 'joint_names': {e}"))
            })?;
            frames.t.push(round::significant(s.t));
            frames.bodies.push(data.x_world.iter().flat_map(round::transform).collect());
            frames.object.push(round::pose(&s.R_WO, &s.p_WO));
            if let (Some(d), Some(r)) = (frames.desired.as_mut(), s.R_d) {
                d.push(round::pose(&r, &s.p_WO));
            }
            let mut contacts = Vec::with_capacity(6 * scene.fingertips.len());
            for (tip, dr) in scene.fingertips.iter().zip(&s.delta_r) {
                let centre = frame_placement(model, &data, tip.frame).translation;
                let n_W = s.R_WO * scene.object.faces()[tip.face].normal_O();
                contacts.extend(round::point(&centre));
                contacts.extend(round::point(&(centre - n_W * *dr)));
            }
            frames.contacts.push(contacts);
            frames.force.push(s.force.iter().map(|f| round::significant(*f)).collect());
            if let (Some(e), Some(x)) = (frames.attitude_error.as_mut(), s.attitude_error) {
                e.push(round::significant(x));
            }
            frames.energy.push(round::significant(s.energy));
        }
        Ok(frames)
    }

    pub fn len(&self) -> usize {
        self.t.len()
    }
}
