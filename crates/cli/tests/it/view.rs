//! `softgrasp view` in a real browser: replays of a short run and of a fault run, loaded by
//! headless Chromium. Screenshots are kept in `target/view-artifacts/`.
//!
//! Without Chromium the browser checks are skipped with a message, unless
//! `SOFTGRASP_REQUIRE_BROWSER=1` (CI), which makes a missing browser a failure.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::OnceLock;
use std::time::Duration;

fn softgrasp(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_softgrasp")).args(args).output().expect("binary runs")
}

fn scenario(name: &str) -> String {
    format!("{}/../../scenarios/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn fresh_dir(tag: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("view-{tag}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn artifacts() -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).parent().unwrap().join("view-artifacts");
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// `softgrasp run SCENARIO --duration D` into `run`.
fn run_into(run: &Path, scenario_file: &str, duration: &str, exit: i32) {
    let out = softgrasp(&[
        "run",
        &scenario(scenario_file),
        "--out",
        run.to_str().unwrap(),
        "--duration",
        duration,
    ]);
    assert_eq!(out.status.code(), Some(exit), "{}", String::from_utf8_lossy(&out.stderr));
}

/// `softgrasp run SCENARIO --duration D` into `dir/run`, then `softgrasp view` of it.
fn run_and_view(dir: &Path, scenario_file: &str, duration: &str, exit: i32) -> PathBuf {
    let run = dir.join("run");
    run_into(&run, scenario_file, duration, exit);
    let view = softgrasp(&["view", run.to_str().unwrap()]);
    assert!(view.status.success(), "{}", String::from_utf8_lossy(&view.stderr));
    let html = run.join("replay.html");
    assert!(String::from_utf8_lossy(&view.stdout).contains("replay.html"));
    html
}

/// The files of a run directory.
const RUN_FILES: [&str; 4] =
    ["columns.json", "scenario.resolved.json", "summary.json", "timeseries.csv"];

/// A copy in `dir/run` of one 0.1 s run of `paper_converging.toml`, made once per test binary
/// (a run takes long in the dev profile), for a test to change.
fn short_run(dir: &Path) -> PathBuf {
    static RUN: OnceLock<PathBuf> = OnceLock::new();
    let source = RUN.get_or_init(|| {
        let run = fresh_dir("short").join("run");
        run_into(&run, "paper_converging.toml", "0.1", 0);
        run
    });
    let run = dir.join("run");
    std::fs::create_dir_all(&run).unwrap();
    for file in RUN_FILES {
        std::fs::copy(source.join(file), run.join(file)).unwrap();
    }
    run
}

/// `softgrasp view RUN --out OUT`, a failure if it takes more than a minute (as a blocked read
/// would).
fn view(run: &Path, out: &Path) -> Output {
    let child = Command::new(env!("CARGO_BIN_EXE_softgrasp"))
        .args(["view", run.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("binary runs");
    let what = format!("softgrasp view {} --out {}", run.display(), out.display());
    softgrasp_testkit::output_within(child, Duration::from_secs(60), &what)
}

/// The one line of a refused `softgrasp view`, whose exit code must be 2.
fn refused(out: &Output) -> String {
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stderr));
    let err = String::from_utf8(out.stderr.clone()).unwrap();
    assert_eq!(err.lines().count(), 1, "{err}");
    err
}

/// The JSON file at `path`, changed by `edit`.
fn edit_json(path: &Path, edit: impl FnOnce(&mut serde_json::Value)) {
    let mut value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    edit(&mut value);
    std::fs::write(path, value.to_string()).unwrap();
}

/// The paper's robot with `<visual>` geometry (half a metre along the link's `z`) added to
/// links, one `(link, geometry)` per visual.
fn urdf_with_visuals(visuals: &[(&str, &str)]) -> String {
    let mut urdf = std::fs::read_to_string(format!(
        "{}/../../robots/paper_hand_arm.urdf",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    for (link, geometry) in visuals {
        let open = format!("<link name=\"{link}\">");
        assert!(urdf.contains(&open), "{link}");
        let visual = format!(
            "{open}<visual><origin xyz=\"0 0 0.5\"/><geometry>{geometry}</geometry></visual>"
        );
        urdf = urdf.replace(&open, &visual);
    }
    urdf
}

/// `urdf` written to `path` and made the robot of `run`.
fn set_urdf(run: &Path, path: &Path, urdf: &str) {
    std::fs::write(path, urdf).unwrap();
    edit_json(&run.join("scenario.resolved.json"), |r| r["urdf"] = path.to_str().unwrap().into());
}

fn mkfifo(path: &Path) {
    assert!(Command::new("mkfifo").arg(path).status().unwrap().success());
}

fn browser() -> Option<PathBuf> {
    let path = std::env::var_os("PATH").unwrap_or_default();
    let found = std::env::split_paths(&path)
        .flat_map(|dir| ["chromium", "chromium-browser"].map(|name| dir.join(name)))
        .find(|p| p.is_file());
    if found.is_none() {
        let required = std::env::var("SOFTGRASP_REQUIRE_BROWSER").is_ok_and(|v| v == "1");
        assert!(!required, "SOFTGRASP_REQUIRE_BROWSER=1 but no chromium on PATH");
        eprintln!("skipped: no chromium on PATH (apt-get install chromium) for the browser checks");
    }
    found
}

/// The browser window of the checks, CSS pixels.
const WINDOW: [u32; 2] = [1000, 700];

/// Headless Chromium on `html#hash` with a fresh profile, its window `window` pixels wide and
/// high: `extra` selects the output.
fn chromium(
    browser: &Path,
    html: &Path,
    hash: &str,
    window: [u32; 2],
    extra: &[String],
    profile: &Path,
) -> Output {
    let url = format!("file://{}#{hash}", html.canonicalize().unwrap().display());
    let out = Command::new(browser)
        .args([
            "--headless=new",
            "--no-sandbox",
            "--disable-gpu",
            "--use-angle=swiftshader",
            "--enable-unsafe-swiftshader",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--no-first-run",
            "--hide-scrollbars",
            &format!("--window-size={},{}", window[0], window[1]),
            "--virtual-time-budget=8000",
            &format!("--user-data-dir={}", profile.display()),
        ])
        .args(extra)
        .arg(&url)
        .output()
        .expect("chromium runs");
    assert!(out.status.success(), "chromium: {}", String::from_utf8_lossy(&out.stderr));
    out
}

/// The `data-*` attributes the page's `#test` mode writes on `<body>`.
struct Status {
    dom: String,
}

impl Status {
    fn get(&self, name: &str) -> Option<&str> {
        let start = self.dom.find(&format!("data-{name}=\""))? + name.len() + 7;
        let end = self.dom[start..].find('"')? + start;
        Some(&self.dom[start..end])
    }

    fn numbers(&self, name: &str) -> Vec<f64> {
        self.get(name).unwrap().split(',').map(|x| x.parse().unwrap()).collect()
    }

    /// A box on the screen, CSS pixels: `x0, y0, x1, y1`.
    fn screen_box(&self, name: &str) -> [u32; 4] {
        self.numbers(name).iter().map(|&x| x as u32).collect::<Vec<_>>().try_into().unwrap()
    }

    /// The page's viewport, which the screen boxes are in: headless Chromium's page is shorter
    /// than its window, except in a screenshot, so a screenshot whose pixels a box picks out is
    /// taken with a window of this size.
    fn viewport(&self) -> [u32; 2] {
        let [w, h] = self.numbers("viewport")[..] else { panic!("a viewport of two numbers") };
        [w as u32, h as u32]
    }

    /// A plot's tick labels (`data-NAME`, `;`-separated), bottom to top or left to right.
    fn ticks(&self, name: &str) -> Vec<String> {
        self.get(name).unwrap().split(';').map(String::from).collect()
    }

    /// The legend's entries: each one's text and its swatch's colour.
    fn legend(&self) -> Vec<(String, [u8; 3])> {
        let start = self.dom.find("id=\"legend\"").unwrap();
        let legend = &self.dom[start..start + self.dom[start..].find("</div>").unwrap()];
        let entries = legend.split("<span").skip(1);
        entries
            .map(|entry| {
                let rgb = &entry[entry.find("rgb(").unwrap() + 4..];
                let rgb = &rgb[..rgb.find(')').unwrap()];
                let rgb: Vec<u8> = rgb.split(',').map(|c| c.trim().parse().unwrap()).collect();
                let text = &entry[entry.find("</i>").unwrap() + 4..entry.find("</span>").unwrap()];
                (text.to_string(), rgb.try_into().unwrap())
            })
            .collect()
    }
}

fn page_status(browser: &Path, html: &Path, t: f64, profile: &Path) -> Status {
    page_status_in(browser, html, t, WINDOW, profile)
}

fn page_status_in(browser: &Path, html: &Path, t: f64, window: [u32; 2], profile: &Path) -> Status {
    page_status_at(browser, html, &format!("t={t}"), window, profile)
}

/// The page's status with the URL fragment `hash` (`t=0.5`, `plot=KEY`), `&test` added.
fn page_status_at(
    browser: &Path,
    html: &Path,
    hash: &str,
    window: [u32; 2],
    profile: &Path,
) -> Status {
    let fragment = format!("{hash}&test");
    let out = chromium(browser, html, &fragment, window, &["--dump-dom".into()], profile);
    let status = Status { dom: String::from_utf8(out.stdout).unwrap() };
    assert_eq!(status.get("status"), Some("ok"), "#{hash}: errors {:?}", status.get("error-text"));
    assert_eq!(status.get("errors"), Some("0"));
    status
}

/// An RGB screenshot of the page at replay time `t` in a window `window` pixels wide and high
/// (the page's viewport in a screenshot), saved as `target/view-artifacts/NAME`.
struct Shot {
    width: usize,
    height: usize,
    rgb: Vec<u8>,
}

fn screenshot(
    browser: &Path,
    html: &Path,
    t: f64,
    window: [u32; 2],
    name: &str,
    profile: &Path,
) -> Shot {
    let png_path = artifacts().join(name);
    let _ = std::fs::remove_file(&png_path);
    let arg = format!("--screenshot={}", png_path.display());
    chromium(browser, html, &format!("t={t}"), window, &[arg], profile);
    let decoder = png::Decoder::new(std::fs::File::open(&png_path).unwrap());
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = info.color_type.samples();
    assert!(channels >= 3 && info.bit_depth == png::BitDepth::Eight);
    let rgb = buf[..info.buffer_size()].chunks(channels).flat_map(|p| [p[0], p[1], p[2]]).collect();
    Shot { width: info.width as usize, height: info.height as usize, rgb }
}

impl Shot {
    /// Pixels in `[x0, x1) × [y0, y1)` as luminance.
    fn region(&self, [x0, y0, x1, y1]: [u32; 4]) -> Vec<f64> {
        let (x1, y1) = ((x1 as usize).min(self.width), (y1 as usize).min(self.height));
        let mut v = Vec::new();
        for y in y0 as usize..y1 {
            for x in x0 as usize..x1 {
                let p = &self.rgb[3 * (y * self.width + x)..];
                v.push(0.299 * p[0] as f64 + 0.587 * p[1] as f64 + 0.114 * p[2] as f64);
            }
        }
        v
    }

    /// Pixels in `[x0, x1) × [y0, y1)` that are not the scene's background (`#f4f6f8`).
    fn drawn(&self, [x0, y0, x1, y1]: [u32; 4]) -> usize {
        let mut n = 0;
        for y in y0 as usize..y1 as usize {
            for x in x0 as usize..x1 as usize {
                let p = &self.rgb[3 * (y * self.width + x)..];
                let off = (0..3).map(|i| p[i].abs_diff([0xf4, 0xf6, 0xf8][i])).max().unwrap();
                n += usize::from(off > 6);
            }
        }
        n
    }

    /// Pixels in `[x0, x1) × [y0, y1)` of `colour` over white at half strength or more (an
    /// antialiased line of that colour).
    fn tinted(&self, [x0, y0, x1, y1]: [u32; 4], colour: [u8; 3]) -> usize {
        let c = colour.map(|v| 255.0 - v as f64);
        let cc: f64 = c.iter().map(|v| v * v).sum();
        let (x1, y1) = ((x1 as usize).min(self.width), (y1 as usize).min(self.height));
        let mut n = 0;
        for y in y0 as usize..y1 {
            for x in x0 as usize..x1 {
                let p = &self.rgb[3 * (y * self.width + x)..];
                let d = [0, 1, 2].map(|i| 255.0 - p[i] as f64);
                let a = (0..3).map(|i| d[i] * c[i]).sum::<f64>() / cc;
                let off = (0..3).map(|i| (d[i] - a * c[i]).powi(2)).sum::<f64>().sqrt();
                n += usize::from((0.5..1.1).contains(&a) && off < 16.0);
            }
        }
        n
    }
}

fn variance(v: &[f64]) -> f64 {
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / v.len() as f64
}

/// Share of pixels of two equal regions that differ by more than 8 levels.
fn changed(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).filter(|(x, y)| (*x - *y).abs() > 8.0).count() as f64 / a.len() as f64
}

/// The replays of a 1 s run of `paper_converging.toml` and of the fault run of `paper.toml`
/// (finger 2 loses contact at 0.56 s), made once per test binary.
fn browser_replays() -> &'static [PathBuf; 2] {
    static REPLAYS: OnceLock<[PathBuf; 2]> = OnceLock::new();
    REPLAYS.get_or_init(|| {
        let dir = fresh_dir("replays");
        [
            run_and_view(&dir.join("converging"), "paper_converging.toml", "1.0", 0),
            run_and_view(&dir.join("fault"), "paper.toml", "1.0", 3),
        ]
    })
}

#[test]
fn replays_load_in_a_browser_and_show_the_motion_and_the_fault() {
    let dir = fresh_dir("browser");
    let [converging, fault] = browser_replays();
    let Some(browser) = browser() else { return };
    let profile = |tag: &str| dir.join(format!("profile-{tag}"));

    // The short run: loads without errors, no fault marker, the canvas drawn and moving.
    let start = page_status(&browser, converging, 0.0, &profile("a"));
    assert_eq!(start.get("fault-marker"), Some("0"));
    let end = page_status(&browser, converging, 1.0, &profile("b"));
    assert_eq!(end.get("time"), Some("1"));
    let window = start.viewport();
    let at = |t, name, tag| screenshot(&browser, converging, t, window, name, &profile(tag));
    let (a, b) = (at(0.0, "converging_t0.png", "c"), at(1.0, "converging_t1.png", "d"));
    assert_eq!([a.width, a.height], window.map(|x| x as usize));
    let canvas = [0, 0, window[0] - 310, window[1] - 60];
    assert!(variance(&a.region(canvas)) > 100.0, "a blank canvas: {}", variance(&a.region(canvas)));
    // Where the object is (its screen box at either time), the two times differ.
    let (s, e) = (start.screen_box("object-box"), end.screen_box("object-box"));
    let object = [s[0].min(e[0]), s[1].min(e[1]), s[2].max(e[2]), s[3].max(e[3])];
    assert!(object[2] > object[0] + 20 && object[3] > object[1] + 20, "object box {object:?}");
    let moved = changed(&a.region(object), &b.region(object));
    assert!(moved > 0.02, "the object region barely changes: {moved}");

    // The fault run: its marker on the timeline; the lost contact shown from its time on.
    let before = page_status(&browser, fault, 0.2, &profile("e"));
    assert_eq!(before.get("fault-marker"), Some("1"));
    assert_eq!(before.get("fault-shown"), Some("0"));
    let after = page_status(&browser, fault, 1.0, &profile("f"));
    assert_eq!(after.get("fault-marker"), Some("1"));
    assert_eq!(after.get("fault-shown"), Some("1"));
    let shot = screenshot(&browser, fault, 1.0, window, "fault_end.png", &profile("g"));
    assert!(variance(&shot.region(canvas)) > 100.0);
}

/// Every number in `v`, nested arrays flattened.
fn numbers(v: &serde_json::Value) -> Vec<f64> {
    match v.as_array() {
        Some(items) => items.iter().flat_map(numbers).collect(),
        None => vec![v.as_f64().unwrap()],
    }
}

/// Every body's origin, the object's centre and every fingertip's centre at every frame of the
/// replay `html`.
fn recorded_points(html: &Path) -> Vec<[f64; 3]> {
    let data = replay_data(&std::fs::read_to_string(html).unwrap());
    let frames = &data["frames"];
    let mut points = Vec::new();
    for k in 0..frames["t"].as_array().unwrap().len() {
        points.extend(numbers(&frames["bodies"][k]).chunks(7).map(|b| [b[0], b[1], b[2]]));
        points.extend(numbers(&frames["object"][k]).chunks(7).map(|o| [o[0], o[1], o[2]]));
        points.extend(numbers(&frames["contacts"][k]).chunks(6).map(|c| [c[0], c[1], c[2]]));
    }
    points
}

/// How far from the centre of the view the farthest of `points` is, in normalized device
/// coordinates (1: the edge), for the world-to-clip matrix `m` (column-major); a failure if one
/// is behind the camera or out of its depth range.
fn reach(m: &[f64], points: &[[f64; 3]]) -> f64 {
    let mut reach = 0.0f64;
    for p in points {
        let clip =
            [0, 1, 2, 3].map(|r| m[r] * p[0] + m[4 + r] * p[1] + m[8 + r] * p[2] + m[12 + r]);
        assert!(clip[3] > 0.0 && clip[2].abs() < clip[3], "{p:?} is out of the view's depth");
        reach = reach.max((clip[0] / clip[3]).abs()).max((clip[1] / clip[3]).abs());
    }
    reach
}

#[test]
fn the_first_view_holds_the_whole_recording_whatever_the_robot_and_the_canvas() {
    let dir = fresh_dir("framing");
    let [converging, fault] = browser_replays();
    let allegro = run_and_view(&dir.join("allegro"), "allegro_box.toml", "0.05", 0);
    let Some(browser) = browser() else { return };
    // Windows of the default shape, wide and tall (the plots keep 300 px of their width).
    let cases = [
        (converging, WINDOW),
        (converging, [1600, 500]),
        (converging, [700, 1000]),
        (fault, WINDOW),
        (&allegro, WINDOW),
    ];
    for (k, (html, window)) in cases.into_iter().enumerate() {
        let status = page_status_in(&browser, html, 0.0, window, &dir.join(format!("profile-{k}")));
        // Every link in view with a margin, and framed: the farthest one near the edge.
        let reach = reach(&status.numbers("camera"), &recorded_points(html));
        assert!((0.6..0.97).contains(&reach), "{} in {window:?}: reach {reach}", html.display());
    }
    // Chromium lays a screenshot's page out in a shorter viewport first, then resizes it to the
    // window: the view follows the canvas (left of the plots' 300 px) as it resizes, so nothing
    // is drawn at its left, top and right edges.
    for (k, [w, h]) in [[700, 1000], [1600, 500]].into_iter().enumerate() {
        let shot = screenshot(
            &browser,
            converging,
            0.0,
            [w, h],
            &format!("framed_{w}x{h}.png"),
            &dir.join(format!("profile-shot-{k}")),
        );
        let (right, bottom) = (w - 300, h - 60);
        for edge in [[0, 0, 4, bottom], [0, 0, right, 4], [right - 4, 0, right, bottom]] {
            let drawn = shot.drawn(edge);
            assert_eq!(drawn, 0, "{w} × {h}: {drawn} pixels drawn in {edge:?}");
        }
    }
}

/// Tick labels `labels` ending in `unit`, more than two, evenly spaced by 1, 2 or 5 × 10^k:
/// their values.
fn nice_ticks(labels: &[String], unit: &str) -> Vec<f64> {
    assert!(labels.len() > 2, "{labels:?}");
    let values: Vec<f64> =
        labels.iter().map(|l| l.strip_suffix(unit).unwrap().parse().unwrap()).collect();
    let step = values[1] - values[0];
    assert!(values.windows(2).all(|w| ((w[1] - w[0]) / step - 1.0).abs() < 1e-6), "{labels:?}");
    let mantissa = step / 10f64.powf(step.log10().floor());
    assert!([1.0, 2.0, 5.0, 10.0].iter().any(|m| (mantissa - m).abs() < 1e-6), "{labels:?}");
    values
}

#[test]
fn the_plots_have_ticks_the_error_on_a_log_axis_and_a_legend_names_the_fingers() {
    let dir = fresh_dir("plots");
    let run = short_run(&dir);
    let plain = dir.join("plain.html");
    assert!(view(&run, &plain).status.success());
    // The attitude error from 0.3 rad down to 3e-4 rad, 0 in the first row (skipped on a log
    // axis).
    let csv = run.join("timeseries.csv");
    let record = std::fs::read_to_string(&csv).unwrap();
    let mut lines = record.lines();
    let header = lines.next().unwrap();
    let column = header.split(',').position(|c| c == "attitude_error").unwrap();
    let rows: Vec<&str> = lines.collect();
    let mut text = format!("{header}\n");
    for (r, row) in rows.iter().enumerate() {
        let s = r as f64 / (rows.len() - 1) as f64;
        let error = if r == 0 { 0.0 } else { 0.3 * 10f64.powf(-3.0 * s * s) };
        let mut cells: Vec<String> = row.split(',').map(String::from).collect();
        cells[column] = error.to_string();
        text.push_str(&(cells.join(",") + "\n"));
    }
    std::fs::write(&csv, text).unwrap();
    let out = dir.join("replay.html");
    assert!(view(&run, &out).status.success());
    // The plots' titles: the record's quantities with their units (its column table).
    assert_eq!(
        replay_data(&std::fs::read_to_string(&out).unwrap())["titles"],
        serde_json::json!({ "error": "attitude error [rad]", "energy": "E [J]", "force": "f [N]" })
    );
    let [_, fault] = browser_replays();
    let Some(browser) = browser() else { return };

    // Decades on the error's axis (and 2 and 5 times them within one decade: the short run's
    // error stays near 0.3 rad), nice linear ticks on the others and on every time axis.
    let status = page_status(&browser, &plain, 0.0, &dir.join("profile-plain"));
    assert_eq!(status.ticks("error-ticks"), ["1e-1", "2e-1", "5e-1", "1e0"]);
    let status = page_status(&browser, &out, 0.0, &dir.join("profile-a"));
    assert_eq!(status.ticks("error-ticks"), ["1e-4", "1e-3", "1e-2", "1e-1", "1e0"]);
    let data = replay_data(&std::fs::read_to_string(&out).unwrap());
    for plot in ["energy", "force"] {
        let ticks = nice_ticks(&status.ticks(&format!("{plot}-ticks")), "");
        // Within the plotted values' range, give or take a tenth of it.
        let values = numbers(&data["frames"][plot]);
        let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let within = (lo - 0.1 * (hi - lo))..=(hi + 0.1 * (hi - lo));
        assert!(ticks.iter().all(|t| within.contains(t)), "{plot}: {ticks:?} for [{lo}, {hi}]");
    }
    for plot in ["error", "energy", "force"] {
        let times = nice_ticks(&status.ticks(&format!("{plot}-time-ticks")), " s");
        assert!(times[0] >= 0.0 && times[times.len() - 1] <= 0.1 + 1e-9, "{times:?}");
    }

    // One legend entry per finger, each in a colour of its own, the colour of its f_i line.
    let status = page_status(&browser, fault, 0.0, &dir.join("profile-b"));
    let fingers = replay_data(&std::fs::read_to_string(fault).unwrap())["fingertips"]
        .as_array()
        .unwrap()
        .len();
    let legend = status.legend();
    let names: Vec<String> = legend.iter().map(|e| e.0.clone()).collect();
    assert_eq!(names, (1..=fingers).map(|i| format!("finger {i}")).collect::<Vec<_>>());
    let (window, profile) = (status.viewport(), dir.join("profile-c"));
    let shot = screenshot(&browser, fault, 0.0, window, "fault_plots.png", &profile);
    let plot = status.screen_box("force-plot-box");
    for (k, (name, colour)) in legend.iter().enumerate() {
        assert!(legend[..k].iter().all(|e| e.1 != *colour), "{name}: {colour:?} again");
        let drawn = shot.tinted(plot, *colour);
        assert!(drawn > 20, "{name}: {drawn} pixels of {colour:?} in the f_i plot");
    }
}

#[test]
fn a_bad_run_directory_gets_a_one_line_error_and_nothing_is_written() {
    let dir = fresh_dir("bad");
    std::fs::write(dir.join("scenario.resolved.json"), "{\"urdf\": 3}").unwrap();
    let out = softgrasp(&["view", dir.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("scenario.resolved.json") && err.contains("parameters"), "{err}");
    let missing = softgrasp(&["view", dir.join("nothing").to_str().unwrap()]);
    assert_eq!(missing.status.code(), Some(2));
    assert!(String::from_utf8(missing.stderr).unwrap().contains("not a run directory"));
    let files: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(files, ["scenario.resolved.json"]);
}

/// The embedded replay data of a page.
fn replay_data(html: &str) -> serde_json::Value {
    let open = "<script type=\"application/json\" id=\"replay-data\">";
    let start = html.find(open).unwrap() + open.len();
    let end = html[start..].find("</script>").unwrap() + start;
    serde_json::from_str(&html[start..end]).unwrap()
}

/// A binary STL of one triangle.
fn one_triangle_stl() -> Vec<u8> {
    let mut stl = vec![0u8; 80];
    stl.extend(1u32.to_le_bytes());
    for x in [0f32, 0., 1., 0., 0., 0., 0.1, 0., 0., 0., 0.1, 0.] {
        stl.extend(x.to_le_bytes());
    }
    stl.extend([0u8; 2]);
    stl
}

#[test]
fn visual_geometry_is_drawn_and_a_missing_mesh_is_a_warning() {
    let dir = fresh_dir("visuals");
    let run = short_run(&dir);
    let html = dir.join("plain.html");
    assert!(view(&run, &html).status.success());
    let plain = replay_data(&std::fs::read_to_string(&html).unwrap());
    // The robot has no <visual>: a skeleton, all of it on bodies; frames at most 60 per second.
    assert!(plain["parts"].as_array().unwrap().iter().all(|p| p["skeleton"] == true));
    let t = plain["frames"]["t"].as_array().unwrap();
    assert_eq!((t[0].as_f64(), t.last().unwrap().as_f64()), (Some(0.0), Some(0.1)));
    assert!(t.windows(2).all(|w| w[1].as_f64().unwrap() - w[0].as_f64().unwrap() >= 1.0 / 60.0));
    let bodies = plain["frames"]["bodies"][0].as_array().unwrap().len();
    assert_eq!(bodies, 7 * 18);

    // The same robot with visuals: a box, a cylinder, a sphere, a mesh present, one missing.
    let urdf = urdf_with_visuals(&[
        ("arm_link1", "<box size=\"0.1 0.2 1.3\"/>"),
        ("arm_link2", "<cylinder radius=\"0.05\" length=\"1\"/>"),
        ("f1_link1", "<sphere radius=\"0.03\"/>"),
        ("f2_link1", "<mesh filename=\"tri.stl\" scale=\"1 2 -1\"/>"),
        ("f3_link1", "<mesh filename=\"gone.stl\"/>"),
    ]);
    set_urdf(&run, &dir.join("visual.urdf"), &urdf);
    std::fs::write(dir.join("tri.stl"), one_triangle_stl()).unwrap();
    let out = dir.join("visual.html");
    let view = view(&run, &out);
    assert!(view.status.success(), "{}", String::from_utf8_lossy(&view.stderr));
    let warning =
        "visual.urdf: link 'f3_link1': mesh 'gone.stl' is missing; drawn as the link's frame axes";
    assert_eq!(String::from_utf8(view.stderr).unwrap(), format!("softgrasp: warning: {warning}\n"));
    let data = replay_data(&std::fs::read_to_string(&out).unwrap());
    let kind_of = |link: &str| -> Vec<String> {
        let parts = data["parts"].as_array().unwrap();
        let own = parts.iter().filter(|p| p["link"] == link && p["skeleton"] == false);
        own.map(|p| p["shape"]["kind"].as_str().unwrap().to_string()).collect()
    };
    assert_eq!(kind_of("arm_link1"), ["box"]);
    assert_eq!(kind_of("arm_link2"), ["cylinder"]);
    assert_eq!(kind_of("f1_link1"), ["sphere"]);
    assert_eq!(kind_of("f2_link1"), ["mesh"]);
    assert_eq!(kind_of("f3_link1"), ["axes"]);
    let mesh = data["parts"].as_array().unwrap().iter().find(|p| p["shape"]["kind"] == "mesh");
    assert_eq!(
        mesh.unwrap()["shape"],
        serde_json::json!({"kind": "mesh", "mesh": 0, "scale": [1.0, 2.0, -1.0]})
    );
    assert_eq!(data["meshes"], serde_json::json!([[0.0, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0, 0.1, 0.0]]));
    assert_eq!(data["warnings"], serde_json::json!([warning]));
    // The shared, scaled mesh draws without errors.
    if let Some(browser) = browser() {
        page_status(&browser, &out, 0.0, &dir.join("profile"));
    }
}

/// The page must not name where it was made: no absolute path of the test's directories.
fn assert_no_local_path(html: &str, dir: &Path) {
    for path in
        [dir.to_path_buf(), dir.canonicalize().unwrap(), PathBuf::from(env!("CARGO_TARGET_TMPDIR"))]
    {
        assert!(!html.contains(path.to_str().unwrap()), "{} in the page", path.display());
    }
}

#[test]
fn meshes_outside_the_urdf_directory_are_not_read_and_no_local_path_is_embedded() {
    let dir = fresh_dir("confined");
    let run = short_run(&dir);
    let robot = dir.join("robot");
    std::fs::create_dir_all(robot.join("dir.stl")).unwrap();
    std::fs::write(dir.join("secret.stl"), one_triangle_stl()).unwrap();
    std::os::unix::fs::symlink("../secret.stl", robot.join("out.stl")).unwrap();
    std::os::unix::fs::symlink("../gone.stl", robot.join("gone_out.stl")).unwrap();
    mkfifo(&robot.join("fifo.stl"));
    let secret = dir.join("secret.stl");
    let secret = secret.to_str().unwrap();
    let mesh = |name: &str| format!("<mesh filename=\"{name}\"/>");
    let urdf = urdf_with_visuals(&[
        ("arm_link1", &mesh(secret)),
        ("arm_link2", &mesh(&format!("file://{secret}"))),
        ("arm_link3", &mesh("../secret.stl")),
        ("f1_link1", &mesh("package://robot/../../secret.stl")),
        ("f1_link2", &mesh("out.stl")),
        ("f1_link3", &mesh("gone_out.stl")),
        ("f2_link1", &mesh("fifo.stl")),
        ("f2_link2", &mesh("dir.stl")),
    ]);
    set_urdf(&run, &robot.join("robot.urdf"), &urdf);
    let out = dir.join("replay.html");
    let view = view(&run, &out);
    assert!(view.status.success(), "{}", String::from_utf8_lossy(&view.stderr));
    let absolute = "is an absolute path (meshes are read only from inside the URDF's directory)";
    let outside = "lies outside the URDF's directory";
    let expected = [
        ("arm_link1", "'…/secret.stl'", absolute),
        ("arm_link2", "'…/secret.stl'", absolute),
        ("arm_link3", "'../secret.stl'", outside),
        (
            "f1_link1",
            "'package://robot/../../secret.stl'",
            "lies outside the URDF's directory and its parent (where package:// paths are looked for)",
        ),
        // Whether the file a link points to exists or not, the same answer.
        ("f1_link2", "'out.stl'", outside),
        ("f1_link3", "'gone_out.stl'", outside),
        ("f2_link1", "'fifo.stl'", "is not a regular file"),
        ("f2_link2", "'dir.stl'", "is not a regular file"),
    ]
    .map(|(link, name, why)| {
        format!("robot.urdf: link '{link}': mesh {name} {why}; drawn as the link's frame axes")
    });
    let stderr = String::from_utf8(view.stderr).unwrap();
    let warnings: Vec<&str> =
        stderr.lines().map(|l| l.strip_prefix("softgrasp: warning: ").unwrap()).collect();
    assert_eq!(warnings, expected);
    let html = std::fs::read_to_string(&out).unwrap();
    assert_no_local_path(&html, &dir);
    let data = replay_data(&html);
    assert_eq!(data["warnings"], serde_json::json!(expected));
    assert_eq!(data["meshes"], serde_json::json!([]));
    assert_eq!(data["urdf"], "robot.urdf");
    let drawn = data["parts"].as_array().unwrap().iter().filter(|p| p["skeleton"] == false);
    assert!(drawn.clone().count() == 8 && drawn.into_iter().all(|p| p["shape"]["kind"] == "axes"));
}

/// A binary STL of `bytes` bytes (rounded down to whole triangles), all its corners at the
/// origin; a sparse file, quick to write.
fn sparse_stl(path: &Path, bytes: u64) {
    let triangles = (bytes - 84) / 50;
    let mut header = vec![0u8; 80];
    header.extend((triangles as u32).to_le_bytes());
    std::fs::write(path, header).unwrap();
    std::fs::OpenOptions::new()
        .write(true)
        .open(path)
        .unwrap()
        .set_len(84 + 50 * triangles)
        .unwrap();
}

#[derive(serde::Deserialize)]
struct Meshes {
    /// Their triangles, skipped.
    meshes: Vec<serde::de::IgnoredAny>,
    parts: Vec<serde_json::Value>,
    warnings: Vec<String>,
}

#[test]
fn a_mesh_drawn_many_times_is_read_and_embedded_once_and_meshes_past_the_budget_are_axes() {
    let dir = fresh_dir("budget");
    let run = short_run(&dir);
    // Two 30 MiB meshes fit the 64 MiB budget, a third does not.
    for name in ["a.stl", "b.stl", "c.stl"] {
        sparse_stl(&dir.join(name), 30 << 20);
    }
    let a = "<mesh filename=\"a.stl\"/>";
    let mut visuals = vec![("f1_link1", a); 16];
    visuals.extend([
        ("f2_link1", "<mesh filename=\"b.stl\"/>"),
        ("f3_link1", "<mesh filename=\"c.stl\"/>"),
    ]);
    set_urdf(&run, &dir.join("robot.urdf"), &urdf_with_visuals(&visuals));
    let out = dir.join("replay.html");
    let view = view(&run, &out);
    assert!(view.status.success(), "{}", String::from_utf8_lossy(&view.stderr));
    let warning = format!(
        "robot.urdf: link 'f3_link1': mesh 'c.stl' would pass the replay's budget of {} bytes of mesh files; drawn as the link's frame axes",
        softgrasp_view::MAX_MESH_TOTAL_BYTES
    );
    assert_eq!(String::from_utf8(view.stderr).unwrap(), format!("softgrasp: warning: {warning}\n"));
    let html = std::fs::read_to_string(&out).unwrap();
    let start = html.find("id=\"replay-data\">").unwrap() + 17;
    let end = html[start..].find("</script>").unwrap() + start;
    let page: Meshes = serde_json::from_str(&html[start..end]).unwrap();
    assert_eq!(page.meshes.len(), 2);
    assert_eq!(page.warnings, [warning]);
    let mesh_of = |link: &str| -> Vec<serde_json::Value> {
        let own = page.parts.iter().filter(|p| p["link"] == link && p["skeleton"] == false);
        own.map(|p| p["shape"]["mesh"].clone()).collect()
    };
    assert_eq!(mesh_of("f1_link1"), vec![serde_json::json!(0); 16]);
    assert_eq!(mesh_of("f2_link1"), [1]);
    assert_eq!(mesh_of("f3_link1"), [serde_json::Value::Null]);
    // Each 30 MiB mesh is 5.7 million zeros (`0.0,`), about 23 MB of the page: two, not 17.
    assert!(html.len() < 50_000_000, "{} bytes", html.len());
}

#[test]
fn run_files_that_are_not_regular_or_too_large_are_refused_at_once() {
    let dir = fresh_dir("inputs");
    let run = short_run(&dir);
    let out = dir.join("replay.html");
    let csv = run.join("timeseries.csv");
    let record = std::fs::read(&csv).unwrap();
    let header = &record[..record.iter().position(|&b| b == b'\n').unwrap() + 1];
    let refusal = |make: &dyn Fn(&Path), file: &str| -> String {
        let path = run.join(file);
        let kept = std::fs::read(&path).unwrap();
        std::fs::remove_file(&path).unwrap();
        make(&path);
        let err = refused(&view(&run, &out));
        std::fs::remove_file(&path).unwrap();
        std::fs::write(&path, kept).unwrap();
        assert!(!out.exists());
        let prefix = format!("softgrasp: {}: ", path.display());
        err.trim_end().strip_prefix(&prefix).unwrap_or_else(|| panic!("{err}")).to_string()
    };
    let zero = |p: &Path| std::os::unix::fs::symlink("/dev/zero", p).unwrap();
    assert_eq!(refusal(&mkfifo, "timeseries.csv"), "is not a regular file");
    assert_eq!(refusal(&zero, "timeseries.csv"), "is not a regular file");
    assert_eq!(refusal(&mkfifo, "summary.json"), "is not a regular file");
    assert_eq!(refusal(&zero, "scenario.resolved.json"), "is not a regular file");
    let huge = |p: &Path| std::fs::File::create(p).unwrap().set_len(2 << 30 | 1).unwrap();
    assert_eq!(refusal(&huge, "timeseries.csv"), "is larger than 2147483648 bytes");
    let long_line = |p: &Path| {
        let mut text = header.to_vec();
        text.resize(header.len() + (2 << 20), b'1');
        std::fs::write(p, text).unwrap();
    };
    assert_eq!(refusal(&long_line, "timeseries.csv"), "line 2: a record longer than 1048576 bytes");
    // Put back, the run views again.
    assert!(view(&run, &out).status.success());
}

/// The replay times of the page at `out`.
fn frame_times(out: &Path) -> Vec<f64> {
    let data = replay_data(&std::fs::read_to_string(out).unwrap());
    data["frames"]["t"].as_array().unwrap().iter().map(|t| t.as_f64().unwrap()).collect()
}

#[test]
fn a_long_run_is_replayed_in_at_most_max_frames_spread_over_it() {
    use softgrasp_view::MAX_FRAMES;
    let dir = fresh_dir("frames");
    let run = short_run(&dir);
    // 200 s of rows 20 ms apart, each the first row at another time: 10,001 rows.
    let csv = run.join("timeseries.csv");
    let record = std::fs::read_to_string(&csv).unwrap();
    let mut lines = record.lines();
    let header = lines.next().unwrap();
    let row = lines.next().unwrap().split_once(',').unwrap().1;
    let mut text = format!("{header}\n");
    for k in 0..=10_000 {
        text.push_str(&format!("{},{row}\n", k as f64 * 0.02));
    }
    std::fs::write(&csv, text).unwrap();
    let summary = run.join("summary.json");
    edit_json(&summary, |s| s["simulated_time"] = 200.0.into());
    let out = dir.join("replay.html");
    let view_out = view(&run, &out);
    assert!(view_out.status.success(), "{}", String::from_utf8_lossy(&view_out.stderr));
    let t = frame_times(&out);
    assert!(String::from_utf8(view_out.stdout).unwrap().contains(&format!("({} frames", t.len())));
    // Evenly: 200 s / (MAX_FRAMES - 1) apart at least, so every other row, 40 ms apart.
    assert_eq!(t.len(), 5001);
    assert_eq!((t[0], t[t.len() - 1]), (0.0, 200.0));
    let spacing = 200.0 / (MAX_FRAMES - 1) as f64;
    assert!(t.windows(2).all(|w| w[1] - w[0] >= spacing), "{t:?}");
    // The chosen plot's series: at most 1000 points of the 5001 frames, the first and the last.
    let data = replay_data(&std::fs::read_to_string(&out).unwrap());
    let points: Vec<f64> = numbers(&data["choices"]["t"]);
    assert!(points.len() <= 1000 && points.len() > 500, "{} points", points.len());
    assert_eq!((points[0], points[points.len() - 1]), (0.0, 200.0));

    // A summary that says less than the record holds: still at most MAX_FRAMES frames.
    edit_json(&summary, |s| s["simulated_time"] = 1.0.into());
    assert!(view(&run, &out).status.success());
    let t = frame_times(&out);
    assert!(t.len() <= MAX_FRAMES && t.len() > MAX_FRAMES / 2, "{} frames", t.len());
    assert_eq!((t[0], t[t.len() - 1]), (0.0, 200.0));
}

#[test]
fn the_replay_never_replaces_the_run_or_a_file_that_is_not_a_replay() {
    let dir = fresh_dir("out");
    let run = short_run(&dir);
    let unchanged = |path: &Path, before: &[u8]| assert_eq!(std::fs::read(path).unwrap(), before);
    for file in RUN_FILES {
        let path = run.join(file);
        let before = std::fs::read(&path).unwrap();
        for out in [path.clone(), run.join("..").join("run").join(file)] {
            let err = refused(&view(&run, &out));
            assert!(err.ends_with(": is one of the run's own files: not overwritten\n"), "{err}");
            unchanged(&path, &before);
        }
    }
    let err = refused(&view(&run, &dir));
    assert_eq!(err, format!("softgrasp: {}: is a directory\n", dir.display()));
    let notes = dir.join("notes.html");
    std::fs::write(&notes, "<html>mine</html>").unwrap();
    let link = dir.join("link.html");
    std::os::unix::fs::symlink(run.join("timeseries.csv"), &link).unwrap();
    for out in [&notes, &link] {
        let err = refused(&view(&run, out));
        let reason = "exists and is not a replay softgrasp view wrote: not overwritten";
        assert_eq!(err, format!("softgrasp: {}: {reason}\n", out.display()));
    }
    unchanged(&notes, b"<html>mine</html>");
    assert_eq!(std::fs::read_link(&link).unwrap(), run.join("timeseries.csv"));
    // A replay is replaced by the next one; no temporary file is left.
    let out = dir.join("replay.html");
    assert!(view(&run, &out).status.success());
    let html = std::fs::read_to_string(&out).unwrap();
    assert!(html.contains(softgrasp_view::GENERATOR));
    assert!(view(&run, &out).status.success());
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    // The run directory's lock, which the replay took, is gone with it.
    assert_eq!(names, ["link.html", "notes.html", "replay.html", "run"]);
    let mut in_run: Vec<String> = std::fs::read_dir(&run)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    in_run.sort();
    assert_eq!(in_run, RUN_FILES);
}

/// A user's controller: the paper's law, and one column of its own per finger, the normal
/// force above the desired grasping force.
struct Gripping(softgrasp_control::PaperController);

const GRIP: softgrasp_record::ColumnGroup = softgrasp_record::ColumnGroup {
    key: "grip_",
    symbol: "f − f_d",
    repeat: softgrasp_record::Repeat::PerFinger,
    unit: "N",
    meaning: "each finger's normal force above the desired grasping force `f_d`",
    presence: softgrasp_record::Presence::Controller,
};

impl softgrasp_control::Controller for Gripping {
    fn torques(
        &mut self,
        input: &softgrasp_control::ControlInput<'_>,
        u: &mut [f64],
    ) -> Result<(), softgrasp_control::ControlError> {
        self.0.torques(input, u)
    }

    fn energy(
        &self,
        input: &softgrasp_control::ControlInput<'_>,
        u: &[f64],
        omega_W: &nalgebra::Vector3<f64>,
        terms: &mut softgrasp_control::EnergyTerms,
    ) {
        self.0.energy(input, u, omega_W, terms);
    }

    fn desired_attitude(&self, t: f64) -> Option<nalgebra::Matrix3<f64>> {
        self.0.desired_attitude(t)
    }

    fn diagnostic_columns(&self) -> &[softgrasp_record::ColumnGroup] {
        std::slice::from_ref(&GRIP)
    }

    fn diagnostics(&self, plant: &softgrasp_control::PlantState<'_>, out: &mut [f64]) {
        let f_d = self.0.gains().desired_force;
        for (value, contact) in out.iter_mut().zip(&plant.contact.contacts) {
            *value = contact.normal_force - f_d;
        }
    }
}

/// A user's controller adds a column: it is in the CSV (with the values its diagnostics
/// compute), in the column table the docs' is generated by, in the run directory's
/// `columns.json` and in the replay's plot list, where the page plots it.
#[test]
fn a_users_controller_adds_a_column_to_the_csv_the_docs_table_and_the_plot_list() {
    use softgrasp_record::{RunDir, TIMESERIES};
    use softgrasp_scenario::{Record, Scenario};
    let dir = fresh_dir("user-column");
    let scenario = Scenario::load(scenario("paper_converging.toml")).unwrap();
    let controller = Gripping(scenario.controller.clone());
    let f_d = controller.0.gains().desired_force;
    let run = dir.join("run");
    let out_dir = RunDir::create(&run).unwrap();
    let file = out_dir.create_file(TIMESERIES).unwrap();
    let record = Record::streaming(&scenario.system, &controller, Box::new(file));
    let settled = softgrasp_scenario::settle(&scenario, &|| false);
    let duration = 0.05;
    let mut outcome = softgrasp_scenario::run_settled_with(
        &scenario,
        settled,
        controller,
        duration,
        record,
        &|| false,
        |_| std::ops::ControlFlow::Continue(()),
    );
    outcome.record.finish().unwrap();
    assert!(outcome.fault.is_none());
    let summary = softgrasp_scenario::summarize(&scenario, &outcome, 0.0);
    softgrasp_scenario::write_run_files(&out_dir, &scenario, &outcome, &summary, duration).unwrap();
    out_dir.commit(true).unwrap();

    // The CSV: grip_1..3 where the paper's Δλ columns end, each f_i − f_d of its row.
    let text = std::fs::read_to_string(run.join(TIMESERIES)).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let at =
        |name: &str| header.iter().position(|h| *h == name).unwrap_or_else(|| panic!("{name}"));
    assert_eq!(at("grip_1"), at("D") + 1, "after the powers");
    assert_eq!(at("power_residual"), at("grip_3") + 1, "before the residuals");
    assert!(!header.iter().any(|h| h.starts_with("dl")), "not the paper's law's columns");
    let mut rows = 0;
    for line in lines {
        let cells: Vec<f64> = line.split(',').map(|c| c.parse().unwrap()).collect();
        for i in 1..=3 {
            let (grip, f) = (cells[at(&format!("grip_{i}"))], cells[at(&format!("f_{i}"))]);
            assert_eq!(grip, f - f_d, "row {rows}, finger {i}");
        }
        rows += 1;
    }
    assert_eq!(rows, 6, "t = 0, 0.01, …, 0.05");

    // The docs' column table, generated for this controller.
    let table = softgrasp_record::markdown_table("the gripping law", &[GRIP]);
    let line = "| `grip_<i>` ×N | f − f_d | each finger's normal force above the desired grasping force `f_d` | N | the gripping law |";
    assert!(table.lines().any(|l| l == line), "{table}");

    // columns.json and the replay's plot list.
    let columns: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("columns.json")).unwrap()).unwrap();
    let grip = columns["groups"].as_array().unwrap().iter().find(|g| g["key"] == "grip_").unwrap();
    assert_eq!(grip["columns"], serde_json::json!(["grip_1", "grip_2", "grip_3"]));
    assert_eq!(grip["labels"][1], "f − f_d finger 2");
    let html = dir.join("replay.html");
    assert!(view(&run, &html).status.success());
    let data = replay_data(&std::fs::read_to_string(&html).unwrap());
    let choices = data["choices"]["groups"].as_array().unwrap();
    let choice = choices.iter().find(|g| g["key"] == "grip_").expect("grip_ in the plot list");
    assert_eq!(choice["title"], "f − f_d [N]");
    assert_eq!(choice["series"].as_array().unwrap().len(), 3);
    assert_eq!(
        choice["series"][0].as_array().unwrap().len(),
        data["choices"]["t"].as_array().unwrap().len()
    );
    assert!(!choices.iter().any(|g| g["key"] == "t"), "time is the axis, not a choice");

    let Some(browser) = browser() else { return };
    let status = page_status_at(&browser, &html, "plot=grip_", WINDOW, &dir.join("profile"));
    assert_eq!(status.get("chosen-title"), Some("f − f_d [N]"));
    assert!(status.ticks("choices").iter().any(|k| k == "grip_"));
    assert!(!status.ticks("chosen-ticks").is_empty());
}

