//! Planner commands: `lagoon mission`, `lagoon benchmark-planners` and `lagoon bench planner`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, bail};
use clap::{Args, Subcommand};
use lagoon::campaign::journal::Shard;
use lagoon::merge::{MergeManifest, MergedShard};
use lagoon::mission::physics::MissionView;
use lagoon::mission::{Fidelity, RunId};
use lagoon::output::{self, CsvFile};
use lagoon::scenario::{Scenario, base_dir_of};
use lagoon_planner::benchmark::{Benchmark, benchmark_all, benchmark_with, summarise};
use lagoon_planner::heuristics::Heuristic;
use lagoon_planner::indices::{INDEX_COUNT, INDEX_NAMES};
use lagoon_planner::kmeans::{KMeansParams, kmeans};
use lagoon_planner::mission::{Method, MissionResult, start_state};
use lagoon_planner::partition::stream;
use lagoon_planner::plots::{PALETTE, Series, grouped_bars, line_panels, radar};
use lagoon_planner::protocol::{
    Protocol, THESIS_RUNS, ThesisBenchmark, thesis_benchmark, thesis_benchmark_with,
};
use lagoon_planner::scenario::PlannerScenario;
use lagoon_planner::stats::{PairedDiff, Verdict};
use lagoon_planner::sweep::{Sweep, markdown as sweep_markdown, run_sweep};
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};
use std::sync::atomic::Ordering;

#[derive(Subcommand)]
pub enum PlannerCommand {
    /// Runs one planner mission; writes per-cycle and event logs (CSV) and a summary (JSON).
    Mission(super::mission::MissionArgs),
    /// Runs every method under a protocol (`lagoon`: the same start states; `thesis`: one
    /// start state, per-cycle means, best of five) and writes the ranking table (and plots),
    /// or with `--sweep` a sensitivity table.
    BenchmarkPlanners(BenchmarkArgs),
}

#[derive(Args)]
pub struct BenchmarkArgs {
    /// Planner scenario file (`PlannerScenario(...)`), or a `Scenario(...)` with a `mission`
    /// section (any fidelity).
    #[arg(long)]
    scenario: PathBuf,
    /// What executes the missions: des, physics or pixels (physical fidelities need a
    /// `Scenario(...)` file and no `--sweep`).
    #[arg(long, default_value = "des", value_parser = clap::value_parser!(Fidelity))]
    fidelity: Fidelity,
    /// `lagoon`: every method on `--seeds` start states, ranked per seed on mission totals,
    /// paired intervals against roulette. `thesis`: the start state of `--first-seed` only,
    /// indices as per-cycle means, best of `--runs` for the stochastic methods (roulette,
    /// random selection, the Random heuristic).
    #[arg(long, default_value = "lagoon")]
    protocol: String,
    /// Number of seeds (start states) per method (`lagoon` protocol).
    #[arg(long, default_value_t = 30)]
    seeds: u64,
    /// First seed; evaluation uses 0.., keep tuning runs on another range (e.g. 1000..).
    #[arg(long, default_value_t = 0)]
    first_seed: u64,
    /// Runs per stochastic method in the `thesis` protocol (best of these).
    #[arg(long, default_value_t = THESIS_RUNS)]
    runs: usize,
    /// Sensitivity sweep `PARAM=v1,v2,...` (amussels, area_scale, apad_speed, battery_min,
    /// dock_s, undock_s): one table row per value, under `--protocol`.
    #[arg(long)]
    sweep: Option<String>,
    /// Run only shard i of N of the seeds (the k-th seed, from 0, when k mod N = i; `lagoon`
    /// protocol without --sweep): writes the missions to benchmark-shard.json in --out; join
    /// the shards' directories with `lagoon merge benchmark`.
    #[arg(long)]
    shard: Option<Shard>,
    /// Worker threads; default: all cores.
    #[arg(long)]
    threads: Option<usize>,
    /// Output directory.
    #[arg(long, default_value = "out/benchmark-planners")]
    out: PathBuf,
    /// Print a JSON summary as the last line.
    #[arg(long)]
    json: bool,
}

pub fn run(command: PlannerCommand) -> anyhow::Result<()> {
    match command {
        PlannerCommand::Mission(args) => super::mission::run(&args),
        PlannerCommand::BenchmarkPlanners(args) => benchmark_planners(&args),
    }
}

/// Writes `bytes` to `path` atomically (the workspace's one writer), naming the path on error.
pub(super) fn write_atomic(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    output::write_atomic(path, bytes).with_context(|| format!("writing {}", path.display()))
}

/// Writes `rows` under `header` as the CSV file `path`, atomically, naming the path on error.
pub(super) fn write_csv(
    path: &Path,
    header: Vec<String>,
    rows: impl IntoIterator<Item = Vec<String>>,
) -> anyhow::Result<()> {
    let write = || {
        let mut csv = CsvFile::create(path, header)?;
        for row in rows {
            csv.record(row)?;
        }
        csv.commit()
    };
    write().with_context(|| format!("writing {}", path.display()))
}

