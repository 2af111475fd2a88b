//! A full disk, on a real 1 MiB tmpfs (mounting needs root; elsewhere the test says so and
//! passes without checking): runs that need more space than there is are refused before
//! any work, without creating their `--out`; runs that fill it mid-way fail naming the
//! file, and leave no temporary file behind.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use lagoon_camera::vision::runtime::repo_root;

/// A 1 MiB tmpfs mounted for the test's lifetime.
struct Tmpfs(PathBuf);

impl Tmpfs {
    fn mount(name: &str) -> Option<Self> {
        let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
        std::fs::create_dir_all(&dir).ok()?;
        let mounted = Command::new("mount")
            .args(["-t", "tmpfs", "-o", "size=1m", "tmpfs"])
            .arg(&dir)
            .status()
            .is_ok_and(|s| s.success());
        mounted.then_some(Self(dir))
    }

    /// Empties it, then fills it but for `free_kib`.
    fn fill(&self, free_kib: usize) {
        for entry in std::fs::read_dir(&self.0).expect("mount").flatten() {
            let path = entry.path();
            if path.is_dir() {
                std::fs::remove_dir_all(&path).expect("empty");
            } else {
                std::fs::remove_file(&path).expect("empty");
            }
        }
        std::fs::write(self.0.join("fill"), vec![0u8; (1024 - free_kib) * 1024]).expect("fill");
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
        let _ = std::fs::remove_dir(&self.0);
    }
}

fn lagoon(args: &[&str], out: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_lagoon"))
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .expect("lagoon runs")
}

/// Files under `dir` whose names mark an unfinished write.
fn temporaries(dir: &Path) -> Vec<PathBuf> {
    let mut found = Vec::new();
    for entry in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let path = entry.path();
        if path.is_dir() {
            found.extend(temporaries(&path));
        } else if lagoon_output::is_temporary(&entry.file_name()) {
            found.push(path);
        }
    }
    found
}

fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

#[test]
fn a_full_disk_is_refused_early_or_leaves_no_temporary_file() {
    let Some(disk) = Tmpfs::mount("full-disk") else {
        eprintln!("full_disk: cannot mount a tmpfs here (not root?); not checked");
        return;
    };
    let venice = repo_root().join("assets/scenarios/venice-baseline.ron");
    let venice = venice.to_string_lossy();

    // Too little room for the outputs: refused before any work, --out never made.
    disk.fill(1000);
    for (args, need) in [
        (&["dock"][..], "a docking run's outputs need about"),
        (&["dataset", "--frames", "6"][..], "6 frames need about"),
    ] {
        let out = disk.0.join("out");
        let output = lagoon(args, &out);
        let text = stderr(&output);
        assert_eq!(output.status.code(), Some(1), "{args:?}: {text}");
        assert!(
            text.contains("MB free") && text.contains(need),
            "{args:?}: {text}"
        );
        assert!(
            output.stdout.is_empty(),
            "{args:?} started: {}",
            String::from_utf8_lossy(&output.stdout)
        );
        assert!(!out.exists(), "{args:?} made its --out");
    }

    // Filled mid-way: an error naming the file, and no temporary file left.
    for (args, free_kib) in [
        (
            vec![
                "mission",
                "--scenario",
                &venice,
                "--method",
                "greedy",
                "--seed",
                "1",
            ],
            // The mission's outputs take about 56 KiB (5 aMussels, 45 days).
            24,
        ),
        (
            vec!["benchmark-planners", "--scenario", &venice, "--seeds", "2"],
            144,
        ),
    ] {
        disk.fill(free_kib);
        let out = disk.0.join("out");
        let output = lagoon(&args, &out);
        let text = stderr(&output);
        assert_eq!(output.status.code(), Some(1), "{args:?}: {text}");
        assert!(
            text.contains(&out.display().to_string()) && text.contains("No space left"),
            "{args:?}: {text}"
        );
        assert_eq!(temporaries(&disk.0), Vec::<PathBuf>::new(), "{args:?}");
    }
}
