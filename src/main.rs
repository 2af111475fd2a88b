//! `lagoon`: the command-line front end of the testbed.

mod cli;

use clap::{Parser, Subcommand};

/// Lagoon: a physics-based 3D testbed of the subCULTron marine robot swarm.
#[derive(Parser)]
#[command(name = "lagoon", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Headless physics run of a scenario: prints a summary, writes a trajectory CSV.
    Run(cli::run::RunArgs),
    /// Headless closed-loop docking: rendered frames → vision → docking controller → physics.
    Dock(cli::dock::DockArgs),
    /// Randomised closed-loop docking trials: success rate, time to dock, failure reasons.
    DockCampaign(cli::dock_campaign::DockCampaignArgs),
    /// Joins the output directories of a long job's shards.
    #[command(subcommand)]
    Merge(cli::merge::MergeCommand),
    /// Benchmarks; with --json the last line printed is a JSON object.
    Bench(cli::bench::BenchArgs),
    #[command(flatten)]
    Planner(cli::planner::PlannerCommand),
    #[command(flatten)]
    Camera(cli::camera::CameraCommand),
    /// Runs every vision source (IR, hue, detector, tracker) against a dataset's ground truth.
    EvalVision(cli::vision::EvalVisionArgs),
    /// Scripted stress run: the scenario's timeline, invariants every step, metrics per window.
    Stress(cli::stress::StressArgs),
    /// Fits the docking vision's measurement model on rendered approaches (JSON file).
    CalibrateVision(cli::calibrate_vision::CalibrateVisionArgs),
    /// The original's simulated aMussels as UDP/JSON packets, for real aPads to dock and charge.
    AmusselFeed(cli::feed::FeedArgs),
    /// Which home, model, ONNX Runtime, calibration and font this binary uses, and whether each loads.
    Paths(cli::paths::PathsArgs),
}

fn main() -> std::process::ExitCode {
    // SAFETY: first thing in main, before any thread exists; nothing else reads or writes
    // the environment or signal dispositions concurrently.
    unsafe {
        // Mesa's device-select Vulkan layer prints "error: XDG_RUNTIME_DIR is invalid" on
        // headless machines although nothing is wrong; Lagoon picks its adapter itself.
        if std::env::var_os("NODEVICE_SELECT").is_none() {
            std::env::set_var("NODEVICE_SELECT", "1");
        }
        // A closed pipe (`lagoon mission ... | head`) ends the process quietly, as for
        // other command-line tools, instead of panicking in `println!`.
        let _ = nix::sys::signal::signal(
            nix::sys::signal::Signal::SIGPIPE,
            nix::sys::signal::SigHandler::SigDfl,
        );
    }
    let result = match Cli::parse().command {
        Command::Run(args) => cli::run::run(&args),
        Command::Dock(args) => cli::dock::run(&args),
        Command::DockCampaign(args) => cli::dock_campaign::run(&args),
        Command::Merge(command) => cli::merge::run(command),
        Command::Bench(args) => cli::bench::run(&args),
        Command::Planner(command) => cli::planner::run(command),
        Command::Camera(command) => cli::camera::run(command),
        Command::EvalVision(args) => cli::vision::run(&args),
        Command::CalibrateVision(args) => cli::calibrate_vision::run(&args),
        Command::Stress(args) => cli::stress::run(&args),
        Command::AmusselFeed(args) => cli::feed::run(&args),
        Command::Paths(args) => cli::paths::run(&args),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(error) => match error.downcast_ref::<cli::exit::Exit>() {
            Some(exit) => {
                eprintln!("{exit}");
                std::process::ExitCode::from(exit.status)
            }
            None => {
                eprintln!("error: {}", cli::exit::describe(&error));
                std::process::ExitCode::FAILURE
            }
        },
    }
}
