//! The `lagoon run` command end to end: summary, trajectory CSV, clear errors, nothing
//! written on failure, bit-identical reruns.

use std::path::PathBuf;
use std::process::Command;

fn lagoon() -> Command {
    Command::new(env!("CARGO_BIN_EXE_lagoon"))
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("lagoon-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
fn default_run_writes_a_trajectory_and_is_reproducible() {
    let out = temp_dir("run");
    let run = |dir: &PathBuf| {
        let output = lagoon()
            .args(["run", "--seconds", "3", "--out"])
            .arg(dir)
            .output()
            .unwrap();
        assert!(
            output.status.success(),
            "{}",
            String::from_utf8_lossy(&output.stderr)
        );
        String::from_utf8(output.stdout).unwrap()
    };
    let summary = run(&out);
    assert!(
        summary.contains("simulated 3.0 s in 300 steps"),
        "{summary}"
    );
    let csv = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert!(lines[0].starts_with("time_s,object,x_m"));
    // 1 aPad, 2 aMussels and 2 objects × 31 rows (0 to 3 s at 10 Hz).
    assert_eq!(lines.len(), 1 + 5 * 31);
    assert!(lines[1].starts_with("0.000,apad1,"), "{}", lines[1]);
    let again = temp_dir("run-again");
    run(&again);
    assert_eq!(
        csv,
        std::fs::read_to_string(again.join("trajectory.csv")).unwrap()
    );
    std::fs::remove_dir_all(&out).unwrap();
    std::fs::remove_dir_all(&again).unwrap();
}

#[test]
fn object_names_with_commas_and_quotes_keep_every_trajectory_row_in_its_columns() {
    let dir = temp_dir("comma");
    std::fs::create_dir_all(&dir).unwrap();
    // The default scenario with its objects named `buoy, red` and `debris "a"`.
    let text = lagoon::scenario::DEFAULT_SCENARIO
        .replace(r#"name: "buoy""#, r#"name: "buoy, red""#)
        .replace(r#"name: "debris""#, r#"name: "debris \"a\"""#);
    assert!(text.contains("buoy, red") && text.contains(r#"debris \"a\""#));
    let scenario = dir.join("comma.ron");
    std::fs::write(&scenario, text).unwrap();
    let out = dir.join("out");
    let output = lagoon()
        .args(["run", "--seconds", "1", "--scenario"])
        .arg(&scenario)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let path = out.join("trajectory.csv");
    let mut reader = csv::ReaderBuilder::new()
        .flexible(true)
        .from_path(&path)
        .unwrap();
    let header = reader.headers().unwrap().clone();
    assert_eq!(&header, lagoon::physics_run::TRAJECTORY_COLUMNS.as_slice());
    let mut objects = std::collections::BTreeMap::new();
    for (i, row) in reader.records().enumerate() {
        let row = row.unwrap();
        assert_eq!(row.len(), header.len(), "row {}: {row:?}", i + 1);
        for (k, field) in row.iter().enumerate().filter(|&(k, _)| k != 1) {
            field
                .parse::<f64>()
                .unwrap_or_else(|e| panic!("row {}, {}: {field:?}: {e}", i + 1, &header[k]));
        }
        *objects.entry(row[1].to_string()).or_insert(0) += 1;
    }
    // 1 aPad, 2 aMussels and 2 objects × 11 rows (0 to 1 s at 10 Hz).
    let expected = ["amussel1", "amussel2", "apad1", "buoy, red", "debris \"a\""];
    assert_eq!(
        objects.keys().map(String::as_str).collect::<Vec<_>>(),
        expected
    );
    assert!(objects.values().all(|&n| n == 11), "{objects:?}");
    let raw = std::fs::read_to_string(&path).unwrap();
    assert!(
        raw.contains("\n0.000,\"buoy, red\",") && raw.contains("\n0.000,\"debris \"\"a\"\"\","),
        "RFC 4180 quoting"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_readme_documents_every_trajectory_column_in_order() {
    let readme =
        std::fs::read_to_string(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md"))
            .unwrap();
    let start = readme
        .find("#### `trajectory.csv`")
        .expect("a trajectory.csv section");
    let section = &readme[start..];
    let section = &section[..section[1..].find("\n#").map_or(section.len(), |e| e + 1)];
    let documented: Vec<&str> = section
        .lines()
        .filter_map(|l| l.strip_prefix("| `"))
        .filter_map(|l| l.split_once('`'))
        .map(|(name, _)| name)
        .collect();
    assert_eq!(documented, lagoon::physics_run::TRAJECTORY_COLUMNS);
}

#[test]
fn a_bad_scenario_fails_with_its_location_and_writes_nothing() {
    let dir = temp_dir("bad");
    std::fs::create_dir_all(&dir).unwrap();
    let scenario = dir.join("bad.ron");
    std::fs::write(
        &scenario,
        "Scenario(\n  name: \"bad\",\n  world: World(\n    area: [(0.0, 0.0), (5.0, 0.0), (5.0, 5.0)],\n    water_density_kg_m3: -1000.0,\n    seabed: Flat(depth_m: 2.0),\n  ),\n)\n",
    )
    .unwrap();
    let out = dir.join("out");
    let output = lagoon()
        .args(["run", "--scenario"])
        .arg(&scenario)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("bad.ron:5:5") && stderr.contains("water_density_kg_m3"),
        "{stderr}"
    );
    assert!(!out.exists(), "nothing may be written for a bad scenario");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A failed read names the file and says the cause once (not once per error layer).
#[test]
fn a_missing_scenario_is_named_and_its_cause_said_once() {
    let output = lagoon()
        .args(["run", "--scenario", "/nonexistent/x.ron"])
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("/nonexistent/x.ron"), "{stderr}");
    assert_eq!(stderr.matches("No such file").count(), 1, "{stderr}");
}

/// Output into a closed pipe ends the command quietly, not with a panic (exit 101).
#[test]
fn a_closed_pipe_is_not_a_panic() {
    let venice = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("assets/scenarios/venice-baseline.ron");
    let mut child = lagoon()
        .args(["mission", "--method", "greedy", "--seed", "1", "--scenario"])
        .arg(&venice)
        .arg("--out")
        .arg(temp_dir("pipe"))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let output = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_ne!(output.status.code(), Some(101), "{stderr}");
}

/// The README's main job succeeds silently on stderr's error channel: a successful
/// `lagoon dock` prints no line starting with `error` (the Vulkan loader's XDG_RUNTIME_DIR
/// complaint included), and exits 0; a run that cannot dock exits 3.
#[test]
fn a_successful_dock_prints_no_error_and_a_failed_one_exits_3() {
    let out = temp_dir("dock");
    let output = lagoon().args(["dock", "--out"]).arg(&out).output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(output.status.success(), "{stderr}");
    assert!(
        !stderr
            .lines()
            .chain(stdout.lines())
            .any(|l| l.starts_with("error")),
        "{stderr}"
    );
    let short = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/dock-calm.ron"),
    )
    .unwrap()
    .replace("duration_s: 90.0", "duration_s: 2.0");
    assert!(
        short.contains("duration_s: 2.0"),
        "the scenario's duration moved"
    );
    let scenario = out.join("short.ron");
    std::fs::write(&scenario, short).unwrap();
    let output = lagoon()
        .args(["dock", "--no-detector", "--scenario"])
        .arg(&scenario)
        .arg("--out")
        .arg(out.join("short"))
        .output()
        .unwrap();
    assert_eq!(
        output.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(
        out.join("short/report.json").exists(),
        "the outputs are written"
    );
    std::fs::remove_dir_all(&out).unwrap();
}

/// Seeds that would run past u64::MAX are refused, not wrapped into an empty benchmark.
#[test]
fn benchmark_seeds_past_the_last_u64_are_refused() {
    let venice = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("assets/scenarios/venice-baseline.ron");
    let output = lagoon()
        .args([
            "benchmark-planners",
            "--seeds",
            "1",
            "--first-seed",
            "18446744073709551615",
        ])
        .arg("--scenario")
        .arg(&venice)
        .arg("--out")
        .arg(temp_dir("seeds"))
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("--first-seed"), "{stderr}");
    assert!(
        !temp_dir("seeds").exists(),
        "nothing created before the check"
    );
}

/// Arguments that would run nothing or silently do something else are refused up front.
#[test]
fn arguments_that_would_mislead_are_refused() {
    let refused = |args: &[&str], needle: &str| {
        let output = lagoon().args(args).output().unwrap();
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(1), "{args:?}: {stderr}");
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
    };
    let out = temp_dir("refused");
    let out = out.to_str().unwrap();
    refused(&["run", "--seconds", "0", "--out", out], "--seconds");
    refused(
        &[
            "dataset",
            "--frames",
            "4",
            "--seed",
            "1",
            "--renderers",
            "100",
            "--out",
            out,
        ],
        "--renderers",
    );
    refused(
        &["eval-vision", "--dataset", out, "--limit", "0"],
        "--limit",
    );
    refused(
        &[
            "eval-vision",
            "--dataset",
            out,
            "--onnxruntime",
            "/nonexistent.so",
        ],
        "/nonexistent.so",
    );
    let calm = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/assets/scenarios/dock-calm.ron"
    );
    refused(
        &[
            "dock-campaign",
            "--scenario",
            calm,
            "--trials",
            "1",
            "--sun-side",
            "--out",
            out,
        ],
        "--sun-side",
    );
    refused(
        &[
            "dock-campaign",
            "--scenario",
            calm,
            "--trials",
            "1",
            "--distance-m",
            "2",
            "8",
            "--out",
            out,
        ],
        "--reported-error-m",
    );
    refused(
        &[
            "dock-campaign",
            "--scenario",
            calm,
            "--trials",
            "100001",
            "--out",
            out,
        ],
        "--trials: expected 1 to 100000",
    );
    // The ROS flags need --ros, and a mission published on ROS needs vessels.
    let pool = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/scenarios/vil-pool.ron");
    let mission = [
        "mission",
        "--scenario",
        pool,
        "--method",
        "greedy",
        "--seed",
        "1",
    ];
    refused(
        &[&mission[..], &["--ros", "--out", out]].concat(),
        "--ros: a des mission has no vessels",
    );
    refused(
        &[&mission[..], &["--realtime-factor", "2", "--out", out]].concat(),
        "need --ros",
    );
    refused(
        &["run", "--lock-step", "--seconds", "1", "--out", out],
        "need --ros",
    );
    refused(
        &[
            "run",
            "--ros",
            "--lock-step",
            "--realtime-factor",
            "2",
            "--seconds",
            "1",
            "--out",
            out,
        ],
        "a lock-step run has no pace",
    );
    // An --out that is a file is named as one, by every command that writes a directory.
    std::fs::create_dir_all(out).unwrap();
    let file = std::path::Path::new(out).join("a-file");
    std::fs::write(&file, b"").unwrap();
    let file = file.to_str().unwrap();
    let venice = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/assets/scenarios/venice-baseline.ron"
    );
    for args in [
        &["run", "--seconds", "1", "--out", file][..],
        &["dock", "--out", file],
        &[
            "mission",
            "--scenario",
            venice,
            "--method",
            "greedy",
            "--seed",
            "1",
            "--out",
            file,
        ],
        &[
            "benchmark-planners",
            "--scenario",
            venice,
            "--seeds",
            "1",
            "--out",
            file,
        ],
        &["dataset", "--frames", "1", "--seed", "1", "--out", file],
    ] {
        refused(args, "is a file, not a directory");
    }
}
