//! Issue 17's guards before the run: scenarios that would blow the simulation up or start a
//! body where no body can be are refused before anything runs, with file:line:column, the
//! field and what is allowed.

use std::path::{Path, PathBuf};

use lagoon::scenario::Scenario;

fn default_text() -> String {
    std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/default.ron"),
    )
    .unwrap()
}

/// `text` with `from` replaced once (it must be there).
fn edit(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "default.ron changed: {from}");
    text.replacen(from, to, 1)
}

/// 1-based line and column of the `nth` occurrence of `needle` in `text`.
fn at(text: &str, needle: &str, nth: usize) -> (usize, usize) {
    let offset = text
        .match_indices(needle)
        .nth(nth)
        .unwrap_or_else(|| panic!("no {nth}th {needle}"))
        .0;
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().unwrap().chars().count() + 1;
    (line, column)
}

/// The error `text` gives when parsed as `bad.ron`, checked to start with
/// `bad.ron:LINE:COLUMN: `FIELD``, the position of the `nth` `needle`; the message is returned.
fn refused(text: &str, field: &str, needle: &str, nth: usize) -> String {
    let error = Scenario::from_ron_str(text, "bad.ron")
        .err()
        .unwrap_or_else(|| panic!("accepted: {field}"))
        .to_string();
    assert_located(&error, "bad.ron", text, field, needle, nth);
    error
}

fn assert_located(error: &str, file: &str, text: &str, field: &str, needle: &str, nth: usize) {
    let (line, column) = at(text, needle, nth);
    let head = format!("{file}:{line}:{column}: `{field}`: expected ");
    assert!(error.starts_with(&head), "want {head}\n got {error}");
}

#[test]
fn seas_steeper_than_one_seventh_are_refused() {
    let base = default_text();
    // Issue 17's seas: Hs 2 m and 0.5 m at Tp 0.3 s (L_p = 0.14 m), Hs 15 m at Tp 2.2 s.
    for sea in [
        "hs_m: 2.0, tp_s: 0.3",
        "hs_m: 0.5, tp_s: 0.3",
        "hs_m: 15.0, tp_s: 2.2",
    ] {
        let text = edit(&base, "hs_m: 0.15, tp_s: 2.2", sea);
        let error = refused(&text, "world.waves.hs_m", "hs_m:", 0);
        assert!(error.contains("Hs / L_p ≤ 1/7"), "{error}");
    }
    // A regular wave is held to H / L.
    let regular = edit(
        &base,
        "Irregular(hs_m: 0.15, tp_s: 2.2, direction_deg: 20.0, spreading_s: 10.0, components: 32)",
        "Regular(height_m: 0.3, period_s: 1.0, direction_deg: 0.0)",
    );
    let error = refused(&regular, "world.waves.height_m", "height_m:", 0);
    assert!(error.contains("H / L ≤ 1/7"), "{error}");
}

#[test]
fn a_time_step_too_long_for_the_shortest_wave_is_refused() {
    let base = default_text();
    // dt 0.1 s (issue 17 saw z = 4315 m with it under Hs 15 m): Tp 2.2 s allows only
    // T_min / 20 = (Tp / 3) / 20 = 0.0367 s; Tp 12 s (4 s / 20 = 0.2 s) allows it, Tp 5.9 s not.
    let text = edit(&base, "dt_s: 0.01", "dt_s: 0.1");
    let error = refused(&text, "dt_s", "dt_s:", 0);
    assert!(
        error.contains("T_min / 20") && error.contains("Tp / 3"),
        "{error}"
    );
    let storm = edit(&text, "hs_m: 0.15, tp_s: 2.2", "hs_m: 15.0, tp_s: 12.0");
    Scenario::from_ron_str(&storm, "storm.ron").unwrap();
    let short = edit(&text, "hs_m: 0.15, tp_s: 2.2", "hs_m: 7.0, tp_s: 5.9");
    refused(&short, "dt_s", "dt_s:", 0);
    let short_waves = edit(&base, "hs_m: 0.15, tp_s: 2.2", "hs_m: 0.05, tp_s: 0.5");
    let error = refused(&short_waves, "dt_s", "dt_s:", 0);
    assert!(error.contains("got 0.01"), "{error}");
}

