//! URDF loading: supported features are represented faithfully, unsupported ones refused with
//! one line naming the file, the element and the reason.

mod common;

use common::{Rng, random_urdf, robot_files, state};
use nalgebra::{Matrix3, Vector3};
use softgrasp_multibody::{self as mb, Data, Model, ModelError};
use spatial::so3;
use std::path::PathBuf;

fn link(name: &str) -> String {
    format!(
        "<link name=\"{name}\"><inertial><origin xyz=\"0.1 0 0\"/><mass value=\"1\"/>\
         <inertia ixx=\"0.1\" ixy=\"0\" ixz=\"0\" iyy=\"0.1\" iyz=\"0\" izz=\"0.1\"/></inertial></link>"
    )
}

fn joint(name: &str, kind: &str, parent: &str, child: &str, extra: &str) -> String {
    format!(
        "<joint name=\"{name}\" type=\"{kind}\"><parent link=\"{parent}\"/><child link=\"{child}\"/>\
         <axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/>{extra}</joint>"
    )
}

fn robot(body: &str) -> String {
    format!("<robot name=\"r\"><link name=\"base\"/>{body}</robot>")
}

fn refused(urdf: &str) -> String {
    let err = Model::from_urdf_str(urdf, "test.urdf").expect_err("must be refused");
    let text = err.to_string();
    assert!(text.starts_with("test.urdf: "), "error does not name the file: {text}");
    assert!(!text.contains('\n'), "error is not one line: {text}");
    text
}

#[test]
fn unsupported_joints_are_refused_naming_the_joint() {
    for kind in ["floating", "planar", "spherical"] {
        let text = refused(&robot(&(link("a") + &joint("j", kind, "base", "a", ""))));
        assert_eq!(
            text,
            format!(
                "test.urdf: joint 'j': type '{kind}' is not supported (revolute, continuous, prismatic and fixed are)"
            )
        );
    }
    let mimic = robot(
        &(link("a")
            + &link("b")
            + &joint("j1", "revolute", "base", "a", "")
            + &joint("j2", "revolute", "a", "b", "<mimic joint=\"j1\"/>")),
    );
    assert!(refused(&mimic).contains("joint 'j2': <mimic> is not supported"));
}

#[test]
fn broken_structure_is_refused() {
    // A link with two parents: a closed loop.
    let closed = robot(
        &(link("a")
            + &link("b")
            + &joint("j1", "revolute", "base", "a", "")
            + &joint("j2", "revolute", "base", "b", "")
            + &joint("j3", "revolute", "a", "b", "")),
    );
    assert!(refused(&closed).contains("joint 'j3': link 'b' is already the child of joint 'j2'"));
    let unknown = robot(&(link("a") + &joint("j", "revolute", "nowhere", "a", "")));
    assert!(refused(&unknown).contains("joint 'j': link 'nowhere' does not exist"));
    let two_roots = format!("<robot name=\"r\"><link name=\"base\"/>{}</robot>", link("loose"));
    assert!(refused(&two_roots).contains("several root links (base, loose)"));
    let duplicate = robot(&(link("a") + &link("a")));
    assert!(refused(&duplicate).contains("link 'a': is defined twice"));
    assert!(refused("<robot name=\"r\"><link name=").contains("not a readable URDF"));
}

#[test]
fn bad_axes_and_inertias_are_refused() {
    let zero_axis =
        robot(&(link("a") + &joint("j", "revolute", "base", "a", "")).replace("0 0 1", "0 0 0"));
    assert!(
        refused(&zero_axis).contains("joint 'j' <axis>: xyz = [0.0, 0.0, 0.0] is not a direction")
    );
    let negative = robot(
        &(link("a").replace("mass value=\"1\"", "mass value=\"-1\"")
            + &joint("j", "revolute", "base", "a", "")),
    );
    assert!(
        refused(&negative)
            .contains("link 'a' <inertial>: mass -1 is not a finite non-negative number")
    );
    let unphysical = robot(
        &(link("a").replace("izz=\"0.1\"", "izz=\"0.5\"")
            + &joint("j", "revolute", "base", "a", "")),
    );
    assert!(refused(&unphysical).contains("is not physical"));
    // A joint that moves nothing: its link has no <inertial>.
    let massless = robot(
        "<link name=\"a\"/><joint name=\"j\" type=\"revolute\"><parent link=\"base\"/><child link=\"a\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>",
    );
    assert!(refused(&massless).contains("joint 'j': moves no mass at q = 0"));
}