/// The mission's CSV logs in `out`: `cycles.csv` (one row per aPad cycle), `events.csv`
/// (one row per event) and `amussels.csv` (uptime per aMussel).
pub(super) fn write_mission_csvs(r: &MissionResult, out: &Path) -> anyhow::Result<()> {
    let text = |s: &str| s.to_string();
    let mut header: Vec<String> = [
        "apad",
        "cycle",
        "start_s",
        "planned_s",
        "end_s",
        "heuristic",
        "route",
    ]
    .map(text)
    .to_vec();
    header.extend(INDEX_NAMES.map(text));
    header.extend(["movement_m", "sse_m2", "active_mean"].map(text));
    header.extend(r.arms.iter().map(|h| format!("fitness_{}", h.name())));
    let rows = r.cycles.iter().map(|c| {
        let route: Vec<String> = c.route.iter().map(u32::to_string).collect();
        let mut row = vec![
            c.apad.to_string(),
            c.cycle.to_string(),
            c.start_s.to_string(),
            c.planned_s.to_string(),
            c.end_s.to_string(),
            heuristic_name(c.heuristic).to_string(),
            route.join(" "),
        ];
        row.extend(c.indices.to_array().map(|v| v.to_string()));
        row.extend([
            c.indices.movement_m.to_string(),
            c.sse_m2.to_string(),
            c.active_mean.to_string(),
        ]);
        row.extend(c.fitness.iter().map(f64::to_string));
        row
    });
    write_csv(&out.join("cycles.csv"), header, rows)?;
    let header = ["t_s", "apad", "event", "amussel", "battery"]
        .map(text)
        .to_vec();
    let rows = r.events.iter().map(|e| {
        vec![
            e.t_s.to_string(),
            e.apad.to_string(),
            e.kind.to_string(),
            e.amussel.to_string(),
            e.battery.to_string(),
        ]
    });
    write_csv(&out.join("events.csv"), header, rows)?;
    let header = ["amussel", "uptime_pct"].map(text).to_vec();
    let rows = r
        .uptime_pct
        .iter()
        .enumerate()
        .map(|(i, u)| vec![(i + 1).to_string(), u.to_string()]);
    write_csv(&out.join("amussels.csv"), header, rows)
}

fn load(path: &Path) -> anyhow::Result<PlannerScenario> {
    Ok(PlannerScenario::load(path)?)
}

fn heuristic_name(h: Option<Heuristic>) -> &'static str {
    h.map_or("de", Heuristic::name)
}

fn threads(requested: Option<usize>) -> usize {
    requested.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, usize::from))
}

fn benchmark_planners(args: &BenchmarkArgs) -> anyhow::Result<()> {
    let origin = args.scenario.display().to_string();
    let text = std::fs::read_to_string(&args.scenario)
        .with_context(|| format!("{origin}: cannot read scenario"))?;
    let world = super::mission::is_world_scenario(&text)
        .then(|| Scenario::from_ron_str(&text, &origin))
        .transpose()?;
    let s = match &world {
        Some(w) => w
            .mission
            .clone()
            .with_context(|| format!("{origin}: the scenario has no `mission` section"))?,
        None => PlannerScenario::from_ron_str(&text, &origin)?,
    };
    if args.fidelity != Fidelity::Des {
        let Some(world) = &world else {
            bail!(
                "{origin}: a PlannerScenario file has no world; --fidelity {} needs a Scenario(...) with a `mission` section",
                args.fidelity.name()
            );
        };
        world.check_physical(&origin)?;
        if args.fidelity == Fidelity::Pixels {
            world.check_renderable(&origin)?;
        }
        if args.sweep.is_some() {
            bail!("--fidelity {} runs no --sweep", args.fidelity.name());
        }
    }
    if args.seeds == 0 {
        bail!("--seeds must be at least 1");
    }
    if args.threads == Some(0) {
        bail!("--threads must be at least 1");
    }
    if args.runs == 0 {
        bail!("--runs must be at least 1");
    }
    let Some(protocol) = Protocol::parse(&args.protocol) else {
        bail!(
            "unknown --protocol {:?}; expected thesis or lagoon",
            args.protocol
        );
    };
    let Some(end) = args.first_seed.checked_add(args.seeds) else {
        bail!(
            "--first-seed {} with --seeds {}: the seeds run past {}",
            args.first_seed,
            args.seeds,
            u64::MAX
        );
    };
    if let Some(shard) = args.shard {
        if protocol != Protocol::Lagoon || args.sweep.is_some() {
            bail!("--shard splits the lagoon protocol's seeds (no --sweep, not thesis)");
        }
        if u64::from(shard.count) > args.seeds {
            bail!(
                "--shard {shard}: more shards than the {} seeds (every shard needs one)",
                args.seeds
            );
        }
    }
    output::prepare_dir(&args.out)?;
    let seeds: Vec<u64> = (args.first_seed..end)
        .filter(|seed| {
            args.shard.is_none_or(|sh| {
                (seed - args.first_seed) % u64::from(sh.count) == u64::from(sh.index)
            })
        })
        .collect();
    if let Some(text) = &args.sweep {
        return sweep_planners(&s, text, protocol, &seeds, args);
    }
    // The physical testbed runs each mission as `RunId` says; SIGINT/SIGTERM stop them.
    let physical = match (&world, args.fidelity) {
        (Some(world), fidelity) if fidelity != Fidelity::Des => Some((world, fidelity)),
        _ => None,
    };
    let flag = physical
        .is_some()
        .then(super::interrupt::flag)
        .transpose()?;
    let at = (origin.as_str(), base_dir_of(&args.scenario));
    let execute = |world: &Scenario, run: RunId| {
        let progress = |_: &MissionView| flag.as_ref().is_none_or(|f| !f.load(Ordering::Relaxed));
        super::mission::execute(world, (at.0, &at.1), run, progress).map(|r| r.result)
    };
    if protocol == Protocol::Thesis {
        let started = Instant::now();
        let b = match physical {
            Some((world, fidelity)) => thesis_benchmark_with(
                &s,
                args.first_seed,
                args.runs,
                threads(args.threads),
                |m, replicate| {
                    execute(
                        world,
                        RunId {
                            replicate,
                            ..RunId::new(m, args.first_seed, fidelity)
                        },
                    )
                },
            )?,
            None => thesis_benchmark(&s, args.first_seed, args.runs, threads(args.threads))?,
        };
        return thesis_planners(&b, args, started.elapsed().as_secs_f64());
    }
    let started = Instant::now();
    let b = match physical {
        Some((world, fidelity)) => benchmark_with(
            &s,
            &Method::all(&s),
            &seeds,
            threads(args.threads),
            |m, seed| execute(world, RunId::new(m, seed, fidelity)),
        )?,
        _ => benchmark_all(std::slice::from_ref(&s), &seeds, threads(args.threads))?
            .pop()
            .context("benchmark returned no scenario")?,
    };
    let elapsed = started.elapsed().as_secs_f64();
    if let Some(shard) = args.shard {
        let job = BenchmarkJob::new(&s, world.as_ref(), args, &b)?;
        let file = BenchmarkShard {
            layout: SHARD_LAYOUT,
            version: env!("CARGO_PKG_VERSION").into(),
            job,
            shard,
            seeds,
            runs: b.runs,
        };
        write_atomic(
            &args.out.join(SHARD_FILE),
            serde_json::to_string(&file)?.as_bytes(),
        )?;
        println!(
            "shard {shard}: {} missions in {elapsed:.2} s into {}; join the shards with `lagoon merge benchmark`",
            file.runs.iter().map(Vec::len).sum::<usize>(),
            args.out.join(SHARD_FILE).display()
        );
        return Ok(());
    }
    write_reports(&s, &b, &args.out, args.fidelity)?;
    print!("{}", markdown_table(&b));
    println!(
        "{} missions in {elapsed:.2} s; reports in {}",
        b.methods.len() * seeds.len(),
        args.out.display()
    );
    if args.json {
        println!("{}", summary_json(&b, args.fidelity));
    }
    Ok(())
}

