//! `cargo xtask tables`: rebake every shipped table and rewrite
//! `tables/manifest.toml`. `cargo xtask verify-tables`: check every file
//! against the manifest (checksum, metadata, accuracy) and that a fresh bake
//! reproduces it byte for byte. `cargo xtask study [K]`: the mapping study
//! of docs/accuracy.md.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::AtomicBool;

use psi_bake::bake::{bake, BakeConfig};
use psi_lookup::format::{self, Format};
use psi_lookup::{Precision, PsiTable};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

/// Lookup points per cell and axis for the recorded accuracy.
const VERIFY_SAMPLES: usize = 5;

/// What each shipped table is.
struct Spec {
    stem: &'static str,
    size: usize,
    mapping_back: &'static str,
    mapping_front: &'static str,
    precision: Precision,
    role: &'static str,
}

const SPECS: &[Spec] = &[
    Spec {
        stem: "default-512",
        size: 512,
        mapping_back: psi_bake::bake::DEFAULT_MAPPING_BACK,
        mapping_front: psi_bake::bake::DEFAULT_MAPPING_FRONT,
        precision: Precision::F32,
        role: "default: embedded in psi-lookup (PsiTable::embedded)",
    },
    Spec {
        stem: "moreland-512",
        size: 512,
        mapping_back: "power:1",
        mapping_front: "power:1",
        precision: Precision::F32,
        role: "VTK-compatible: Moreland's γ = x/(1+x) on both axes",
    },
];

#[derive(Debug, Serialize, Deserialize, PartialEq)]
struct Manifest {
    table: Vec<Entry>,
}

#[derive(Debug, Serialize, Deserialize, PartialEq)]
struct Entry {
    file: String,
    role: String,
    sha256: String,
    bytes: u64,
    format: String,
    format_version: u32,
    width: usize,
    height: usize,
    mapping_back: String,
    mapping_front: String,
    precision: String,
    tolerance: f64,
    max_error_estimate: f64,
    max_lookup_error: f64,
    rms_lookup_error: f64,
    generator: String,
}

fn tables_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../tables")
}

fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

fn bake_spec(spec: &Spec) -> Result<PsiTable, String> {
    let config = BakeConfig {
        width: spec.size,
        height: spec.size,
        mapping_back: spec.mapping_back.parse().map_err(|e| format!("{e}"))?,
        mapping_front: spec.mapping_front.parse().map_err(|e| format!("{e}"))?,
        precision: spec.precision,
        tolerance: psi_bake::bake::DEFAULT_TOLERANCE,
    };
    bake(&config, &|| {}, &AtomicBool::new(false))
        .map(|(t, _)| t)
        .map_err(|e| format!("{}: {e}", spec.stem))
}

fn entry(file: &str, role: &str, format: Format, bytes: &[u8], table: &PsiTable) -> Entry {
    let m = table.meta();
    let report = psi_bake::verify::verify(table, VERIFY_SAMPLES);
    Entry {
        file: file.to_owned(),
        role: role.to_owned(),
        sha256: sha256_hex(bytes),
        bytes: bytes.len() as u64,
        format: format.extension().to_owned(),
        format_version: format::FORMAT_VERSION,
        width: m.width,
        height: m.height,
        mapping_back: m.mapping_back.to_string(),
        mapping_front: m.mapping_front.to_string(),
        precision: m.precision.to_string(),
        tolerance: m.tolerance,
        max_error_estimate: m.max_error_estimate,
        max_lookup_error: report.lookup.max,
        rms_lookup_error: report.lookup.rms,
        generator: m.generator.clone(),
    }
}

fn tables() -> Result<(), String> {
    let dir = tables_dir();
    let mut manifest = Manifest { table: Vec::new() };
    for spec in SPECS {
        let table = bake_spec(spec)?;
        for format in [Format::Psit, Format::Exr] {
            let file = format!("{}.{}", spec.stem, format.extension());
            let bytes = format::encode(&table, format).map_err(|e| e.to_string())?;
            let path = dir.join(&file);
            format::write_atomically(&path, |w| std::io::Write::write_all(w, &bytes))
                .map_err(|e| format!("{}: {e}", path.display()))?;
            let e = entry(&file, spec.role, format, &bytes, &table);
            println!(
                "wrote tables/{file}: {}×{} {} / {}, max lookup error {:.3e}",
                e.width, e.height, e.mapping_back, e.mapping_front, e.max_lookup_error
            );
            manifest.table.push(e);
        }
    }
    let text = format!(
        "# The shipped Ψ tables. Written by `cargo xtask tables`; checked by\n\
         # `cargo xtask verify-tables` (and .ci/run). Errors are max/RMS of\n\
         # |bilinear lookup − exact Ψ| at {VERIFY_SAMPLES}×{VERIFY_SAMPLES} points a cell.\n\n{}",
        toml::to_string(&manifest).map_err(|e| e.to_string())?
    );
    let path = dir.join("manifest.toml");
    format::write_atomically(&path, |w| std::io::Write::write_all(w, text.as_bytes()))
        .map_err(|e| format!("{}: {e}", path.display()))?;
    println!("wrote tables/manifest.toml");
    Ok(())
}

