//! The command line: raw clap arguments, their validation into a
//! [`BakeConfig`], and the commands.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use clap::{Args, Parser, Subcommand};
use psi_lookup::format::Format;
use psi_lookup::{AxisMapping, Precision, PsiTable};

use crate::bake::{self, BakeConfig};
use crate::verify;

/// Bake, verify, describe and plot partial pre-integration Ψ tables.
#[derive(Debug, Parser)]
#[command(name = "psi-bake", version, about)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Integrate Ψ over a grid and write a table (.exr or .psit, by extension).
    Bake(BakeArgs),
    /// Check a table against the closed form; exit 1 above --max-error.
    Verify {
        /// The table (.exr or .psit).
        file: PathBuf,
        /// Largest acceptable bilinear lookup error.
        #[arg(long, default_value_t = 3e-6, allow_negative_numbers = true)]
        max_error: f64,
        /// Lookup points per cell and axis.
        #[arg(long, default_value_t = 5)]
        samples: usize,
    },
    /// Print a table's metadata.
    Info {
        /// The table (.exr or .psit).
        file: PathBuf,
    },
    /// Draw heatmaps of Ψ and of the lookup error (log scale) to a PNG.
    Plot {
        /// The table (.exr or .psit).
        file: PathBuf,
        /// The PNG to write.
        #[arg(short, long)]
        output: PathBuf,
    },
}

#[derive(Debug, Args)]
struct BakeArgs {
    /// Nodes on both axes (width = height = N).
    #[arg(long, conflicts_with_all = ["width", "height"])]
    size: Option<usize>,
    /// Nodes on the back axis (columns, x).
    #[arg(long, requires = "height")]
    width: Option<usize>,
    /// Nodes on the front axis (rows, y).
    #[arg(long, requires = "width")]
    height: Option<usize>,
    /// Mapping of both axes, e.g. power:0.25 or power:0.5,scale=3.
    #[arg(long, conflicts_with_all = ["mapping_back", "mapping_front"])]
    mapping: Option<String>,
    /// Mapping of the back axis.
    #[arg(long)]
    mapping_back: Option<String>,
    /// Mapping of the front axis.
    #[arg(long)]
    mapping_front: Option<String>,
    /// Stored precision: f32 or f16.
    #[arg(long, default_value = "f32")]
    precision: String,
    /// Absolute error target of each entry.
    #[arg(long, default_value_t = bake::DEFAULT_TOLERANCE, allow_negative_numbers = true)]
    tolerance: f64,
    /// Worker threads (default: all cores). The output does not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// Output file: .exr or .psit.
    #[arg(short, long)]
    output: PathBuf,
}

/// Default grid side.
pub const DEFAULT_SIZE: usize = 512;
/// Tolerances the quadrature can honour in f64.
pub const TOLERANCE_RANGE: (f64, f64) = (1e-15, 1e-3);

/// A failed command: the one line the user sees, and the exit code.
#[derive(Debug)]
pub struct Failure {
    /// The message, without the `psi-bake: error:` prefix.
    pub message: String,
    /// Process exit code.
    pub code: u8,
}

impl Failure {
    fn new(message: impl Into<String>) -> Self {
        Failure {
            message: message.into(),
            code: 2,
        }
    }
}

fn mapping(text: &str, flag: &str) -> Result<AxisMapping, Failure> {
    text.parse::<AxisMapping>()
        .map_err(|e| Failure::new(format!("--{flag} {text:?}: {e}")))
}

fn output_format(path: &Path) -> Result<Format, Failure> {
    let format = Format::from_extension(path).ok_or_else(|| {
        Failure::new(format!(
            "{}: unknown output extension (expected .exr or .psit)",
            path.display()
        ))
    })?;
    check_output_dir(path)?;
    Ok(format)
}

fn check_output_dir(path: &Path) -> Result<(), Failure> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        return Err(Failure::new(format!(
            "{}: output directory {} does not exist",
            path.display(),
            dir.display()
        )));
    }
    Ok(())
}

