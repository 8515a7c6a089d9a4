//! The mesh files of a URDF's `<visual>`s. A replay is shared, so a mesh is read only from
//! inside the URDF's directory (for `package://NAME/rest` also from its parent): a path that is
//! absolute, or leads outside by `..` or a symbolic link, is refused without looking at what
//! it points to. Each file is read once, within a budget of bytes per replay.

use crate::files::{open_regular, read_bounded};
use crate::{MAX_MESH_BYTES, round};
use softgrasp_message::quoted;
use std::collections::HashMap;
use std::ffi::OsString;
use std::io::ErrorKind;
use std::path::{Component, Path, PathBuf};

/// Symbolic links followed while resolving one mesh path (as Linux's `MAXSYMLINKS`).
const MAX_LINKS: usize = 40;

/// Why no file was found for a mesh in one root; in order of preference when a `package://`
/// path is looked for in two roots and found in neither.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
enum Refusal {
    NotRegular,
    Unreadable(String),
    Links,
    Missing,
    Outside,
}

/// The meshes of one replay: each file read once (by its resolved path), unscaled.
pub struct Meshes {
    /// The URDF's directory and its parent, canonical.
    roots: Vec<PathBuf>,
    /// Per resolved path: its index in `positions`, or why it is not drawn.
    read: HashMap<PathBuf, Result<usize, String>>,
    /// Triangles, 9 numbers each, rounded; a mesh's index is its place here.
    pub positions: Vec<Vec<f64>>,
    /// Bytes that may be read in all, and read so far.
    budget: u64,
    used: u64,
}

impl Meshes {
    /// The meshes of the URDF in `dir`, at most `budget` bytes of them read.
    pub fn new(dir: &Path, budget: u64) -> Result<Meshes, String> {
        let dir = if dir.as_os_str().is_empty() { Path::new(".") } else { dir };
        let root = std::fs::canonicalize(dir).map_err(|e| format!("directory unreadable: {e}"))?;
        let roots = std::iter::once(root.clone()).chain(root.parent().map(Path::to_path_buf));
        let (read, positions) = (HashMap::new(), Vec::new());
        Ok(Meshes { roots: roots.collect(), read, positions, budget, used: 0 })
    }

    /// The index of the mesh file `filename` (as the URDF names it) in [`Self::positions`];
    /// why it is not drawn, otherwise.
    pub fn get(&mut self, filename: &str) -> Result<usize, String> {
        let path = self.locate(filename)?;
        if let Some(known) = self.read.get(&path) {
            return known.clone();
        }
        let read = self.load(&path);
        self.read.insert(path, read.clone());
        read
    }

    /// The regular file `filename` names, every link resolved.
    fn locate(&self, filename: &str) -> Result<PathBuf, String> {
        let (rel, package) = split(filename);
        let roots = if package { &self.roots[..] } else { &self.roots[..1] };
        if rel.has_root() {
            return Err(
                "is an absolute path (meshes are read only from inside the URDF's directory)"
                    .into(),
            );
        }
        let found = roots.iter().map(|root| {
            let path = resolve(root, rel)?;
            match std::fs::symlink_metadata(&path) {
                Ok(m) if m.is_file() => Ok(path),
                Ok(_) => Err(Refusal::NotRegular),
                Err(e) if missing(&e) => Err(Refusal::Missing),
                Err(e) => Err(Refusal::Unreadable(e.to_string())),
            }
        });
        let mut best = Refusal::Outside;
        for candidate in found {
            match candidate {
                Ok(path) => return Ok(path),
                Err(refusal) => best = best.min(refusal),
            }
        }
        Err(match best {
            Refusal::NotRegular => "is not a regular file".into(),
            Refusal::Unreadable(e) => format!("cannot be read: {e}"),
            Refusal::Links => format!("goes through more than {MAX_LINKS} symbolic links"),
            Refusal::Missing => "is missing".into(),
            Refusal::Outside if roots.len() > 1 => {
                "lies outside the URDF's directory and its parent (where package:// paths are looked for)".into()
            }
            Refusal::Outside => "lies outside the URDF's directory".into(),
        })
    }