fn verify_tables() -> Result<(), String> {
    let dir = tables_dir();
    let path = dir.join("manifest.toml");
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let manifest: Manifest =
        toml::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut failures = Vec::new();
    for spec in SPECS {
        let fresh = bake_spec(spec)?;
        for format in [Format::Psit, Format::Exr] {
            let file = format!("{}.{}", spec.stem, format.extension());
            let Some(recorded) = manifest.table.iter().find(|e| e.file == file) else {
                failures.push(format!("{file}: not in the manifest"));
                continue;
            };
            let bytes = match std::fs::read(dir.join(&file)) {
                Ok(b) => b,
                Err(e) => {
                    failures.push(format!("{file}: {e}"));
                    continue;
                }
            };
            let table = match PsiTable::from_bytes(&bytes) {
                Ok(t) => t,
                Err(e) => {
                    failures.push(format!("{file}: {e}"));
                    continue;
                }
            };
            let now = entry(&file, &recorded.role, format, &bytes, &table);
            if &now != recorded {
                failures.push(format!(
                    "{file}: does not match its manifest entry\n  manifest: {recorded:?}\n  file:     {now:?}"
                ));
            }
            let rebaked = format::encode(&fresh, format).map_err(|e| e.to_string())?;
            if rebaked != bytes {
                failures.push(format!(
                    "{file}: a fresh bake does not reproduce it byte for byte"
                ));
            }
            println!(
                "tables/{file}: sha256 {}…, max lookup error {:.3e}: {}",
                &now.sha256[..12],
                now.max_lookup_error,
                if failures.is_empty() {
                    "ok"
                } else {
                    "see below"
                }
            );
        }
    }
    if manifest.table.len() != 2 * SPECS.len() {
        failures.push(format!(
            "the manifest lists {} tables, the repository ships {}",
            manifest.table.len(),
            2 * SPECS.len()
        ));
    }
    if failures.is_empty() {
        println!("all {} tables verified", manifest.table.len());
        Ok(())
    } else {
        Err(failures.join("\n"))
    }
}

/// The mapping study of docs/accuracy.md: every mapping × size × precision,
/// filled with the closed form (which agrees with the quadrature to ~1e-14,
/// far below f32 rounding), measured by `psi_bake::verify` at `samples`²
/// points a cell. Prints Markdown table rows.
fn study(samples: usize) -> Result<(), String> {
    use psi_bake::bake::fill_exact;
    use psi_lookup::TableMeta;
    let mappings: &[(&str, &str)] = &[
        ("power:1", "power:1"),
        ("power:0.5", "power:0.5"),
        ("power:0.25", "power:0.25"),
        ("power:0.25", "power:0.4"),
        ("power:0.25", "power:0.5"),
        ("power:0.25,scale=2", "power:0.5,scale=3"),
        ("power:0.25,scale=3", "power:0.5,scale=3"),
    ];
    println!("| back | front | size | precision | max error | RMS error | worst at (τ_bD, τ_fD) |");
    println!("|---|---|---|---|---|---|---|");
    for &(mb, mf) in mappings {
        for n in [256usize, 512, 1024] {
            for precision in [Precision::F32, Precision::F16] {
                let is_default = mb == psi_bake::bake::DEFAULT_MAPPING_BACK;
                if precision == Precision::F16 && !(n == 512 && (is_default || mb == "power:1")) {
                    continue;
                }
                let config = BakeConfig {
                    width: n,
                    height: n,
                    mapping_back: mb.parse().map_err(|e| format!("{e}"))?,
                    mapping_front: mf.parse().map_err(|e| format!("{e}"))?,
                    precision,
                    tolerance: psi_bake::bake::DEFAULT_TOLERANCE,
                };
                let meta = TableMeta {
                    width: n,
                    height: n,
                    mapping_back: config.mapping_back,
                    mapping_front: config.mapping_front,
                    precision,
                    tolerance: config.tolerance,
                    max_error_estimate: 0.0,
                    generator: "xtask study".into(),
                };
                let table = PsiTable::new(meta, fill_exact(&config)).map_err(|e| e.to_string())?;
                let r = psi_bake::verify::verify(&table, samples).lookup;
                println!(
                    "| `{mb}` | `{mf}` | {n}² | {precision} | {:.2e} | {:.2e} | ({:.3e}, {:.3e}) |",
                    r.max, r.rms, r.worst_back, r.worst_front
                );
            }
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    let mut args = std::env::args().skip(1);
    let task = args.next().unwrap_or_default();
    let result = match task.as_str() {
        "tables" => tables(),
        "verify-tables" => verify_tables(),
        "study" => match args.next().map(|s| s.parse::<usize>()) {
            None => study(VERIFY_SAMPLES),
            Some(Ok(k)) if (1..=64).contains(&k) => study(k),
            Some(_) => Err("usage: cargo xtask study [SAMPLES 1..=64]".into()),
        },
        _ => Err("usage: cargo xtask <tables|verify-tables|study [SAMPLES]>".into()),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask: error: {e}");
            ExitCode::FAILURE
        }
    }
}
