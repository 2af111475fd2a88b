//! Scale-out end to end: `scripts/ray_sweep.py` on a local Ray cluster (127.0.0.1, 2 CPUs,
//! so 2 worker processes run shards at once) renders a 24-frame dataset in 3 shards and
//! runs a 6-trial docking campaign in 2 shards, one of whose workers is killed mid-run and
//! retried; each merged result is byte-identical to the single-process run. `lagoon merge
//! benchmark` joins seed shards into the single run's reports, and every `merge` refuses
//! shards of another seed or scenario contents.

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use lagoon_camera::vision::runtime::repo_root;

fn lagoon() -> Command {
    Command::new(env!("CARGO_BIN_EXE_lagoon"))
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("lagoon-scaleout-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn ok(output: Output, what: &str) -> String {
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(output.status.success(), "{what} failed:\n{text}");
    text
}

fn refused(output: Output, what: &str) -> String {
    let stderr = String::from_utf8_lossy(&output.stderr).to_string();
    assert_eq!(output.status.code(), Some(1), "{what}: {stderr}");
    stderr
}

/// `ray_sweep.py KIND --shards N --out OUT` on a local 2-CPU cluster, with `lagoon_args`.
fn sweep(kind: &str, shards: u32, out: &Path, lagoon_args: &[&str]) -> Command {
    let mut c = Command::new(common::venv_python());
    c.arg(repo_root().join("scripts/ray_sweep.py"))
        .args([kind, "--shards", &shards.to_string(), "--num-cpus", "2"])
        .arg("--out")
        .arg(out)
        .arg("--lagoon")
        .arg(env!("CARGO_BIN_EXE_lagoon"))
        .arg("--")
        .args(lagoon_args)
        .current_dir(repo_root());
    c
}

/// Every file under `dir` (relative path → bytes).
fn files(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut found = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else {
                let rel = path.strip_prefix(dir).unwrap().to_path_buf();
                found.insert(rel, std::fs::read(&path).unwrap());
            }
        }
    }
    found
}

/// `merged` holds every file of `single`, byte for byte (in `data.yaml` the directory's
/// own path aside), and besides them only the merge manifest.
fn assert_same_outputs(single: &Path, merged: &Path) {
    let (a, mut b) = (files(single), files(merged));
    let manifest = b
        .remove(Path::new(lagoon::merge::MERGE_MANIFEST))
        .expect("merge-manifest.json");
    serde_json::from_slice::<serde_json::Value>(&manifest).expect("merge manifest JSON");
    assert_eq!(
        a.keys().collect::<Vec<_>>(),
        b.keys().collect::<Vec<_>>(),
        "the same files"
    );
    let root = |d: &Path| std::fs::canonicalize(d).unwrap().display().to_string();
    for (path, bytes) in &a {
        let (x, y) = if path == Path::new("data.yaml") {
            let x = String::from_utf8_lossy(bytes).replace(&root(single), "ROOT");
            let y = String::from_utf8_lossy(&b[path]).replace(&root(merged), "ROOT");
            (x.into_bytes(), y.into_bytes())
        } else {
            (bytes.clone(), b[path].clone())
        };
        assert!(x == y, "{} differs", path.display());
    }
}

