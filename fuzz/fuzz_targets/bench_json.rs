//! The bench JSON readers on arbitrary bytes: `rptam bench --summarize FILE`,
//! `bench --replot FILE --plot OUT.png` and `bench --replot FILE --fronts-plot DIR`,
//! run through the tool's own command line (the CLI's source, compiled into this
//! target: the readers live in the binary, not the library). Errors, never a
//! panic, short messages, and a bounded time per input (libFuzzer's -timeout).
//! The plots are drawn at the smallest `--plot-size` (64x48): every check of the
//! data and every element of the plot (axes, tags, legend, the text of the
//! input's labels) as at full size, the text scaled down with the plot, for a
//! fraction of the pixels to fill, rasterize and encode (each accepted sweep drew
//! six 1000x600 PNGs): 3 to 5 times less time per accepted input. The three
//! command lines are parsed once per process (clap's parse took three quarters
//! of each execution) and each input runs them through `cli::run`.
#![no_main]

// The tool's modules, as in src/main.rs; what this target does not call is dead here.
#[allow(dead_code, unused_imports)]
#[path = "../../src/cli/mod.rs"]
mod cli;

use std::path::PathBuf;
use std::sync::{LazyLock, Once};

use clap::Parser;
use libfuzzer_sys::fuzz_target;

static QUIET: Once = Once::new();

/// The smallest plot `bench --plot-size` accepts (`cli::plot::MIN_SIZE`).
const PLOT_SIZE: &str = "64x48";

/// This process's scratch folder: the input file, the plot and the fronts' folder.
static SCRATCH: LazyLock<PathBuf> = LazyLock::new(|| {
    let dir = std::env::temp_dir().join(format!("rptam-fuzz-bench-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("fronts")).expect("the scratch folder can be made");
    dir
});

/// The three command lines, parsed once: the paths are this process's, the same
/// for every input. Parsing them per input (building clap's command, matching,
/// dropping it) took about three quarters of each execution.
static COMMANDS: LazyLock<[cli::Cli; 3]> = LazyLock::new(|| {
    let path = |name: &str| SCRATCH.join(name).to_str().unwrap().to_string();
    let (json, plot, fronts) = (path("input.json"), path("plot.png"), path("fronts"));
    let parse = |args: &[&str]| {
        cli::Cli::try_parse_from(args).expect("the fuzz target's own arguments parse")
    };
    [
        parse(&["rptam", "bench", "--summarize", &json]),
        parse(&[
            "rptam",
            "bench",
            "--replot",
            &json,
            "--plot",
            &plot,
            "--plot-size",
            PLOT_SIZE,
        ]),
        parse(&[
            "rptam",
            "bench",
            "--replot",
            &json,
            "--fronts-plot",
            &fronts,
            "--plot-size",
            PLOT_SIZE,
        ]),
    ]
});

fn run(cli: &cli::Cli) {
    if let Err(e) = cli::run(cli) {
        let message = format!("{e:#}");
        assert!(
            message.len() < 4000,
            "{} bytes: {message:.200}",
            message.len()
        );
    }
}

fuzz_target!(|data: &[u8]| {
    // The summary's markdown goes to stdout; libFuzzer reports on stderr.
    QUIET.call_once(|| {
        let null = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/null")
            .unwrap();
        // SAFETY: plain descriptor calls; stdout is replaced by /dev/null.
        unsafe { libc::dup2(std::os::fd::AsRawFd::as_raw_fd(&null), 1) };
    });
    std::fs::write(SCRATCH.join("input.json"), data).unwrap();
    for cli in COMMANDS.iter() {
        run(cli);
    }
});