/// A benchmark shard's file in its `--out`.
const SHARD_FILE: &str = "benchmark-shard.json";
/// Version of [`BenchmarkShard`]'s layout; another is refused.
const SHARD_LAYOUT: u32 = 1;

/// What every shard of one `benchmark-planners` run shares.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct BenchmarkJob {
    /// The planner scenario (its mission section for a `Scenario(...)` file).
    planner: PlannerScenario,
    /// [`lagoon::output::fingerprint`] of the scenario's contents (world and mission) as JSON.
    scenario_hash: String,
    fidelity: Fidelity,
    first_seed: u64,
    /// Seeds of the whole run.
    seeds: u64,
    /// Methods, in table order.
    methods: Vec<String>,
}

impl BenchmarkJob {
    fn new(
        s: &PlannerScenario,
        world: Option<&Scenario>,
        args: &BenchmarkArgs,
        b: &Benchmark,
    ) -> anyhow::Result<Self> {
        Ok(Self {
            planner: s.clone(),
            scenario_hash: output::fingerprint(&serde_json::to_vec(&(world, s))?),
            fidelity: args.fidelity,
            first_seed: args.first_seed,
            seeds: args.seeds,
            methods: b.methods.iter().map(|m| m.to_string()).collect(),
        })
    }

    /// What differs from `other`, first found.
    fn difference(&self, other: &Self) -> Option<&'static str> {
        if self.scenario_hash != other.scenario_hash || self.planner != other.planner {
            Some("scenario contents")
        } else if (self.first_seed, self.seeds) != (other.first_seed, other.seeds) {
            Some("seeds")
        } else if self.fidelity != other.fidelity {
            Some("fidelity")
        } else if self.methods != other.methods {
            Some("methods")
        } else {
            None
        }
    }
}

/// `benchmark-shard.json`: one shard's missions.
#[derive(Debug, Serialize, Deserialize)]
struct BenchmarkShard {
    layout: u32,
    /// The `lagoon` version that ran it.
    version: String,
    job: BenchmarkJob,
    shard: Shard,
    /// This shard's seeds, in order.
    seeds: Vec<u64>,
    /// `runs[method][k]`: the missions on `seeds[k]`.
    runs: Vec<Vec<MissionResult>>,
}