    /// The triangles of the STL file at `path`, rounded, within the budget.
    fn load(&mut self, path: &Path) -> Result<usize, String> {
        let is_stl = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("stl"));
        if !is_stl {
            return Err("is not an STL file (the only mesh format read)".into());
        }
        let (file, size) = open_regular(path, MAX_MESH_BYTES)?;
        let left = self.budget - self.used;
        if size > left {
            let budget = self.budget;
            return Err(format!("would pass the replay's budget of {budget} bytes of mesh files"));
        }
        let bytes = read_bounded(file, left.min(MAX_MESH_BYTES))?;
        self.used += bytes.len() as u64;
        let positions: Vec<f64> =
            stl_vertices(&bytes)?.iter().flatten().map(|&x| round::fixed(x)).collect();
        if !positions.iter().all(|x| x.is_finite()) {
            return Err("has coordinates that are not finite numbers".into());
        }
        self.positions.push(positions);
        Ok(self.positions.len() - 1)
    }
}

/// The path a mesh's name gives (`package://NAME/rest`: `rest`; `file://` stripped) and
/// whether it is a `package://` one.
fn split(filename: &str) -> (&Path, bool) {
    match filename.strip_prefix("package://") {
        Some(rest) => (Path::new(rest.split_once('/').map_or(rest, |(_, r)| r)), true),
        None => (Path::new(filename.strip_prefix("file://").unwrap_or(filename)), false),
    }
}

/// A mesh's name for a message, quoted: as the URDF gives it, an absolute path by its file
/// name only (no local path goes into the page).
pub fn shown(filename: &str) -> String {
    let (path, _) = split(filename);
    if path.has_root() {
        let name = path.file_name().map(|n| n.to_string_lossy()).unwrap_or_default();
        quoted(&format!("…/{name}"))
    } else {
        quoted(filename)
    }
}

/// A path that does not exist (or runs through a file as if it were a directory).
fn missing(e: &std::io::Error) -> bool {
    matches!(e.kind(), ErrorKind::NotFound | ErrorKind::NotADirectory)
}

/// The components of a relative path, last first (a stack).
fn push(pending: &mut Vec<OsString>, path: &Path) {
    for c in path.components().rev() {
        match c {
            Component::Normal(name) => pending.push(name.to_os_string()),
            Component::ParentDir => pending.push("..".into()),
            Component::CurDir | Component::RootDir | Component::Prefix(_) => {}
        }
    }
}

/// `rel` followed from the canonical directory `root` as the system would, each symbolic link
/// resolved by hand: the path it leads to (which may not exist), or [`Refusal::Outside`] as
/// soon as it would leave `root`, before anything outside is looked at.
fn resolve(root: &Path, rel: &Path) -> Result<PathBuf, Refusal> {
    let mut pending = Vec::new();
    push(&mut pending, rel);
    let mut at = root.to_path_buf();
    let mut links = 0;
    while let Some(part) = pending.pop() {
        if part == ".." {
            if at == root {
                return Err(Refusal::Outside);
            }
            at.pop();
            continue;
        }
        let next = at.join(&part);
        match std::fs::symlink_metadata(&next) {
            Ok(m) if m.file_type().is_symlink() => {
                links += 1;
                if links > MAX_LINKS {
                    return Err(Refusal::Links);
                }
                let target =
                    std::fs::read_link(&next).map_err(|e| Refusal::Unreadable(e.to_string()))?;
                if target.has_root() {
                    // An absolute link is followed only when it names a place inside `root`.
                    let inside = target.strip_prefix(root).map_err(|_| Refusal::Outside)?;
                    push(&mut pending, inside);
                    at = root.to_path_buf();
                } else {
                    push(&mut pending, &target);
                }
            }
            Ok(_) => at = next,
            // Nothing below exists either; a later `..` may still come back.
            Err(e) if missing(&e) => at = next,
            Err(e) => return Err(Refusal::Unreadable(e.to_string())),
        }
    }
    Ok(at)
}

