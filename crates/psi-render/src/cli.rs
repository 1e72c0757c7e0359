//! The `psi-render` command line.

use crate::camera::{Camera, V3};
use crate::integrate::RenderStats;
use crate::mesh::{self, Encoding};
use crate::tf::{ControlPoint, TransferFunction};
use crate::traverse::Scene;
use crate::{generate, image, integrate, reference, Error};
use clap::{Parser, Subcommand};
use psi_lookup::PsiTable;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

/// Unstructured tetrahedral volume rendering with partial pre-integration.
#[derive(Debug, Parser)]
#[command(name = "psi-render", version, about)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Render a tetrahedral mesh (.vtu or .vtk) to an 8-bit PNG.
    Render(RenderArgs),
    /// Write a built-in test mesh (.vtu or .vtk).
    Generate(GenerateArgs),
    /// Print the largest per-channel difference of two PNGs, in 1/255 steps.
    Diff {
        /// First image.
        a: PathBuf,
        /// Second image.
        b: PathBuf,
    },
}

#[derive(Debug, clap::Args)]
struct RenderArgs {
    /// The mesh: VTK XML unstructured grid (.vtu) or legacy VTK (.vtk).
    mesh: PathBuf,
    /// Name of the point-data scalar array to render.
    #[arg(long)]
    scalar: String,
    /// Transfer function JSON; default: a ramp over the scalar's range.
    #[arg(long)]
    tf: Option<PathBuf>,
    /// Image size, W or WxH.
    #[arg(long, default_value = "512")]
    size: String,
    /// Eye position X,Y,Z; default: in front of the mesh's bounds along +Z.
    #[arg(long, allow_hyphen_values = true)]
    camera_position: Option<String>,
    /// Focal point X,Y,Z; default: the center of the mesh's bounds.
    #[arg(long, allow_hyphen_values = true)]
    focal_point: Option<String>,
    /// View-up X,Y,Z.
    #[arg(long, allow_hyphen_values = true, default_value = "0,1,0")]
    view_up: String,
    /// Vertical field of view in degrees (VTK's view angle).
    #[arg(long, default_value_t = 30.0, allow_hyphen_values = true)]
    view_angle: f64,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Render by brute-force ray marching with this many samples per unit
    /// length instead (no Ψ), for comparison.
    #[arg(long, allow_hyphen_values = true)]
    reference: Option<f64>,
    /// Ψ table (.psit or .exr); default: the table built into psi-lookup.
    #[arg(long)]
    table: Option<PathBuf>,
    /// Render this many times and report the fastest (benchmarking).
    #[arg(long, default_value_t = 1)]
    repeat: usize,
    /// Output PNG.
    #[arg(short, long)]
    output: PathBuf,
}

#[derive(Debug, clap::Args)]
struct GenerateArgs {
    /// marschner-lobb, blob or torus.
    name: String,
    /// Voxels a side (each cut into 6 tetrahedra).
    #[arg(long, default_value_t = 32)]
    resolution: usize,
    /// binary or zlib for .vtu; ascii or binary for .vtk.
    #[arg(long, default_value = "binary")]
    encoding: String,
    /// Output mesh, .vtu or .vtk.
    #[arg(short, long)]
    output: PathBuf,
}

/// Run the command line; `Ok` carries nothing, errors are one line each.
pub fn run(cli: Cli) -> Result<(), Error> {
    run_cancellable(cli, &AtomicBool::new(false))
}

/// [`run`], with a render that stops with [`Error::Cancelled`] (and writes
/// nothing) once `cancel` is set, as the binary's Ctrl-C handler does.
pub fn run_cancellable(cli: Cli, cancel: &AtomicBool) -> Result<(), Error> {
    match cli.command {
        Command::Render(args) => render(args, cancel),
        Command::Generate(args) => generate_cmd(args),
        Command::Diff { a, b } => {
            let (ia, ib) = (image::read_png(&a)?, image::read_png(&b)?);
            let d = ia.max_abs_diff(&ib).ok_or_else(|| {
                Error::Usage(format!(
                    "{} is {}x{} but {} is {}x{}",
                    a.display(),
                    ia.width,
                    ia.height,
                    b.display(),
                    ib.width,
                    ib.height
                ))
            })?;
            let _ = writeln!(std::io::stdout(), "max difference: {:.0}/255", d * 255.0);
            Ok(())
        }
    }
}

fn parse_v3(flag: &str, s: &str) -> Result<V3, Error> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let bad = || Error::Usage(format!("--{flag} \"{s}\": expected three numbers X,Y,Z"));
    if parts.len() != 3 {
        return Err(bad());
    }
    let mut v = [0.0; 3];
    for k in 0..3 {
        v[k] = parts[k].parse::<f64>().map_err(|_| bad())?;
        if !v[k].is_finite() {
            return Err(bad());
        }
    }
    Ok(v)
}