/// `lagoon merge benchmark`: the shards' directories `dirs` joined into `out`, the reports
/// one run over every seed writes.
pub fn merge(dirs: &[PathBuf], out: &Path, json: bool) -> anyhow::Result<()> {
    let mut shards = Vec::with_capacity(dirs.len());
    for dir in dirs {
        let path = dir.join(SHARD_FILE);
        let text = std::fs::read(&path)
            .with_context(|| format!("cannot merge: {} holds no benchmark shard", dir.display()))?;
        let shard: BenchmarkShard = serde_json::from_slice(&text)
            .with_context(|| format!("cannot merge: {}", path.display()))?;
        shards.push(shard);
    }
    let first = shards
        .first()
        .context("cannot merge: no directories given")?;
    let count = first.shard.count;
    let mut slot: Vec<Option<usize>> = vec![None; count as usize];
    for (d, (dir, sh)) in dirs.iter().zip(&shards).enumerate() {
        let what = if sh.layout != first.layout {
            Some("file layout")
        } else if sh.version != first.version {
            Some("lagoon version")
        } else {
            sh.job.difference(&first.job)
        };
        if let Some(what) = what {
            bail!(
                "cannot merge: {} is a shard of another benchmark than {} (its {what} differs: \
                 scenario {} {} seeds {}..{} lagoon {}, against {} {} seeds {}..{} lagoon {})",
                dir.display(),
                dirs[0].display(),
                sh.job.planner.name,
                sh.job.scenario_hash,
                sh.job.first_seed,
                sh.job.first_seed + sh.job.seeds,
                sh.version,
                first.job.planner.name,
                first.job.scenario_hash,
                first.job.first_seed,
                first.job.first_seed + first.job.seeds,
                first.version
            );
        }
        if sh.shard.count != count || slot[sh.shard.index as usize].replace(d).is_some() {
            bail!(
                "cannot merge: {} is shard {}: the shards must be distinct parts of one split into {count}",
                dir.display(),
                sh.shard
            );
        }
    }
    if let Some(i) = slot.iter().position(Option::is_none) {
        bail!("cannot merge: shard {i}/{count} is missing");
    }
    let job = &first.job;
    let seeds: Vec<u64> = (job.first_seed..job.first_seed + job.seeds).collect();
    let methods: Vec<Method> = job
        .methods
        .iter()
        .map(|n| Method::parse(n).with_context(|| format!("cannot merge: unknown method {n}")))
        .collect::<anyhow::Result<_>>()?;
    let mut runs: Vec<Vec<MissionResult>> = vec![Vec::with_capacity(seeds.len()); methods.len()];
    for (k, &seed) in seeds.iter().enumerate() {
        let c = count as usize;
        let sh = &shards[slot[k % c].unwrap_or_default()];
        let at = k / c;
        if sh.seeds.get(at) != Some(&seed) || sh.runs.len() != methods.len() {
            bail!("cannot merge: shard {} does not hold seed {seed}", sh.shard);
        }
        for (m, r) in runs.iter_mut().enumerate() {
            r.push(
                sh.runs[m]
                    .get(at)
                    .cloned()
                    .with_context(|| format!("cannot merge: shard {} lacks a mission", sh.shard))?,
            );
        }
    }
    let s = &job.planner;
    let b = summarise(s.name.clone(), seeds, &methods, runs);
    output::prepare_dir(out)?;
    write_reports(s, &b, out, job.fidelity)?;
    let merged = dirs
        .iter()
        .zip(&shards)
        .map(|(dir, sh)| MergedShard {
            dir: dir.clone(),
            shard: Some(sh.shard.to_string()),
            items: sh.runs.iter().map(|r| r.len() as u64).sum(),
        })
        .collect();
    let manifest_job = json!({
        "version": first.version,
        "scenario": s.name,
        "scenario_hash": job.scenario_hash,
        "fidelity": job.fidelity,
        "first_seed": job.first_seed,
        "seeds": job.seeds,
        "methods": job.methods,
    });
    MergeManifest::new("benchmark", manifest_job, merged).write(out)?;
    print!("{}", markdown_table(&b));
    println!(
        "merged {} shards: {} missions; reports in {}",
        dirs.len(),
        b.methods.len() * b.seeds.len(),
        out.display()
    );
    if json {
        println!("{}", summary_json(&b, job.fidelity));
    }
    Ok(())
}

fn sweep_planners(
    s: &PlannerScenario,
    text: &str,
    protocol: Protocol,
    seeds: &[u64],
    args: &BenchmarkArgs,
) -> anyhow::Result<()> {
    let sweep: Sweep = text.parse()?;
    let started = Instant::now();
    let rows = run_sweep(s, &sweep, protocol, seeds, args.runs, threads(args.threads))?;
    let elapsed = started.elapsed().as_secs_f64();
    let table = sweep_markdown(sweep.param, &rows);
    let stem = format!("{}-sweep-{}-{}", s.name, sweep.param, protocol.name());
    let regime = match protocol {
        Protocol::Lagoon => format!(
            "protocol lagoon, {} seeds ({}..={}); scores are mean per-seed total scores over the thesis' methods",
            seeds.len(),
            seeds.first().copied().unwrap_or(0),
            seeds.last().copied().unwrap_or(0)
        ),
        Protocol::Thesis => format!(
            "protocol thesis, start state of seed {}, best of {}; scores are total scores of per-cycle means",
            args.first_seed, args.runs
        ),
    };
    let md = format!(
        "# Planner sweep: {} over {}\n\n{regime}. Best per index from the index ranks; idle-wait cycles: share of cycles in which the aPad waited for the pool; thesis signature: idle waits occur and Rush and Cautious are each best on some index.\n\n{table}",
        s.name, sweep.param
    );
    write_atomic(&args.out.join(format!("{stem}.md")), md.as_bytes())?;
    write_atomic(
        &args.out.join(format!("{stem}.json")),
        serde_json::to_string_pretty(
            &json!({"scenario": s.name, "protocol": protocol.name(), "sweep": sweep, "rows": rows}),
        )?
        .as_bytes(),
    )?;
    print!("{table}");
    println!(
        "{} values in {elapsed:.2} s; reports in {}",
        rows.len(),
        args.out.display()
    );
    if args.json {
        println!(
            "{}",
            json!({"scenario": s.name, "protocol": protocol.name(), "rows": rows})
        );
    }
    Ok(())
}

