//! What the grasp checks share: a robot posed by the project's forward kinematics, and the
//! report that prints one line per check with what it measured.

use softgrasp_multibody::{self as mb, Data, Model};
use softgrasp_spatial::Transform;

/// A model at one configuration, its frames placed by [`mb::forward_kinematics`].
pub struct Posed<'a> {
    model: &'a Model,
    data: Data,
}

impl<'a> Posed<'a> {
    pub fn new(model: &'a Model, q: &[f64]) -> Result<Self, String> {
        let mut data = Data::new(model);
        mb::forward_kinematics(model, &mut data, q).map_err(|e| format!("{}: {e}", model.name))?;
        Ok(Self { model, data })
    }

    /// `X_WF` of the link called `frame`.
    pub fn place(&self, frame: &str) -> Result<Transform, String> {
        let id = self
            .model
            .frame_id(frame)
            .ok_or_else(|| format!("{}: no link '{frame}'", self.model.name))?;
        Ok(mb::frame_placement(self.model, &self.data, id))
    }
}

/// Prints each check as it runs, `<what was measured>: ok` or `...: FAILED`, and remembers the
/// failures.
#[derive(Default)]
pub struct Report {
    failures: Vec<String>,
}

impl Report {
    pub fn check(&mut self, ok: bool, line: String) {
        println!("{line}: {}", if ok { "ok" } else { "FAILED" });
        if !ok {
            self.failures.push(line);
        }
    }

    /// `Err` naming the number of failed checks and the first one.
    pub fn finish(self) -> Result<(), String> {
        match self.failures.first() {
            None => Ok(()),
            Some(first) => Err(format!(
                "robots --check: {} check(s) failed, the first: {first}",
                self.failures.len()
            )),
        }
    }
}