#[test]
fn missing_file_is_refused_naming_it() {
    let err = Model::from_urdf_file("/nonexistent/robot.urdf").unwrap_err();
    assert!(matches!(err, ModelError::Read { .. }));
    assert!(err.to_string().starts_with("/nonexistent/robot.urdf: "));
}

/// Every file under `tests/fixtures/bad` is refused, with its own name in the message.
#[test]
fn bad_fixture_files_are_refused() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures/bad");
    let Ok(entries) = std::fs::read_dir(&dir) else { return };
    for path in entries.filter_map(|e| e.ok().map(|e| e.path())) {
        let err =
            Model::from_urdf_file(&path).expect_err(&format!("{} must be refused", path.display()));
        let text = err.to_string();
        assert!(text.starts_with(&path.display().to_string()) && !text.contains('\n'), "{text}");
    }
}

#[test]
fn joints_limits_and_frames_are_kept() {
    let urdf = robot(
        &(link("a")
            + &link("b")
            + "<link name=\"tip\"/>"
            + &joint(
                "j1",
                "revolute",
                "base",
                "a",
                "<dynamics damping=\"0.5\" friction=\"0.1\"/>",
            )
            + &joint("j2", "continuous", "a", "b", "")
            + "<joint name=\"f\" type=\"fixed\"><parent link=\"b\"/><child link=\"tip\"/><origin xyz=\"0 0 0.3\"/></joint>"),
    );
    let model = Model::from_urdf_str(&urdf, "test.urdf").unwrap();
    assert_eq!(model.joint_names().collect::<Vec<_>>(), ["j1", "j2"]);
    let j1 = &model.joints[0];
    assert_eq!((j1.limits.lower, j1.limits.upper, j1.damping, j1.friction), (-1.0, 1.0, 0.5, 0.1));
    assert!(model.joints[1].continuous && model.joints[1].limits.upper == f64::INFINITY);
    let tip = model.frame(model.frame_id("tip").unwrap());
    assert_eq!(tip.body, Some(1));
    assert_eq!(tip.x_BF.translation, Vector3::new(0.0, 0.0, 0.3));
    assert_eq!(model.frame(model.frame_id("base").unwrap()).body, None);
}

/// Fixed joints merge inertias into the parent body. Checked independently of the merge:
/// the model's kinetic energy equals the sum over URDF links of `½ m |v_com|² + ½ ωᵀ I_W ω`,
/// with each link's centre-of-mass velocity taken from its own frame.
#[test]
fn merged_inertias_give_the_kinetic_energy_of_the_links() {
    let mut files: Vec<(String, String)> = robot_files()
        .into_iter()
        .map(|p| (p.display().to_string(), std::fs::read_to_string(&p).unwrap()))
        .collect();
    for seed in 21..26 {
        files.push((format!("random seed {seed}"), random_urdf(seed, 14)));
    }
    for (name, text) in files {
        let model = Model::from_urdf_str(&text, &name).unwrap();
        let robot = urdf_rs::read_from_string(&text).unwrap();
        let mut data = Data::new(&model);
        let mut rng = Rng::new(3);
        let (q, v, _) = state(&mut rng, model.nv());
        let ke_model = mb::kinetic_energy(&model, &mut data, &q, &v);
        let mut ke_links = 0.0;
        for link in &robot.links {
            let f = model.frame_id(&link.name).unwrap();
            let inertial = &link.inertial;
            let [r, p, y] = inertial.origin.rpy.0;
            let r_LI = so3::exp(&(Vector3::z() * y))
                * so3::exp(&(Vector3::y() * p))
                * so3::exp(&(Vector3::x() * r));
            let com_L = Vector3::from(inertial.origin.xyz.0);
            let i = &inertial.inertia;
            let i_I = Matrix3::new(i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz);
            let (v_com, w) = mb::point_velocity(&model, &data, f, &com_L);
            let r_WI = mb::frame_placement(&model, &data, f).rotation * r_LI;
            ke_links += 0.5 * inertial.mass.value * v_com.norm_squared()
                + 0.5 * w.dot(&(r_WI * i_I * r_WI.transpose() * w));
        }
        assert!(
            (ke_model - ke_links).abs() < 1e-12 * (1.0 + ke_model),
            "{name}: {ke_model} vs {ke_links}"
        );
    }
}