/// Writes and prints the thesis protocol's benchmark `b`, run in `elapsed` s.
fn thesis_planners(b: &ThesisBenchmark, args: &BenchmarkArgs, elapsed: f64) -> anyhow::Result<()> {
    let table = thesis_table(b);
    let fidelity = args.fidelity.name();
    let world = if args.fidelity == Fidelity::Des {
        ""
    } else {
        " The replicates share the seed's world (waves, wind, sensor noise, eddies); only the planner's streams differ."
    };
    let md = format!(
        "# Planner benchmark (thesis protocol, {fidelity} fidelity): {}\n\nOne start state (seed {}); the deterministic single heuristics run once, every stochastic method (roulette, random selection, \
         and the Random heuristic where it is in the pool) {} times (replicates with other selector streams), reporting the replicate with the highest total score when ranked beside the single heuristics alone.{world} \
         Indices are per-cycle means (v_ij, §4.2.1); the table's ranks, differential ranks (eq. 4.2) and total score (eq. 4.3) are of those means. \
         `movement_m`: distance over ground per cycle (not scored); mission movement: the mission total thruster time.\n\n{table}",
        b.scenario, b.seed, b.runs
    );
    let mut json = serde_json::to_value(b)?;
    json["fidelity"] = fidelity.into();
    let stem = format!("{}-thesis", b.scenario);
    write_atomic(&args.out.join(format!("{stem}.md")), md.as_bytes())?;
    write_atomic(
        &args.out.join(format!("{stem}.json")),
        serde_json::to_string_pretty(&json)?.as_bytes(),
    )?;
    print!("{table}");
    println!(
        "{} missions in {elapsed:.2} s; reports in {}",
        b.methods
            .iter()
            .map(|m| m.replicate_scores.len().max(1))
            .sum::<usize>(),
        args.out.display()
    );
    if args.json {
        println!("{}", serde_json::to_string(&json)?);
    }
    Ok(())
}

fn thesis_table(b: &ThesisBenchmark) -> String {
    let mut t = String::from(
        "| Method | Median [%] | Min [%] | Max [%] | Average rank | Total score | Rank | Run reported (scores of the runs) | uptime_pct | movement_s | movement_m | outlier_m | imbalance_pct | Cycles | Mission movement [s] |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for m in &b.methods {
        let r = &m.table;
        let runs = if m.replicate_scores.is_empty() {
            "single run".to_string()
        } else {
            let scores: Vec<String> = m
                .replicate_scores
                .iter()
                .map(|s| format!("{s:.1}"))
                .collect();
            format!("{} ({})", m.replicate, scores.join(", "))
        };
        let v = &m.cycle_means;
        let _ = writeln!(
            t,
            "| {} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {} | {runs} | {:.2} | {:.1} | {:.1} | {:.2} | {:.2} | {} | {:.0} |",
            m.method,
            r.median_pct,
            r.min_pct,
            r.max_pct,
            r.average_rank,
            r.total_score,
            b.rank_of(m.method).unwrap_or(0),
            v.uptime_pct,
            v.movement_s,
            v.movement_m,
            v.outlier_m,
            v.imbalance_pct,
            m.cycles,
            m.totals.movement_s
        );
    }
    t
}

fn verdict_name(d: &PairedDiff) -> &'static str {
    match d.verdict() {
        Verdict::Beats => "beats roulette",
        Verdict::Loses => "roulette beats it",
        Verdict::Unresolved => "not resolved",
    }
}

fn paired_json(d: Option<PairedDiff>) -> Value {
    d.map_or(Value::Null, |d| {
        json!({"mean": d.mean, "ci95": d.ci95, "wins": d.wins, "n": d.n, "verdict": verdict_name(&d)})
    })
}

fn summary_json(b: &Benchmark, fidelity: Fidelity) -> Value {
    let methods: serde_json::Map<String, Value> = b
        .summary
        .iter()
        .map(|m| {
            let indices: serde_json::Map<String, Value> = (0..INDEX_COUNT)
                .map(|j| {
                    (
                        INDEX_NAMES[j].to_string(),
                        json!({"mean": m.indices_mean[j], "ci95": m.indices_ci95[j]}),
                    )
                })
                .collect();
            let value = json!({
                "total_score": m.total_score,
                "total_score_ci95": m.total_score_ci95,
                "rank_by_total_score": m.rank_by_total_score,
                "total_score_of_means": m.table.total_score,
                "average_rank": m.table.average_rank,
                "differential_median_pct": m.table.median_pct,
                "differential_min_pct": m.table.min_pct,
                "differential_max_pct": m.table.max_pct,
                "indices": indices,
                "movement_m": m.movement_m,
                "active_mean": m.active_mean,
                "vs_roulette_paired": paired_json(m.vs_roulette),
            });
            (m.method.to_string(), value)
        })
        .collect();
    json!({"scenario": b.scenario, "fidelity": fidelity, "seeds": b.seeds.len(), "methods": methods})
}