impl BakeArgs {
    fn config(&self) -> Result<BakeConfig, Failure> {
        let (width, height) = match (self.size, self.width, self.height) {
            (Some(n), _, _) => (n, n),
            (None, Some(w), Some(h)) => (w, h),
            _ => (DEFAULT_SIZE, DEFAULT_SIZE),
        };
        let flags = if self.size.is_some() {
            ["size", "size"]
        } else {
            ["width", "height"]
        };
        for (flag, n) in [(flags[0], width), (flags[1], height)] {
            if !(2..=psi_lookup::MAX_SIDE).contains(&n) {
                return Err(Failure::new(format!(
                    "--{flag} {n}: a table needs 2 to {} nodes a side",
                    psi_lookup::MAX_SIDE
                )));
            }
        }
        if width * height > psi_lookup::MAX_ENTRIES {
            return Err(Failure::new(format!(
                "{width}×{height} = {} entries exceeds the limit of {}",
                width * height,
                psi_lookup::MAX_ENTRIES
            )));
        }
        let (back, front) = match (&self.mapping, &self.mapping_back, &self.mapping_front) {
            (Some(m), _, _) => (mapping(m, "mapping")?, mapping(m, "mapping")?),
            (None, b, f) => (
                mapping(
                    b.as_deref().unwrap_or(bake::DEFAULT_MAPPING_BACK),
                    "mapping-back",
                )?,
                mapping(
                    f.as_deref().unwrap_or(bake::DEFAULT_MAPPING_FRONT),
                    "mapping-front",
                )?,
            ),
        };
        let precision: Precision = self
            .precision
            .parse()
            .map_err(|e: String| Failure::new(format!("--precision: {e}")))?;
        let (lo, hi) = TOLERANCE_RANGE;
        if !(self.tolerance >= lo && self.tolerance <= hi) {
            return Err(Failure::new(format!(
                "--tolerance {}: must be a number from {lo:e} to {hi:e}",
                self.tolerance
            )));
        }
        Ok(BakeConfig {
            width,
            height,
            mapping_back: back,
            mapping_front: front,
            precision,
            tolerance: self.tolerance,
        })
    }
}

fn load(path: &Path) -> Result<PsiTable, Failure> {
    PsiTable::load(path).map_err(|e| match e {
        psi_lookup::TableError::Io { .. } => Failure::new(e.to_string()),
        other => Failure::new(format!("{}: {other}", path.display())),
    })
}

/// Print a command-line parse error as one line (help and version requests
/// print as usual) and give the exit code: 0 for help/version, 2 otherwise.
pub fn report_usage_error(e: &clap::Error) -> std::process::ExitCode {
    use clap::error::ErrorKind;
    if matches!(
        e.kind(),
        ErrorKind::DisplayHelp
            | ErrorKind::DisplayVersion
            | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
    ) {
        let _ = e.print();
        return if e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
            std::process::ExitCode::from(2)
        } else {
            std::process::ExitCode::SUCCESS
        };
    }
    // clap's message up to its usage block, joined into one line.
    let text = e.render().to_string();
    let message: Vec<&str> = text
        .lines()
        .map(str::trim)
        .take_while(|l| !l.starts_with("Usage:") && !l.starts_with("For more information"))
        .filter(|l| !l.is_empty())
        .collect();
    let message = message.join(" ");
    let message = message.strip_prefix("error: ").unwrap_or(&message);
    eprintln!("psi-bake: error: {message} (see psi-bake --help)");
    std::process::ExitCode::from(2)
}

/// Most worker threads `--threads` accepts.
pub const MAX_THREADS: usize = 1024;

