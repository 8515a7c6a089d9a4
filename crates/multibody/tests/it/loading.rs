//! URDF loading: supported features are represented faithfully, unsupported ones refused with
//! one line naming the file, the element and the reason.

use crate::common::{Rng, random_urdf, random_urdf_with_mimics, robot_files, state};
use nalgebra::{Matrix3, Vector3};
use softgrasp_multibody::{self as mb, Data, LoadOptions, Model, ModelError};
use softgrasp_spatial::so3;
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
}

#[test]
fn mimic_joints_follow_their_master() {
    let urdf = robot(
        &(link("a")
            + &link("b")
            + &link("c")
            + &joint("j1", "revolute", "base", "a", "")
            + &joint(
                "j2",
                "revolute",
                "a",
                "b",
                "<mimic joint=\"j1\" multiplier=\"-2\" offset=\"0.5\"/>",
            )
            + &joint("j3", "prismatic", "base", "c", "<mimic joint=\"j1\"/>")),
    );
    let model = Model::from_urdf_str(&urdf, "test.urdf").unwrap();
    assert_eq!((model.nq(), model.nv(), model.nbodies()), (1, 1, 3));
    assert_eq!(model.joint_names().collect::<Vec<_>>(), ["j1"]);
    let names: Vec<&str> = model.mimics.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(names, ["j2", "j3"]);
    let j2 = &model.mimics[0];
    assert_eq!((j2.master, j2.multiplier, j2.offset), (0, -2.0, 0.5));
    assert_eq!((model.mimics[1].multiplier, model.mimics[1].offset), (1.0, 0.0));
    assert_eq!(model.coordinates, [0, 0, 0]);
    // The mimic body's joint value: its frame turns by -2 q + 0.5 about z relative to a.
    let mut data = Data::new(&model);
    mb::forward_kinematics(&model, &mut data, &[0.3]).unwrap();
    let (fa, fb) = (model.frame_id("a").unwrap(), model.frame_id("b").unwrap());
    let r_ab = mb::frame_placement(&model, &data, fa).rotation.transpose()
        * mb::frame_placement(&model, &data, fb).rotation;
    let angle = so3::log(&r_ab);
    assert!((angle - Vector3::new(0.0, 0.0, -2.0 * 0.3 + 0.5)).amax() < 1e-15, "{angle}");
    // The fixture with a mimic loads as one coordinate.
    let good = fixtures().join("good/mimic.urdf");
    let model = Model::from_urdf_file(&good).unwrap();
    assert_eq!((model.nv(), model.nbodies(), model.mimics[0].multiplier), (1, 2, -1.0));
    // The fixture with a joint that moves no mass loads with a warning naming it.
    let massless = Model::from_urdf_file(fixtures().join("good/massless_joint.urdf")).unwrap();
    assert_eq!(massless.massless, [1]);
    assert!(massless.warnings[0].contains("joint 'j2': moves no mass"), "{:?}", massless.warnings);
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
    assert!(refused(&two_roots).contains("several root links ('base', 'loose')"));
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
    assert_eq!(
        refused(&negative),
        "test.urdf: link 'a' <inertial>: <mass> value = -1 is out of range [0, 1e6] kg"
    );
    let huge = robot(
        &(link("a").replace("mass value=\"1\"", "mass value=\"1e300\"")
            + &joint("j", "revolute", "base", "a", "")),
    );
    assert!(refused(&huge).contains("<mass> value = 1e300 is out of range [0, 1e6] kg"));
}