/// `lagoon merge KIND DIRS... --out OUT`, run.
fn merge<P: AsRef<std::ffi::OsStr>>(kind: &str, dirs: &[P], out: &Path) -> Output {
    lagoon()
        .args(["merge", kind])
        .args(dirs)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

/// Runs `lagoon COMMAND ARGS --shard SHARD` (`args` of another seed) into `dir/other-seed`,
/// then merges it with the shards `good`: refused; its error message.
fn refuses_other_seed(
    kind: &str,
    command: &str,
    args: &[&str],
    shard: &str,
    good: &[PathBuf],
    dir: &Path,
) -> String {
    let other = dir.join("other-seed");
    let run = lagoon()
        .arg(command)
        .args(args)
        .args(["--shard", shard, "--out"])
        .arg(&other)
        .output()
        .unwrap();
    ok(run, "a shard of another seed");
    let dirs: Vec<&Path> = good
        .iter()
        .map(PathBuf::as_path)
        .chain([other.as_path()])
        .collect();
    refused(
        merge(kind, &dirs, &dir.join("bad")),
        "merge of another seed",
    )
}

#[test]
fn ray_dataset_in_three_shards_is_the_single_run() {
    let dir = temp_dir("dataset");
    let args = ["--frames", "24", "--seed", "11", "--renderers", "1"];
    let single = dir.join("single");
    ok(
        lagoon()
            .arg("dataset")
            .args(args)
            .arg("--out")
            .arg(&single)
            .output()
            .unwrap(),
        "single dataset",
    );
    let merged = dir.join("merged");
    let text = ok(
        sweep("dataset", 3, &merged, &args).output().unwrap(),
        "ray_sweep dataset",
    );
    assert!(text.contains("shard 2/3 done"), "{text}");
    assert!(text.contains("24 frames written"), "{text}");
    assert_same_outputs(&single, &merged);
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(merged.join("merge-manifest.json")).unwrap())
            .unwrap();
    assert_eq!(manifest["kind"], "dataset");
    assert_eq!(manifest["shards"].as_array().unwrap().len(), 3);
    assert_eq!(manifest["job"]["seed"], 11);

    // A shard of another seed is refused, and so is one of other scenario contents
    // (the same file, edited between the shards).
    let shards = merged.with_file_name("merged.shards");
    let mut other_args = args.to_vec();
    other_args[3] = "12";
    let good = [shards.join("shard-0"), shards.join("shard-1")];
    let err = refuses_other_seed("dataset", "dataset", &other_args, "2/3", &good, &dir);
    assert!(err.contains("its seed differs"), "{err}");
    let scenario = dir.join("world.ron");
    let calm = repo_root().join("assets/scenarios/dock-calm.ron");
    let text = std::fs::read_to_string(&calm).unwrap();
    std::fs::write(&scenario, &text).unwrap();
    let shard = |i: u32, out: &Path| {
        let o = lagoon()
            .args(["dataset", "--frames", "4", "--renderers", "1", "--scenario"])
            .arg(&scenario)
            .args(["--shard", &format!("{i}/2"), "--out"])
            .arg(out)
            .output()
            .unwrap();
        ok(o, "scenario shard");
    };
    shard(0, &dir.join("s0"));
    std::fs::write(
        &scenario,
        text.replace("elevation_deg: 45.0", "elevation_deg: 35.0"),
    )
    .unwrap();
    assert_ne!(std::fs::read_to_string(&scenario).unwrap(), text, "edited");
    shard(1, &dir.join("s1"));
    let err = refused(
        merge(
            "dataset",
            &[dir.join("s0"), dir.join("s1")],
            &dir.join("bad"),
        ),
        "merge of other scenario contents",
    );
    assert!(err.contains("its scene contents differs"), "{err}");
    std::fs::remove_dir_all(dir).unwrap();
}

/// The calm docking scenario cut to 3 s, written to `path`: its trials time out quickly.
fn short_scenario(path: &Path, duration_s: f32) {
    let calm = repo_root().join("assets/scenarios/dock-calm.ron");
    let text = std::fs::read_to_string(calm).unwrap();
    let mut scenario = lagoon::scenario::Scenario::from_ron_str(&text, "dock-calm").unwrap();
    scenario.duration_s = duration_s;
    let ron = ron::ser::to_string_pretty(&scenario, ron::ser::PrettyConfig::new()).unwrap();
    std::fs::write(path, ron).unwrap();
}

/// The process whose command line holds `needle`, other than this one.
fn process_with(needle: &str) -> Option<u32> {
    let me = std::process::id();
    std::fs::read_dir("/proc").ok()?.flatten().find_map(|e| {
        let pid: u32 = e.file_name().to_str()?.parse().ok()?;
        let cmdline = std::fs::read(e.path().join("cmdline")).ok()?;
        let cmdline = String::from_utf8_lossy(&cmdline).replace('\0', " ");
        (pid != me && cmdline.contains(needle)).then_some(pid)
    })
}

