//! Print what psi-render's readers make of mesh files, one JSON line each:
//! `{"path", "ok": true, "points": [x, y, z, …], "tets": [i, j, k, l, …],
//! "scalars": […]}` or `{"path", "ok": false, "error"}`. A file is read as
//! legacy `.vtk` when its name ends in `.vtk` or `--legacy` is given, else
//! as VTK XML; the scalar is `--scalar NAME` (default `density`).
//!
//! `fuzz/vtk_differential.py` compares these lines with what VTK's own
//! readers make of the same files.
//!
//! ```sh
//! cargo run --release -p psi-render --example mesh_json -- [--legacy] [--scalar NAME] FILE...
//! ```

use psi_render::mesh;
use std::io::Write as _;
use std::path::Path;

fn main() {
    // vtkio panics on some malformed files; the reader contains that and
    // returns an error, which is what this prints, not the panic message.
    std::panic::set_hook(Box::new(|_| {}));
    let mut legacy = false;
    let mut scalar = "density".to_string();
    let mut files = Vec::new();
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        match arg.as_str() {
            "--legacy" => legacy = true,
            "--scalar" => match args.next() {
                Some(name) => scalar = name,
                None => {
                    eprintln!("mesh_json: --scalar needs a name");
                    std::process::exit(2);
                }
            },
            _ => files.push(arg),
        }
    }
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    for file in files {
        let is_legacy = legacy || file.to_ascii_lowercase().ends_with(".vtk");
        let value = match std::fs::read(Path::new(&file)) {
            Err(e) => serde_json::json!({"path": file, "ok": false, "error": e.to_string()}),
            Ok(bytes) => match mesh::from_bytes(&bytes, is_legacy, &scalar) {
                Err(e) => serde_json::json!({"path": file, "ok": false, "error": e.to_string()}),
                Ok(m) => serde_json::json!({
                    "path": file,
                    "ok": true,
                    "points": m.points.iter().flatten().collect::<Vec<_>>(),
                    "tets": m.tets.iter().flatten().collect::<Vec<_>>(),
                    "scalars": m.scalars,
                }),
            },
        };
        if writeln!(out, "{value}").is_err() {
            std::process::exit(1);
        }
    }
}