/// Parse `W` or `WxH`.
pub fn parse_size(s: &str) -> Result<(usize, usize), Error> {
    let bad = || {
        Error::Usage(format!(
            "--size \"{s}\": expected W or WxH, e.g. 512 or 640x480"
        ))
    };
    let (w, h) = match s.split_once(['x', 'X']) {
        Some((w, h)) => (
            w.trim().parse().map_err(|_| bad())?,
            h.trim().parse().map_err(|_| bad())?,
        ),
        None => {
            let w: usize = s.trim().parse().map_err(|_| bad())?;
            (w, w)
        }
    };
    if w == 0 || h == 0 || w > crate::traverse::MAX_SIDE || h > crate::traverse::MAX_SIDE {
        return Err(Error::Usage(format!(
            "--size \"{s}\": each side must be between 1 and {}",
            crate::traverse::MAX_SIDE
        )));
    }
    Ok((w, h))
}

fn default_tf(range: (f64, f64), diag: f64) -> Result<TransferFunction, Error> {
    let (lo, mut hi) = range;
    // A transfer function takes values up to 1e30 (tf.rs); meshes at the
    // ends of f32 (seeds of fuzz/make_seeds.py) need one of their own.
    if lo.abs() > 1e30 || hi.abs() > 1e30 {
        return Err(Error::Usage(format!(
            "the mesh's scalars run from {lo:e} to {hi:e}, beyond the ±1e30 a transfer \
             function takes, so there is no default one: pass --tf (scalars beyond its \
             points take the end values)"
        )));
    }
    if hi <= lo {
        hi = lo + 1.0;
    }
    let tau = 8.0 / diag.max(1e-30);
    if 2.0 * tau > 1e30 {
        return Err(Error::Usage(format!(
            "the mesh is {diag:e} across, too small for the default transfer function \
             (its attenuation, 16 over that, would exceed 1e30): pass --tf, or scale the mesh"
        )));
    }
    let at = |f: f64| lo + (hi - lo) * f;
    TransferFunction::new(vec![
        ControlPoint {
            scalar: at(0.0),
            color: [0.0, 0.0, 0.0],
            attenuation: 0.0,
        },
        ControlPoint {
            scalar: at(0.35),
            color: [0.1, 0.3, 1.0],
            attenuation: 0.3 * tau,
        },
        ControlPoint {
            scalar: at(0.7),
            color: [1.0, 0.6, 0.1],
            attenuation: 0.8 * tau,
        },
        ControlPoint {
            scalar: at(1.0),
            color: [1.0, 1.0, 0.9],
            attenuation: 2.0 * tau,
        },
    ])
}

fn render(args: RenderArgs, cancel: &AtomicBool) -> Result<(), Error> {
    let (w, h) = parse_size(&args.size)?;
    if args.repeat == 0 || args.repeat > 1000 {
        return Err(Error::Usage("--repeat must be between 1 and 1000".into()));
    }
    if let Some(s) = args.reference {
        if !(s.is_finite() && s > 0.0 && s <= reference::MAX_SAMPLES) {
            return Err(Error::Usage(format!(
                "--reference {s}: the sample rate must be a number in (0, {}]",
                reference::MAX_SAMPLES
            )));
        }
    }
    let view_up = parse_v3("view-up", &args.view_up)?;
    let cam_pos = args
        .camera_position
        .as_deref()
        .map(|s| parse_v3("camera-position", s))
        .transpose()?;
    let focal = args
        .focal_point
        .as_deref()
        .map(|s| parse_v3("focal-point", s))
        .transpose()?;
    // Parse the transfer function and table before the (slow) mesh.
    let tf_given = args.tf.as_deref().map(TransferFunction::load).transpose()?;
    let loaded_table;
    let table: &PsiTable = match &args.table {
        Some(p) => {
            loaded_table = PsiTable::load(p)?;
            &loaded_table
        }
        None => PsiTable::embedded(),
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads.unwrap_or(0))
        .build()
        .map_err(|e| Error::Usage(format!("cannot start threads: {e}")))?;
    if args.threads.is_some_and(|t| t > 1024) {
        return Err(Error::Usage("--threads must be at most 1024".into()));
    }

    let t0 = std::time::Instant::now();
    let mesh = mesh::read(&args.mesh, &args.scalar)?;
    let scene = pool.install(|| Scene::new(&mesh)).map_err(|e| match e {
        Error::Mesh { message, .. } => Error::Mesh {
            path: args.mesh.clone(),
            message,
        },
        other => other,
    })?;
    let load_time = t0.elapsed();
    let (lo, hi) = scene.bounds();
    let center = [0, 1, 2].map(|k| 0.5 * (lo[k] + hi[k]));
    let diag = ((hi[0] - lo[0]).powi(2) + (hi[1] - lo[1]).powi(2) + (hi[2] - lo[2]).powi(2)).sqrt();
    let tf = match tf_given {
        Some(tf) => tf,
        None => default_tf(mesh.scalar_range(), diag)?,
    };
    let focal = focal.unwrap_or(center);
    let cam_pos = cam_pos.unwrap_or_else(|| {
        let dist = 0.5 * diag / (args.view_angle.to_radians() * 0.5).tan().max(1e-6) * 1.1;
        [focal[0], focal[1], focal[2] + dist.max(1e-30)]
    });
    let camera = Camera::new(cam_pos, focal, view_up, args.view_angle)?;
    drop(mesh);

    let mut best: Option<(integrate::Image, RenderStats)> = None;
    for _ in 0..args.repeat {
        let r = pool.install(|| match args.reference {
            Some(s) => reference::render_cancellable(&scene, &tf, &camera, w, h, s, cancel),
            None => integrate::render_cancellable(&scene, &tf, &camera, w, h, table, cancel),
        })?;
        if best.as_ref().is_none_or(|b| r.1.wall < b.1.wall) {
            best = Some(r);
        }
    }
    let Some((img, stats)) = best else {
        return Err(Error::Usage("nothing rendered".into()));
    };
    if cancel.load(Ordering::Relaxed) {
        return Err(Error::Cancelled);
    }
    image::write_png(&args.output, &img)?;
    if let Some(pairs) = scene.overlaps_untested() {
        let _ = writeln!(
            std::io::stdout(),
            "note: cells not tested for overlaps ({pairs} candidate pairs, more than {} a cell)",
            crate::traverse::MAX_OVERLAP_PAIRS_PER_CELL
        );
    }
    print_stats(&stats, &args, load_time, w, h, scene.num_boundary_faces());
    Ok(())
}