#[test]
fn bodies_outside_the_area_are_refused() {
    let base = default_text();
    let mussel = edit(
        &base,
        "position_m: (-3.0, 2.0)",
        "position_m: (1000.0, 1000.0)",
    );
    let error = refused(&mussel, "amussels[1].position_m", "position_m:", 2);
    assert!(error.contains("inside the world's area") && error.contains("(1000, 1000)"));
    let apad = edit(&base, "position_m: (0.0, 0.0)", "position_m: (60.0, 0.0)");
    refused(&apad, "apads[0].position_m", "position_m:", 0);
    let object = edit(
        &base,
        "position_m: (6.0, -4.0, 0.0)",
        "position_m: (6.0, -400.0, 0.0)",
    );
    refused(&object, "objects[0].position_m", "position_m:", 3);
    // The polygon, not its bounding box: a triangle's empty corner is outside.
    let triangle = edit(
        &base,
        "(-50.0, -50.0), (50.0, -50.0), (50.0, 50.0), (-50.0, 50.0)",
        "(-50.0, -50.0), (50.0, -50.0), (-50.0, 80.0)",
    );
    let corner = edit(
        &triangle,
        "position_m: (4.5, 0.0)",
        "position_m: (40.0, 40.0)",
    );
    refused(&corner, "amussels[0].position_m", "position_m:", 1);
}

#[test]
fn bodies_below_the_seabed_or_far_above_the_water_are_refused() {
    let base = default_text();
    let buoy = "position_m: (6.0, -4.0, 0.0)";
    let deep = edit(&base, buoy, "position_m: (6.0, -4.0, -100.0)");
    let error = refused(&deep, "objects[0].position_m", "position_m:", 3);
    assert!(error.contains("seabed's depth there, 3 m"), "{error}");
    let high = edit(&base, buoy, "position_m: (6.0, -4.0, 1e9)");
    let error = refused(&high, "objects[0].position_m", "position_m:", 3);
    assert!(error.contains("at most 10 m above still water"), "{error}");
    // On the bed is allowed; just under it is not.
    Scenario::from_ron_str(
        &edit(&base, buoy, "position_m: (6.0, -4.0, -3.0)"),
        "ok.ron",
    )
    .unwrap();
    refused(
        &edit(&base, buoy, "position_m: (6.0, -4.0, -3.01)"),
        "objects[0].position_m",
        "position_m:",
        3,
    );
    let mussel = edit(&base, "mode: Sink)", "mode: Sink, depth_m: 5.0)");
    let error = refused(&mussel, "amussels[1].depth_m", "depth_m: 5.0", 0);
    assert!(error.contains("got 5 m below"), "{error}");
    let hover = edit(&base, "mode: Sink)", "mode: Hover(depth_m: 4.0))");
    refused(&hover, "amussels[1].mode", "mode: Hover", 0);
}

#[test]
fn object_names_are_unique() {
    let base = default_text();
    let twice = edit(&base, "name: \"debris\"", "name: \"buoy\"");
    let error = refused(&twice, "objects[1].name", "name:", 2);
    assert!(error.contains("already objects[0]'s"), "{error}");
    let vessel = edit(&base, "name: \"debris\"", "name: \"amussel2\"");
    refused(&vessel, "objects[1].name", "name:", 2);
}