fn markdown_table(b: &Benchmark) -> String {
    let mut t = format!(
        "| Method | Median [%] | Min [%] | Max [%] | Average rank | Total score (of means) | Mean total score [95 % CI] | − roulette, paired [95 % CI] (wins) | {} | movement_m |\n|---|---|---|---|---|---|---|---|{}---|\n",
        INDEX_NAMES.join(" | "),
        "---|".repeat(INDEX_COUNT)
    );
    for m in &b.summary {
        let r = &m.table;
        let _ = write!(
            t,
            "| {} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} [{:.2}, {:.2}] |",
            m.method,
            r.median_pct,
            r.min_pct,
            r.max_pct,
            r.average_rank,
            r.total_score,
            m.total_score,
            m.total_score_ci95[0],
            m.total_score_ci95[1]
        );
        let _ = match m.vs_roulette {
            Some(d) => write!(
                t,
                " {:+.2} [{:+.2}, {:+.2}] ({}/{}): {} |",
                d.mean,
                d.ci95[0],
                d.ci95[1],
                d.wins,
                d.n,
                verdict_name(&d)
            ),
            None => write!(t, " – |"),
        };
        for j in 0..INDEX_COUNT {
            let _ = write!(
                t,
                " {:.2} [{:.2}, {:.2}] |",
                m.indices_mean[j], m.indices_ci95[j][0], m.indices_ci95[j][1]
            );
        }
        let _ = writeln!(t, " {:.0} |", m.movement_m);
    }
    t
}

/// The benchmark's summary as the CSV file `path`: one row per method.
fn write_csv_table(b: &Benchmark, path: &Path) -> anyhow::Result<()> {
    let mut header: Vec<String> = [
        "method",
        "median_pct",
        "min_pct",
        "max_pct",
        "average_rank",
        "total_score_of_means",
        "total_score",
        "total_score_ci95_lo",
        "total_score_ci95_hi",
    ]
    .map(str::to_string)
    .to_vec();
    for name in INDEX_NAMES {
        header.extend([
            name.to_string(),
            format!("{name}_ci95_lo"),
            format!("{name}_ci95_hi"),
        ]);
    }
    header.extend(
        [
            "movement_m",
            "minus_roulette_paired",
            "minus_roulette_ci95_lo",
            "minus_roulette_ci95_hi",
            "higher_than_roulette_seeds",
        ]
        .map(str::to_string),
    );
    let rows = b.summary.iter().map(|m| {
        let r = &m.table;
        let mut row = vec![
            m.method.to_string(),
            r.median_pct.to_string(),
            r.min_pct.to_string(),
            r.max_pct.to_string(),
            r.average_rank.to_string(),
            r.total_score.to_string(),
            m.total_score.to_string(),
            m.total_score_ci95[0].to_string(),
            m.total_score_ci95[1].to_string(),
        ];
        for j in 0..INDEX_COUNT {
            row.extend([
                m.indices_mean[j].to_string(),
                m.indices_ci95[j][0].to_string(),
                m.indices_ci95[j][1].to_string(),
            ]);
        }
        row.push(m.movement_m.to_string());
        match m.vs_roulette {
            Some(d) => row.extend([
                d.mean.to_string(),
                d.ci95[0].to_string(),
                d.ci95[1].to_string(),
                d.wins.to_string(),
            ]),
            None => row.extend([String::new(), String::new(), String::new(), String::new()]),
        }
        row
    });
    write_csv(path, header, rows)
}

/// Moving average over `window` of `values`, paired with `times`.
fn moving_average(times: &[f64], values: &[f64], window: usize) -> Vec<(f64, f64)> {
    (0..values.len())
        .map(|k| {
            let from = (k + 1).saturating_sub(window);
            let slice = &values[from..=k];
            (times[k], slice.iter().sum::<f64>() / slice.len() as f64)
        })
        .collect()
}

