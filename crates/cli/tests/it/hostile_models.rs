//! Hostile robots and object shapes, generated at test time: each is refused quickly with exit
//! code 2 and one bounded stderr line naming the file or the field, before the work its size
//! would cost (a URDF over `MAX_LINKS`, a shape over its constructor's limit); names and
//! option values from the user are escaped and cut.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

use softgrasp_multibody::MAX_LINKS;
use softgrasp_testkit::{output_within, scratch_dir};

/// `softgrasp_contact`'s limits (not a dependency of this crate): `MAX_FACES`,
/// `MAX_SECTION_SIDES`, `MAX_VERTICES`.
const MAX_FACES: usize = 150;
const MAX_SECTION_SIDES: usize = 500;
const MAX_VERTICES: usize = 1000;

/// Far longer than any of these refusals takes, even in a debug build.
const PATIENCE: Duration = Duration::from_secs(60);

/// Longest line a refusal may print, in characters.
const MAX_LINE: usize = 600;

fn repo(path: &str) -> String {
    format!("{}/../../{path}", env!("CARGO_MANIFEST_DIR"))
}

/// A fresh directory for one test's files.
fn workdir(tag: &str) -> PathBuf {
    scratch_dir(&format!("hostile-model-{tag}"))
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path.to_str().unwrap().to_string()
}