fn print_stats(
    s: &RenderStats,
    args: &RenderArgs,
    load: std::time::Duration,
    w: usize,
    h: usize,
    bfaces: usize,
) {
    let mut out = std::io::stdout().lock();
    // A closed stdout (e.g. `| head`) is not an error of the render.
    macro_rules! say { ($($a:tt)*) => { let _ = writeln!(out, $($a)*); } }
    let mode = match args.reference {
        Some(r) => format!("reference ray marching, {r} samples/unit"),
        None => format!(
            "partial pre-integration, {} kernel",
            psi_lookup::Kernel::active().name()
        ),
    };
    say!(
        "rendered {w}x{h} ({} rays) of {} tetrahedra ({bfaces} boundary faces) in {:.4} s on {} threads [{mode}]",
        s.rays,
        s.tets,
        s.wall.as_secs_f64(),
        s.threads
    );
    say!(
        "rays/s: {:.3e}   tetrahedra/s: {:.3e}   cell segments: {} ({:.3e}/s)",
        s.rays_per_sec(),
        s.tets_per_sec(),
        s.cells_crossed,
        s.cells_crossed as f64 / s.wall.as_secs_f64()
    );
    if args.reference.is_none() {
        let total = s.traversal_secs + s.integration_secs;
        say!(
            "time split (thread time): traversal {:.1}%, integration {:.1}% ({} segments integrated); camera setup {:.1} ms; mesh load {:.1} ms",
            100.0 * s.traversal_secs / total.max(1e-30),
            100.0 * s.integration_secs / total.max(1e-30),
            s.segments,
            s.setup.as_secs_f64() * 1e3,
            load.as_secs_f64() * 1e3
        );
    }
    say!("wrote {}", args.output.display());
}

fn generate_cmd(args: GenerateArgs) -> Result<(), Error> {
    let ext = args
        .output
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    let encoding = match (ext.as_str(), args.encoding.as_str()) {
        ("vtu", "binary") => Encoding::Binary,
        ("vtu", "zlib") => Encoding::Zlib,
        ("vtk", "ascii") => Encoding::LegacyAscii,
        ("vtk", "binary") => Encoding::LegacyBinary,
        ("vtu" | "vtk", e) => {
            return Err(Error::Usage(format!(
                "--encoding {e}: use binary or zlib for .vtu, ascii or binary for .vtk"
            )))
        }
        _ => {
            return Err(Error::Usage(format!(
                "{}: the output must end in .vtu or .vtk",
                args.output.display()
            )))
        }
    };
    let mesh = generate::generate(&args.name, args.resolution)?;
    mesh::write(&mesh, Path::new(&args.output), encoding)?;
    let _ = writeln!(
        std::io::stdout(),
        "wrote {} ({} points, {} tetrahedra, scalar \"{}\")",
        args.output.display(),
        mesh.points.len(),
        mesh.tets.len(),
        mesh.scalar_name
    );
    Ok(())
}