fn write_reports(
    s: &PlannerScenario,
    b: &Benchmark,
    out: &Path,
    fidelity: Fidelity,
) -> anyhow::Result<()> {
    let name = &b.scenario;
    // Plots show the first seed's missions.
    let first: Vec<&MissionResult> = b.runs.iter().filter_map(|r| r.first()).collect();
    let hours = |t: f64| t / 3600.0;
    let index_panels: Vec<Vec<Series>> = (0..INDEX_COUNT)
        .map(|j| {
            first
                .iter()
                .enumerate()
                .map(|(m, r)| {
                    let times: Vec<f64> = r.cycles.iter().map(|c| hours(c.end_s)).collect();
                    let values: Vec<f64> =
                        r.cycles.iter().map(|c| c.indices.to_array()[j]).collect();
                    Series {
                        colour: m,
                        points: moving_average(&times, &values, s.method.cma_window),
                    }
                })
                .collect()
        })
        .collect();
    write_atomic(
        &out.join(format!("{name}-indices.png")),
        &line_panels(&index_panels, 2, (1200, 800))?,
    )?;
    let uptime: Vec<Vec<f64>> = first.iter().map(|r| r.uptime_pct.clone()).collect();
    write_atomic(
        &out.join(format!("{name}-uptime.png")),
        &grouped_bars(&uptime, (1400, 500))?,
    )?;
    let scaled: Vec<Vec<f64>> = b.summary.iter().map(|m| m.table.scaled.to_vec()).collect();
    write_atomic(
        &out.join(format!("{name}-radar.png")),
        &radar(&scaled, (600, 600))?,
    )?;
    let mut selector_notes = String::new();
    for r in first
        .iter()
        .filter(|r| r.method == "roulette" || r.method == "ucb")
    {
        let arms = &r.arms;
        let mut counts = vec![0.0; arms.len()];
        let mut occurrences: Vec<Series> = (0..arms.len())
            .map(|a| Series {
                colour: a,
                points: vec![],
            })
            .collect();
        let mut fitness: Vec<Series> = occurrences.clone();
        for c in &r.cycles {
            if let Some(a) = c.heuristic.and_then(|h| arms.iter().position(|&x| x == h)) {
                counts[a] += 1.0;
            }
            for a in 0..arms.len() {
                occurrences[a].points.push((hours(c.end_s), counts[a]));
                fitness[a]
                    .points
                    .push((hours(c.end_s), c.fitness.get(a).copied().unwrap_or(0.0)));
            }
        }
        let png = line_panels(&[occurrences, fitness], 2, (1200, 450))?;
        write_atomic(
            &out.join(format!("{name}-{}-selection.png", r.method)),
            &png,
        )?;
        let legend: Vec<String> = arms
            .iter()
            .enumerate()
            .map(|(a, h)| format!("{} {}", hex(a), h.name()))
            .collect();
        let _ = writeln!(
            selector_notes,
            "- `{name}-{}-selection.png`: cumulative occurrences (left) and fitness (right) over time [h], seed {}; colours {}",
            r.method,
            r.seed,
            legend.join(", ")
        );
    }
    let legend: Vec<String> = b
        .methods
        .iter()
        .enumerate()
        .map(|(m, n)| format!("{} {n}", hex(m)))
        .collect();
    let md = format!(
        "# Planner benchmark: {name}\n\n{} seeds ({}..={}), every method on the same start states.\n\
         Table columns follow the thesis (Tables 4.1-4.6): differential percent rank (eq. 4.2) median/min/max \
         over the four indices and average rank, from the index means over seeds; total score (eq. 4.3) of \
         those means; and the mean over seeds of the per-seed total score with its 95 % bootstrap interval. \
         \"− roulette, paired\": the mean over seeds of the method's per-seed total score minus roulette's, with a paired \
         bootstrap interval (seeds resampled together) and the seeds on which the method scored higher; a method beats \
         roulette, or roulette it, only where that interval excludes 0. \
         Index columns: mean over seeds [95 % bootstrap interval]; movement_m: mean aPad distance over ground [m], not scored.\n\n{}\n\
         ## Plots (no text: colours by method)\n\nMethod colours: {}.\n\n\
         - `{name}-indices.png`: moving averages (window {}) of the cycle indices over time [h], seed {}; panels {}.\n\
         - `{name}-uptime.png`: uptime per aMussel [%], bars grouped by aMussel id, one colour per method, seed {}.\n\
         - `{name}-radar.png`: scaled scores per index (axes clockwise from the top: {}), rings at 25/50/75/100.\n{}",
        b.seeds.len(),
        b.seeds.first().copied().unwrap_or(0),
        b.seeds.last().copied().unwrap_or(0),
        markdown_table(b),
        legend.join(", "),
        s.method.cma_window,
        b.seeds.first().copied().unwrap_or(0),
        INDEX_NAMES.join(", "),
        b.seeds.first().copied().unwrap_or(0),
        INDEX_NAMES.join(", "),
        selector_notes
    );
    write_atomic(&out.join(format!("{name}.md")), md.as_bytes())?;
    write_csv_table(b, &out.join(format!("{name}.csv")))?;
    write_atomic(
        &out.join(format!("{name}.json")),
        serde_json::to_string_pretty(&summary_json(b, fidelity))?.as_bytes(),
    )?;
    Ok(())
}

fn hex(i: usize) -> String {
    let (r, g, b) = PALETTE[i % PALETTE.len()];
    format!("#{r:02x}{g:02x}{b:02x}")
}

/// The four Venice scenarios, from the repository's assets.
const VENICE: [&str; 4] = [
    "venice-baseline",
    "venice-thruster-failure-third",
    "venice-thruster-failure-half",
    "venice-outlier",
];

/// The two Biograd scenarios, from the repository's assets.
const BIOGRAD: [&str; 2] = ["biograd-pool", "biograd-bay"];