/// A joint that moves no mass (its link has no <inertial>, as romeo's gripper joints) loads
/// with a warning naming it, or is refused when strict; kinematics and inverse dynamics work,
/// forward dynamics refuses it naming the joint.
#[test]
fn a_massless_joint_warns_and_forward_dynamics_refuses_it() {
    let urdf = robot(
        &("<link name=\"a\"/>".to_string()
            + &joint("j", "revolute", "base", "a", "")
            + &link("c")
            + &joint("m", "revolute", "base", "c", "")),
    );
    let model = Model::from_urdf_str(&urdf, "test.urdf").unwrap();
    assert_eq!(model.massless, [0]);
    assert_eq!(
        model.warnings,
        ["test.urdf: joint 'j': moves no mass at q = 0 (its links have no <inertial>, or all \
          their mass lies on its axis): the mass matrix is singular; kinematics and inverse \
          dynamics work, forward dynamics and simulation refuse the model"]
    );
    let strict = Model::from_urdf_str_with(&urdf, "test.urdf", &LoadOptions { strict: true });
    let strict = strict.unwrap_err().to_string();
    assert!(strict.starts_with("test.urdf: joint 'j': moves no mass at q = 0"), "{strict}");
    assert!(!strict.contains("refuse the model"), "{strict}");
    // H has a zero row and column for j, the other joint's entry is 0.01 + 1 · 0.1².
    let mut data = Data::new(&model);
    let (q, v, a) = ([0.3, -0.2], [0.5, 1.0], [2.0, -1.0]);
    let h = mb::crba(&model, &mut data, &q).unwrap().clone();
    assert_eq!(h.row(0).amax(), 0.0);
    approx::assert_relative_eq!(h[(1, 1)], 0.11, epsilon = 1e-15);
    let tau = mb::rnea(&model, &mut data, &q, &v, &a, &Vector3::zeros()).unwrap();
    assert_eq!(tau[0], 0.0);
    approx::assert_relative_eq!(tau[1], 0.11 * a[1], epsilon = 1e-15);
    let err = mb::aba(&model, &mut data, &q, &v, &[0.0; 2], &Vector3::zeros()).unwrap_err();
    assert_eq!(err, mb::ForwardError::MasslessJoint { joint: "j".to_string() });
    assert_eq!(
        err.to_string(),
        "joint 'j' moves no mass at q = 0: the mass matrix is singular, so forward dynamics is undefined"
    );
    // A wrong size is still a size error.
    let size = mb::aba(
        &Model::from_urdf_str(&robot(&(link("a") + &joint("j", "revolute", "base", "a", ""))), "t")
            .unwrap(),
        &mut data,
        &q,
        &v,
        &q,
        &Vector3::zeros(),
    );
    assert!(matches!(size, Err(mb::ForwardError::Size(_))), "{size:?}");
}

/// Triangle-inequality violations load with a warning naming the file and the link, or are
/// refused with `strict`; round-off below zero is accepted silently.
#[test]
fn doubtful_inertias_warn_and_strict_refuses_them() {
    let triangle = robot(
        &(link("a").replace("izz=\"0.1\"", "izz=\"0.5\"")
            + &joint("j", "revolute", "base", "a", "")),
    );
    let model = Model::from_urdf_str(&triangle, "test.urdf").unwrap();
    assert_eq!(model.warnings.len(), 1);
    let w = &model.warnings[0];
    assert!(
        w.starts_with("test.urdf: link 'a' <inertial>: inertia with principal moments")
            && w.contains("breaks the triangle inequality")
            && !w.contains('\n'),
        "{w}"
    );
    let strict = Model::from_urdf_str_with(&triangle, "test.urdf", &LoadOptions { strict: true })
        .unwrap_err()
        .to_string();
    assert!(
        strict.contains("breaks the triangle inequality") && !strict.contains("loaded"),
        "{strict}"
    );
    // A principal moment of -2.2e-22 on a trace of 0.2 (hyq's round-off) is zero.
    let round_off = robot(
        &(link("a").replace("izz=\"0.1\"", "izz=\"-2.2e-22\"")
            + &joint("j", "revolute", "base", "a", "")),
    );
    let model = Model::from_urdf_str(&round_off, "test.urdf").unwrap();
    assert!(model.warnings.is_empty(), "{:?}", model.warnings);
    assert!(
        Model::from_urdf_str(&robot(&(link("a") + &joint("j", "revolute", "base", "a", ""))), "t")
            .unwrap()
            .warnings
            .is_empty()
    );
}