fn parent_of(pid: u32) -> u32 {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap();
    // pid (comm) state ppid ...
    let after = &stat[stat.rfind(')').unwrap() + 2..];
    after.split(' ').nth(1).unwrap().parse().unwrap()
}

fn lines(path: &Path) -> usize {
    std::fs::read_to_string(path).map_or(0, |t| t.lines().count())
}

#[test]
fn ray_campaign_survives_a_killed_worker_and_is_the_single_run() {
    let dir = temp_dir("campaign");
    let scenario = dir.join("short.ron");
    short_scenario(&scenario, 3.0);
    let scenario_arg = scenario.display().to_string();
    let args = [
        "--scenario",
        &scenario_arg,
        "--trials",
        "6",
        "--seed",
        "3",
        "--jobs",
        "1",
        "--no-detector",
        "--distance-m",
        "1.5",
        "2.5",
    ];
    let single = dir.join("single");
    ok(
        lagoon()
            .arg("dock-campaign")
            .args(args)
            .arg("--out")
            .arg(&single)
            .output()
            .unwrap(),
        "single campaign",
    );
    let merged = dir.join("merged");
    let shard_1 = dir.join("merged.shards/shard-1");
    let driver = sweep("campaign", 2, &merged, &args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Once shard 1 has finished a trial, kill the Ray worker running it (its lagoon dies
    // with it) in the middle of the next.
    let needle = format!("--out {}", shard_1.display());
    let started = Instant::now();
    let lagoon_pid = loop {
        assert!(
            started.elapsed() < Duration::from_secs(120),
            "shard 1 never finished a trial"
        );
        if lines(&shard_1.join("trials.jsonl")) >= 1
            && let Some(pid) = process_with(&needle)
        {
            break pid;
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let worker = parent_of(lagoon_pid);
    nix::sys::signal::kill(
        nix::unistd::Pid::from_raw(worker as i32),
        nix::sys::signal::Signal::SIGKILL,
    )
    .unwrap();
    let text = ok(driver.wait_with_output().unwrap(), "ray_sweep campaign");
    assert!(text.contains("shard 1/2 done"), "{text}");
    let log = std::fs::read_to_string(dir.join("merged.shards/logs/shard-1.log")).unwrap();
    assert_eq!(log.matches("# attempt").count(), 2, "retried once:\n{log}");
    assert_same_outputs(&single, &merged);

    // A shard of another seed is refused.
    let mut other_args = args.to_vec();
    other_args[5] = "4";
    let good = [dir.join("merged.shards/shard-0")];
    let err = refuses_other_seed("campaign", "dock-campaign", &other_args, "1/2", &good, &dir);
    assert!(err.contains("the seed differs"), "{err}");
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn benchmark_seed_shards_merge_into_the_single_run() {
    let dir = temp_dir("benchmark");
    let scenario = dir.join("pool.ron");
    let text =
        std::fs::read_to_string(repo_root().join("assets/scenarios/biograd-pool.ron")).unwrap();
    std::fs::write(&scenario, &text).unwrap();
    let run = |out: &Path, shard: Option<&str>| {
        let mut c = lagoon();
        c.args([
            "benchmark-planners",
            "--seeds",
            "5",
            "--first-seed",
            "2",
            "--scenario",
        ])
        .arg(&scenario)
        .arg("--out")
        .arg(out);
        if let Some(s) = shard {
            c.args(["--shard", s]);
        }
        ok(c.output().unwrap(), "benchmark-planners")
    };
    let single = dir.join("single");
    run(&single, None);
    let shards: Vec<PathBuf> = (0..2).map(|i| dir.join(format!("shard-{i}"))).collect();
    for (i, d) in shards.iter().enumerate() {
        run(d, Some(&format!("{i}/2")));
    }
    let merged = dir.join("merged");
    ok(merge("benchmark", &shards, &merged), "merge benchmark");
    assert_same_outputs(&single, &merged);

    // Shard 1 again from other scenario contents: refused.
    let edited = dir.join("edited");
    std::fs::write(&scenario, text.replace("amussels: 12", "amussels: 13")).unwrap();
    run(&edited, Some("1/2"));
    let err = refused(
        merge("benchmark", &[&shards[0], &edited], &dir.join("bad")),
        "merge of other scenario contents",
    );
    assert!(err.contains("its scenario contents differs"), "{err}");
    std::fs::remove_dir_all(dir).unwrap();
}

/// Runs `script` with bash, `env` set, from the repository root; its stdout.
fn bash(script: &Path, env: &[(&str, &str)], args: &[&str]) -> Output {
    let mut c = Command::new("bash");
    c.arg(script).args(args).current_dir(repo_root());
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().unwrap()
}

#[test]
fn slurm_and_kubernetes_indices_map_to_shards() {
    let root = repo_root();
    // Slurm: array task 2 of 8 runs shard 2/8 (dry run: the command printed, not run).
    let sbatch = root.join("deploy/slurm/lagoon-array.sbatch");
    let env = [
        ("SLURM_ARRAY_TASK_ID", "2"),
        ("SLURM_ARRAY_TASK_COUNT", "8"),
    ];
    let text = ok(bash(&sbatch, &env, &["--dry-run"]), "sbatch dry run");
    assert!(
        text.contains(" dataset ") && text.contains("--shard 2/8"),
        "{text}"
    );
    assert!(text.contains("/shard-2"), "{text}");
    let bad = bash(
        &sbatch,
        &[
            ("SLURM_ARRAY_TASK_ID", "8"),
            ("SLURM_ARRAY_TASK_COUNT", "8"),
        ],
        &["--dry-run"],
    );
    assert_eq!(bad.status.code(), Some(2), "index 8 of 8 refused");
    // The script runs the real command: a 2-frame dataset's shard 1/2.
    let dir = temp_dir("slurm");
    let out = dir.display().to_string();
    let run = bash(
        &root.join("deploy/run-shard.sh"),
        &[("LAGOON", env!("CARGO_BIN_EXE_lagoon"))],
        &[
            "dataset",
            "1",
            "2",
            &out,
            "--",
            "--frames",
            "2",
            "--renderers",
            "1",
        ],
    );
    ok(run, "run-shard.sh");
    assert!(dir.join("shard-1/records/000001.json").exists());
    assert!(!dir.join("shard-1/records/000000.json").exists());

    // Kubernetes: an Indexed Job whose command passes JOB_COMPLETION_INDEX and
    // `completions` to run-shard.sh.
    let check = r#"
import shlex, subprocess, sys, yaml
job = yaml.safe_load(open(sys.argv[1]))
spec = job["spec"]
assert job["kind"] == "Job" and spec["completionMode"] == "Indexed", spec
container = spec["template"]["spec"]["containers"][0]
script = container["args"][0]
assert '"$JOB_COMPLETION_INDEX"' in script, script
words = shlex.split(script.replace('"$JOB_COMPLETION_INDEX"', "5"))
at = words.index("/opt/lagoon/deploy/run-shard.sh")
assert int(words[at + 3]) == spec["completions"] == spec["parallelism"], words
cmd = ["bash", sys.argv[2], "--dry-run"] + words[at + 1:]
print(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)
"#;
    let output = Command::new(common::venv_python())
        .args(["-c", check])
        .arg(root.join("deploy/kubernetes/lagoon-indexed-job.yaml"))
        .arg(root.join("deploy/run-shard.sh"))
        .output()
        .unwrap();
    let text = ok(output, "Kubernetes manifest check");
    assert!(
        text.contains("--shard 5/8") && text.contains("/shards/shard-5"),
        "{text}"
    );
    std::fs::remove_dir_all(dir).unwrap();
}