/// The sizes that drive a replay's memory are bounded before the rows are kept: a record wider
/// than MAX_RECORD_COLUMNS, and a columns.json that lists a column twice (each would make the
/// fourth plot's series grow past the record's width), are refused in one line naming the file.
#[test]
fn a_record_too_wide_or_a_column_listed_twice_is_refused() {
    let dir = fresh_dir("wide");
    let run = short_run(&dir);
    let out = dir.join("replay.html");
    let columns = run.join("columns.json");
    edit_json(&columns, |c| {
        let groups = c["groups"].as_array_mut().unwrap();
        let force = groups.iter().find(|g| g["key"] == "f_").unwrap().clone();
        groups.push(force);
    });
    let err = refused(&view(&run, &out));
    assert!(
        err.contains("columns.json") && err.contains("group 'f_': column 'f_1' listed twice"),
        "{err}"
    );

    let run = short_run(&dir);
    let csv = run.join("timeseries.csv");
    let text = std::fs::read_to_string(&csv).unwrap();
    let (header, rows) = text.split_once('\n').unwrap();
    let extra = 5000 - header.split(',').count();
    let names: String = (0..extra).map(|k| format!(",pad_{k}")).collect();
    let zeros = ",0".repeat(extra);
    let rows: String = rows.lines().map(|r| format!("{r}{zeros}\n")).collect();
    std::fs::write(&csv, format!("{header}{names}\n{rows}")).unwrap();
    let err = refused(&view(&run, &out));
    assert!(
        err.contains("timeseries.csv: 5000 columns, more than the 4096 a replay reads"),
        "{err}"
    );
    assert!(!out.exists(), "nothing written");
}