/// Prints and returns, for one scenario's `lagoon` benchmark `b`: roulette's rank among the
/// thesis' methods (scored over those only), their paired differences to roulette, and the
/// thesis protocol's ranking from seed 0.
fn report_scenario(s: &PlannerScenario, b: &Benchmark, workers: usize) -> anyhow::Result<Value> {
    let names: Vec<&str> = Method::thesis(s).into_iter().map(Method::name).collect();
    let n = names.len();
    let thesis_set = b.subset(&names);
    let roulette = thesis_set.method("roulette").map(|m| m.rank_by_total_score);
    let total = |n: &str| b.method(n).map(|m| m.total_score);
    let ucb_minus_roulette = total("ucb").zip(total("roulette")).map(|(u, r)| u - r);
    println!(
        "  {}: roulette rank {} of the {n} thesis methods; ucb - roulette mean total score (all {} scored) {:+.2}",
        b.scenario,
        roulette.map_or("?".into(), |r| r.to_string()),
        b.methods.len(),
        ucb_minus_roulette.unwrap_or(f64::NAN)
    );
    let mut paired = serde_json::Map::new();
    for m in &thesis_set.summary {
        if let Some(d) = m.vs_roulette {
            println!(
                "    {} - roulette ({n} scored, paired): {:+.2} [{:+.2}, {:+.2}], higher on {}/{} seeds: {}",
                m.method,
                d.mean,
                d.ci95[0],
                d.ci95[1],
                d.wins,
                d.n,
                verdict_name(&d)
            );
            paired.insert(m.method.to_string(), paired_json(Some(d)));
        }
    }
    let thesis = thesis_benchmark(s, 0, THESIS_RUNS, workers)?;
    let thesis_scores: serde_json::Map<String, Value> = thesis
        .methods
        .iter()
        .map(|m| (m.method.to_string(), json!(m.table.total_score)))
        .collect();
    let thesis_rank = thesis.rank_of("roulette");
    println!(
        "    thesis protocol (seed 0, best of {THESIS_RUNS}, per-cycle means): roulette rank {} of {n}; scores {}",
        thesis_rank.map_or("?".into(), |r| r.to_string()),
        thesis
            .methods
            .iter()
            .map(|m| format!("{} {:.2}", m.method, m.table.total_score))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let scores: serde_json::Map<String, Value> = thesis_set
        .summary
        .iter()
        .map(|m| (m.method.to_string(), json!(m.total_score)))
        .collect();
    Ok(json!({
        "thesis_methods": n,
        "roulette_rank_of_thesis_methods": roulette,
        "ucb_minus_roulette": ucb_minus_roulette,
        "thesis_method_total_scores": scores,
        "thesis_method_minus_roulette_paired": paired,
        "thesis_protocol_roulette_rank": thesis_rank,
        "thesis_protocol_total_scores": thesis_scores,
    }))
}

/// `lagoon bench planner`: prints the planner figures; with `json` the last line is JSON.
pub fn bench(json: bool) -> anyhow::Result<()> {
    // k-means of 120 uniform points (100 m x 100 m) into 5 clusters, default parameters.
    let mut scenario = PlannerScenario::default();
    scenario.world.amussels = 120;
    let points = start_state(&scenario, 7).homes;
    let mut rng = stream(7, 1);
    let params = KMeansParams::default();
    let runs = 2000;
    let started = Instant::now();
    let mut sse = 0.0;
    for _ in 0..runs {
        sse += kmeans(&points, 5, &params, &mut rng)?.total_sse();
    }
    let kmeans_us = started.elapsed().as_secs_f64() * 1e6 / runs as f64;
    println!(
        "k-means 120 points -> 5 clusters ({} restarts): {kmeans_us:.1} us per clustering (mean SSE {:.0} m^2)",
        params.restarts,
        sse / runs as f64
    );
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios");
    let scenarios: Vec<PlannerScenario> = VENICE
        .iter()
        .map(|n| load(&dir.join(format!("{n}.ron"))))
        .collect::<anyhow::Result<_>>()?;
    let seeds: Vec<u64> = (0..30).collect();
    let workers = threads(None);
    let started = Instant::now();
    let benchmarks = benchmark_all(&scenarios, &seeds, workers)?;
    let venice_s = started.elapsed().as_secs_f64();
    let missions: usize = benchmarks
        .iter()
        .map(|b| b.methods.len() * seeds.len())
        .sum();
    println!(
        "Venice: 4 scenarios x all methods x 30 seeds = {missions} missions in {venice_s:.2} s on {workers} threads"
    );
    let mut ranks = serde_json::Map::new();
    for (s, b) in scenarios.iter().zip(&benchmarks) {
        ranks.insert(b.scenario.clone(), report_scenario(s, b, workers)?);
    }
    // Biograd (not timed): the same report.
    let biograd: Vec<PlannerScenario> = BIOGRAD
        .iter()
        .map(|n| load(&dir.join(format!("{n}.ron"))))
        .collect::<anyhow::Result<_>>()?;
    let mut biograd_ranks = serde_json::Map::new();
    for (s, b) in biograd
        .iter()
        .zip(benchmark_all(&biograd, &seeds, workers)?)
    {
        biograd_ranks.insert(b.scenario.clone(), report_scenario(s, &b, workers)?);
    }
    if json {
        println!(
            "{}",
            json!({
                "kmeans_120_us": kmeans_us,
                "venice_all_30_seeds_s": venice_s,
                "venice_missions": missions,
                "threads": workers,
                "venice": ranks,
                "biograd": biograd_ranks,
            })
        );
    }
    Ok(())
}