/// Deep nesting is refused before the (recursive) parser sees it; non-regular and oversized
/// files are refused before they are read.
#[test]
fn hostile_input_is_refused_without_reading_it_all() {
    let depth = 20_000;
    let deep = format!(
        "<robot name=\"r\"><link name=\"base\"/>{}{}</robot>",
        "<a>".repeat(depth),
        "</a>".repeat(depth)
    );
    assert!(refused(&deep).contains("XML elements nested deeper than 64 levels"));
    // Comments, CDATA and quoted '>' do not count as elements.
    let fine = robot(
        &(link("a")
            + "<!-- <x><y><z> --><![CDATA[<p><q>]]>"
            + &joint("j", "revolute", "base", "a", "")),
    )
    .replace("<robot name=\"r\">", "<?xml version=\"1.0\"?><robot name=\"r>\">");
    Model::from_urdf_str(&fine, "test.urdf").unwrap();
    let dir = std::env::temp_dir().join(format!("softgrasp-loading-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let err = Model::from_urdf_file(&dir).unwrap_err().to_string();
    assert!(err.ends_with(": is not a regular file"), "{err}");
    let big = dir.join("big.urdf");
    // A sparse file: no disk is used.
    std::fs::File::create(&big).unwrap().set_len(mb::MAX_URDF_BYTES + 1).unwrap();
    let err = Model::from_urdf_file(&big).unwrap_err().to_string();
    assert!(err.contains("is larger than 67108864 bytes (64 MiB)"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// More than [`mb::MAX_LINKS`] links or joints are refused before the file is parsed (the
/// garbage at the end would make the parser refuse it otherwise); exactly that many load.
#[test]
fn too_many_links_or_joints_are_refused_before_parsing() {
    let n = mb::MAX_LINKS;
    let fixed = |i: usize| {
        format!(
            "<link name=\"l{i}\"/><joint name=\"j{i}\" type=\"fixed\"><parent link=\"{}\"/><child link=\"l{i}\"/></joint>",
            if i == 1 { "base".to_string() } else { format!("l{}", i - 1) }
        )
    };
    let at_limit = robot(&(1..n).map(fixed).collect::<String>());
    assert_eq!(Model::from_urdf_str(&at_limit, "test.urdf").unwrap().frames.len(), n);
    let over = robot(&(1..=n).map(fixed).collect::<String>()) + "<unclosed";
    let over_by_one = |element: &str| {
        format!("test.urdf: has {} <{element}> elements; at most {n} are supported", n + 1)
    };
    assert_eq!(refused(&over), over_by_one("link"));
    let joints = robot(&"<joint name=\"j\" type=\"fixed\"/>".repeat(n + 1)) + "<unclosed";
    assert_eq!(refused(&joints), over_by_one("joint"));
    // A transmission's <joint> is not one of the robot's.
    let transmissions = "<transmission name=\"t\"><joint name=\"j\"/></transmission>".repeat(n + 1);
    assert_eq!(Model::from_urdf_str(&robot(&transmissions), "test.urdf").unwrap().nv(), 0);
}

/// Every name a loader error or warning shows is escaped and cut: a 1 MB duplicate name gives
/// a line of 150 characters, [`mb::MAX_LINKS`] root links a list of three and a count.
#[test]
fn names_in_messages_are_escaped_and_cut() {
    let long = "x".repeat(1 << 20);
    let cut = format!("'{}…'", "x".repeat(softgrasp_message::MAX_NAME));
    let duplicate = robot(&(link(&long) + &link(&long)));
    let text = refused(&duplicate);
    assert_eq!(text, format!("test.urdf: link {cut}: is defined twice"));
    assert!(text.chars().count() < 160, "{} characters", text.chars().count());
    // XML allows C1 controls (U+009B, the terminal's CSI) raw and a newline as a reference.
    let escaped = robot(&(link("a") + &joint("j&#10;k", "revolute", "base", "no\u{9b}31m", "")));
    assert_eq!(refused(&escaped), "test.urdf: joint 'j\\nk': link 'no\\u{9b}31m' does not exist");
    let roots =
        robot(&(1..mb::MAX_LINKS).map(|i| format!("<link name=\"r{i}\"/>")).collect::<String>());
    assert_eq!(
        refused(&roots),
        format!(
            "test.urdf: robot 'r': has several root links ('base', 'r1', 'r2', … and {} more); a URDF is one tree",
            mb::MAX_LINKS - 3
        )
    );
    // Every other message that shows a name: each name cut, the line bounded.
    let long = "x".repeat(1000);
    let j = |extra: &str| joint(&long, "revolute", "base", "a", extra);
    let cases = [
        robot(
            &(link(&long).replace("value=\"1\"", "value=\"-1\"")
                + &joint("j", "revolute", "base", &long, "")),
        ),
        robot(&(link("a") + &j("").replace("0 0 1", "0 0 0"))),
        robot(&(link("a") + &j("").replace("lower=\"-1\"", "lower=\"2\""))),
        robot(&(link("a") + &j("<dynamics damping=\"-1\"/>"))),
        robot(&(link("a") + &j("<origin xyz=\"1e5 0 0\"/>"))),
        robot(
            &(link("a")
                + &joint("j", "revolute", "base", "a", "")
                + &link(&long)
                + &joint(&long, "revolute", "a", &long, &format!("<mimic joint=\"{long}\"/>"))),
        ),
        robot(
            &(link("a")
                + &joint("j", "revolute", "base", "a", "")
                + &link("b")
                + &joint("k", "revolute", "a", "b", &format!("<mimic joint=\"{long}\"/>"))),
        ),
        robot(
            &(link("a")
                + &link(&long)
                + &joint("j", "revolute", "base", "a", "")
                + &joint("k", "revolute", "base", &long, "")
                + &joint(&long, "revolute", "a", &long, "")),
        ),
        format!("<robot name=\"{long}\"><link name=\"{long}\"/><link name=\"b\"/></robot>"),
        robot(
            &(link(&long)
                + &link("b")
                + &joint("j", "revolute", &long, "b", "")
                + &joint("k", "revolute", "b", &long, "")),
        ),
    ];
    let head = |text: &str| text.chars().take(300).collect::<String>();
    for urdf in &cases {
        let text = refused(urdf);
        assert!(text.contains(&cut) && !text.contains(&"x".repeat(200)), "{}", head(&text));
        assert!(text.chars().count() < 600, "{} characters: {}", text.chars().count(), head(&text));
    }
    let warned = robot(
        &(link(&long).replace("izz=\"0.1\"", "izz=\"0.5\"")
            + &joint("j", "revolute", "base", &long, "")),
    );
    let massless = robot(&("<link name=\"a\"/>".to_string() + &j("")));
    for (urdf, element) in
        [(warned, format!("link {cut} <inertial>")), (massless, format!("joint {cut}"))]
    {
        let warning = &Model::from_urdf_str(&urdf, "test.urdf").unwrap().warnings[0];
        assert!(warning.starts_with(&format!("test.urdf: {element}: ")), "{}", head(warning));
        assert!(warning.chars().count() < 400, "{warning}");
    }
}

/// Self-closing elements count as one level below their parent, as any element: 70 siblings
/// are at depth 2, and 65 nested elements are refused whether the innermost has content.
#[test]
fn nesting_counts_every_element_once() {
    let siblings = robot(&"<a/>".repeat(70));
    assert_eq!(Model::from_urdf_str(&siblings, "test.urdf").unwrap().frames.len(), 1);
    // `<robot>` is level 1, then `inner` levels of `<a>`, then the innermost element.
    let nested = |inner: usize, innermost: &str| {
        robot(&format!("{}{innermost}{}", "<a>".repeat(inner), "</a>".repeat(inner)))
    };
    for innermost in ["<b/>", "<b></b>"] {
        Model::from_urdf_str(&nested(62, innermost), "test.urdf").unwrap();
        assert_eq!(
            refused(&nested(63, innermost)),
            "test.urdf: XML elements nested deeper than 64 levels: not a URDF"
        );
    }
}

/// `H` positive on its diagonal at `q = 0` but indefinite (two coaxial joints, the first
/// link's moment about the axis negative) is refused by the check at a generic `q`.
#[test]
fn an_indefinite_mass_matrix_is_refused() {
    let urdf = robot(
        &(link("a").replace("izz=\"0.1\"", "izz=\"-0.05\"")
            + &joint("j1", "revolute", "base", "a", "")
            + &link("b")
            + &joint("j2", "revolute", "a", "b", "")),
    );
    assert_eq!(
        refused(&urdf),
        "test.urdf: robot 'r': the mass matrix is not positive definite (at q_i = sin(1.3 i + 0.5)): an inertia is not positive semi-definite"
    );
}

/// What the model never reads cannot refuse a URDF: visuals, collisions and materials (a
/// `<texture/>` without a file, as in icub), and an unphysical inertia fixed to the world
/// only warns. Limits beyond ±1e4 are how URDFs write "none".
#[test]
fn what_the_model_does_not_use_does_not_refuse_a_urdf() {
    let visual = "<visual><geometry><mesh/></geometry><material name=\"m\"><texture/></material></visual><collision><geometry><box/></geometry></collision>";
    let urdf = robot(
        &(link("a").replace("</link>", &format!("{visual}</link>"))
            + "<material name=\"top\"><texture/></material>"
            + &joint("j", "revolute", "base", "a", "")
                .replace("lower=\"-1\" upper=\"1\"", "lower=\"-1e16\" upper=\"1e16\"")
            + &link("antenna").replace("ixx=\"0.1\" ixy=\"0\"", "ixx=\"0.1\" ixy=\"0.5\"")
            + "<joint name=\"f\" type=\"fixed\"><parent link=\"base\"/><child link=\"antenna\"/></joint>"),
    );
    let model = Model::from_urdf_str(&urdf, "test.urdf").unwrap();
    let l = model.joints[0].limits;
    assert_eq!((l.lower, l.upper), (f64::NEG_INFINITY, f64::INFINITY));
    assert_eq!(model.warnings.len(), 1, "{:?}", model.warnings);
    assert!(
        model.warnings[0].contains("link 'antenna' <inertial>")
            && model.warnings[0].contains("is not positive semi-definite; fixed to the world"),
        "{}",
        model.warnings[0]
    );
}

#[test]
fn missing_file_is_refused_naming_it() {
    let err = Model::from_urdf_file("/nonexistent/robot.urdf").unwrap_err();
    assert!(matches!(err, ModelError::Read { .. }));
    assert!(err.to_string().starts_with("/nonexistent/robot.urdf: "));
}

fn fixtures() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures")
}

/// Every file under `tests/fixtures/bad` is refused, with its own name in the message and,
/// where its comment has an `EXPECT: ...` line, that text in the message.
#[test]
fn bad_fixture_files_are_refused() {
    let entries = std::fs::read_dir(fixtures().join("bad")).expect("tests/fixtures/bad exists");
    let mut count = 0;
    for path in entries.filter_map(|e| e.ok().map(|e| e.path())) {
        let err =
            Model::from_urdf_file(&path).expect_err(&format!("{} must be refused", path.display()));
        let text = err.to_string();
        assert!(text.starts_with(&path.display().to_string()) && !text.contains('\n'), "{text}");
        let source = std::fs::read_to_string(&path).unwrap();
        if let Some(expect) = source.lines().find_map(|l| l.trim().strip_prefix("EXPECT: ")) {
            let expect = expect.trim_end_matches("-->").trim();
            assert!(text.contains(expect), "{}: {text}\n  expected: {expect}", path.display());
        }
        count += 1;
    }
    assert!(count >= 19, "{count} bad fixtures");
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
    assert_eq!(tip.body, Some(mb::BodyId(1)));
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
        files.push((format!("random seed {seed} with mimics"), random_urdf_with_mimics(seed, 14)));
    }
    for (name, text) in files {
        let model = Model::from_urdf_str(&text, &name).unwrap();
        let robot = urdf_rs::read_from_string(&text).unwrap();
        let mut data = Data::new(&model);
        let mut rng = Rng::new(3);
        let (q, v, _) = state(&mut rng, model.nv());
        let ke_model = mb::kinetic_energy(&model, &mut data, &q, &v).unwrap();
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