/// The one line `softgrasp args` is refused with (without `softgrasp: ` and the newline),
/// after checking the refusal: within [`PATIENCE`], exit code 2, nothing on stdout, one line of
/// at most [`MAX_LINE`] characters without a raw control character.
fn refusal(args: &[&str]) -> String {
    let child = Command::new(env!("CARGO_BIN_EXE_softgrasp"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("binary runs");
    let out = output_within(child, PATIENCE, &format!("softgrasp {:?}", &args[..2]));
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(out.stdout.is_empty());
    let line = err.strip_suffix('\n').unwrap_or_else(|| panic!("no line end: {err}"));
    assert!(!line.contains('\n') && !line.chars().any(char::is_control), "{line}");
    assert!(line.chars().count() <= MAX_LINE, "{} characters", line.chars().count());
    line.strip_prefix("softgrasp: ").unwrap_or_else(|| panic!("{line}")).to_string()
}

/// A URDF of `links` links: a base and `links - 1` revolute joints on it, each moving a
/// 1 kg link; `tail` follows the root element.
fn star_urdf(links: usize, tail: &str) -> String {
    let mut text = String::from("<robot name=\"star\"><link name=\"base\"/>");
    for i in 1..links {
        text += &format!(
            "<link name=\"l{i}\"><inertial><origin xyz=\"0.1 0 0\"/><mass value=\"1\"/>\
             <inertia ixx=\"0.1\" ixy=\"0\" ixz=\"0\" iyy=\"0.1\" iyz=\"0\" izz=\"0.1\"/></inertial></link>\
             <joint name=\"j{i}\" type=\"revolute\"><parent link=\"base\"/><child link=\"l{i}\"/>\
             <axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>"
        );
    }
    text + "</robot>" + tail
}

/// The paper's own `[object.shape]`.
const PAPER_SHAPE: &str = "kind = \"prism\"\ncross_section = [[0.092, 1.833], [0.048, 1.833], [0.048, 2.618]]\nlength = 0.6\n";

/// The paper's scenario with `urdf` as its robot and `shape` as its `[object.shape]` table.
fn scenario(urdf: &str, shape: &str) -> String {
    let paper = std::fs::read_to_string(repo("scenarios/paper.toml")).unwrap();
    let (head, rest) = paper.split_once("[object.shape]").unwrap();
    let (_, fingers) = rest.split_once("length = 0.60").unwrap();
    let head = head.replace("../robots/paper_hand_arm.urdf", urdf);
    format!("{head}[object.shape]\n{shape}{fingers}")
}

/// A TOML array of `n` unit vectors spread over the sphere (a Fibonacci lattice).
fn directions(n: usize) -> String {
    let turn = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let rows: Vec<String> = (0..n)
        .map(|i| {
            let y = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let (r, a) = ((1.0 - y * y).sqrt(), turn * i as f64);
            format!("[{}, {y}, {}]", r * a.cos(), r * a.sin())
        })
        .collect();
    format!("[{}]", rows.join(", "))
}

/// A URDF with one link more than [`MAX_LINKS`] is refused by every command before it is
/// parsed (the unclosed tag at its end would be the parser's complaint), naming the file and
/// the count; so is a scenario that uses it, naming `robot.urdf`.
#[test]
fn a_urdf_over_the_link_limit_is_refused_before_parsing() {
    let dir = workdir("links");
    let urdf = write(&dir, "over.urdf", &star_urdf(MAX_LINKS + 1, "<unclosed"));
    let expected =
        format!("{urdf}: has {} <link> elements; at most {MAX_LINKS} are supported", MAX_LINKS + 1);
    for command in ["dynamics", "bench"] {
        assert_eq!(refusal(&[command, "--urdf", &urdf]), expected);
    }
    let toml = write(&dir, "over.toml", &scenario(&urdf, PAPER_SHAPE));
    let out = dir.join("out");
    let line = refusal(&["run", &toml, "--out", out.to_str().unwrap()]);
    assert_eq!(line, format!("{toml}: robot.urdf: {expected}"));
    assert!(!out.exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A 1 MB link name, defined twice, is shown cut at 120 characters.
#[test]
fn a_huge_duplicate_name_is_cut() {
    let dir = workdir("name");
    let name = "x".repeat(1 << 20);
    let link = format!("<link name=\"{name}\"/>");
    let urdf = write(&dir, "dup.urdf", &format!("<robot name=\"r\">{link}{link}</robot>"));
    let line = refusal(&["dynamics", "--urdf", &urdf]);
    assert_eq!(line, format!("{urdf}: link '{}…': is defined twice", "x".repeat(120)));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `--frame` and `--q` values are escaped and cut; a `--q` of the wrong length on a model of
/// `MAX_LINKS - 1` joints names three of them and counts the rest.
#[test]
fn option_values_and_joint_lists_stay_one_bounded_line() {
    let arm = repo("robots/arm7.urdf");
    let line = refusal(&["dynamics", "--urdf", &arm, "--frame", "\u{1b}[31mred\nx"]);
    assert_eq!(line, format!("--frame '\\u{{1b}}[31mred\\nx': {arm} has no link of that name"));
    let long = "\u{7}".repeat(50_000);
    let line = refusal(&["dynamics", "--urdf", &arm, "--frame", &long]);
    // Cut at 120 characters of the escaped text: 24 escapes of 5.
    let cut = "\\u{7}".repeat(24);
    assert_eq!(line, format!("--frame '{cut}…': {arm} has no link of that name"));
    let line = refusal(&["dynamics", "--urdf", &arm, "--q", "1,\u{1b}[2J"]);
    assert_eq!(line, "--q: '\\u{1b}[2J' is not a number");
    let dir = workdir("joints");
    let urdf = write(&dir, "star.urdf", &star_urdf(MAX_LINKS, ""));
    let joints = MAX_LINKS - 1;
    let line = refusal(&["dynamics", "--urdf", &urdf, "--q", "1,2"]);
    assert_eq!(
        line,
        format!(
            "--q: 2 numbers given, the model has {joints} joints ('j1', 'j2', 'j3', … and {} more)",
            joints - 3
        )
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Object shapes one element over their constructor's limit are refused at once, naming the
/// list: planes (the review's 3,000 took minutes), prism sides and hull vertices.
#[test]
fn shapes_over_their_limits_are_refused_naming_the_list() {
    let dir = workdir("shapes");
    let urdf = repo("robots/paper_hand_arm.urdf");
    let section: Vec<String> = (0..=MAX_SECTION_SIDES)
        .map(|_| format!("[0.05, {}]", std::f64::consts::TAU / (MAX_SECTION_SIDES + 1) as f64))
        .collect();
    let planes = |n: usize| {
        format!(
            "kind = \"planes\"\nnormals = {}\noffsets = [{}]\n",
            directions(n),
            vec!["0.05"; n].join(", ")
        )
    };
    let cases = [
        (
            format!("kind = \"prism\"\ncross_section = [{}]\nlength = 0.6\n", section.join(", ")),
            format!(
                "object.shape.cross_section: {} cross-section sides given, more than the {MAX_SECTION_SIDES} supported",
                MAX_SECTION_SIDES + 1
            ),
        ),
        (
            planes(MAX_FACES + 1),
            format!(
                "object.shape.normals: {} planes given, more than the {MAX_FACES} supported",
                MAX_FACES + 1
            ),
        ),
        (
            planes(3000),
            format!("object.shape.normals: 3000 planes given, more than the {MAX_FACES} supported"),
        ),
        (
            format!("kind = \"vertices\"\nvertices = {}\n", directions(MAX_VERTICES + 1)),
            format!(
                "object.shape.vertices: {} vertices given, more than the {MAX_VERTICES} supported",
                MAX_VERTICES + 1
            ),
        ),
    ];
    for (i, (shape, expected)) in cases.iter().enumerate() {
        let toml = write(&dir, &format!("shape{i}.toml"), &scenario(&urdf, shape));
        let out = dir.join(format!("out{i}"));
        let line = refusal(&["run", &toml, "--out", out.to_str().unwrap()]);
        assert_eq!(line, format!("{toml}: {expected}"));
        assert!(!out.exists());
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