/// The triangle corners of an STL file, binary or ASCII.
fn stl_vertices(bytes: &[u8]) -> Result<Vec<[f64; 3]>, String> {
    let binary_count =
        bytes.get(80..84).map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]) as usize);
    if let Some(n) = binary_count
        && bytes.len() == 84 + 50 * n
    {
        let corner = |t: usize, k: usize| {
            let at = 84 + 50 * t + 12 + 12 * k;
            let f = |o: usize| {
                f32::from_le_bytes([
                    bytes[at + o],
                    bytes[at + o + 1],
                    bytes[at + o + 2],
                    bytes[at + o + 3],
                ]) as f64
            };
            [f(0), f(4), f(8)]
        };
        return Ok((0..n).flat_map(|t| (0..3).map(move |k| corner(t, k))).collect());
    }
    let text =
        std::str::from_utf8(bytes).map_err(|_| "is neither binary nor ASCII STL".to_string())?;
    let mut vertices = Vec::new();
    for line in text.lines() {
        let mut words = line.split_whitespace();
        if words.next() != Some("vertex") {
            continue;
        }
        let v: Vec<f64> = words.filter_map(|w| w.parse().ok()).collect();
        let [x, y, z] = v[..] else {
            return Err(format!("has a vertex line {}", quoted(line.trim())));
        };
        vertices.push([x, y, z]);
    }
    if vertices.is_empty() || vertices.len() % 3 != 0 {
        return Err("is neither binary nor ASCII STL with whole triangles".into());
    }
    Ok(vertices)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::fs::symlink;

    /// A binary STL of `n` triangles, the first with the corners (1, 0, 0), (0, 2, 0), (0, 0, 3).
    fn stl(n: u32) -> Vec<u8> {
        let mut bytes = vec![0u8; 80];
        bytes.extend(n.to_le_bytes());
        for t in 0..n {
            bytes.extend([0u8; 12]);
            let corners = if t == 0 { [1f32, 0., 0., 0., 2., 0., 0., 0., 3.] } else { [0.; 9] };
            corners.iter().for_each(|x| bytes.extend(x.to_le_bytes()));
            bytes.extend([0u8; 2]);
        }
        bytes
    }

    #[test]
    fn binary_and_ascii_stl_read_the_same_triangle() {
        let binary = stl(1);
        let ascii = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 1 0 0\nvertex 0 2 0\nvertex 0 0 3\nendloop\nendfacet\nendsolid t\n";
        let expected = vec![[1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 3.0]];
        assert_eq!(stl_vertices(&binary).unwrap(), expected);
        assert_eq!(stl_vertices(ascii.as_bytes()).unwrap(), expected);
        assert!(stl_vertices(b"solid broken\nvertex 1 2\n").is_err());
        assert!(stl_vertices(&binary[..100]).is_err());
    }

    /// `base/secret.stl` outside `base/pkg/robot`, the URDF's directory, with links in it.
    fn layout(tag: &str) -> PathBuf {
        let base =
            std::env::temp_dir().join(format!("softgrasp-mesh-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&base);
        let robot = base.join("pkg/robot");
        std::fs::create_dir_all(robot.join("meshes/dir.stl")).unwrap();
        std::fs::write(robot.join("meshes/a.stl"), stl(1)).unwrap();
        std::fs::write(base.join("pkg/up.stl"), stl(1)).unwrap();
        std::fs::write(base.join("secret.stl"), stl(1)).unwrap();
        symlink("meshes/a.stl", robot.join("in.stl")).unwrap();
        symlink(robot.join("meshes/a.stl"), robot.join("absolute_in.stl")).unwrap();
        symlink("../../secret.stl", robot.join("out.stl")).unwrap();
        symlink("../../gone.stl", robot.join("out_gone.stl")).unwrap();
        symlink(base.join("secret.stl"), robot.join("absolute_out.stl")).unwrap();
        symlink("loop.stl", robot.join("loop.stl")).unwrap();
        let fifo = robot.join("fifo.stl");
        assert!(std::process::Command::new("mkfifo").arg(&fifo).status().unwrap().success());
        base
    }

    #[test]
    fn meshes_are_read_once_and_only_from_inside_the_urdf_directory() {
        let base = layout("confined");
        let mut meshes = Meshes::new(&base.join("pkg/robot"), MAX_MESH_BYTES).unwrap();
        // One file, however it is named, read once.
        for name in ["meshes/a.stl", "in.stl", "./meshes/../in.stl", "absolute_in.stl"] {
            assert_eq!(meshes.get(name), Ok(0), "{name}");
            assert_eq!(meshes.get(&format!("file://{name}")), Ok(0), "{name}");
            assert_eq!(meshes.get(&format!("package://robot/{name}")), Ok(0), "{name}");
        }
        assert_eq!(meshes.get("package://pkg/robot/meshes/a.stl"), Ok(0));
        assert_eq!(meshes.get("package://pkg/up.stl"), Ok(1));
        assert_eq!(meshes.positions.len(), 2);
        assert_eq!(meshes.positions[0], [1., 0., 0., 0., 2., 0., 0., 0., 3.]);
        assert_eq!(meshes.used, 2 * stl(1).len() as u64);

        let outside = Err("lies outside the URDF's directory".to_string());
        // The same answer whether the file outside exists or not.
        for name in ["../../secret.stl", "../../gone.stl", "out.stl", "out_gone.stl"] {
            assert_eq!(meshes.get(name), outside, "{name}");
        }
        assert_eq!(meshes.get("absolute_out.stl"), outside);
        assert_eq!(meshes.get("../up.stl"), outside);
        assert_eq!(
            meshes.get("package://robot/../../secret.stl"),
            Err("lies outside the URDF's directory and its parent (where package:// paths are looked for)".into())
        );
        let absolute =
            Err("is an absolute path (meshes are read only from inside the URDF's directory)"
                .into());
        let secret = base.join("secret.stl").display().to_string();
        assert_eq!(meshes.get(&secret), absolute);
        assert_eq!(meshes.get(&format!("file://{secret}")), absolute);
        assert_eq!(meshes.get(&format!("package://x/{secret}")), absolute);
        assert_eq!(shown(&format!("file://{secret}")), "'…/secret.stl'");
        assert_eq!(shown("package://robot/meshes/a.stl"), "'package://robot/meshes/a.stl'");

        let not_regular = Err("is not a regular file".to_string());
        assert_eq!(meshes.get("fifo.stl"), not_regular);
        assert_eq!(meshes.get("meshes/dir.stl"), not_regular);
        assert_eq!(meshes.get("meshes/gone.stl"), Err("is missing".into()));
        assert_eq!(meshes.get("meshes/a.stl/x.stl"), Err("is missing".into()));
        assert_eq!(meshes.get("loop.stl"), Err("goes through more than 40 symbolic links".into()));
        assert_eq!(meshes.positions.len(), 2);
        std::fs::remove_dir_all(&base).unwrap();
    }

    #[test]
    fn meshes_past_the_budget_are_not_read() {
        let base = layout("budget");
        let robot = base.join("pkg/robot");
        let size = stl(1000).len() as u64;
        for name in ["b.stl", "c.stl", "d.stl"] {
            std::fs::write(robot.join(name), stl(1000)).unwrap();
        }
        let mut meshes = Meshes::new(&robot, 2 * size + 10).unwrap();
        assert_eq!(meshes.get("b.stl"), Ok(0));
        assert_eq!(meshes.get("c.stl"), Ok(1));
        let past =
            format!("would pass the replay's budget of {} bytes of mesh files", 2 * size + 10);
        assert_eq!(meshes.get("d.stl"), Err(past.clone()));
        // Once refused, refused again without a read; those read stay shared.
        assert_eq!(meshes.get("d.stl"), Err(past));
        assert_eq!(meshes.get("b.stl"), Ok(0));
        assert_eq!((meshes.positions.len(), meshes.used), (2, 2 * size));
        std::fs::remove_dir_all(&base).unwrap();
    }
}
