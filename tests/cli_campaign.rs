//! `lagoon dock-campaign` end to end: SIGTERM stops it with exit status 130 and only whole
//! files, the same command resumes to the campaign.json an uninterrupted run writes, and
//! every failed trial gets its replayable scenario file.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn lagoon() -> Command {
    Command::new(env!("CARGO_BIN_EXE_lagoon"))
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("lagoon-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The calm docking scenario cut to 3 s: its trials time out quickly.
fn short_scenario(dir: &Path) -> PathBuf {
    let calm = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/dock-calm.ron");
    let text = std::fs::read_to_string(calm).unwrap();
    let mut scenario = lagoon::scenario::Scenario::from_ron_str(&text, "dock-calm").unwrap();
    scenario.duration_s = 3.0;
    let path = dir.join("short.ron");
    let ron = ron::ser::to_string_pretty(&scenario, ron::ser::PrettyConfig::new()).unwrap();
    std::fs::write(&path, ron).unwrap();
    path
}

fn campaign(scenario: &Path, out: &Path) -> Command {
    let mut c = lagoon();
    c.args([
        "dock-campaign",
        "--trials",
        "4",
        "--seed",
        "3",
        "--jobs",
        "1",
    ])
    .args(["--distance-m", "1.5", "2.5", "--no-detector", "--scenario"])
    .arg(scenario)
    .arg("--out")
    .arg(out);
    c
}

fn lines(path: &Path) -> usize {
    std::fs::read_to_string(path).map_or(0, |t| t.lines().count())
}

#[test]
fn sigterm_keeps_finished_trials_and_the_same_command_resumes() {
    let dir = temp_dir("campaign");
    let scenario = short_scenario(&dir);
    let whole = dir.join("whole");
    let output = campaign(&scenario, &whole).output().unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let reference = std::fs::read(whole.join("campaign.json")).unwrap();

    let cut = dir.join("cut");
    let mut child = campaign(&scenario, &cut)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let journal = cut.join("trials.jsonl");
    let started = Instant::now();
    while lines(&journal) < 1 {
        assert!(
            started.elapsed() < Duration::from_secs(120),
            "no trial finished"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    let pid = child.id().to_string();
    assert!(
        Command::new("kill")
            .args(["-TERM", &pid])
            .status()
            .unwrap()
            .success()
    );
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130), "interrupted exit status");
    let kept = lines(&journal);
    assert!((1..4).contains(&kept), "{kept} trials kept");
    for entry in std::fs::read_dir(&cut).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().to_string();
        assert!(!name.starts_with('.'), "a temporary file was left: {name}");
        assert_ne!(
            name, "campaign.json",
            "no report from an unfinished campaign"
        );
    }

    let output = campaign(&scenario, &cut).output().unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(String::from_utf8_lossy(&output.stderr).contains("resuming"));
    assert_eq!(
        std::fs::read(cut.join("campaign.json")).unwrap(),
        reference,
        "resumed campaign.json equals the uninterrupted one"
    );
    let report: serde_json::Value = serde_json::from_slice(&reference).unwrap();
    for trial in report["trials"].as_array().unwrap() {
        let failed = !trial["success"].as_bool().unwrap();
        let file = cut.join(format!(
            "failed-trial-{:03}.ron",
            trial["index"].as_u64().unwrap() + 1
        ));
        assert_eq!(file.exists(), failed, "{}", file.display());
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