/// Run a parsed command line.
pub fn run(cli: Cli) -> Result<(), Failure> {
    match cli.command {
        Command::Bake(args) => run_bake(&args),
        Command::Verify {
            file,
            max_error,
            samples,
        } => {
            if !(max_error.is_finite() && max_error >= 0.0) {
                return Err(Failure::new(format!(
                    "--max-error {max_error}: must be a finite number ≥ 0"
                )));
            }
            if !(1..=64).contains(&samples) {
                return Err(Failure::new(format!(
                    "--samples {samples}: must be 1 to 64"
                )));
            }
            let table = load(&file)?;
            let r = verify::verify(&table, samples);
            println!("{}", file.display());
            for (name, s) in [("stored nodes", r.nodes), ("bilinear lookup", r.lookup)] {
                println!(
                    "  {name:<16} max {:.3e}  rms {:.3e}  over {} points; worst at τ_bD = {:.6e}, τ_fD = {:.6e}",
                    s.max, s.rms, s.count, s.worst_back, s.worst_front
                );
            }
            if r.lookup.max > max_error || r.nodes.max > max_error {
                return Err(Failure {
                    message: format!(
                        "{}: max error {:.3e} exceeds --max-error {max_error:e}",
                        file.display(),
                        r.lookup.max.max(r.nodes.max)
                    ),
                    code: 1,
                });
            }
            println!("  ok: within {max_error:e}");
            Ok(())
        }
        Command::Info { file } => {
            let table = load(&file)?;
            let m = table.meta();
            let bytes = std::fs::metadata(&file).map(|m| m.len()).unwrap_or(0);
            println!("file:                 {} ({bytes} bytes)", file.display());
            println!(
                "format version:       {}",
                psi_lookup::format::FORMAT_VERSION
            );
            println!(
                "size:                 {} × {} (back × front)",
                m.width, m.height
            );
            println!("mapping back:         {}", m.mapping_back);
            println!("mapping front:        {}", m.mapping_front);
            println!("precision:            {}", m.precision);
            println!("tolerance:            {:e}", m.tolerance);
            println!("max error estimate:   {:e}", m.max_error_estimate);
            println!("generator:            {}", m.generator);
            Ok(())
        }
        Command::Plot { file, output } => {
            if !output
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("png"))
            {
                return Err(Failure::new(format!(
                    "{}: the plot is a PNG; use a .png file name",
                    output.display()
                )));
            }
            check_output_dir(&output)?;
            let table = load(&file)?;
            crate::plot::write_png(&table, &output)
                .map_err(|e| Failure::new(format!("{}: {e}", output.display())))?;
            eprintln!("wrote {}", output.display());
            Ok(())
        }
    }
}

fn run_bake(args: &BakeArgs) -> Result<(), Failure> {
    let config = args.config()?;
    let format = output_format(&args.output)?;
    let cancel = Arc::new(AtomicBool::new(false));
    {
        let cancel = Arc::clone(&cancel);
        // If a handler cannot be installed (one already is), Ctrl-C simply
        // kills the process; no partial file can exist before the final
        // rename in either case.
        let _ = ctrlc::set_handler(move || cancel.store(true, Ordering::Relaxed));
    }
    if let Some(n) = args.threads {
        if !(1..=MAX_THREADS).contains(&n) {
            return Err(Failure::new(format!(
                "--threads {n}: must be 1 to {MAX_THREADS}"
            )));
        }
    }
    let pool = crate::thread_pool(args.threads.unwrap_or(0))
        .map_err(|e| Failure::new(format!("--threads: {e}")))?;
    let bar = if std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        let bar = indicatif::ProgressBar::new(config.height as u64);
        if let Ok(style) = indicatif::ProgressStyle::with_template(
            "{spinner} baking rows {pos}/{len} [{bar:40}] {elapsed_precise} eta {eta}",
        ) {
            bar.set_style(style.progress_chars("=> "));
        }
        Some(bar)
    } else {
        None
    };
    let start = std::time::Instant::now();
    let tick = || {
        if let Some(b) = &bar {
            b.inc(1);
        }
    };
    let result = pool.install(|| bake::bake(&config, &tick, &cancel));
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let (table, stats) = match result {
        Ok(r) => r,
        Err(crate::BakeError::Interrupted) => {
            return Err(Failure {
                message: "interrupted; nothing written".into(),
                code: 130,
            })
        }
        Err(e) => return Err(Failure::new(e.to_string())),
    };
    let bytes =
        psi_lookup::format::encode(&table, format).map_err(|e| Failure::new(e.to_string()))?;
    if cancel.load(Ordering::Relaxed) {
        return Err(Failure {
            message: "interrupted; nothing written".into(),
            code: 130,
        });
    }
    psi_lookup::format::write_atomically(&args.output, |w| std::io::Write::write_all(w, &bytes))
        .map_err(|e| Failure::new(format!("{}: {e}", args.output.display())))?;
    let n = (config.width * config.height) as f64;
    eprintln!(
        "wrote {} ({}×{}, {}, {} / {}) in {:.2} s; max error estimate {:.2e}, {:.1} evaluations an entry",
        args.output.display(),
        config.width,
        config.height,
        config.precision,
        config.mapping_back,
        config.mapping_front,
        start.elapsed().as_secs_f64(),
        stats.max_error_estimate,
        stats.evaluations as f64 / n
    );
    Ok(())
}