/// A scenario in a fresh directory beside a bathymetry grid whose node (20, 10) is
/// `shallow_m` deep (the rest 3 m); returns the scenario's path and text.
fn with_bathymetry(tag: &str, shallow_m: f32, edits: &[(&str, &str)]) -> (PathBuf, String) {
    let dir = std::env::temp_dir().join(format!("lagoon-guards-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut csv = String::from("x_m,y_m,depth_m\n");
    for iy in 0..=2 {
        for ix in 0..=2 {
            let depth = if (ix, iy) == (2, 1) { shallow_m } else { 3.0 };
            csv += &format!(
                "{},{},{depth}\n",
                -20.0 + 20.0 * ix as f32,
                -10.0 + 10.0 * iy as f32
            );
        }
    }
    std::fs::write(dir.join("bed.csv"), csv).unwrap();
    let mut text = edit(
        &default_text(),
        "Flat(depth_m: 3.0)",
        "Bathymetry(file: \"bed.csv\")",
    );
    for (from, to) in edits {
        text = edit(&text, from, to);
    }
    let path = dir.join("scenario.ron");
    std::fs::write(&path, &text).unwrap();
    (path, text)
}

/// Loads and builds the scenario at `path`; the build's error, which must come before any
/// step (there is none to take).
fn build_error(path: &Path) -> String {
    let scenario = Scenario::load(path).unwrap_or_else(|e| panic!("{e}"));
    let base = lagoon::scenario::base_dir_of(path);
    let error = scenario
        .build(&base, &path.display().to_string())
        .err()
        .expect("refused at build")
        .to_string();
    std::fs::remove_dir_all(base).ok();
    error
}

#[test]
fn bathymetry_above_the_water_is_refused_at_build() {
    let (path, text) = with_bathymetry("fine", 0.5, &[]);
    let scenario = Scenario::load(&path).unwrap();
    scenario
        .build(&lagoon::scenario::base_dir_of(&path), "fine.ron")
        .unwrap_or_else(|e| panic!("{e}"));
    std::fs::remove_dir_all(path.parent().unwrap()).ok();
    for shallow in [-3.37, 0.1] {
        let (path, _) = with_bathymetry("dry", shallow, &[]);
        let error = build_error(&path);
        assert_located(
            &error,
            &path.display().to_string(),
            &text,
            "world.seabed.file",
            "file:",
            0,
        );
        assert!(
            error.contains(&format!("got depth_m {shallow} at (20, 0) in bed.csv")),
            "{error}"
        );
    }
}

#[test]
fn bodies_below_a_bathymetry_bed_are_refused_at_build() {
    // 2 m deep at (20, 0): an object at z = −2.5 m there is in the bed, one at (−20, 0) is not.
    let buoy = "position_m: (6.0, -4.0, 0.0)";
    let (path, _) = with_bathymetry("above", 2.0, &[(buoy, "position_m: (-20.0, 0.0, -2.5)")]);
    let scenario = Scenario::load(&path).unwrap();
    scenario
        .build(&lagoon::scenario::base_dir_of(&path), "x.ron")
        .unwrap_or_else(|e| panic!("{e}"));
    std::fs::remove_dir_all(path.parent().unwrap()).ok();
    let (path, text) = with_bathymetry("below", 2.0, &[(buoy, "position_m: (20.0, 0.0, -2.5)")]);
    let error = build_error(&path);
    assert_located(
        &error,
        &path.display().to_string(),
        &text,
        "objects[0].position_m",
        "position_m:",
        3,
    );
    assert!(error.contains("seabed's depth there, 2 m"), "{error}");
    let (path, text) = with_bathymetry(
        "mussel",
        2.0,
        &[(
            "position_m: (-3.0, 2.0), mode: Sink)",
            "position_m: (20.0, 0.0), mode: Sink, depth_m: 2.5)",
        )],
    );
    let error = build_error(&path);
    assert_located(
        &error,
        &path.display().to_string(),
        &text,
        "amussels[1].depth_m",
        "depth_m: 2.5",
        0,
    );
}

#[test]
fn what_the_renderer_cannot_draw_is_refused_before_a_rendering_command_writes_anything() {
    let base = default_text();
    let many: String = (3..=40)
        .map(|i| {
            format!(
                "        (id: {i}, position_m: ({:.1}, {:.1}), mode: Sink),\n",
                (i % 8) as f32 - 4.0,
                -5.0 - (i / 8) as f32
            )
        })
        .collect();
    let crowded = edit(
        &base,
        "        (id: 2, position_m: (-3.0, 2.0), mode: Sink),\n",
        &format!("        (id: 2, position_m: (-3.0, 2.0), mode: Sink),\n{many}"),
    );
    let rough = edit(&base, "components: 32", "components: 65");
    let dir = std::env::temp_dir().join(format!("lagoon-renderable-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for (name, text, field, needle, expected) in [
        (
            "crowded",
            &crowded,
            "amussels",
            "amussels:",
            "at most 32 aMussels for the renderer, got 40",
        ),
        (
            "rough",
            &rough,
            "world.waves.components",
            "components:",
            "at most 64 wave components",
        ),
    ] {
        // Valid as a scenario: a mission or `lagoon run` may simulate it.
        Scenario::from_ron_str(text, "ok.ron").expect("valid without rendering");
        let file = dir.join(format!("{name}.ron"));
        std::fs::write(&file, text).unwrap();
        for command in [&["dock"][..], &["dataset", "--frames", "2"][..]] {
            let out = dir.join(format!("{name}-out"));
            let output = std::process::Command::new(env!("CARGO_BIN_EXE_lagoon"))
                .args(command)
                .arg("--scenario")
                .arg(&file)
                .arg("--out")
                .arg(&out)
                .output()
                .expect("lagoon runs");
            let stderr = String::from_utf8_lossy(&output.stderr);
            assert_eq!(
                output.status.code(),
                Some(1),
                "{command:?} {name}: {stderr}"
            );
            let (line, column) = at(text, needle, 0);
            let head = format!("{}:{line}:{column}: `{field}`: expected ", file.display());
            assert!(
                stderr.contains(&head),
                "{command:?} {name}: want {head}\n got {stderr}"
            );
            assert!(stderr.contains(expected), "{command:?} {name}: {stderr}");
            assert!(!out.exists(), "{command:?} {name}: --out was created");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
